"""BVH motion files: a robust reader.

A BVH file has a ``HIERARCHY`` section (a tree of joints, each with an ``OFFSET`` from its
parent and a list of ``CHANNELS``) and a ``MOTION`` section (one row of channel values per
frame). The conventions of channels, rotation order and forward kinematics are those of
:mod:`keyposes.animation`.

The motion section is parsed with vectorised numpy operations on the raw bytes (no Python
object per number), so files with 100,000 frames load in about a second.
"""

from __future__ import annotations

import math
import os

import numpy as np

from keyposes._defaults import MAX_BVH_BYTES
from keyposes._validation import check_int
from keyposes.animation import CHANNELS, Animation, forward_kinematics
from keyposes.exceptions import BVHError, BVHSizeError, BVHWarning
from keyposes.io._motion import clip, parse_motion, show
from keyposes.io._read import check_memory, gunzip, read_file, read_stream, too_big

__all__ = ["Animation", "BVHError", "BVHWarning", "load_bvh", "parse_bvh"]


_CANONICAL = {
    "xposition": "Xposition",
    "yposition": "Yposition",
    "zposition": "Zposition",
    "xrotation": "Xrotation",
    "yrotation": "Yrotation",
    "zrotation": "Zrotation",
}

# --------------------------------------------------------------------------------------------
# Reading


def load_bvh(path, *, max_bytes: int = MAX_BVH_BYTES) -> Animation:
    """Read a BVH file (plain or gzip-compressed) and run forward kinematics.

    Parameters
    ----------
    path : str, os.PathLike or binary file object
        A ``.bvh`` or ``.bvh.gz`` file (gzip is recognised by its magic bytes, whatever the
        name), or an open binary file. Only regular files are read: a folder, a FIFO, a
        device or a socket is refused (OSError) before anything is read.
    max_bytes : int, default 1 GiB (``2**30``)
        The most bytes read, and the most a gzip file may inflate to: a larger file is a
        BVHError that says so (a 100,000-frame take of 31 joints is about 60 MB).

    Returns
    -------
    Animation
        Hierarchy, raw channel values, global positions (N, J, 3) and global rotations
        (N, J, 4, scalar-last quaternions) for every frame.

    Raises
    ------
    BVHError
        If the file is malformed (the message gives the line number and what was expected),
        larger than `max_bytes`, or its forward kinematics leave the float range.
    OSError
        If the file cannot be read: missing, no permission, or not a regular file.

    Warns
    -----
    BVHWarning
        If the ``Frames:`` count in the header differs from the number of data rows (the rows
        present are used).

    Examples
    --------
    >>> import keyposes
    >>> anim = keyposes.sample("jumps")          # the bundled CMU clip, via load_bvh
    >>> anim.positions.shape, anim.rotations.shape
    ((2752, 31, 3), (2752, 31, 4))
    >>> anim.names[:3]
    ('Hips', 'LHipJoint', 'LeftUpLeg')
    """
    max_bytes = check_int(max_bytes, "max_bytes", 1)
    if hasattr(path, "read"):
        data = read_stream(path, max_bytes)
        source = str(getattr(path, "name", "<file>"))
    else:
        source = os.fspath(path)
        data = read_file(source, max_bytes)
    if isinstance(data, str):
        data = data.encode("utf-8")
    if len(data) > max_bytes:
        raise BVHSizeError(too_big(source, max_bytes), max_bytes)
    return parse_bvh(data, source=source, max_bytes=max_bytes)


