"""The result type of the long-take methods: keyframe sets with a status per k."""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from keyposes._kernels.band import minmax_convolve_scan
from keyposes._kernels.dp import allocation_weights
from keyposes._validation import check_computed_ks
from keyposes.exceptions import ParameterError
from keyposes.selection import Selections

__all__ = ["LongTakeSelections", "Outcome", "RefinedSelections"]


class Outcome(NamedTuple):
    """What a method's ``run`` returns: the selections, and the full error table when the
    method made one (the exact method), else None."""

    selections: Selections
    table: np.ndarray | None = None


class LongTakeSelections(Selections):
    """Keyframe sets of a long-take method, for every computed k.

    A :class:`~keyposes.Selections` (``keyframes(k)``, ``error(k)``, ``errors``, ``ks``) made
    of segments, with what the method can say about each k.

    Attributes
    ----------
    method : str
        ``"segmented"``, ``"banded"`` or ``"exact"`` (a fallback when the take fits one
        window or band).
    cuts : ndarray of int64
        Segment boundaries, 0 and N - 1 included: the segmented variant's cuts and any pins.
        Every set contains them.
    certified : ndarray of bool, shape (k_max + 1,)
        ``certified[k]``: the result for k is proven equal to the exact method's.
    bound : float
        Banded: the lower bound on every interval longer than the band (NaN when it does
        not apply: line error or sphere parts); NaN for the other methods. The banded
        method certifies the k whose C_k is below ``certify_below`` (the bound less its
        rounding margins).
    band, window : int or None
        The parameters that ran.
    """

    def __init__(self, segments, n_frames, k_max, fixed, *, method, bound=math.nan,
                 certify_below=None, band=None, window=None, cut_inclusion=None,
                 capped=False):
        super().__init__(segments, n_frames, k_max, fixed)
        self.cut_inclusion = cut_inclusion or {}
        self.method = method
        self.cuts = np.array([segments[0].start] + [s.stop for s in segments], dtype=np.int64)
        cert = np.zeros(self.k_max + 1, dtype=bool)
        if method == "exact":
            cert[:] = np.isfinite(self.errors)
        elif certify_below is not None:  # banded: the values proven below the bound
            cert[:] = np.nan_to_num(self.errors, nan=np.inf) < certify_below
        cert.flags.writeable = False
        self.certified = cert
        self.bound = float(bound)
        self.band = band
        self.window = window
        self._capped = capped  # banded: only values below the certificate's bound were kept

    def _allocate(self):
        """The exact optimal allocation across segments (as Selections), with a faster
        (max, min) convolution and compact choices: long takes have many segments."""
        n_max = self.k_max - 1
        wide = max(seg.n for seg in self._segments) >= 65536
        choices = np.zeros((len(self._segments), n_max + 1),
                           dtype=np.int32 if wide else np.uint16)
        F = None
        for s, seg in enumerate(self._segments):
            C = np.full(seg.m_max, np.inf)
            C[1:] = seg.errors[2:]
            C[~np.isfinite(C)] = np.inf
            if F is None:
                F = np.full(n_max + 1, np.inf)
                F[: min(C.shape[0], n_max + 1)] = C[: n_max + 1]
                continue
            F, ch = minmax_convolve_scan(F, C, n_max)
            choices[s] = ch
        errors = np.full(self.k_max + 1, np.nan)
        errors[1:] = F
        return errors, choices

    def frame_weights(self, ks) -> np.ndarray:
        """As for Selections, but a cut's weight is estimated rather than counted.

        Every set contains the cuts, which would give each cut the weight of an end frame
        (sum of 1/K over all K) and a spike the exact diagram does not have. A cut instead
        gets 1/K times how often its window's own optimal sets, with as many keyframes
        before the cut, contain it (:func:`cut_inclusion`). Pins keep their full weight.
        """
        ks = check_computed_ks(ks, self.ks)
        h = super().frame_weights(ks)
        if not self.cut_inclusion:
            return h
        lens = np.array([seg.n for seg in self._segments], dtype=np.int64)
        W = allocation_weights(self._choices, ks, lens)
        for s, q in self.cut_inclusion.items():
            m = np.arange(min(W.shape[1], q.shape[0]))
            h[self._segments[s].stop] -= float((W[s, m] * (1.0 - q[m])).sum())
        return np.maximum(h, 0.0)

    def _check_k(self, k) -> int:
        k = super()._check_k(k)
        if not np.isfinite(self.errors[k]):
            raise ParameterError(f"k={k} has no result: the banded DP keeps only certified "
                                 "values; pass {uncertified:set} for the band's optimum",
                                 kind="uncertified_k", uncertified=True)
        return k

    def _fewest_k_hint(self) -> str:
        if self.method == "segmented" and self.cuts.size > 2:
            inner = self.cuts.size - 2
            return (f"; the segmented method's {inner} inner cuts (and pins) and both ends are "
                    "keyframes of every set")
        if self.method == "banded" and self._capped:
            return (f"; smaller k could not be certified with band={self.band} (a larger band "
                    "certifies smaller k), or pass uncertified=True for the band's unproven "
                    "optimum")
        if self.method == "banded":
            return f"; fewer keyframes need intervals longer than band={self.band}"
        return super()._fewest_k_hint()

    def status(self, k: int) -> str:
        """``"exact"``, ``"certified"`` or ``"approximate"`` for the result with k keyframes
        (fixed when the result was made).

        ``"exact"``: the exact method ran. ``"certified"``: the banded DP's result is proven
        to be the exact optimum: C_k and the set's largest error in the full table equal the
        exact C_k to the tables' rounding (1e-9 of the data's extent); where several sets
        tie (held poses), the set may differ from the one the exact method's tie rule picks.
        ``"approximate"``: a valid k-set whose error may exceed the optimum.
        """
        k = self._check_k(k)
        if self.method == "exact":
            return "exact"
        return "certified" if self.certified[k] else "approximate"

    def __repr__(self) -> str:
        return (f"LongTakeSelections(method={self.method!r}, n_frames={self.n_frames}, "
                f"k_max={self.k_max}, segments={len(self._segments)})")

    @classmethod
    def from_exact(cls, sel: Selections, **params) -> LongTakeSelections:
        """The exact method's result `sel` as a LongTakeSelections (method ``"exact"``), for
        a long-take call whose window or band covers the take; ``params`` (``window=`` or
        ``band=``) record what was asked."""
        return cls(sel.segments, sel.n_frames, sel.k_max, sel.fixed, method="exact", **params)


