"""Run the command-line examples of docs/cli.md and check (or rewrite) the output they show.

    python docs/cli_examples.py            # check: exit status 1 and a diff if one is stale
    python docs/cli_examples.py --write    # rewrite the outputs shown in docs/cli.md

An example is an indented block whose first line is ``    $ keyposes ...``; the lines after it,
up to a blank line, are what it prints (stderr's notes first, then stdout, as a terminal shows
them when the run is quick). A line ``...`` stands for any number of lines. The examples run
in a temporary folder holding ``jumps.bvh.gz``, the bundled CMU clip. ``tests/test_docs.py``
runs the check, so the page cannot go stale unnoticed.
"""

from __future__ import annotations

import contextlib
import io
import os
import shlex
import shutil
import sys
import tempfile
from pathlib import Path

PAGE = Path(__file__).with_name("cli.md")
PROMPT = "    $ "
ANY = "..."


def examples(text):
    """(first line index, command, documented output lines) of each example in ``text``."""
    lines = text.split("\n")
    out = []
    i = 0
    while i < len(lines):
        if lines[i].startswith(PROMPT + "keyposes"):
            j = i + 1
            while j < len(lines) and lines[j].startswith("    ") and lines[j].strip():
                j += 1
            shown = [ln[4:] for ln in lines[i + 1 : j]]
            out.append((i, lines[i][len(PROMPT):], shown))
            i = j
        else:
            i += 1
    return out


def run(command, folder):
    """What ``command`` prints (stderr, then stdout) when run in ``folder``."""
    from keyposes.cli import main

    argv = shlex.split(command)
    assert argv[0] == "keyposes", command
    out, err = io.StringIO(), io.StringIO()
    here = os.getcwd()
    os.chdir(folder)
    try:
        with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
            main(argv[1:])
    finally:
        os.chdir(here)
    return err.getvalue().splitlines() + out.getvalue().splitlines()


def matches(shown, got):
    """True when ``got`` is ``shown``, each ``...`` line standing for any lines."""
    if not shown:
        return not got
    if shown[0] == ANY:
        return any(matches(shown[1:], got[i:]) for i in range(len(got) + 1))
    return bool(got) and got[0] == shown[0] and matches(shown[1:], got[1:])


def refreshed(shown, got):
    """``got`` cut as ``shown`` was: as many lines before a ``...`` line as it kept."""
    if ANY not in shown:
        return got
    keep = shown.index(ANY)
    return got[:keep] + [ANY] if len(got) > keep else got


def check(write=False):
    """The stale examples as (command, shown, got); with ``write``, the page is rewritten."""
    from keyposes._sample import sample_path

    text = PAGE.read_text(encoding="utf-8")
    lines = text.split("\n")
    stale = []
    with tempfile.TemporaryDirectory() as folder:
        shutil.copy(sample_path("jumps"), Path(folder) / "jumps.bvh.gz")
        for first, command, shown in reversed(examples(text)):
            got = run(command, folder)
            if not matches(shown, got):
                stale.append((command, shown, got))
                new = ["    " + ln for ln in refreshed(shown, got)]
                lines[first + 1 : first + 1 + len(shown)] = new
    if write and stale:
        PAGE.write_text("\n".join(lines), encoding="utf-8")
    return stale[::-1]


def main(argv):
    os.environ.setdefault("MPLBACKEND", "Agg")
    write = "--write" in argv
    stale = check(write=write)
    for command, shown, got in stale:
        print(f"$ {command}\n  shown:\n" + "\n".join(f"    {ln}" for ln in shown)
              + "\n  prints:\n" + "\n".join(f"    {ln}" for ln in got))
    if write:
        print(f"{len(stale)} example(s) rewritten in {PAGE}")
        return 0
    return 1 if stale else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
