"""The steps of a series from file names and globs, and the frame name of each step.

Kept minimal on purpose: explicit paths keep their order, each glob's matches are sorted
by the numbers in their names (plt00100 after plt00020, fort.q0010 after fort.q0009).
"""

from __future__ import annotations

import glob
import os
import re
from collections.abc import Iterable
from pathlib import Path

from ..cli import file_stem

_NUMBERS = re.compile(r"(\d+)")


def _natural_key(path: str) -> list:
    return [int(p) if p.isdigit() else p for p in _NUMBERS.split(path)]


def _has_magic(s: str) -> bool:
    return any(c in s for c in "*?[")


def expand_steps(inputs: Iterable[str | os.PathLike]) -> list[str]:
    """Paths of the steps: each input is a path, or a glob expanded in numeric order."""
    steps: list[str] = []
    for item in inputs:
        s = os.fspath(item)
        if _has_magic(s):
            found = sorted(glob.glob(s), key=_natural_key)
            if not found:
                raise FileNotFoundError(f"{s}: the pattern matches no file or folder")
            steps += found
        else:
            if not os.path.exists(s):
                raise FileNotFoundError(f"{s}: no such file or folder")
            steps.append(s)
    if not steps:
        raise ValueError("no steps given")
    names = [frame_name(p) for p in steps]
    seen: dict[str, str] = {}
    for p, n in zip(steps, names, strict=True):
        if n in seen:
            raise ValueError(f"{seen[n]} and {p} would both write frame {n!r}; rename one")
        seen[n] = p
    return steps


def frame_name(path: str | os.PathLike) -> str:
    """The frame stem of a step, as `python -m amrstitch render` names its final image:
    plt00100 (or plt00100/Header) -> plt00100, fort.q0003 -> fort_q0003."""
    p = Path(os.path.normpath(path))
    if p.name == "Header":
        p = p.parent
    return file_stem(p.name)
