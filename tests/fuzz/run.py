"""Run one reader's fuzz target under atheris (libFuzzer) for a bounded time.

    python tests/fuzz/run.py TARGET [--seconds 25] [--runs N] [--seed S] [--timeout 10]
                             [--rss-mb 3072] [--work build/fuzz] [libFuzzer flags...]

TARGET is one of targets.make_targets(): plotfile, amrclaw_ascii, amrclaw_binary, npz.
The seeds are every file of every base (written to WORK/TARGET/seeds) plus the
regression corpus tests/fuzz/corpus/TARGET/; new coverage goes to WORK/TARGET/corpus.
A finding (an exception outside the allowed types, a crash, an input running past
--timeout seconds, memory past --rss-mb) ends the run with a non-zero status and leaves
the input as WORK/TARGET/crash-*, timeout-* or oom-*. Known open findings
(findings.py) are counted and tolerated.
"""

from __future__ import annotations

import argparse
import collections
import json
import shutil
import sys
import time
from pathlib import Path

import atheris
import numpy  # noqa: F401  (imported before instrumentation: never instrument numpy)

with atheris.instrument_imports(include=["amrstitch"]):
    import amrstitch  # noqa: F401

from findings import known  # noqa: E402
from targets import CORPUS, make_targets  # noqa: E402


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("target")
    ap.add_argument("--seconds", type=int, default=25, help="time limit")
    ap.add_argument("--runs", type=int, default=-1, help="input count limit (-1: none)")
    ap.add_argument("--seed", type=int, default=0, help="libFuzzer seed (0: random)")
    ap.add_argument("--timeout", type=int, default=10)
    ap.add_argument("--rss-mb", type=int, default=3072)
    ap.add_argument("--work", type=Path, default=Path("build/fuzz"))
    args, libfuzzer = ap.parse_known_args()
    targets = make_targets()
    if args.target not in targets:
        ap.error(f"unknown target {args.target!r}; choose from {', '.join(targets)}")
    target = targets[args.target]
    work = args.work / target.name
    seeds, corpus = work / "seeds", work / "corpus"
    for d in (seeds, corpus):
        d.mkdir(parents=True, exist_ok=True)
    # The bases live in WORK/TARGET/data (libFuzzer's exit skips any cleanup).
    shutil.rmtree(work / "data", ignore_errors=True)
    target.setup(work / "data")
    for i, s in enumerate(target.seeds()):
        (seeds / f"seed-{i:02d}").write_bytes(s)
    regression = CORPUS / target.name
    counts: collections.Counter[str] = collections.Counter()
    outcomes = work / "outcomes.json"  # libFuzzer exits without atexit: saved as it goes
    last = [0.0]

    def one_input(data: bytes) -> None:
        try:
            outcome = target.run(data)
        except Exception as e:  # noqa: BLE001  (the property decides what is allowed)
            finding = known(target.name, e)
            if finding is None:
                raise
            outcome = f"known:{finding.reproducer}"
        counts[outcome] += 1
        if time.monotonic() - last[0] > 1.0:
            outcomes.write_text(json.dumps(dict(counts), indent=1, sort_keys=True))
            last[0] = time.monotonic()

    argv = [
        sys.argv[0],
        f"-max_total_time={args.seconds}",
        f"-runs={args.runs}",
        f"-seed={args.seed}",
        f"-timeout={args.timeout}",
        f"-rss_limit_mb={args.rss_mb}",
        f"-artifact_prefix={work}/",
        "-max_len=131072",
        "-print_final_stats=1",
        *libfuzzer,
        str(corpus),
        str(seeds),
    ]
    if regression.is_dir():
        argv.append(str(regression))
    atheris.Setup(argv, one_input)
    atheris.Fuzz()


if __name__ == "__main__":
    main()
