"""The keyframe methods, by name: one module each, one entry ``run(prepared, **params)``.

``REGISTRY`` maps a method's name to its :class:`Method`: the module that runs it, the
parameters it takes besides the prepared curve, and an estimate of its cost. :func:`resolve`
is the one rule for ``method="auto"``. :func:`keyposes.analyze`, the command line and batch
runs all dispatch through here, so a new method is one module plus one registry line.

Importing this package is cheap (no numba): a method's module is imported when it first runs.

Examples
--------
>>> from keyposes import methods
>>> methods.resolve("auto", 1000), methods.resolve("auto", 100_000)
('exact', 'segmented')
>>> methods.cost("exact", 1000) > methods.cost("banded", 1000, band=300)
True
"""

from __future__ import annotations

import importlib
from collections.abc import Callable
from dataclasses import dataclass

import keyposes._defaults
from keyposes._defaults import BAND, METHODS, WINDOW
from keyposes._validation import check_choice

__all__ = ["REGISTRY", "Method", "cost", "resolve"]


@dataclass(frozen=True)
class Method:
    """A registered method: its module (with ``run``), parameters and cost estimate."""

    name: str
    module: str
    params: tuple[str, ...]
    estimate: Callable[..., float]  # (n, **params) -> interval evaluations (in-between frames)

    @property
    def run(self):
        """The method's ``run(prepared, **params) -> Outcome`` (imported on first use)."""
        return importlib.import_module(self.module).run


def _exact_cost(n, **_):
    return n**3 / 6.0


def _segmented_cost(n, window=WINDOW, **_):
    w = min(window or WINDOW, n)
    return n * w * w / 3.0  # windows advance by about half their length


def _banded_cost(n, band=BAND, **_):
    b = min(band or BAND, n)
    return n * b * b / 2.0


_COMMON = ("k_max", "fixed", "progress")
REGISTRY: dict[str, Method] = {
    "exact": Method("exact", "keyposes.methods.exact", _COMMON, _exact_cost),
    "segmented": Method("segmented", "keyposes.methods.segmented",
                        _COMMON + ("window", "threshold", "sigma"), _segmented_cost),
    "banded": Method("banded", "keyposes.methods.banded", _COMMON + ("band", "uncertified"),
                     _banded_cost),
}


def resolve(method: str, n: int) -> str:
    """The method that runs for ``method`` on a take of ``n`` frames.

    ``"auto"``: the exact method up to ``AUTO_EXACT_MAX`` frames (12,000), the segmented
    variant beyond; any other registered name is itself. A ValueError for an unknown name.
    """
    check_choice(method, "method", METHODS)
    if method == "auto":
        return "exact" if n <= keyposes._defaults.AUTO_EXACT_MAX else "segmented"
    return method


def cost(method: str, n: int, **params) -> float:
    """Estimated work of ``method`` (after :func:`resolve`) on n frames: the number of
    (interval, in-between frame) evaluations of its tables; ``window=``/``band=`` as given
    (None: the default)."""
    return REGISTRY[resolve(method, n)].estimate(n, **params)
