"""Writing a file so that readers see the old file or the complete new one, never half."""

from __future__ import annotations

import contextlib
import os
import re
import shutil
import stat
import time
from collections.abc import Callable
from pathlib import Path

# The temporary files replace_atomically writes: ".NAME.PID-HEX.tmp".
TEMPORARY = re.compile(r"\..+\.(?P<pid>[0-9]+)-[0-9a-f]{8}\.tmp")
# A temporary left by a writer that died (kill -9, a power cut) is removed by the next write
# into its folder once its process is gone and it has not changed for this long (a writer
# in another PID namespace, e.g. a container sharing the folder, looks dead from here).
STALE_SECONDS = 60.0
_swept: set[str] = set()  # folders this process has swept (once each: a folder of many
                          # files is listed once, not at every write)


def replace_atomically(path, write: Callable, *, binary: bool = False,
                       fsync: bool = False) -> Path:
    """Write ``path`` through ``write(f)``, replacing it in one step once complete.

    The data goes to a hidden temporary file in the same folder (``.NAME.PID-HEX.tmp``),
    which is renamed over ``path`` when ``write`` returns; on any failure the temporary file
    is removed and ``path`` keeps what it held. The first write of a process into a folder
    removes the temporaries a killed writer left there (:func:`sweep_stale`). A link keeps
    pointing at the file written (its target is replaced), an existing file keeps its
    permissions, and a destination that exists but is not a regular file (a device such as
    /dev/stdout, a pipe) is written directly. ``fsync`` flushes the data to disk before the
    rename. The folder must exist; ``OSError`` propagates. Returns the path written (links
    resolved).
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
    sweep_stale(real.parent)
    tmp = real.with_name(f".{real.name}.{os.getpid()}-{os.urandom(4).hex()}.tmp")
    try:
        fd = os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o666)
    except OSError as e:  # said of the file asked for, not of the hidden temporary
        raise _about(e, given) from None
    try:
        with open(fd, mode, **kw) as f:
            write(f)
            if fsync:
                f.flush()
                os.fsync(f.fileno())
        if real.exists():
            shutil.copymode(real, tmp)
        try:
            os.replace(tmp, real)
        except OSError as e:
            raise _about(e, given) from None
    except BaseException:
        with contextlib.suppress(OSError):
            os.unlink(tmp)
        raise
    return real


def _about(e: OSError, path: Path) -> OSError:
    """``e`` (the same kind: FileNotFoundError, PermissionError, ...) said of ``path``, with
    the folder's part in it: a missing folder, or one where no file can be created."""
    import errno

    folder = path.parent
    why = e.strerror or str(e)
    if e.errno == errno.ENOENT and not folder.is_dir():
        why += f" (the folder {str(folder)!r} does not exist)"
    elif e.errno in (errno.EACCES, errno.EPERM, errno.EROFS):
        why += f" (no file can be created in the folder {str(folder)!r})"
    return OSError(e.errno, why, os.fspath(path))


def sweep_stale(folder, *, now: float | None = None) -> list[Path]:
    """Remove the stale temporaries of :func:`replace_atomically` in ``folder``, once per
    process and folder: files named ``.NAME.PID-HEX.tmp`` whose process is not running and
    that have not changed for :data:`STALE_SECONDS`. Anything else (other names, a live or
    unknown process, links, folders) is left alone; errors are ignored (a write must not fail
    for want of a cleanup). Returns the paths removed. POSIX only (elsewhere, asking whether
    a process runs can end it)."""
    key = os.fspath(folder)
    if os.name != "posix" or key in _swept:
        return []
    _swept.add(key)
    try:
        entries = list(os.scandir(key))
    except OSError:
        return []
    now = time.time() if now is None else now
    removed = []
    for entry in entries:
        found = TEMPORARY.fullmatch(entry.name)
        if found is None or _running(int(found["pid"])):
            continue
        try:
            st = entry.stat(follow_symlinks=False)
            if stat.S_ISREG(st.st_mode) and now - st.st_mtime >= STALE_SECONDS:
                os.unlink(entry.path)
                removed.append(Path(entry.path))
        except OSError:
            continue
    return removed


def _running(pid: int) -> bool:
    """Whether process ``pid`` exists (True when unsure: another user's, out of range)."""
    if pid == os.getpid():
        return True
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except (OSError, OverflowError):
        return True
    return True


def refuse_source(animation, path) -> None:
    """Raise a ValueError if ``path`` is the file ``animation`` was read from (an input file
    is never overwritten); nothing to check for an animation from bytes or a new path."""
    source = animation.source
    path = Path(os.fspath(path))
    if not source or not os.path.exists(source) or not path.exists():
        return
    if os.path.samefile(source, path):
        raise ValueError(f"path {str(path)!r} is the file the animation was read from; "
                         "write the result to another file")
