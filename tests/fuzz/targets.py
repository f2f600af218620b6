"""Fuzz targets for the readers, one per format, and the property they check.

A target owns one or more *bases*: small complete datasets written once into a work
folder (synthetic ones made with the project's writers, and the real shared data where
it is present). A fuzz input replaces one file of one base: its first byte picks the
base and the file, the rest is the file's new content. The property, for every input:

    amrstitch.load() returns a Hierarchy that passes `check_hierarchy` (and meshes), or
    raises HierarchyError, ValueError or OSError with a non-empty message.

Any other exception type is a finding. Findings already reported and not yet fixed are
listed in `findings.py`; the fuzz run tolerates those (and counts them) so that CI
fails only on new ones, while their reproducers in corpus/<target>/ are replayed by
tests/test_fuzz_corpus.py, strictly expected to fail until the reader is fixed.
"""

from __future__ import annotations

import shutil
import tempfile
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

import amrstitch
from amrstitch.io.amrclaw import ClawGrid, write_amrclaw

HERE = Path(__file__).resolve().parent
CORPUS = HERE / "corpus"
ALLOWED = (amrstitch.HierarchyError, ValueError, OSError)
MESH_CELL_LIMIT = 20_000  # mesh accepted hierarchies up to this size (keeps runs fast)


def shared_data() -> Path:
    """The shared real datasets (see tests/test_readers_data.py)."""
    import sys

    sys.path.insert(0, str(HERE.parent))
    from test_readers_data import DATA

    return DATA


@dataclass
class Base:
    """One dataset: `make(folder)` writes it and returns the path to load."""

    name: str
    make: object  # Callable[[Path], Path]
    files: tuple[str, ...]  # the files an input may replace, relative to `folder`
    folder: Path | None = None  # the entry if it is a folder, else the entry's folder
    entry: Path | None = None
    originals: dict[str, bytes] = field(default_factory=dict)

    def ready(self, root: Path) -> None:
        if self.folder is None:
            (root / self.name).mkdir(parents=True)
            self.entry = self.make(root / self.name)
            self.folder = self.entry if self.entry.is_dir() else self.entry.parent
            self.originals = {f: (self.folder / f).read_bytes() for f in self.files}


@dataclass
class Target:
    name: str
    bases: list[Base]
    root: Path | None = None

    def setup(self, root: Path | None = None) -> None:
        """Write the bases into `root` (which must not exist), or a temporary folder."""
        if self.root is None:
            if root is None:
                root = Path(tempfile.mkdtemp(prefix=f"amrstitch-fuzz-{self.name}-"))
            else:
                root.mkdir(parents=True)
            self.root = root
        for b in self.bases:
            b.ready(self.root)

    def cleanup(self) -> None:
        if self.root is not None:
            shutil.rmtree(self.root, ignore_errors=True)
            self.root = None
            for b in self.bases:
                b.folder = None

    def pick(self, data: bytes) -> tuple[Base, str, bytes]:
        sel = data[0] if data else 0
        base = self.bases[(sel >> 4) % len(self.bases)]
        return base, base.files[(sel & 15) % len(base.files)], data[1:]

    def seeds(self) -> list[bytes]:
        """Every file of every base, unchanged: each seed loads successfully."""
        self.setup()
        out = []
        for bi, b in enumerate(self.bases):
            for fi, f in enumerate(b.files):
                out.append(bytes([(bi << 4) | fi]) + b.originals[f])
        return out

    def run(self, data: bytes) -> str:
        """Describe and load the input: 'accepted' (it loaded), 'rejected', or the
        exception that breaks the property propagates."""
        self.setup()
        base, name, content = self.pick(data)
        path = base.folder / name
        path.write_bytes(content)
        try:
            _allowed(amrstitch.io.describe, base.entry)  # what the add-on calls first
            h = _allowed(amrstitch.load, base.entry)
            if h is None:
                return "rejected"
            check_hierarchy(h)
            if h.num_cells <= MESH_CELL_LIMIT:
                mesh = _allowed(amrstitch.Mesh, h)
                if mesh is None:
                    return "rejected"
                mesh.sample(np.asarray(h.origin)[None, :] + np.asarray(h.dx(0)) * 1.5)
            return "accepted"
        finally:
            path.write_bytes(base.originals[name])


def _allowed(fn, *args):
    """fn(*args), or None when it raises an allowed error (which must say something)."""
    try:
        return fn(*args)
    except ALLOWED as e:
        if not str(e).strip():
            raise AssertionError(f"{type(e).__name__} without a message") from e
        return None


