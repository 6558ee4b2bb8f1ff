"""BVH motion files: a robust reader and vectorised forward kinematics.

A BVH file has a ``HIERARCHY`` section (a tree of joints, each with an ``OFFSET`` from its
parent and a list of ``CHANNELS``) and a ``MOTION`` section (one row of channel values per
frame). Conventions implemented here:

* Channel values appear in each row in the order the channels are declared, joint by joint in
  file order. Angles are in degrees.
* A joint's local rotation is the **intrinsic** product of its rotation channels in channel
  order: ``CHANNELS 3 Zrotation Xrotation Yrotation`` means ``R = Rz @ Rx @ Ry``. Any order, and
  different orders in one file, are allowed.
* Position channels replace the matching component of the joint's ``OFFSET`` (on any joint,
  not only the root).
* Global rotation = parent's global rotation times the local one; global position = parent's
  global position + parent's global rotation applied to the local offset.

Quaternions are scalar-last ``(x, y, z, w)``, as in :class:`scipy.spatial.transform.Rotation`.

The motion section is parsed with vectorised numpy operations on the raw bytes (no Python
object per number), so files with 100,000 frames load in about a second.
"""

from __future__ import annotations

import gzip
import math
import os
import warnings
import zlib
from dataclasses import dataclass, field

import numpy as np

__all__ = ["Animation", "BVHError", "BVHWarning", "load_bvh", "parse_bvh"]


class BVHError(ValueError):
    """A malformed BVH file. The message gives the line number and what was expected."""


class BVHWarning(UserWarning):
    """A recoverable oddity in a BVH file (e.g. a wrong frame count in the header)."""


_CHANNELS = {
    "xposition": ("pos", 0),
    "yposition": ("pos", 1),
    "zposition": ("pos", 2),
    "xrotation": ("rot", 0),
    "yrotation": ("rot", 1),
    "zrotation": ("rot", 2),
}
_CANONICAL = {
    "xposition": "Xposition",
    "yposition": "Yposition",
    "zposition": "Zposition",
    "xrotation": "Xrotation",
    "yrotation": "Yrotation",
    "zrotation": "Zrotation",
}


@dataclass(frozen=True, eq=False)
class Animation:
    """A skeleton animation: hierarchy, channel data and forward-kinematics results.

    Attributes
    ----------
    names : tuple of str
        Joint names in file order (``End Site`` entries excluded), length J.
    parents : ndarray of int64, shape (J,)
        Index of each joint's parent, -1 for a root. Parents precede their children.
    offsets : ndarray of float64, shape (J, 3)
        The ``OFFSET`` of each joint from its parent, in the file's units.
    channels : tuple of tuple of str
        Each joint's channel names in file order (e.g. ``("Zrotation", "Xrotation",
        "Yrotation")``).
    frame_time : float
        Seconds per frame (``Frame Time`` in the file).
    motion : ndarray of float64, shape (N, C)
        The raw channel values, one row per frame (angles in degrees).
    positions : ndarray of float64, shape (N, J, 3)
        Global joint positions for every frame.
    rotations : ndarray of float64, shape (N, J, 4)
        Global joint rotations as unit quaternions, scalar-last ``(x, y, z, w)``.
    end_sites : tuple of (int, ndarray)
        ``(parent joint index, offset)`` of each ``End Site``.
    source : str
        Where the animation came from (a path, or ``"<bytes>"``).
    """

    names: tuple[str, ...]
    parents: np.ndarray
    offsets: np.ndarray
    channels: tuple[tuple[str, ...], ...]
    frame_time: float
    motion: np.ndarray = field(repr=False)
    positions: np.ndarray = field(repr=False)
    rotations: np.ndarray = field(repr=False)
    end_sites: tuple = field(default=(), repr=False)
    source: str = "<bytes>"

    @property
    def fps(self) -> float:
        """Frames per second, ``1 / frame_time``."""
        return 1.0 / self.frame_time

    @property
    def n_frames(self) -> int:
        """Number of frames N."""
        return int(self.positions.shape[0])

    @property
    def n_joints(self) -> int:
        """Number of joints J (end sites excluded)."""
        return len(self.names)

    def joint_index(self, name: str) -> int:
        """Index of the joint called `name`.

        Raises
        ------
        ValueError
            If no joint has that name; the message suggests the closest names.
        """
        from keyposes.curve import _resolve_joints

        return int(_resolve_joints(self, [name], "name")[0])

    def rest_positions(self) -> np.ndarray:
        """Global joint positions of the rest pose (all channels zero, OFFSETs only).

        Returns
        -------
        ndarray of float64, shape (J, 3)
        """
        rest = np.zeros((self.n_joints, 3))
        for j, p in enumerate(self.parents):
            rest[j] = self.offsets[j] if p < 0 else rest[p] + self.offsets[j]
        return rest

    def size(self) -> float:
        """The skeleton's size: the largest extent of its rest pose along x, y or z.

        For a skeleton standing in its rest pose this is its height (end sites included).
        Returns 0.0 for a skeleton without offsets.
        """
        rest = self.rest_positions()
        pts = [rest] + [rest[p] + off for p, off in self.end_sites]
        pts = np.vstack(pts)
        return float(np.max(pts.max(axis=0) - pts.min(axis=0)))

    def __repr__(self) -> str:
        return (
            f"Animation({self.n_frames} frames, {self.n_joints} joints, "
            f"{self.fps:g} fps, source={self.source!r})"
        )


