"""Saliency diagrams: optimal keyframe sets averaged over k, blurred; spikes are key poses."""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass

import numpy as np

from keyposes._defaults import SIGMA, WEIGHTINGS
from keyposes._peaks import find_peaks
from keyposes._validation import (
    check_bool,
    check_choice,
    check_int,
    check_k_range,
    check_real,
    check_sigma,
)
from keyposes.gain import IntervalSource, gain_frame_weights
from keyposes.selection import Selections

__all__ = ["SaliencyDiagram", "Spikes", "saliency_diagram"]

TRUNCATE = 4.0  # Gaussian kernel radius in sigmas
# Blur matrices kept by blur_matrix (one per window length and sigma of batch calls).
BLUR_MATRICES = 8
_BLUR_CACHE: dict = {}
RADIUS_NUMPY = 256  # kernel radii (frames) blurred by numpy's passes; wider ones by scipy
# Below this sigma the kernel's radius, int(TRUNCATE * sigma + 0.5), is 0 frames: the blur is
# the identity (as scipy.ndimage would do for such sigma, but without its 1 / sigma^2).
SIGMA_NONE = 0.5 / TRUNCATE
#: Default ``min_distance`` of key poses, in sigmas of the blur.
MIN_DISTANCE_SIGMAS = 3.0
#: Spikes whose rank gap is below this are near ties (see SaliencyDiagram.keyposes).
NEAR_TIE = 1e-3


@dataclass(frozen=True)
class Spikes:
    """Key poses of a diagram with what tells a strong one from noise, most salient first.

    Attributes
    ----------
    frames : ndarray of int64
        The spikes' frames (rows of the diagram).
    heights : ndarray of float64
        The diagram's value at each spike (the saliency; the values sum to 1 over the take).
    prominences : ndarray of float64
        How far each spike rises above the higher of the two lowest points that separate it
        from a higher spike (:func:`scipy.signal.peak_prominences`), in saliency units.
    gaps : ndarray of float64
        Rank stability: ``(score[i] - score[i + 1]) / score[i]`` by the ranking's score (the
        last spike against 0). A gap below ``NEAR_TIE`` means the rank is a near tie.
    """

    frames: np.ndarray
    heights: np.ndarray
    prominences: np.ndarray
    gaps: np.ndarray


