"""The MOTION section of a BVH file: rows of numbers, parsed as vectorised numpy passes.

No Python object per number, so files with 100,000 frames load in about a second. Errors name
the line and quote at most a short excerpt (:func:`clip`).
"""

from __future__ import annotations

import warnings

import numpy as np

from keyposes.exceptions import BVHError, BVHWarning

__all__ = ["clip", "parse_motion", "show"]

SHOWN = 40  # characters of a token or name quoted in a message


def clip(text: str, limit: int = SHOWN) -> str:
    """At most ``limit`` characters of ``text`` (messages quote excerpts, never a file)."""
    return text if len(text) <= limit else text[: limit - 3] + "..."


def show(tok: bytes | None) -> str:
    if tok is None:
        return "end of file"
    return repr(clip(tok.decode("utf-8", "replace")))


def parse_motion(data: bytes, body_start: int, body_line: int, n_ch: int, n_header: int,
                 source: str) -> tuple[np.ndarray, np.ndarray]:
    """The motion rows as an (N, C) float64 array, parsed without Python objects per number,
    and the line number of each row."""
    buf = np.frombuffer(data, dtype=np.uint8, offset=min(body_start, len(data)))
    base = body_line
    where = f"{source}, line"

    # Validate the bytes: only whitespace and characters of numbers. Cheap comparisons pick
    # the few candidates (tabs, newlines, letters, ...), a table look-up checks them.
    rare = (buf > 57) | (buf < 43) | (buf == 44) | (buf == 47)
    rare &= buf != 32
    cand = np.flatnonzero(rare)
    bad = cand[~_ALLOWED[buf[cand]]]
    newlines = cand[buf[cand] == 10]
    if bad.size:
        line, tok = _token_at(data, body_start, newlines, int(bad[0]))
        raise BVHError(f"{where} {base + line}: expected a number, found {show(tok)}")

    ws = buf <= 32  # all that is left below '!' is whitespace
    if buf.size:
        starts_mask = ~ws
        starts_mask[1:] &= ws[:-1]
        starts = np.flatnonzero(starts_mask)
    else:
        starts = np.zeros(0, dtype=np.intp)
    line_of = np.searchsorted(newlines, starts)  # 0-based line within the body
    counts = np.bincount(line_of, minlength=newlines.size + 1)
    row_lines = np.flatnonzero(counts)
    if row_lines.size == 0:
        raise BVHError(f"{where} {base}: expected motion data rows, found no frames")
    wrong = counts[row_lines] != n_ch
    if wrong.any():
        i = int(row_lines[np.argmax(wrong)])
        raise BVHError(
            f"{where} {base + i}: expected {n_ch} values in a motion row "
            f"(one per channel), found {int(counts[i])}"
        )

    # Turn the whitespace byte just before each token (but the first) into ',': numpy's
    # strict comma-separated parser then reads exactly one number per token and skips the
    # other whitespace (with a space separator it would also match zero whitespace).
    marked = buf.copy()
    marked[starts[1:] - 1] = 44  # ','
    text = marked.tobytes()
    del marked, ws, rare
    try:
        # NumPy >= 2 raises on unparsable text; older versions warn and stop early, which
        # the count check below catches (commas are mandatory, so a token never gives two).
        values = np.fromstring(text, dtype=np.float64, sep=",")
    except ValueError:
        values = None
    if values is None or values.size != starts.size:
        line, tok = _first_bad_number(data, body_start, newlines, starts, line_of)
        raise BVHError(f"{where} {base + line}: expected a number, found {show(tok)}")
    values = values.reshape(row_lines.size, n_ch)
    finite = np.isfinite(values)
    if not finite.all():
        r, c = np.unravel_index(int(np.argmin(finite)), finite.shape)
        kind = "NaN" if np.isnan(values[r, c]) else "an infinite value"
        raise BVHError(
            f"{where} {base + int(row_lines[r])}: expected finite channel values, "
            f"found {kind} in column {c + 1}"
        )
    if row_lines.size != n_header:
        warnings.warn(
            f"{source}: the header says {n_header} frames but {row_lines.size} data "
            f"rows follow; using the {row_lines.size} rows",
            BVHWarning,
            stacklevel=4,
        )
    return values, base + row_lines


def _byte_table(chars: bytes) -> np.ndarray:
    table = np.zeros(256, dtype=bool)
    table[np.frombuffer(chars, dtype=np.uint8)] = True
    return table


_ALLOWED = _byte_table(b" \t\n\r\x0b\x0c0123456789+-.eEnNaAiIfFtTyY")


def _token_at(data: bytes, body_start: int, newlines: np.ndarray, pos: int):
    """(0-based body line, token bytes) of the token containing body byte `pos`."""
    line = int(np.searchsorted(newlines, pos))
    lo = int(newlines[line - 1]) + 1 if line > 0 else 0
    hi = int(newlines[line]) if line < newlines.size else len(data) - body_start
    text = data[body_start + lo : body_start + hi]
    for tok_start, tok in _tokens_with_offsets(text):
        if tok_start <= pos - lo < tok_start + len(tok):
            return line, tok
    return line, text.strip() or None


def _tokens_with_offsets(text: bytes):
    i = 0
    for tok in text.split():
        i = text.index(tok, i)
        yield i, tok
        i += len(tok)


def _first_bad_number(data, body_start, newlines, starts, line_of):
    """Slow path, only on error: the first token that is not exactly one float."""
    lines = np.unique(line_of)
    for line in lines:
        lo = int(newlines[line - 1]) + 1 if line > 0 else 0
        hi = int(newlines[line]) if line < newlines.size else len(data) - body_start
        for tok in data[body_start + lo : body_start + hi].split():
            try:
                float(tok)
            except ValueError:
                return int(line), tok
            if b"_" in tok:  # Python's float() accepts "1_0"; numpy and the header do not
                return int(line), tok
    return int(lines[-1]) if lines.size else 0, None