def parse_bvh(data: bytes, *, source: str = "<bytes>",
              max_bytes: int = MAX_BVH_BYTES) -> Animation:
    """Parse the contents of a BVH file (bytes, plain or gzip) into an :class:`Animation`.

    Parameters
    ----------
    data : bytes
        The file's contents.
    source : str, optional
        A label stored in :attr:`Animation.source` and used in messages.
    max_bytes : int, default 1 GiB
        The most bytes gzip data may inflate to (see :func:`load_bvh`).

    Returns
    -------
    Animation

    Raises
    ------
    BVHError
        If the contents are malformed.

    Examples
    --------
    >>> text = b'''HIERARCHY
    ... ROOT Hips
    ... {
    ...   OFFSET 0 0 0
    ...   CHANNELS 3 Zrotation Xrotation Yrotation
    ...   End Site
    ...   {
    ...     OFFSET 0 1 0
    ...   }
    ... }
    ... MOTION
    ... Frames: 1
    ... Frame Time: 0.5
    ... 90 0 0
    ... '''
    >>> parse_bvh(text).fps
    2.0
    """
    if not isinstance(data, bytes | bytearray | memoryview):
        raise TypeError(f"data must be bytes, got {type(data).__name__}")
    max_bytes = check_int(max_bytes, "max_bytes", 1)
    data = bytes(data)
    if data[:2] == b"\x1f\x8b":
        data = gunzip(data, max_bytes, source)
    if data.startswith(b"\xef\xbb\xbf"):  # UTF-8 byte-order mark (some Windows exporters)
        data = data[3:]
    if data.count(b"\r") != data.count(b"\r\n"):  # classic Mac line ends, maybe mixed
        data = data.replace(b"\r\n", b"\n").replace(b"\r", b"\n")
    header = _parse_header(data, source)
    check_memory(data, header.body_start, header.n_channels, header.parents, source)
    motion, lines = parse_motion(data, header.body_start, header.body_line, header.n_channels,
                                 header.n_frames_header, source)
    positions, rotations = forward_kinematics(header.parents, header.offsets, header.channels,
                                              motion)
    finite = np.isfinite(positions).all(axis=(1, 2)) & np.isfinite(rotations).all(axis=(1, 2))
    if not finite.all():
        raise BVHError(f"{source}, line {int(lines[np.argmin(finite)])}: expected joint "
                       "positions within the float range, but the OFFSETs and position "
                       "channels of this frame add up beyond ~1.8e308")
    return Animation(
        names=tuple(header.names),
        parents=np.asarray(header.parents, dtype=np.int64),
        offsets=np.asarray(header.offsets, dtype=np.float64).reshape(-1, 3),
        channels=tuple(tuple(_CANONICAL[c] for c in chans) for chans in header.channels),
        frame_time=header.frame_time,
        motion=motion,
        positions=positions,
        rotations=rotations,
        end_sites=tuple(header.end_sites),
        source=source,
    )


class _Header:
    """What the HIERARCHY section and the two MOTION header lines say."""

    def __init__(self):
        self.names: list[str] = []
        self.parents: list[int] = []
        self.offsets: list[tuple[float, float, float]] = []
        self.channels: list[list[str]] = []  # lower-case channel names
        self.end_sites: list[tuple[int, np.ndarray]] = []
        self.n_frames_header = 0
        self.frame_time = 0.0
        self.body_start = 0  # byte offset of the first data row
        self.body_line = 1  # its line number (1-based)

    @property
    def n_channels(self) -> int:
        return sum(len(c) for c in self.channels)


class _Tokens:
    """Whitespace-separated tokens of a byte string, line by line, with 1-based line numbers.

    Reads lazily so that the (small) header of a huge file is parsed without touching the
    motion data.
    """

    def __init__(self, data: bytes):
        self.data = data
        self.pos = 0  # byte offset of the next unread line
        self.line = 0  # number of the current line
        self.toks: list[bytes] = []
        self.i = 0

    def _fill(self) -> bool:
        while self.i >= len(self.toks):
            if self.pos >= len(self.data):
                return False
            end = self.data.find(b"\n", self.pos)
            if end < 0:
                end = len(self.data)
            self.toks = self.data[self.pos : end].split()
            self.i = 0
            self.line += 1
            self.pos = end + 1
        return True

    def peek(self) -> bytes | None:
        return self.toks[self.i] if self._fill() else None

    def next(self) -> bytes | None:
        if not self._fill():
            return None
        tok = self.toks[self.i]
        self.i += 1
        return tok

    def rest_of_line(self) -> list[bytes]:
        """The unread tokens of the current line (consumed)."""
        rest = self.toks[self.i :]
        self.i = len(self.toks)
        return rest


def _parse_header(data: bytes, source: str) -> _Header:
    ts = _Tokens(data)
    h = _Header()

    def fail(expected: str, tok: bytes | None = None, line: int | None = None):
        line = ts.line if line is None else line
        raise BVHError(f"{source}, line {max(line, 1)}: expected {expected}, found {show(tok)}")

    def expect_number(what: str) -> float:
        tok = ts.next()
        try:
            value = float(tok) if tok is not None and b"_" not in tok else None
        except ValueError:
            value = None
        if value is None or not math.isfinite(value):
            fail(f"a finite number ({what})", tok)
        return value

    tok = ts.next()
    if tok is None or tok.upper() != b"HIERARCHY":
        fail("'HIERARCHY' at the start of the file", tok)

    # One or more ROOT trees, then MOTION.
    tok = ts.next()
    while True:
        if tok is None:
            fail("'ROOT' or 'MOTION'", tok)
        up = tok.upper()
        if up == b"MOTION":
            break
        if up != b"ROOT":
            fail("'ROOT' or 'MOTION'", tok)
        _parse_joint_tree(ts, h, fail, expect_number)
        tok = ts.next()
    if not h.names:
        fail("at least one ROOT joint before 'MOTION'", tok)

    # "Frames: N" and "Frame Time: t", tolerant of spacing ("Frames:N", "Frame Time :").
    line = _next_nonblank_line(ts)
    words = b" ".join(line).replace(b":", b" : ").split() if line else []
    if len(words) != 3 or words[0].upper() != b"FRAMES" or words[1] != b":":
        fail("'Frames: <count>'", b" ".join(line) if line else None)
    try:
        n = int(words[2]) if b"_" not in words[2] else -1
    except ValueError:
        n = -1
    if n < 0:
        fail("a non-negative whole number of frames", words[2])
    h.n_frames_header = n

    line = _next_nonblank_line(ts)
    words = b" ".join(line).replace(b":", b" : ").split() if line else []
    if (
        len(words) != 4
        or words[0].upper() != b"FRAME"
        or words[1].upper() != b"TIME"
        or words[2] != b":"
    ):
        fail("'Frame Time: <seconds>'", b" ".join(line) if line else None)
    try:
        ft = float(words[3]) if b"_" not in words[3] else math.nan
    except ValueError:
        ft = math.nan
    if not (math.isfinite(ft) and ft > 0 and math.isfinite(1.0 / ft)):
        fail("a positive, finite frame time in seconds (whose frame rate is finite)",
             words[3])
    h.frame_time = ft
    h.body_start = ts.pos
    h.body_line = ts.line + 1
    if h.n_channels == 0:
        raise BVHError(f"{source}: the hierarchy declares no channels, so there is no motion")
    return h