class SaliencyDiagram:
    """Per-frame saliency of a take and its key poses.

    Attributes
    ----------
    raw : ndarray of shape (N,)
        ``h[f] = (1/|K|) sum over k in K of w_k(f)``, where ``w_k`` spreads weight 1 over
        the optimal k-set: ``1/k`` per frame (uniform) or by gain; sums to 1.
    values : ndarray of shape (N,)
        ``raw`` blurred by a Gaussian of ``sigma`` frames, mass kept at the borders; sums to 1.
    sigma : float
        Blur in frames (0, or anything below 1/8 of a frame: none).
    ks : ndarray of int
        The k values averaged.
    weighting : str
        ``"uniform"`` or ``"gain"``: how each k-set's weight is spread over its frames.
    """

    def __init__(self, raw: np.ndarray, values: np.ndarray, sigma: float, ks: np.ndarray,
                 weighting: str = "uniform"):
        self.raw = raw
        self.values = values
        self.sigma = float(sigma)
        self.ks = ks
        self.weighting = weighting
        for a in (raw, values, ks):
            a.flags.writeable = False

    @property
    def saliency(self) -> np.ndarray:
        """Alias of :attr:`values`."""
        return self.values

    @property
    def n_frames(self) -> int:
        return self.values.shape[0]

    def keyposes(self, n: int | None = None, *, include_ends: bool = False,
                 by: str = "height", min_distance: float | None = None) -> np.ndarray:
        """Frames of the diagram's spikes, most salient first.

        Parameters
        ----------
        n : int, optional
            How many to return (the n most salient); default all spikes.
        include_ends : bool
            Also offer frames 0 and N - 1 (where they are at least their neighbour), which
            are in every optimal set and so dominate the diagram; off by default.
        by : {"height", "prominence"}
            Rank spikes by their height (default) or their prominence.
        min_distance : float, optional
            Spikes closer than this many frames to a higher spike are dropped, as
            :func:`scipy.signal.find_peaks` does with ``distance=`` (the higher spike is kept
            whatever `by` ranks by). Default ``max(1, 3 * sigma)`` (``MIN_DISTANCE_SIGMAS``
            sigmas): spikes closer than that are one blurred bump, not two poses; 0 or 1 keeps
            every spike.

        Returns
        -------
        ndarray of int64
            Frame indices (rows of the diagram).

        Notes
        -----
        Ties: equal scores go to the earlier frame. Near ties: the diagram's values are sums of
        1/k over optimal sets, and another set among equally good ones (picked, say, for
        float32 input) can move a spike's height; :meth:`spikes` gives each spike's ``gap`` to
        the next, and spikes whose gap is below ``NEAR_TIE`` (1e-3) should be read as tied
        (docs/definitions.md).

        Examples
        --------
        >>> import numpy as np, keyposes
        >>> t = np.linspace(0, 4 * np.pi, 200)
        >>> res = keyposes.analyze(np.column_stack([t, np.sin(t)]))
        >>> res.diagram.keyposes(4).tolist()       # the four extremes of the sine
        [25, 75, 125, 174]
        """
        return self.spikes(n, include_ends=include_ends, by=by, min_distance=min_distance).frames

    def spikes(self, n: int | None = None, *, include_ends: bool = False, by: str = "height",
               min_distance: float | None = None) -> Spikes:
        """The key poses with their heights, prominences and rank gaps (see :class:`Spikes`).

        Parameters as in :meth:`keyposes`, which returns ``spikes(...).frames``.

        Examples
        --------
        >>> import numpy as np, keyposes
        >>> t = np.linspace(0, 4 * np.pi, 200)
        >>> sp = keyposes.analyze(np.column_stack([t, np.sin(t)])).diagram.spikes(2)
        >>> sp.frames.tolist(), bool((sp.prominences > 0).all())
        ([25, 75], True)
        """
        by = check_choice(by, "by", ("height", "prominence"))
        include_ends = check_bool(include_ends, "include_ends")
        if n is not None:
            n = check_int(n, "n", 0)
        d = (max(1.0, MIN_DISTANCE_SIGMAS * self.sigma) if min_distance is None
             else check_real(min_distance, "min_distance"))
        v = self.values
        peaks, prom = find_peaks(v)  # as scipy.signal.find_peaks(v, prominence=0.0)
        if include_ends:  # an end is a spike when it is at least its neighbour
            ends = np.unique(np.array([f for f, g in ((0, 1), (v.shape[0] - 1, v.shape[0] - 2))
                                       if v[f] >= v[g]], dtype=np.int64))
            peaks = np.concatenate([peaks, ends])
            prom = np.concatenate([prom, v[ends] - v.min()])
        keep = _apart(peaks, v[peaks], d)
        peaks, prom = peaks[keep], prom[keep]
        score = v[peaks] if by == "height" else prom
        order = np.lexsort((peaks, -score))
        peaks, prom, score = peaks[order].astype(np.int64), prom[order], score[order]
        nxt = np.append(score[1:], 0.0)
        with np.errstate(invalid="ignore", divide="ignore"):
            gaps = np.where(score > 0, (score - nxt) / score, 0.0)
        sl = slice(None) if n is None else slice(0, n)
        return Spikes(peaks[sl], v[peaks][sl], prom[sl], gaps[sl])
    def __repr__(self) -> str:
        w = "" if self.weighting == "uniform" else f", weighting={self.weighting!r}"
        return f"SaliencyDiagram(n_frames={self.n_frames}, sigma={self.sigma:g}, " \
               f"ks={self.ks[0]}..{self.ks[-1]}{w})"


def _apart(frames: np.ndarray, heights: np.ndarray, d: float) -> np.ndarray:
    """Mask of the spikes kept when each must be >= d frames from every higher kept spike
    (highest first, equal heights: earlier frame first), as find_peaks(distance=d)."""
    keep = np.zeros(frames.shape[0], dtype=bool)
    if d <= 1.0:
        keep[:] = True
        return keep
    blocked = np.zeros(int(frames.max(initial=0)) + 1, dtype=bool)
    r = int(np.ceil(min(d, blocked.size))) - 1  # frames g with |f - g| < d: f - r .. f + r
    for i in np.lexsort((frames, -heights)):
        f = int(frames[i])
        if not blocked[f]:
            keep[i] = True
            blocked[max(f - r, 0) : f + r + 1] = True
    return keep


