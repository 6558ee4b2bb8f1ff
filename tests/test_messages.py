"""One message style: an argument that is refused says ``NAME must be ..., got ...``."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

from keyposes.cli import main

SRC = Path(__file__).resolve().parents[1] / "src" / "keyposes"

# "name: expected ..." (the second style); BVH parse errors ("file, line 20: expected a
# number, found ...") describe a file's content, not an argument, and keep their form.
OTHER_STYLE = re.compile(r"""Error\(\s*f?["'](?!\{source\}|\{where\})[^"']{1,40}: expected """)


def test_no_argument_message_in_the_other_style():
    found = [f"{p.relative_to(SRC)}:{t[:m.start()].count(chr(10)) + 1}"
             for p in sorted(SRC.rglob("*.py"))
             for t in [p.read_text()]
             for m in OTHER_STYLE.finditer(t)]
    assert found == []


@pytest.mark.parametrize(("argv", "message"), [
    (["diagram", "x.bvh", "--sigma", "-1"], "--sigma must be a positive number, got '-1'"),
    (["select", "x.bvh", "-k", "1"], "-k must be a whole number >= 2 (both ends), got '1'"),
    (["diagram", "x.bvh", "--max-read", "2X"], "--max-read must be a size such as 500M"),
    (["diagram", "x.bvh", "--frames", "9:3"], "--frames must be START:END with END after "
                                              "START, got '9:3'"),
])
def test_command_line_types_say_option_must_be(argv, message, capsys):
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert message in err and "argument " not in err