class RefinedSelections(Selections):
    """Keyframe sets of the refined method: one valid set for every k from the fewest the
    pins allow to k_max, each from the part of the method that did best for that k.

    A :class:`~keyposes.Selections` (``keyframes(k)``, ``error(k)``, ``errors``, ``ks``,
    ``status(k)``, the saliency diagram's ``frame_weights``) that combines

    * small k: sets of the exact DP on every ``step``-th frame, those up to ``refine_k``
      then refined, each keyframe moved within +-``step`` frames by exact DPs over those
      windows at full resolution;
    * larger k: the segmented variant's sets and, with ``certify=True`` where its
      certificate holds, the banded DP's (``status(k) == "certified"``).

    Every ``errors[k]`` is the largest interval error of ``keyframes(k)`` at full resolution.

    Attributes
    ----------
    method : str
        ``"refined"``.
    source : ndarray of str, shape (k_max + 1,)
        Which part gave each k: ``"refined"`` (the subsampled DP's set, refined or not),
        ``"segmented"`` or ``"banded"`` ("" where there is no result).
    certified : ndarray of bool, shape (k_max + 1,)
        ``certified[k]``: the banded DP proved the result for k optimal.
    parameters : dict
        What ran: ``step``, ``refine_window``, ``refined_k`` ([first, last] refined at full
        resolution), ``subsample_k`` (the subsampled DP's k left as they are), and
        ``window`` / ``band`` with the k ranges their parts gave (``segmented_k``,
        ``certified_k``), each only where it applies.
    """

    method = "refined"

    def __init__(self, n_frames, k_max, fixed, sets, errors, parts, parameters):
        self.n_frames = int(n_frames)
        self.k_max = int(k_max)
        self.fixed = fixed
        self._sets = sets  # k -> frames of the refined sets
        self._parts = parts  # name -> Selections of segmented / banded (or absent)
        self.errors = np.asarray(errors, dtype=np.float64)
        self.errors.flags.writeable = False
        self.source = np.full(self.k_max + 1, "", dtype="<U9")
        cert = np.zeros(self.k_max + 1, dtype=bool)
        for k in range(self.k_max + 1):
            if k in sets:
                self.source[k] = "refined"
        for name, sel in parts.items():
            for k in np.flatnonzero(self._won(name, sel)):
                self.source[k] = name
                if name == "banded":
                    cert[k] = bool(sel.certified[k])
        cert.flags.writeable = False
        self.certified = cert
        self.parameters = dict(parameters)

    def _won(self, name, sel):
        """The ks where part ``name`` holds the value in ``errors`` (mask, k_max + 1)."""
        theirs = np.full(self.k_max + 1, np.nan)
        m = min(self.k_max, sel.k_max) + 1
        theirs[:m] = sel.errors[:m]
        return np.isfinite(theirs) & (theirs == self.errors)

    @property
    def segments(self):
        """Not defined for combined sets: raises AttributeError."""
        raise AttributeError("the refined method's sets are not made of DP segments")

    @property
    def iterations(self) -> int:
        return 0

    def keyframes(self, k: int) -> np.ndarray:
        """The k-set (sorted frames, both ends and every pin included); see the class."""
        k = self._check_k(k)
        src = str(self.source[k])
        if src == "refined":
            return self._sets[k].copy()
        return self._parts[src].keyframes(k)

    def status(self, k: int) -> str:
        """``"exact"`` for the fewest keyframes (both ends and the pins: the only such set),
        ``"certified"`` where the banded DP proved the k-set optimal, else ``"approximate"``
        (a valid k-set whose largest error may exceed the optimum)."""
        k = self._check_k(k)
        if k == np.union1d(self.fixed, [0, self.n_frames - 1]).size:
            return "exact"
        return "certified" if self.certified[k] else "approximate"

    def frame_weights(self, ks) -> np.ndarray:
        """``sum over k in ks of [f in S(k)] / k`` (the parts' own estimates for theirs)."""
        ks = check_computed_ks(ks, self.ks)
        h = np.zeros(self.n_frames)
        src = self.source[ks]
        for k in ks[src == "refined"]:
            h[self._sets[int(k)]] += 1.0 / k
        for name, sel in self._parts.items():
            mine = ks[src == name]
            if mine.size:
                h += sel.frame_weights(mine)
        return h

    def __repr__(self) -> str:
        return (f"RefinedSelections(n_frames={self.n_frames}, k_max={self.k_max}, "
                f"step={self.parameters.get('step')})")
