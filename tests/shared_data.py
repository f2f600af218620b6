"""Where the shared real datasets are: ../shared/data beside the checkout (a worktree
has a link there), else /work/shared/data."""

from pathlib import Path

DATA = Path(__file__).resolve().parents[1] / ".." / "shared" / "data"
if not DATA.exists():
    DATA = Path("/work/shared/data")