def _blur(h: np.ndarray, sigma: float) -> np.ndarray:
    """Gaussian blur that keeps every frame's mass inside the take (tails fold back).

    ``sigma < SIGMA_NONE`` (a kernel of radius 0) is no blur; a kernel wider than the take
    is applied in the DCT-II basis, where any finite sigma is safe (a huge one leaves the
    flat diagram 1/N).
    """
    if sigma < SIGMA_NONE:
        return h.copy()
    n = h.shape[0]
    if TRUNCATE * sigma + 0.5 >= n + 1:  # radius > n, decided before int() (inf at 5e307)
        # Wider than the take: the mirrored signal is 2N-periodic, so the blur is diagonal in
        # the DCT-II basis (exact for the untruncated Gaussian; no padding of size sigma).
        from scipy.fft import dct, idct

        # frequency first, then sigma: the 0 frequency stays 0 (not 0 * inf) for any sigma
        with np.errstate(over="ignore", under="ignore"):  # a huge sigma leaves the mean
            x = (np.pi / n) * np.arange(n) * sigma
            gain = np.exp(-0.5 * x * x)
        out = idct(dct(h, norm="ortho") * gain, norm="ortho")
        out = np.maximum(out, 0.0)
        return out / out.sum()
    radius = int(TRUNCATE * sigma + 0.5)
    y = _gaussian_full(h, sigma, radius)
    out = y[radius : radius + n].copy()
    # Fold the spill (at most n frames each side) back in, mirrored at the half-sample borders.
    out[:radius] += y[:radius][::-1]
    out[n - radius :] += y[radius + n :][::-1]
    return out / out.sum()


def blur_matrix(n: int, sigma: float) -> np.ndarray:
    """The (n, n) matrix M of the diagrams' blur (:class:`SaliencyDiagram`): ``raw @ M``
    divided by its sum is the blurred diagram of ``raw`` (to rounding), for many diagrams of
    one length at once. The last few are kept (BLUR_MATRICES)."""
    key = (int(n), float(sigma))
    M = _BLUR_CACHE.get(key)
    if M is None:
        M = np.stack([_blur(e, sigma) for e in np.eye(n)]) if sigma >= SIGMA_NONE \
            else np.eye(n)
        M.flags.writeable = False
        if len(_BLUR_CACHE) >= BLUR_MATRICES:
            _BLUR_CACHE.pop(next(iter(_BLUR_CACHE)))
        _BLUR_CACHE[key] = M
    return M


def blur_rows(H: np.ndarray, sigma: float) -> np.ndarray:
    """Every row of ``H`` (M, n) blurred as :class:`SaliencyDiagram` blurs ``raw`` (to
    rounding: one product with :func:`blur_matrix`, each row then divided by its sum)."""
    out = H @ blur_matrix(H.shape[1], sigma)
    total = out.sum(axis=1, keepdims=True)
    return np.divide(out, total, out=np.zeros_like(out), where=total > 0)


def _gaussian_full(h: np.ndarray, sigma: float, radius: int) -> np.ndarray:
    """``h`` convolved with the Gaussian of ``sigma`` truncated at ``radius``: the n + 2
    radius values of ``scipy.ndimage.gaussian_filter1d(np.pad(h, radius), sigma,
    mode="constant", truncate=TRUNCATE)``, bitwise (the same weights, and scipy's sum for a
    symmetric kernel: the centre times its weight, then the pairs of samples at distance
    radius, ..., 1 times theirs). Importing scipy.ndimage took a fifth of a second of every
    ``keyposes diagram``; beyond a radius of RADIUS_NUMPY frames scipy's loop is the faster.

    >>> import numpy as np
    >>> from scipy.ndimage import gaussian_filter1d
    >>> h = np.random.default_rng(1).random(300)
    >>> all(np.array_equal(_gaussian_full(h, s, int(TRUNCATE * s + 0.5)), gaussian_filter1d(
    ...     np.pad(h, int(TRUNCATE * s + 0.5)), s, mode="constant", truncate=TRUNCATE))
    ...     for s in (0.4, 1.0, 2.0, 3.7, 12.5))
    True
    """
    if radius > RADIUS_NUMPY:
        from scipy.ndimage import gaussian_filter1d

        return gaussian_filter1d(np.pad(h, radius), sigma, mode="constant", cval=0.0,
                                 truncate=TRUNCATE)
    x = np.arange(-radius, radius + 1)
    weights = np.exp(-0.5 / (sigma * sigma) * x**2)
    weights = weights / weights.sum()
    n, m = h.shape[0], h.shape[0] + 2 * radius
    padded = np.zeros(n + 4 * radius)
    padded[2 * radius : 2 * radius + n] = h
    out = padded[radius : radius + m] * weights[radius]
    for d in range(radius, 0, -1):
        out += (padded[radius - d : radius - d + m] + padded[radius + d : radius + d + m]) \
            * weights[radius - d]
    return out


