"""The two kinds of failure the command reports, and their one-line text."""

from __future__ import annotations


class UsageError(Exception):
    """Bad command line: exit status 2."""


class InputError(Exception):
    """Bad input (file, joint, frame, k): exit status 1."""


def one_line(e):
    text = str(e).strip() or type(e).__name__
    return " ".join(text.split())