def _next_nonblank_line(ts: _Tokens) -> list[bytes] | None:
    """All tokens of the next line that has any (the current line's rest if unread)."""
    if ts.peek() is None:
        return None
    return ts.rest_of_line()


def _parse_joint_tree(ts: _Tokens, h: _Header, fail, expect_number) -> None:
    """Parse one ``ROOT`` (its keyword already read) and everything below it.

    Iterative, with an explicit stack of open braces, so that fuzzed or absurdly deep nesting
    cannot overflow Python's recursion limit.
    """
    stack: list[tuple[int, int, str]] = []  # (joint index or -2 for End Site, line, name)
    parent = -1
    kind = "ROOT"
    while True:
        # We have just read ROOT / JOINT / End: read the name, '{', OFFSET, CHANNELS.
        line = ts.line
        rest = ts.rest_of_line()
        brace_inline = bool(rest) and rest[-1] == b"{"
        if brace_inline:
            rest = rest[:-1]
        if kind == "End":
            name = "End Site"  # rest is "Site" (and any name some exporters add)
        else:
            if not rest:
                fail(f"a joint name after '{kind}'", None, line)
            name = b" ".join(rest).decode("utf-8", "replace")
        if brace_inline:
            ts.toks, ts.i = [b"{"], 0  # the '{' is still to be read, on this line
        tok = ts.next()
        if tok != b"{":
            fail(f"'{{' opening {kind} {clip(name)!r}", tok)
        open_line = ts.line
        tok = ts.next()
        if tok is None or tok.upper() != b"OFFSET":
            fail(f"'OFFSET' in {kind} {clip(name)!r}", tok)
        offset = (expect_number("OFFSET x"), expect_number("OFFSET y"), expect_number("OFFSET z"))
        if kind == "End":
            h.end_sites.append((parent, np.array(offset, dtype=np.float64)))
            index = -2
        else:
            tok = ts.next()
            if tok is None or tok.upper() != b"CHANNELS":
                fail(f"'CHANNELS' in {kind} {clip(name)!r}", tok)
            tok = ts.next()
            try:
                n = int(tok) if tok is not None and b"_" not in tok else -1
            except ValueError:
                n = -1
            if n < 0:
                fail("a channel count (a non-negative whole number)", tok)
            chans = []
            for _ in range(n):
                tok = ts.next()
                key = tok.decode("latin-1").lower() if tok is not None else None
                if key not in CHANNELS:
                    fail(
                        f"a channel name (Xposition, Yposition, Zposition, Xrotation, "
                        f"Yrotation or Zrotation; {clip(str(n))} declared)",
                        tok,
                    )
                chans.append(key)
            index = len(h.names)
            h.names.append(name)
            h.parents.append(parent)
            h.offsets.append(offset)
            h.channels.append(chans)
        stack.append((index, open_line, name))

        # Children, until the closing brace(s).
        while True:
            tok = ts.next()
            up = tok.upper() if tok is not None else None
            if up == b"}":
                stack.pop()
                if not stack:
                    return
                continue
            top_index, top_line, top_name = stack[-1]
            if top_index >= 0 and up == b"JOINT":
                parent, kind = top_index, "JOINT"
                break
            if top_index >= 0 and up == b"END":
                parent, kind = top_index, "End"
                break
            what = "'}'" if top_index < 0 else "'JOINT', 'End Site' or '}'"
            fail(f"{what} in {clip(top_name)!r} (opened at line {top_line})", tok)