# --------------------------------------------------------------------------------------------
# Reading


def load_bvh(path) -> Animation:
    """Read a BVH file (plain or gzip-compressed) and run forward kinematics.

    Parameters
    ----------
    path : str, os.PathLike or binary file object
        A ``.bvh`` or ``.bvh.gz`` file (gzip is recognised by its magic bytes, whatever the
        name), or an open binary file.

    Returns
    -------
    Animation
        Hierarchy, raw channel values, global positions (N, J, 3) and global rotations
        (N, J, 4, scalar-last quaternions) for every frame.

    Raises
    ------
    BVHError
        If the file is malformed; the message gives the line number and what was expected.
    OSError
        If the file cannot be read.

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
    if hasattr(path, "read"):
        data = path.read()
        source = str(getattr(path, "name", "<file>"))
    else:
        source = os.fspath(path)
        with open(source, "rb") as fh:
            data = fh.read()
    if isinstance(data, str):
        data = data.encode("utf-8")
    return parse_bvh(data, source=source)


def parse_bvh(data: bytes, *, source: str = "<bytes>") -> Animation:
    """Parse the contents of a BVH file (bytes, plain or gzip) into an :class:`Animation`.

    Parameters
    ----------
    data : bytes
        The file's contents.
    source : str, optional
        A label stored in :attr:`Animation.source` and used in messages.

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
        raise TypeError(f"data: expected bytes, got {type(data).__name__}")
    data = bytes(data)
    if data[:2] == b"\x1f\x8b":
        try:
            data = gzip.decompress(data)
        except (OSError, EOFError, zlib.error) as exc:
            raise BVHError(f"{source}: not a readable gzip file ({exc})") from None
    if data.startswith(b"\xef\xbb\xbf"):  # UTF-8 byte-order mark (some Windows exporters)
        data = data[3:]
    if b"\n" not in data and b"\r" in data:  # classic Mac line endings
        data = data.replace(b"\r", b"\n")
    header = _parse_header(data, source)
    motion = _parse_motion(data, header, source)
    positions, rotations = _forward_kinematics(header, motion)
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


def _show(tok: bytes | None) -> str:
    if tok is None:
        return "end of file"
    text = tok.decode("utf-8", "replace")
    if len(text) > 40:
        text = text[:37] + "..."
    return repr(text)


