"""The exceptions and warnings keyposes raises for its own conditions.

Bad arguments raise the built-in :class:`TypeError` (wrong kind of thing) or
:class:`ValueError` (right kind, bad value); the classes here name problems of input files and
stores, so that callers can catch them by name.
"""

from __future__ import annotations

__all__ = ["BVHError", "BVHWarning", "JointNameError", "ParameterError", "ParameterWarning",
           "StoreBusyError"]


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


class _Worded:
    """A message whose parameters are data: ``template`` names each parameter as a field,
    ``values`` holds them, and :meth:`words` renders it in a caller's spelling.

    Fields: ``{band}`` reads ``band=300``, ``{band:name}`` reads ``band``,
    ``{uncertified:set}`` reads ``uncertified=True``, ``{or:k_max|band}`` reads
    ``k_max or band`` (a parameter the caller does not offer is left out of it).
    """

    def _setup(self, template: str, kind: str | None, values: dict) -> str:
        self.template, self.kind, self.values = template, kind, dict(values)
        return self.words()

    def words(self, spell=None) -> str:
        """The message, each parameter spelt by ``spell(name, value, form)`` (form "" for
        name and value, "name", "set"); it returns None to keep the library's spelling, ""
        for a parameter the caller does not offer."""

        def say(name, form):
            out = None if spell is None else spell(name, self.values.get(name), form)
            if out is not None:
                return out
            value = self.values.get(name)
            shown = repr(value) if isinstance(value, str) else value
            return {"name": name, "set": f"{name}=True"}.get(form, f"{name}={shown}")

        class Field:
            def __init__(self, name):
                self.name = name

            def __format__(self, form):
                return say(self.name, form)

        class Either:
            def __format__(self, names):
                return " or ".join(s for s in (say(n, "name") for n in names.split("|")) if s)

        fields = {name: Field(name) for name in self.values}
        return self.template.format(**fields, **{"or": Either()})


def _rebuild(cls, template, kind, values):
    return cls(template, kind=kind, **values)


class ParameterError(_Worded, ValueError):
    """A bad value (a ValueError) whose message names the library's parameters as data, so
    that the command line says it in its options' words without reading the wording (see
    ``_Worded``); ``.kind`` is a short tag of the condition, ``.values`` the parameters."""

    def __init__(self, template: str, *, kind: str | None = None, **values):
        super().__init__(self._setup(template, kind, values))

    def __reduce__(self):  # pickled whole (Dask sends exceptions between processes)
        return _rebuild, (type(self), self.template, self.kind, self.values)


class ParameterWarning(_Worded, UserWarning):
    """A UserWarning whose message names the library's parameters as data (as
    :class:`ParameterError`), e.g. a window that covers the whole take."""

    def __init__(self, template: str, *, kind: str | None = None, **values):
        super().__init__(self._setup(template, kind, values))

    def __reduce__(self):
        return _rebuild, (type(self), self.template, self.kind, self.values)
