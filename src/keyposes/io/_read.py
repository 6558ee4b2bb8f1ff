"""Reading a BVH file's bytes within the reader's limits, and what loading them will take.

``max_bytes`` bounds the bytes read (and what gzip data inflates to); the bytes are read in
chunks, so a small file never reserves the limit's worth of memory. :func:`check_memory`
then estimates, from the frames and channels, the memory the take needs before any array
of it is made, and refuses a take larger than what the process may allocate.
"""

from __future__ import annotations

import errno
import gzip
import io
import os
import stat
import zlib

from keyposes._memory import available_memory
from keyposes.exceptions import BVHError, BVHSizeError
from keyposes.io._motion import clip

__all__ = ["check_memory", "gunzip", "load_needs", "read_file", "read_stream"]

CHUNK = 1 << 20  # bytes read at a time where the size is not known
# Memory to load a take (load_needs), in bytes: per byte of the motion text, per channel
# value, per joint and frame, per joint of the widest depth and frame (forward kinematics
# works a depth at once), and per frame. Fitted to the peak address space of load_bvh
# (VmPeak) on takes of 1 to 100 joints, chains and stars, one to six channels each, 20,000
# to 4 million frames: 0.9x to 1.5x of it.
PER_BYTE = 10
PER_VALUE = 12
PER_JOINT_FRAME = 130
PER_WIDE_FRAME = 90
PER_FRAME = 32
# The share of the available memory a load may take.
MEMORY_SHARE = 0.9


def read_file(source: str, limit: int) -> bytes:
    """The bytes of a regular file, at most ``limit + 1`` of them.

    Opened without blocking and checked with ``fstat`` before reading, so that a FIFO, a
    device (``/dev/zero``) or a socket is refused at once instead of hanging or filling memory.
    """
    fd = os.open(source, os.O_RDONLY | getattr(os, "O_NONBLOCK", 0) | getattr(os, "O_BINARY", 0))
    try:
        st = os.fstat(fd)
        if stat.S_ISDIR(st.st_mode):
            raise IsADirectoryError(errno.EISDIR, "is a folder, not a BVH file", source)
        if not stat.S_ISREG(st.st_mode):
            kind = ("a named pipe (FIFO)" if stat.S_ISFIFO(st.st_mode) else
                    "a device" if stat.S_ISCHR(st.st_mode) or stat.S_ISBLK(st.st_mode) else
                    "a socket" if stat.S_ISSOCK(st.st_mode) else "not a regular file")
            raise OSError(errno.EINVAL, f"is {kind}; BVH files are read from regular files "
                          "only", source)
        if st.st_size > limit:
            raise BVHSizeError(too_big(source, limit, st.st_size), limit)
    except BaseException:
        os.close(fd)
        raise
    with os.fdopen(fd, "rb") as fh:
        return read_stream(fh, limit, st.st_size + 1)


def read_stream(fh, limit: int, first: int = CHUNK) -> bytes:
    """At most ``limit + 1`` bytes of a binary (or text) stream, ``first`` bytes (the size
    it says it has, plus one to see its end) and then chunks of CHUNK: Python allocates a
    read's whole size up front, so one read of ``limit + 1`` reserved a GiB for any file."""
    first = max(1, min(first, limit + 1))
    data = fh.read(first)
    if not data or len(data) < first:
        return data
    chunks = [data]
    total = len(data)
    while total <= limit:
        chunk = fh.read(min(CHUNK, limit + 1 - total))
        if not chunk:
            break
        chunks.append(chunk)
        total += len(chunk)
    return chunks[0][:0].join(chunks)


def too_big(source: str, limit: int, size: int | None = None) -> str:
    what = f" ({size:,} bytes)" if size is not None else ""
    return (f"{source}: larger than max_bytes={limit:,} bytes{what}; pass a larger "
            "max_bytes to load_bvh / parse_bvh to read it")


def gunzip(data: bytes, limit: int, source: str) -> bytes:
    """Inflate gzip data (any number of members), at most ``limit`` bytes of it."""
    try:
        with gzip.GzipFile(fileobj=io.BytesIO(data)) as fh:
            out = read_stream(fh, limit)
    except (OSError, EOFError, zlib.error) as exc:
        # (the library's own words, short: SHOWN is for quoting the file, not them)
        raise BVHError(f"{source}: not a readable gzip file ({clip(str(exc), 200)})") from None
    if len(out) > limit:
        raise BVHSizeError(f"{source}: inflates to more than max_bytes={limit:,} bytes; pass "
                           "a larger max_bytes to load_bvh / parse_bvh to read it", limit)
    return out


def load_needs(n_bytes: int, n_rows: int, n_channels: int, n_joints: int,
               widest: int) -> float:
    """Bytes of memory loading a take needs beyond its file's bytes: ``n_bytes`` of motion
    text in at most ``n_rows`` rows of ``n_channels`` values, ``n_joints`` joints of which
    at most ``widest`` at one depth (forward kinematics computes a depth at once).

    Examples
    --------
    >>> load_needs(10_000, 100, 10, 5, 2) > 8 * 100 * 10
    True
    """
    return float(PER_BYTE * n_bytes + PER_VALUE * n_rows * n_channels
                 + (PER_JOINT_FRAME * n_joints + PER_WIDE_FRAME * widest + PER_FRAME) * n_rows)


def check_memory(data: bytes, body_start: int, n_channels: int, parents, source: str):
    """Before the motion is parsed: a BVHError naming the numbers if loading it needs more
    memory than the process may allocate (:func:`keyposes._memory.available_memory`).

    The rows are counted as the lines of the motion text (each row at least 2 bytes per
    channel), so a few kilobytes of gzip that inflate to millions of rows are refused before
    any array of them exists, with the same kind of message as a file over ``max_bytes``.
    """
    n_bytes = max(len(data) - body_start, 0)
    rows = min(data.count(b"\n", body_start) + 1, n_bytes // (2 * n_channels) + 1)
    depth = [0] * len(parents)
    for j, p in enumerate(parents):
        depth[j] = 0 if p < 0 else depth[p] + 1
    counts: dict[int, int] = {}
    for d in depth:
        counts[d] = counts.get(d, 0) + 1
    needs = load_needs(n_bytes, rows, n_channels, len(parents), max(counts.values()))
    avail = available_memory()
    if avail is not None and needs > MEMORY_SHARE * avail:
        raise BVHError(
            f"{source}: too large to load: about {rows:,} frames x {n_channels:,} channels "
            f"({len(parents):,} joints) need about {needs / 2**30:.2f} GiB of memory, and "
            f"{avail / 2**30:.2f} GiB is available to this process; load it on a machine "
            "with more memory (or a higher 'ulimit -v'), or fewer frames of it")
