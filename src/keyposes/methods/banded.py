"""The banded DP for long takes (docs/definitions.md, Long takes): a band table, the exact
DP over it, certified.

The error table is computed for intervals of at most ``band`` frames only and the exact
minimax DP runs over it. Every k whose banded optimum is below a lower bound on all longer
intervals is *certified*: it equals the exact method's result. Linear in N.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence

import numpy as np

from keyposes._defaults import BAND, BANDED_K_MAX
from keyposes._kernels.band import (
    band_block_bounds,
    band_dp,
    band_lower_bound,
    band_reach,
)
from keyposes._prepared import PreparedCurve, prepare
from keyposes._validation import check_band, check_bool, check_frames, check_k, check_progress
from keyposes.exceptions import ParameterError
from keyposes.methods import check_runs
from keyposes.methods.exact import fallback, pieces
from keyposes.methods.result import LongTakeSelections, Outcome
from keyposes.selection import Segment

__all__ = ["banded", "certified", "run"]

# Certified when the banded optimum is below the bound by this relative margin, and by this
# fraction of the data's extent (the tables' documented accuracy): a bound at the rounding
# level (a hold or straight stretch longer than the band makes the true bound 0) proves nothing.
CERT_RTOL = 1e-6
CERT_ATOL = 1e-9
# DP levels per progress report of the banded DP.
LEVELS_PER_STEP = 64

Progress = Callable[[int, int], object] | None


def run(
    prepared: PreparedCurve,
    *,
    band: int = BAND,
    k_max: int | None = None,
    fixed: Sequence[int] | np.ndarray = (),
    uncertified: bool = False,
    progress: Progress = None,
) -> Outcome:
    """The banded DP on a prepared curve (parameters as in :func:`banded`)."""
    check_runs("banded", prepared.error)
    n = prepared.n_frames
    band = check_band(band)
    progress = check_progress(progress)
    pins = check_frames(fixed, n, "fixed")
    k_min = fewest_keyframes(n, pins, band)
    k_max = default_k_max(n, k_min) if k_max is None else check_k(k_max, n, "k_max")
    if band >= n - 1:
        return fallback(prepared, k_max, pins,
                        f"{{band}} >= the {n - 1} frame steps of the take", band=band)
    if k_max < k_min:
        raise ParameterError(f"{{k_max}} is too small: with {{band}} (and the pins) no set has "
                             f"fewer than {k_min} keyframes; raise {{or:k_max|band}}",
                             kind="banded_k_max", k_max=k_max, band=band)
    uncertified = check_bool(uncertified, "uncertified")
    return Outcome(_banded(prepared, pins, band, k_max, uncertified, progress))


def fewest_keyframes(n: int, pins: np.ndarray, band: int) -> int:
    """The fewest keyframes a set of intervals of at most ``band`` frames (and the pins) has."""
    anchors = pieces(n, pins)
    return anchors.size + sum(-(-int(b - a) // band) - 1
                              for a, b in zip(anchors[:-1], anchors[1:], strict=True))


def default_k_max(n: int, k_min: int) -> int:
    """The banded DP's default largest k: min(N, max(2000, 6 k_min))."""
    return min(n, max(BANDED_K_MAX, 6 * k_min))


def certified(prepared: PreparedCurve, *, band: int, k_max: int, pins: np.ndarray,
              progress: Progress = None) -> LongTakeSelections | None:
    """The banded DP's certified results for k up to ``k_max`` (default range where the band
    allows), or None where it cannot certify anything: no bound (sphere parts, line error),
    a band covering the take, too few keyframes for the band, or a bound at rounding level.
    Arguments already validated."""
    n = prepared.n_frames
    k_min = fewest_keyframes(n, pins, band)
    k_max = min(k_max, default_k_max(n, k_min))
    if not prepared.bound_holds or band >= n - 1 or k_max < k_min:
        return None
    return _banded(prepared, pins, band, k_max, False, progress, quiet=True)


