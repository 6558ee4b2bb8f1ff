"""The exceptions and warnings keyposes raises for its own conditions.

Bad arguments raise the built-in :class:`TypeError` (wrong kind of thing) or
:class:`ValueError` (right kind, bad value); the classes here name problems of input files and
stores, so that callers can catch them by name.
"""

from __future__ import annotations

__all__ = ["BVHError", "BVHWarning", "JointNameError", "StoreBusyError"]


class BVHError(ValueError):
    """A malformed BVH file. The message gives the line number and what was expected."""


class BVHSizeError(BVHError):
    """A BVH file larger than the reader's ``max_bytes``, or gzip data inflating past it.
    ``.max_bytes`` is the limit that was exceeded."""

    def __init__(self, message: str, max_bytes: int):
        super().__init__(message)
        self.max_bytes = max_bytes


class BVHWarning(UserWarning):
    """A recoverable oddity in a BVH file (e.g. a wrong frame count in the header)."""


class StoreBusyError(OSError):
    """Another batch run is writing to this store."""


class JointNameError(ValueError):
    """A joint name that names no joint, or several. ``.param`` is the parameter, ``.name``
    the name given, ``.hits`` the indices of the joints with that name (several: ambiguous;
    none: unknown) and ``.close`` the closest names, so that a caller (the command line)
    can say it in its own words without reading the message."""

    def __init__(self, message: str, *, param: str, name: str, hits=(), close=()):
        super().__init__(message)
        self.param, self.name = param, name
        self.hits, self.close = tuple(hits), tuple(close)
