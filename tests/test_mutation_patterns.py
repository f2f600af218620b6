"""bench/mutations.py plants bugs by exact text replacement in the native core; every
pattern must still occur exactly once, or a refactor has silently disabled a mutation."""

import importlib.util
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def load_mutations():
    spec = importlib.util.spec_from_file_location("mutations", ROOT / "bench" / "mutations.py")
    mod = importlib.util.module_from_spec(spec)
    sys.modules["mutations"] = mod  # dataclasses look their module up there
    spec.loader.exec_module(mod)
    return mod


def test_every_mutation_pattern_applies_to_the_current_core():
    mod = load_mutations()
    assert mod.check_patterns() == []
    # The three bugs of issue 11 are in the list.
    names = {m.name for m in mod.MUTATIONS}
    assert {"yz_swap", "newton_1", "back_to_front"} <= names


def test_the_check_notices_a_refactor(tmp_path):
    mod = load_mutations()
    for f in {m.file for m in mod.MUTATIONS}:
        (tmp_path / f).write_text((mod.CORE / f).read_text().replace("sh.shade(", "shade("))
    problems = mod.check_patterns(tmp_path)
    assert any(p.startswith("yz_swap:") for p in problems)