def banded(
    positions,
    spheres: Sequence[np.ndarray] | None = None,
    *,
    weights: Sequence[float] | np.ndarray | None = None,
    error: str = "interp",
    time_weight: float = 0.0,
    band: int = BAND,
    k_max: int | None = None,
    fixed: Sequence[int] | np.ndarray = (),
    uncertified: bool = False,
    progress: Progress = None,
) -> LongTakeSelections:
    """Keyframes of a long take for every k by the band-limited DP, certified where proven.

    The error table is computed for intervals of at most ``band`` frames only, and the exact
    minimax DP runs over it. By the inclusion bound (E[a, b] <= 2 E[i, j] inside [i, j]),
    every interval longer than the band has error >= ``bound`` = half the smallest maximum
    of the band over a window of band + 1 frames. Every k whose banded optimum C_k is below
    ``bound`` is therefore the exact optimum: ``status(k) == "certified"``. Its C_k, and its
    set's largest error in the full table, are the exact C_k to the tables' rounding; among
    sets that tie (held poses, repeated motion) the band's table, computed from differently
    detrended frames, may break the tie otherwise than the exact method does. To allow for
    rounding, "below" means by a relative 1e-6 of the bound and by 1e-9 of the data's extent
    (the tables' accuracy): a take with a hold or straight stretch longer than the band (true
    bound 0) certifies nothing. The bound
    holds for interpolation error on position parts only; with sphere parts or line error
    nothing is certified and every k the band can reach gets the band's optimum
    (``"approximate"``).

    Where the bound applies, the DP keeps only values below it, which proves the same k and
    skips the columns no such value reaches: k that cannot be certified then have no result
    (unless ``uncertified=True``).

    Parameters
    ----------
    positions, spheres, weights, error, time_weight
        The curve, as in :func:`~keyposes.error_table`.
    band : int
        Longest interval L in frames, >= 2; L >= N - 1 runs the exact method (with a
        warning). Larger bands certify more k (smaller k) at O(N L^2) time and 8 N L bytes.
        Default 300.
    k_max : int, optional
        Largest k. Default min(N, max(2000, 6 k_min)) with k_min = ceil((N - 1) / L) + 1,
        the fewest keyframes the band can reach. The DP costs O(k_max N) column steps of
        O(1) typical work each (exact block bounds pick the few predecessors worth a look)
        and 2 N k_max bytes of back-pointers.
    fixed : sequence of int, optional
        Frames that must be keyframes (exact allocation across the pieces between them).
    uncertified : bool
        Also give the band's optimum for the k the certificate cannot prove (status
        ``"approximate"``).
    progress : callable(done, total), optional
        Called after each chunk of the table and each block of DP levels.

    Returns
    -------
    LongTakeSelections
        ``.keyframes(k)``, ``.error(k)``, ``.errors``, ``.certified``, ``.bound``,
        ``.status(k)`` (``"certified"`` or ``"approximate"``).

    Raises
    ------
    ValueError, TypeError
        For a bad curve (as error_table), band < 2, k_max out of range, bad pins.

    Examples
    --------
    >>> import numpy as np, keyposes
    >>> t = np.linspace(0, 40 * np.pi, 4000)
    >>> X = np.column_stack([t, np.sin(t), np.cos(0.5 * t)])
    >>> sel = keyposes.banded(X, band=300, k_max=200)
    >>> sel.status(200)
    'certified'
    """
    prepared = prepare(positions, spheres, weights, error, time_weight)
    return run(prepared, band=band, k_max=k_max, fixed=fixed, uncertified=uncertified,
               progress=progress).selections


def _banded(parts: PreparedCurve, pins, band, k_max, uncertified, progress, quiet=False):
    """The banded DP; ``quiet``: None instead of an error when nothing can be certified."""
    n = parts.n_frames
    n_chunks = parts.n_band_chunks
    anchors = pieces(n, pins)
    n_seg = anchors.size - 1
    m_cap = k_max - n_seg + 1
    m_caps = [min(int(b - a + 1), m_cap) for a, b in zip(anchors[:-1], anchors[1:],
                                                         strict=True)]
    n_steps = n_chunks + sum(-(-(m - 1) // LEVELS_PER_STEP) for m in m_caps)
    Ec = parts.band_table(band, progress, (0, n_steps))
    bound = float(band_lower_bound(Ec, band)) if parts.bound_holds else math.nan
    # Results below `proof` are certified; without `uncertified` the DP keeps only those.
    proof = bound * (1.0 - CERT_RTOL) - CERT_ATOL * parts.extent
    if np.isfinite(bound) and proof <= 0.0 and not uncertified:
        if quiet:
            return None
        raise ParameterError(f"nothing can be certified with {{band}}: the bound on longer "
                             f"intervals ({bound:.3g}) is at the table's rounding level (a hold "
                             f"or straight stretch longer than {band} frames); raise "
                             "{band:name}, or pass {uncertified:set} for the band's unproven "
                             "optimum", kind="uncertifiable", band=band, uncertified=True)
    cap = proof if np.isfinite(bound) and not uncertified else np.inf
    step = n_chunks
    segments = []
    for (a, b), m_max in zip(zip(anchors[:-1], anchors[1:], strict=True), m_caps,
                             strict=True):
        seg, step = _piece(Ec, int(a), int(b), band, m_max, cap, progress, step, n_steps)
        segments.append(seg)
    del Ec
    sel = LongTakeSelections(segments, n, k_max, pins, method="banded", bound=bound,
                             certify_below=proof if np.isfinite(bound) else None,
                             band=band, capped=bool(np.isfinite(cap)))
    if np.isfinite(cap) and not np.isfinite(sel.errors).any():
        if quiet:
            return None
        # With pins, every piece between them needs a certified value for some total k.
        raise ParameterError(f"no k up to {{k_max}} could be certified with {{band}} (bound "
                             f"{bound:.4g}); raise {{or:k_max|band}}, or pass "
                             "{uncertified:set} for the band's unproven optimum",
                             kind="uncertifiable", k_max=k_max, band=band, uncertified=True)
    return sel


def _piece(Ec, a, b, band, m_max, cap, progress, step, n_steps):
    """The banded all-k DP of frames a..b (a Segment), in blocks of LEVELS_PER_STEP levels;
    returns the segment and the progress step reached."""
    m = b - a + 1
    off = np.zeros((m_max + 1, m), dtype=np.uint16)
    C = np.full(m_max + 1, np.nan)
    prev = np.full(m, np.inf)
    prev[0] = 0.0
    iters = 0
    reach = band_reach(Ec, a, m, band, cap)
    Emin, Emax, Tail = band_block_bounds(Ec, a, m, band)
    for m0 in range(2, m_max + 1, LEVELS_PER_STEP):
        m1 = min(m0 + LEVELS_PER_STEP, m_max + 1)
        iters += band_dp(Ec, a, m, band, m0, m1, m_max, cap, reach, Emin, Emax, Tail, prev,
                          C, off)
        step += 1
        if progress is not None:
            progress(step, n_steps)
    return Segment(a, b, C, off, int(iters)), step
