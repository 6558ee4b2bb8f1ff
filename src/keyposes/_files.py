"""Writing a file so that readers see the old file or the complete new one, never half."""

from __future__ import annotations

import contextlib
import os
import shutil
from collections.abc import Callable
from pathlib import Path


def replace_atomically(path, write: Callable, *, binary: bool = False,
                       fsync: bool = False) -> Path:
    """Write ``path`` through ``write(f)``, replacing it in one step once complete.

    The data goes to a hidden temporary file in the same folder (``.NAME.PID-HEX.tmp``),
    which is renamed over ``path`` when ``write`` returns; on any failure the temporary file
    is removed and ``path`` keeps what it held. A link keeps pointing at the file written
    (its target is replaced), an existing file keeps its permissions, and a destination that
    exists but is not a regular file (a device such as /dev/stdout, a pipe) is written
    directly. ``fsync`` flushes the data to disk before the rename. The folder must exist;
    ``OSError`` propagates. Returns the path written (links resolved).
    """
    given = Path(path).expanduser()
    mode = "wb" if binary else "w"
    kw = {} if binary else {"encoding": "utf-8", "newline": ""}
    if given.exists() and not given.is_file():
        # Opened by the name given: /dev/stdout on a pipe resolves to /proc/PID/fd/pipe:[N],
        # a name that cannot be opened, while the link itself opens the pipe.
        with open(given, mode, **kw) as f:
            write(f)
        return given
    real = Path(os.path.realpath(given))
    tmp = real.with_name(f".{real.name}.{os.getpid()}-{os.urandom(4).hex()}.tmp")
    try:
        fd = os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o666)
        with open(fd, mode, **kw) as f:
            write(f)
            if fsync:
                f.flush()
                os.fsync(f.fileno())
        if real.exists():
            shutil.copymode(real, tmp)
        os.replace(tmp, real)
    except BaseException:
        with contextlib.suppress(OSError):
            os.unlink(tmp)
        raise
    return real


def refuse_source(animation, path) -> None:
    """Raise a ValueError if ``path`` is the file ``animation`` was read from (an input file
    is never overwritten); nothing to check for an animation from bytes or a new path."""
    source = getattr(animation, "source", None)
    path = Path(os.fspath(path))
    if not source or not os.path.exists(source) or not path.exists():
        return
    if os.path.samefile(source, path):
        raise ValueError(f"path {str(path)!r} is the file the animation was read from; "
                         "write the result to another file")
