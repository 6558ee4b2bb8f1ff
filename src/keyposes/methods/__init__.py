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
('exact', 'refined')
>>> methods.cost("exact", 1000) > methods.cost("banded", 1000, band=300)
True
"""

from __future__ import annotations

import importlib
import math
from collections.abc import Callable
from dataclasses import dataclass

import keyposes._defaults
from keyposes._defaults import AUTO_BUDGET, BAND, METHODS, REFINE_FRAMES, WINDOW
from keyposes._validation import check_choice
from keyposes.values import get as value_function

__all__ = ["METHOD_SETTINGS", "REGISTRY", "Method", "auto_choice", "auto_step",
           "available_memory", "check_runs", "cost", "exact_needs", "refine_cost", "resolve",
           "unused_settings", "work"]

# The table kernel's rate, seconds per (interval, in-between frame) evaluation of the
# position part, measured on this project's 2-core machine: cost() gives the exact method's
# estimated seconds in these units. A sphere part costs SPHERE_COST evaluations per triple
# (slerp trigonometry is dearer than a Gram update, whose rows run as vector lanes; 1e9
# units were about 0.7 s, 2752 frames of positions only ~2.5 s).
SECONDS_PER_EVALUATION = 0.7e-9
SPHERE_COST = 20.0
# The refined method's refinement of one k-set at full resolution (refine_cost): about this
# many passes over the take's frame errors (CPU per k over bench_smallk's takes: 9-11 passes
# at 30,000 frames, 11-15 at 100,000, each ~5 ms there; 2026-12-24, load 5), each frame of a
# pass about this many table-kernel evaluations (a frame's error over D = 93 coordinates in
# vector lanes, ~20 ns, against 0.7 ns).
REFINE_SCANS = 15
REFINE_PASS_COST = 30.0
#: The exact method plans to use at most this share of the available memory (else
#: method="exact" is refused and "auto" runs the refined method).
MEMORY_SHARE = 0.9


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


def exact_needs(n: int, k_max: int | None = None, d: int | None = None,
                error: str = "interp") -> tuple[float, float]:
    """(bytes, seconds): what the exact method needs for n frames, k_max levels and d
    position coordinates with value function ``error`` (:func:`keyposes.methods.exact.
    needs`; imported on first use).

    >>> nbytes, seconds = exact_needs(10_000)
    >>> nbytes >= 8 * 10_000**2, seconds > 1.0
    (True, True)
    >>> exact_needs(5_000, error="cubic")[1] > exact_needs(5_000)[1]  # and the fits
    True
    """
    return importlib.import_module("keyposes.methods.exact").needs(n, k_max=k_max, d=d,
                                                                   error=error)


def available_memory() -> float | None:
    """Bytes of memory available to a new allocation (Linux MemAvailable, else the free
    physical pages), or None where the system does not say."""
    return importlib.import_module("keyposes.methods.exact").available_memory()


def gib(nbytes: float) -> str:
    """Bytes as GiB for messages: ``"1.5 GiB"``."""
    return f"{nbytes / 2**30:.1f} GiB"


def duration(seconds: float) -> str:
    """Seconds for messages: ``"45 s"``, ``"3 min"``."""
    return f"{seconds:.0f} s" if seconds < 120 else f"{seconds / 60:.0f} min"


def _exact_cost(n, k_max=None, error="interp", **_):
    n = max(math.ceil(n), 1)  # the command line's --step auto asks for n / step frames
    k = None if k_max is None else min(k_max, n)
    return exact_needs(n, k, error=error)[1] / SECONDS_PER_EVALUATION


def _segmented_cost(n, window=WINDOW, **_):
    # windows advance by 1/2 to 7/8 of their length, and the lazy DP on each evaluates a
    # share of its table's W^3 / 6 triples: about N W^2 / 6 in all (measured 4.2-4.4 s of
    # CPU at 100,000 frames, W = 600, D = 93; 2026-12-24, load 5-6)
    w = min(window or WINDOW, n)
    return n * w * w / 6.0


def _banded_cost(n, band=BAND, **_):
    b = min(band or BAND, n)
    return n * b * b / 2.0


def refine_cost(n: float, n_k: int) -> float:
    """Estimated work of refining ``n_k`` k-sets of a take of n frames at full resolution
    (the refined method), in the units of :func:`cost`.

    >>> refine_cost(100_000, 49) > refine_cost(30_000, 49)
    True
    """
    return float(n) * n_k * REFINE_SCANS * REFINE_PASS_COST


def _refined_cost(n, window=WINDOW, band=BAND, refine_k=None, certify=None, **_):
    # the subsampled exact DP, the refinement of k = 2..refine_k, the segmented variant for
    # larger k and, when asked, the banded DP's certificate (its DP about twice its table)
    refine_k = keyposes._defaults.REFINE_K if refine_k is None else refine_k
    certify = keyposes._defaults.REFINE_CERTIFY if certify is None else certify
    sub = min(n, REFINE_FRAMES)
    work = _exact_cost(sub) + refine_cost(n, max(refine_k - 1, 0)) + _segmented_cost(n, window)
    return work + (3.0 * _banded_cost(n, band) if certify else 0.0)


_COMMON = ("k_max", "fixed", "progress")
REGISTRY: dict[str, Method] = {
    "exact": Method("exact", "keyposes.methods.exact", _COMMON, _exact_cost),
    "segmented": Method("segmented", "keyposes.methods.segmented",
                        _COMMON + ("window", "threshold", "sigma"), _segmented_cost),
    "banded": Method("banded", "keyposes.methods.banded", _COMMON + ("band", "uncertified"),
                     _banded_cost),
    "refined": Method("refined", "keyposes.methods.refined",
                      _COMMON + ("window", "threshold", "sigma", "band", "refine_k", "certify"),
                      _refined_cost),
}


#: Settings that only some methods take (the others would ignore them).
METHOD_SETTINGS = ("window", "threshold", "band", "uncertified", "refine_k", "certify")


def unused_settings(method: str, **given) -> list[tuple[str, list[str]]]:
    """(name, the methods that take it) for each of ``given``'s METHOD_SETTINGS that has a
    value (not None or False; 0 is a value) and that ``method`` (a registered name) does not take.

    >>> unused_settings("exact", window=300, band=None)
    [('window', ['segmented', 'refined'])]
    """
    params = REGISTRY[method].params
    return [(name, [m.name for m in REGISTRY.values() if name in m.params])
            for name in METHOD_SETTINGS
            if given.get(name) is not None and given.get(name) is not False
            and name not in params]


def check_runs(method: str, error: str) -> None:
    """A ValueError if ``method`` does not run value function ``error`` (the value
    function's registry entry lists the methods that do).

    >>> try:
    ...     check_runs("banded", "cubic")
    ... except ValueError as e:
    ...     print(str(e)[:50])
    method='banded' does not run error='cubic' (the fa
    """
    vf = value_function(error)
    if method not in vf.methods:
        raise ValueError(f"method={method!r} does not run error={error!r} (the factor-2 "
                         f"inclusion bound behind its certificate fails for it); use "
                         f"method='auto' or one of {vf.methods}")


def resolve(method: str, n: int, error: str = "interp") -> str:
    """The method that runs for ``method`` on a take of ``n`` frames with value function
    ``error``.

    ``"auto"``: see :func:`auto_choice`; any other registered name is itself. A ValueError
    for an unknown name, or for a method that does not run the value function (its
    registry entry lists the methods that do).

    >>> resolve("auto", 1000, "cubic"), resolve("auto", 100_000, "cubic")
    ('exact', 'segmented')
    """
    check_choice(method, "method", METHODS)
    if method == "auto":
        return auto_choice(n, error)[0]
    check_runs(method, error)
    return method


def auto_choice(n: int, error: str = "interp") -> tuple[str, str]:
    """(method, reason): what ``method="auto"`` runs on n frames with value function
    ``error``, and why.

    The exact method up to ``AUTO_EXACT_MAX`` frames (20,000; ``AUTO_FIT_MAX``, 5,000, for a
    value function whose exact method keeps every interval's fit) while this machine has the
    memory it needs (:func:`exact_needs` within ``MEMORY_SHARE`` of :func:`available_memory`);
    otherwise the refined method (every k, small k close to the optimum), or the value
    function's first long-take method where the refined one does not run it.

    >>> auto_choice(100_000)
    ('refined', "100000 analysed frames > 20000, the exact method's limit")
    """
    vf = value_function(error)
    limit = keyposes._defaults.AUTO_FIT_MAX if vf.fits else keyposes._defaults.AUTO_EXACT_MAX
    longer = next(m for m in ("refined", "segmented", "banded") if m in vf.methods)
    if n > limit:
        return longer, f"{n} analysed frames > {limit}, the exact method's limit"
    if n >= 1:
        nbytes, _ = exact_needs(math.ceil(n), error=error)  # (cost() asks for n / step)
        avail = available_memory()
        if avail is not None and nbytes > MEMORY_SHARE * avail:
            return longer, (f"{n} analysed frames <= {limit}, but the exact method would "
                            f"need about {gib(nbytes)} of memory and {gib(avail)} is "
                            "available")
    return "exact", f"{n} analysed frames <= {limit}"


def cost(method: str, n: int, error: str = "interp", **params) -> float:
    """Estimated work of ``method`` (after :func:`resolve`) on n frames, in (interval,
    in-between frame) evaluations of the table kernel (0.7 ns each here): the long-take
    methods' table entries; for the exact method, its estimated seconds
    (:func:`exact_needs`) in those units. ``window=``/``band=`` (and the refined method's
    ``refine_k=``, ``certify=``) as given (None: default)."""
    chosen = resolve(method, n, error)
    extra = {"error": error} if chosen == "exact" else {}
    return REGISTRY[chosen].estimate(n, **params, **extra)


def work(method: str, n: float, *, positions: bool = True, spheres: int = 0,
         window: int | None = None, band: int | None = None, refine_k: int | None = None,
         certify: bool | None = None, error: str = "interp") -> float:
    """Estimated work of analysing n frames of a curve with a position part (or not) and
    ``spheres`` sphere parts, in evaluations of the table kernel's position part
    (``SECONDS_PER_EVALUATION`` each): :func:`cost` times what one (interval, in-between
    frame) triple costs, a sphere part ``SPHERE_COST`` times a position part.

    >>> work("exact", 1000, spheres=1) == 21 * work("exact", 1000)
    True
    """
    per_triple = max((1.0 if positions else 0.0) + SPHERE_COST * spheres, 1.0)
    return cost(method, n, error, window=window, band=band, refine_k=refine_k,
                certify=certify) * per_triple


def auto_step(method: str, n: int, *, positions: bool = True, spheres: int = 0,
              window: int | None = None, band: int | None = None,
              refine_k: int | None = None, certify: bool | None = None,
              error: str = "interp") -> int:
    """The automatic step: the smallest step s whose estimated :func:`work` on n / s frames
    stays below ``AUTO_BUDGET`` (``keyposes._defaults``), or the step leaving 3 frames. One
    rule for the command line's ``--step auto`` and the Blender extension.

    >>> auto_step("auto", 2752), auto_step("auto", 2752, spheres=31) > 1
    (1, True)
    """
    step = 1
    while work(method, n / step, positions=positions, spheres=spheres, window=window,
               band=band, refine_k=refine_k, certify=certify,
               error=error) > AUTO_BUDGET and n / step > 3:
        step += 1
    return step