def _parse_header(data: bytes, source: str) -> _Header:
    ts = _Tokens(data)
    h = _Header()

    def fail(expected: str, tok: bytes | None = None, line: int | None = None):
        line = ts.line if line is None else line
        raise BVHError(f"{source}, line {max(line, 1)}: expected {expected}, found {_show(tok)}")

    def expect_number(what: str) -> float:
        tok = ts.next()
        try:
            value = float(tok) if tok is not None else None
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
        n = int(words[2])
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
        ft = float(words[3])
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
            fail(f"'{{' opening {kind} {name!r}", tok)
        open_line = ts.line
        tok = ts.next()
        if tok is None or tok.upper() != b"OFFSET":
            fail(f"'OFFSET' in {kind} {name!r}", tok)
        offset = (expect_number("OFFSET x"), expect_number("OFFSET y"), expect_number("OFFSET z"))
        if kind == "End":
            h.end_sites.append((parent, np.array(offset, dtype=np.float64)))
            index = -2
        else:
            tok = ts.next()
            if tok is None or tok.upper() != b"CHANNELS":
                fail(f"'CHANNELS' in {kind} {name!r}", tok)
            tok = ts.next()
            try:
                n = int(tok) if tok is not None else -1
            except ValueError:
                n = -1
            if n < 0:
                fail("a channel count (a non-negative whole number)", tok)
            chans = []
            for _ in range(n):
                tok = ts.next()
                key = tok.decode("latin-1").lower() if tok is not None else None
                if key not in _CHANNELS:
                    fail(
                        f"a channel name (Xposition, Yposition, Zposition, Xrotation, "
                        f"Yrotation or Zrotation; {n} declared)",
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
            fail(f"{what} in {top_name!r} (opened at line {top_line})", tok)


def _parse_motion(data: bytes, h: _Header, source: str) -> np.ndarray:
    """The motion rows as an (N, C) float64 array, parsed without Python objects per number."""
    n_ch = h.n_channels
    buf = np.frombuffer(data, dtype=np.uint8, offset=min(h.body_start, len(data)))
    base = h.body_line
    where = f"{source}, line"

    # Validate the bytes: only whitespace and characters of numbers. Cheap comparisons pick
    # the few candidates (tabs, newlines, letters, ...), a table look-up checks them.
    rare = (buf > 57) | (buf < 43) | (buf == 44) | (buf == 47)
    rare &= buf != 32
    cand = np.flatnonzero(rare)
    bad = cand[~_ALLOWED[buf[cand]]]
    newlines = cand[buf[cand] == 10]
    if bad.size:
        line, tok = _token_at(data, h.body_start, newlines, int(bad[0]))
        raise BVHError(f"{where} {base + line}: expected a number, found {_show(tok)}")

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
        line, tok = _first_bad_number(data, h.body_start, newlines, starts, line_of)
        raise BVHError(f"{where} {base + line}: expected a number, found {_show(tok)}")
    values = values.reshape(row_lines.size, n_ch)
    finite = np.isfinite(values)
    if not finite.all():
        r, c = np.unravel_index(int(np.argmin(finite)), finite.shape)
        kind = "NaN" if np.isnan(values[r, c]) else "an infinite value"
        raise BVHError(
            f"{where} {base + int(row_lines[r])}: expected finite channel values, "
            f"found {kind} in column {c + 1}"
        )
    if row_lines.size != h.n_frames_header:
        warnings.warn(
            f"{source}: the header says {h.n_frames_header} frames but {row_lines.size} data "
            f"rows follow; using the {row_lines.size} rows",
            BVHWarning,
            stacklevel=4,
        )
    return values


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
            if b"_" in tok:  # Python's float() accepts "1_0"; numpy does not
                return int(line), tok
    return int(lines[-1]) if lines.size else 0, None


# --------------------------------------------------------------------------------------------
# Forward kinematics (quaternions, scalar-last), vectorised over frames and tree levels


def _qmul(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Hamilton product a * b of scalar-last quaternions (..., 4), broadcasting."""
    return _stack(*_qmul_c(*_split(a), *_split(b)))


def _qrotate(q: np.ndarray, v: np.ndarray) -> np.ndarray:
    """Rotate vectors v (..., 3) by unit quaternions q (..., 4), broadcasting."""
    return _stack(*_qrotate_c(*_split(q), *_split(v)))


def _split(a: np.ndarray):
    return tuple(a[..., i] for i in range(a.shape[-1]))


def _stack(*cs: np.ndarray) -> np.ndarray:
    shape = np.broadcast_shapes(*(c.shape for c in cs))
    out = np.empty(shape + (len(cs),))
    for i, c in enumerate(cs):
        out[..., i] = c
    return out


def _qmul_c(ax, ay, az, aw, bx, by, bz, bw):
    """Hamilton product on quaternion components (component arrays in, out)."""
    return (
        aw * bx + ax * bw + ay * bz - az * by,
        aw * by - ax * bz + ay * bw + az * bx,
        aw * bz + ax * by - ay * bx + az * bw,
        aw * bw - ax * bx - ay * by - az * bz,
    )


def _qrotate_c(qx, qy, qz, qw, vx, vy, vz):
    """Rotate (vx, vy, vz) by unit quaternions: v + w t + u x t with t = 2 u x v."""
    tx = 2.0 * (qy * vz - qz * vy)
    ty = 2.0 * (qz * vx - qx * vz)
    tz = 2.0 * (qx * vy - qy * vx)
    return (
        vx + qw * tx + (qy * tz - qz * ty),
        vy + qw * ty + (qz * tx - qx * tz),
        vz + qw * tz + (qx * ty - qy * tx),
    )


def _forward_kinematics(h: _Header, motion: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Global positions (N, J, 3) and rotations (N, J, 4) from the channel values (N, C).

    Works joint-major on separate component arrays, shape (J, N) each, so that every
    operation is a contiguous vectorised pass; tree levels are processed together.
    """
    n = motion.shape[0]
    n_j = len(h.names)
    mt = motion.T  # (C, N) view
    offsets = np.asarray(h.offsets, dtype=np.float64).reshape(n_j, 3)
    # Local offsets per component, (J, N): OFFSET, replaced by position channels.
    lp = [np.repeat(offsets[:, a, None], n, axis=1) for a in range(3)]
    col = 0
    rot_slots: list[list[tuple[int, int, int]]] = []  # per slot s: (joint, column, axis)
    for j, chans in enumerate(h.channels):
        s = 0
        for c in chans:
            kind, axis = _CHANNELS[c]
            if kind == "pos":
                lp[axis][j] = mt[col]
            else:
                if s == len(rot_slots):
                    rot_slots.append([])
                rot_slots[s].append((j, col, axis))
                s += 1
            col += 1

    # Local rotations: intrinsic product over each joint's rotation channels, slot by slot.
    lq = [np.zeros((n_j, n)) for _ in range(3)] + [np.ones((n_j, n))]
    for s, slot in enumerate(rot_slots):
        joints = np.array([e[0] for e in slot])
        cols = np.array([e[1] for e in slot])
        axes = np.array([e[2] for e in slot])
        half = np.deg2rad(mt[cols]) * 0.5  # (len(slot), N)
        sin, cos = np.sin(half), np.cos(half)
        if s == 0:
            for a in range(3):
                lq[a][joints[axes == a]] = sin[axes == a]
            lq[3][joints] = cos
        else:
            zero = np.zeros_like(sin)
            b = [np.where(axes[:, None] == a, sin, zero) for a in range(3)] + [cos]
            new = _qmul_c(*(c[joints] for c in lq), *b)
            for a in range(4):
                lq[a][joints] = new[a]

    # Global transforms level by level (parents precede children in file order).
    parents = np.asarray(h.parents, dtype=np.int64)
    depth = np.zeros(n_j, dtype=np.int64)
    for j, p in enumerate(parents):
        depth[j] = 0 if p < 0 else depth[p] + 1
    gp = [c.copy() for c in lp]
    gq = [c.copy() for c in lq]
    for d in range(1, int(depth.max()) + 1 if n_j else 0):
        js = np.flatnonzero(depth == d)
        ps = parents[js]
        pq = [c[ps] for c in gq]
        moved = _qrotate_c(*pq, *(c[js] for c in lp))
        for a in range(3):
            gp[a][js] = gp[a][ps] + moved[a]
        new = _qmul_c(*pq, *(c[js] for c in lq))
        for a in range(4):
            gq[a][js] = new[a]
    norm = np.sqrt(gq[0] ** 2 + gq[1] ** 2 + gq[2] ** 2 + gq[3] ** 2)
    positions = np.empty((n, n_j, 3))
    rotations = np.empty((n, n_j, 4))
    for a in range(3):
        positions[..., a] = gp[a].T
    for a in range(4):
        rotations[..., a] = (gq[a] / norm).T
    return positions, rotations
