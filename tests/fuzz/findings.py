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
    # None open: the reader bugs found so far are fixed; their reproducers in corpus/ are
    # plain regression tests now.
]


def known(target: str, exc: BaseException) -> Finding | None:
    return next((f for f in OPEN if f.matches(target, exc)), None)