def saliency_diagram(
    selections: Selections,
    *,
    sigma: float = SIGMA,
    k_range: Iterable[int] | range | None = None,
    weighting: str = "uniform",
    table=None,
    curve=None,
) -> SaliencyDiagram:
    """Average the optimal keyframe sets over k into a per-frame saliency, and blur it.

    Each optimal k-set spreads weight 1 over its frames (1/k on each, or by what each
    frame buys); the diagram is the mean of these over the chosen k values, then convolved
    with a Gaussian (docs/definitions.md, Saliency diagram and key poses).

    Parameters
    ----------
    selections : Selections
        From :func:`salient_poses`.
    sigma : float
        Standard deviation of the blur in frames, any finite number >= 0. Below 1/8 of a
        frame (``SIGMA_NONE``, where the truncated kernel has radius 0) there is no blur, as
        for 0; a sigma much wider than the take gives the flat diagram 1/N.
    k_range : iterable of int, optional
        The k values to average (e.g. ``range(2, 20)`` or ``[5]``); default every computed k.
    weighting : {"uniform", "gain"}
        ``"uniform"`` (default, the saliency paper's): 1/k on each frame of the k-set.
        ``"gain"``: each inner frame in proportion to its gain, the rise of the largest error
        of its two intervals if it were dropped and they merged (:func:`keyframe_gains`);
        the ends get 0; a set with no gain at all (k = 2) falls back to uniform.
    table, curve
        ``"gain"`` only, at most one of the two: the error table the selections came from,
        or the curve (anything :func:`error_table` takes), from which the few entries needed
        are computed directly (the long-take methods keep no table). Default: where the
        selections' errors came from (``selections.origin``: the table given to
        :func:`salient_poses`, the curve given to :func:`~keyposes.analyze`).

    Returns
    -------
    SaliencyDiagram
        ``.raw``, ``.values`` (each summing to 1), ``.keyposes(n)``.

    Examples
    --------
    >>> import numpy as np, keyposes
    >>> t = np.linspace(0, 2 * np.pi, 100)
    >>> sel = keyposes.salient_poses(keyposes.error_table(np.column_stack([t, np.sin(t)])))
    >>> diag = keyposes.saliency_diagram(sel, sigma=3)
    >>> round(float(diag.values.sum()), 12)
    1.0
    >>> diag.keyposes(2).tolist()
    [25, 74]
    >>> gain = keyposes.saliency_diagram(sel, sigma=3, weighting="gain")
    >>> sorted(gain.keyposes(2).tolist()), bool(gain.values[25] > diag.values[25])
    ([25, 74], True)
    """
    if not isinstance(selections, Selections):
        raise TypeError(f"selections must come from salient_poses(), got "
                        f"{type(selections).__name__}")
    sigma = check_sigma(sigma)
    if weighting not in WEIGHTINGS:
        raise ValueError(f"weighting must be 'uniform' or 'gain', got {weighting!r}")
    if weighting == "uniform" and (table is not None or curve is not None):
        raise ValueError("table and curve are used by weighting='gain' only; drop them or "
                         "pass weighting='gain'")
    source = None
    if weighting == "gain":
        if table is None and curve is None and selections.origin is not None:
            origin = selections.origin
            table, curve = (origin, None) if isinstance(origin, np.ndarray) else (None, origin)
        source = IntervalSource(selections.n_frames, table, curve)
    computed = selections.ks
    ks = computed if k_range is None else check_k_range(k_range, computed)
    if source is None:
        raw = selections.frame_weights(ks) / ks.size
    else:
        raw = gain_frame_weights(selections, ks, source) / ks.size
    raw /= raw.sum()
    return SaliencyDiagram(raw, _blur(raw, sigma), sigma, ks, weighting)