def check_hierarchy(h: amrstitch.Hierarchy) -> None:
    """What a returned Hierarchy must be: consistent boxes, data and metadata."""
    assert h.num_levels >= 1
    assert h.field in h.fields, (h.field, h.fields)
    total = 0
    for lev in range(h.num_levels):
        dlo, dhi = (np.asarray(v) for v in h.domain(lev))
        boxes = h.boxes(lev)
        assert len(boxes) >= 1, f"level {lev} has no boxes"
        for b in range(len(boxes)):
            lo, hi = boxes[b]
            d = np.asarray(h.data(lev, b))
            assert d.shape == tuple(int(v) for v in hi - lo + 1), (lev, b, d.shape)
            assert np.all(lo >= dlo) and np.all(hi <= dhi), (lev, b)
            assert not np.isinf(d).any(), (lev, b)
            total += d.size
    assert total == h.num_cells
    assert np.all(np.isfinite(h.origin)) and np.all(np.asarray(h.dx(0)) > 0)


# ------------------------------------------------------------------------ the bases


def _field(shape: tuple[int, ...], seed: int) -> np.ndarray:
    return np.random.default_rng(seed).random(shape) + 0.5


def _plotfile(dtype: str, per_file: int | None):
    def make(folder: Path) -> Path:
        boxes = [
            (0, (0, 0, 0), (5, 5, 5), {"rho": _field((6, 6, 6), 1), "p": _field((6, 6, 6), 2)}),
            (1, (4, 4, 4), (7, 7, 7), {"rho": _field((4, 4, 4), 3), "p": _field((4, 4, 4), 4)}),
        ]
        return amrstitch.write_plotfile(
            boxes, folder / "plt", ratios=[2], dtype=dtype, boxes_per_file=per_file
        )

    return make


def _copy_real_plotfile(name: str):
    def make(folder: Path) -> Path:
        return Path(shutil.copytree(shared_data() / "amrex" / name, folder / name))

    return make


_PLT = ("Header", "Level_0/Cell_H", "Level_1/Cell_H", "Level_0/Cell_D_00000")


def _claw_grids(meqn: int) -> list[ClawGrid]:
    rng = np.random.default_rng(5)
    g1 = ClawGrid(1, 1, (4, 4, 4), (0.0, 0.0, 0.0), (0.25, 0.25, 0.25))
    g2 = ClawGrid(7, 2, (4, 2, 4), (0.25, 0.25, 0.25), (0.125, 0.125, 0.125))
    for g in (g1, g2):
        g.data = rng.random((meqn, *g.n)) + 0.5
    return [g1, g2]


_CLAW_DATA = """\
3                    =: num_dim
0.0 0.0 0.0          =: lower
1.0 1.0 1.0          =: upper
4 4 4                =: num_cells
"""
_AMR_DATA = """\
3                    =: amr_levels_max
2 2                  =: refinement_ratios_x
2 2                  =: refinement_ratios_y
2 2                  =: refinement_ratios_z
"""


def _amrclaw(fmt: str, meqn: int, with_data_files: bool):
    def make(folder: Path) -> Path:
        q = write_amrclaw(_claw_grids(meqn), folder, 0, time=0.5, format=fmt, nghost=2)
        if with_data_files:
            (folder / "claw.data").write_text(_CLAW_DATA)
            (folder / "amr.data").write_text(_AMR_DATA)
        return q

    return make


def _npz(compress: bool):
    def make(folder: Path) -> Path:
        h = amrstitch.Hierarchy.from_arrays(
            (0.0, 0.0, 0.0),
            0.5,
            [2],
            [
                (0, (0, 0, 0), (5, 5, 5), _field((6, 6, 6), 6)),
                (1, (4, 4, 4), (7, 7, 7), _field((4, 4, 4), 7)),
            ],
            field="rho",
            fields=["rho"],
        )
        return amrstitch.save_npz(h, folder / "h.npz", compress=compress)

    return make


def make_targets() -> dict[str, Target]:
    claw = ("fort.t0000", "fort.q0000", "claw.data", "amr.data")
    plot_bases = [
        Base("plt_f8", _plotfile("<f8", None), _PLT),
        Base("plt_f4_big", _plotfile(">f4", 1), _PLT),
    ]
    if (shared_data() / "amrex" / "plt2_F" / "Header").is_file():
        plot_bases.append(Base("plt2_F", _copy_real_plotfile("plt2_F"), _PLT))
    return {
        "plotfile": Target("plotfile", plot_bases),
        "amrclaw_ascii": Target(
            "amrclaw_ascii",
            [
                Base("ascii", _amrclaw("ascii", 2, True), claw),
                Base("ascii_euler", _amrclaw("ascii", 5, False), claw[:2]),
            ],
        ),
        "amrclaw_binary": Target(
            "amrclaw_binary",
            [
                Base("binary64", _amrclaw("binary64", 2, True), (*claw[:2], "fort.b0000")),
                Base("binary32", _amrclaw("binary32", 1, False), (*claw[:2], "fort.b0000")),
            ],
        ),
        "npz": Target(
            "npz",
            [Base("stored", _npz(False), ("h.npz",)), Base("deflated", _npz(True), ("h.npz",))],
        ),
    }
