"""`python -m amrstitch render ...` (see amrstitch.cli)."""

import sys

from .cli import main

sys.exit(main())
