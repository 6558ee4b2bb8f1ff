"""docs/cli.md shows what the command prints: every ``$ keyposes ...`` example is run."""

import importlib.util
from pathlib import Path

import pytest

pytest.importorskip("matplotlib")  # the examples write pictures

SCRIPT = Path(__file__).resolve().parents[1] / "docs" / "cli_examples.py"


def load_script():
    spec = importlib.util.spec_from_file_location("cli_examples", SCRIPT)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_the_matcher_takes_dots_for_any_lines():
    m = load_script()
    assert m.matches(["a", "...", "d"], ["a", "b", "c", "d"])
    assert m.matches(["a", "..."], ["a"])
    assert not m.matches(["a", "b"], ["a", "c"])
    assert m.refreshed(["a", "..."], ["x", "y", "z"]) == ["x", "..."]


def test_cli_page_examples_are_true():
    m = load_script()
    assert m.examples(m.PAGE.read_text(encoding="utf-8")), "no examples found"
    stale = m.check()
    assert not stale, "docs/cli.md is stale; run: python docs/cli_examples.py --write\n" + \
        "\n".join(f"$ {c}\n" + "\n".join(got) for c, _, got in stale)
