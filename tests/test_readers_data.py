"""Where the shared real datasets live, for all reader tests (imported by them).

The project checkout sits next to ``shared/`` (``/work/main`` -> ``/work/shared``);
helper worktrees sit one level deeper, so the first ancestor of this file that has
``shared/data`` wins. ``AMRSTITCH_DATA`` overrides it.
"""

import os
from pathlib import Path


def find_data() -> Path:
    if os.environ.get("AMRSTITCH_DATA"):
        return Path(os.environ["AMRSTITCH_DATA"])
    repo_root = Path(__file__).resolve().parent.parent
    for base in [repo_root.parent, *repo_root.parent.parents]:
        if (base / "shared" / "data" / "README.md").is_file():
            return base / "shared" / "data"
    return repo_root.parent / "shared" / "data"


DATA = find_data()
AMREX = DATA / "amrex"
CLAW = DATA / "amrclaw" / "euler_3d_radial_r22"


def test_shared_data_is_present():
    assert (AMREX / "plt2_F" / "Header").is_file()
    assert (AMREX / "plt_eb_3d" / "Header").is_file()
    assert (CLAW / "fort.q0003").is_file()
