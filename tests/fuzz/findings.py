"""Reader bugs the fuzzer found that are reported and not fixed yet.

Each entry names a reproducer in corpus/<target>/ and how the bug shows: the exception
type and a regular expression its message matches. The fuzz run (run.py) tolerates an
input failing this way (it counts it and goes on), so CI stays green while the fix is
pending and fails on anything new; tests/test_fuzz_corpus.py replays each reproducer
and expects it to fail exactly this way (strict xfail), so a fix shows up as XPASS:
then delete the entry here and the reproducer becomes a plain regression test.
"""

from __future__ import annotations

import re
from dataclasses import dataclass


@dataclass(frozen=True)
class Finding:
    reproducer: str  # corpus/<target>/<file>
    exception: str  # type name, e.g. "IndexError"
    message: str  # regular expression searched in str(exception)
    summary: str

    def matches(self, target: str, exc: BaseException) -> bool:
        return (
            self.reproducer.split("/")[0] == target
            and type(exc).__name__ == self.exception
            and re.search(self.message, str(exc)) is not None
        )


OPEN: list[Finding] = [
    Finding(
        "npz/zip-version-not-implemented",
        "NotImplementedError",
        r"zip file version",
        "npz: a zip member whose 'version needed to extract' zipfile does not support "
        "raises NotImplementedError from zipfile.ZipFile (io/npz.py _read_members does "
        "not catch it)",
    ),
    Finding(
        "npz/zip-compression-not-implemented",
        "NotImplementedError",
        r"compression method is not supported",
        "npz: a zip member with an unknown compression method raises NotImplementedError "
        "from ZipFile.open (same cause: io/npz.py does not catch NotImplementedError)",
    ),
    Finding(
        "npz/zip-encrypted-member",
        "RuntimeError",
        r"is encrypted, password required",
        "npz: a zip member with the 'encrypted' flag bit set raises RuntimeError from "
        "ZipFile.open (io/npz.py _read_members does not catch it)",
    ),
    Finding(
        "amrclaw_ascii/level-gap-describe-stopiteration",
        "StopIteration",
        r"^$",
        "amrclaw: describe() of a frame with grids on AMR levels 1 and 3 but none on 2 "
        "raises a bare StopIteration (io/__init__.py describe: next() over the grids of "
        "the missing level); load() of the same frame gives a clear HierarchyError",
    ),
]


def known(target: str, exc: BaseException) -> Finding | None:
    return next((f for f in OPEN if f.matches(target, exc)), None)
