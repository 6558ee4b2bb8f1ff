"""Numba kernels. Private: callers validate, kernels trust their inputs.

The kernels are compiled with ``cache=True``: Numba writes them next to this package
(``__pycache__``) or, where it cannot, into the user's cache folder. Where neither can be
written (a read-only install used by an account without a writable home) Numba refuses every
``cache=True`` kernel with "cannot cache function ...: no locator available"; then they are
cached in the temporary folder instead (:func:`_cache_where_writable`).
"""

import os
import tempfile

import numba


def _cache_where_writable():
    """Point Numba's cache at a per-user folder of the temporary directory if it has no place
    to cache this package's kernels (decorating a function with cache=True finds one)."""
    if numba.config.CACHE_DIR:
        return
    try:
        numba.njit(cache=True)(_probe)
    except RuntimeError:
        uid = os.getuid() if hasattr(os, "getuid") else "user"
        numba.config.CACHE_DIR = os.path.join(tempfile.gettempdir(), f"keyposes-numba-{uid}")


def _probe():
    return 0


_cache_where_writable()
