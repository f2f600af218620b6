"""The steps of a series from paths and globs, and the frame name of each step.

An input is one of:
- a step (plotfile folder or Header, fort.q/t/bNNNN, .npz): that step;
- a glob (quote it for the shell): its matches that are AMR data, by number;
- a folder that is not a plotfile: every step of the series found in it
  (amrstitch.series.discover: pltNNNNN folders, fort.qNNNN frames, numbered .npz);
and with ``whole_series`` every step input stands for its whole series.
Steps are known by their canonical path (a plotfile's folder, an AMRClaw frame's fort.q
file), so fort.t0003 and fort.q0003 are one step; repeats are dropped.
"""

from __future__ import annotations

import glob
import os
import re
from collections.abc import Iterable
from pathlib import Path

from .._core import HierarchyError
from ..cli import file_stem
from ..io import detect_format
from ..series import canonical_path, discover

_NUMBERS = re.compile(r"(\d+)")


def _natural_key(path: str) -> list:
    return [int(p) if p.isdigit() else p for p in _NUMBERS.split(path)]


def _has_magic(s: str) -> bool:
    return any(c in s for c in "*?[")


def _is_step(path: str) -> bool:
    try:
        detect_format(path)
    except HierarchyError:
        return False
    return True


def _series_in_folder(folder: str) -> list[str]:
    """Every step of the first series found in a folder (by name order)."""
    for name in sorted(os.listdir(folder), key=_natural_key):
        p = os.path.join(folder, name)
        if _is_step(p):
            return [s.path for s in discover(p)]
    raise FileNotFoundError(f"{folder}: holds no plotfile, fort.qNNNN or .npz step")


def expand_steps(inputs: Iterable[str | os.PathLike], whole_series: bool = False) -> list[str]:
    """Paths of the steps, in the order given (globs and series by number)."""
    found: list[str] = []
    for item in inputs:
        s = os.fspath(item)
        if _has_magic(s):
            matches = [m for m in sorted(glob.glob(s), key=_natural_key) if _is_step(m)]
            if not matches:
                raise FileNotFoundError(f"{s}: the pattern matches no AMR step")
            found += matches
        elif not os.path.exists(s):
            raise FileNotFoundError(f"{s}: no such file or folder")
        elif os.path.isdir(s) and not os.path.isfile(os.path.join(s, "Header")):
            found += _series_in_folder(s)
        elif whole_series:
            found += [step.path for step in discover(s)]
        else:
            detect_format(s)  # a clear error for a file that is no AMR data
            found.append(s)
    steps, seen_paths = [], set()
    for p in found:
        key = canonical_path(p)
        if key not in seen_paths:
            seen_paths.add(key)
            steps.append(str(key) if key.name.startswith("fort.") else p)
    if not steps:
        raise ValueError("no steps given")
    names: dict[str, str] = {}
    for p in steps:
        n = frame_name(p)
        if n in names:
            raise ValueError(f"{names[n]} and {p} would both write frame {n!r}; rename one")
        names[n] = p
    return steps


def frame_name(path: str | os.PathLike) -> str:
    """The frame stem of a step, as `python -m amrstitch render` names its final image:
    plt00100 (or plt00100/Header) -> plt00100, fort.q0003 -> fort_q0003."""
    p = Path(os.path.normpath(path))
    if p.name == "Header":
        p = p.parent
    return file_stem(p.name)
