"""Replays the fuzzers' regression corpus (tests/fuzz/corpus/<target>/): every input
that once broke a reader must now load or be rejected with a clear error (the fuzz
property of tests/fuzz/targets.py). Inputs of findings still open (tests/fuzz/
findings.py) are expected to fail exactly as recorded, strictly: a fix makes them
XPASS, which fails until the entry is removed. The seeds (every base file unchanged)
must load."""

import builtins
import faulthandler

import pytest
from fuzz.findings import OPEN
from fuzz.targets import CORPUS, make_targets

TARGETS = make_targets()
OPEN_BY_FILE = {f.reproducer: f for f in OPEN}
CASES = sorted(p for p in CORPUS.glob("*/*") if p.is_file() and p.name != "README.md")
PER_INPUT_S = 30  # a hang fails the run (faulthandler ends the process) instead of stalling


@pytest.fixture(scope="module", autouse=True)
def _cleanup():
    yield
    for t in TARGETS.values():
        t.cleanup()


def replay(name, data):
    faulthandler.dump_traceback_later(PER_INPUT_S, exit=True)
    try:
        return TARGETS[name].run(data)
    finally:
        faulthandler.cancel_dump_traceback_later()


def case_param(path):
    rel = f"{path.parent.name}/{path.name}"
    marks = []
    if rel in OPEN_BY_FILE:
        f = OPEN_BY_FILE[rel]
        raises = getattr(builtins, f.exception, Exception)
        marks.append(
            pytest.mark.xfail(strict=True, raises=raises, reason=f"open finding: {f.summary}")
        )
    return pytest.param(path, id=rel, marks=marks)


def test_every_open_finding_has_its_reproducer():
    missing = [f.reproducer for f in OPEN if not (CORPUS / f.reproducer).is_file()]
    assert not missing


@pytest.mark.parametrize("path", [case_param(p) for p in CASES])
def test_corpus_input_keeps_the_property(path):
    name = path.parent.name
    assert name in TARGETS, f"corpus folder {name} is not a fuzz target"
    try:
        outcome = replay(name, path.read_bytes())
    except Exception as e:
        f = OPEN_BY_FILE.get(f"{name}/{path.name}")
        if f is not None:
            assert f.matches(name, e), f"fails differently than recorded: {e!r}"
        raise
    assert outcome in ("accepted", "rejected")


@pytest.mark.parametrize("name", sorted(TARGETS))
def test_seeds_load(name):
    seeds = TARGETS[name].seeds()
    assert len(seeds) >= 2
    for s in seeds:
        assert replay(name, s) == "accepted"
