"""One call from a curve to its error table, optimal keyframes and saliency diagram."""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from dataclasses import dataclass

import numpy as np

from keyposes.diagram import SaliencyDiagram, saliency_diagram
from keyposes.errors import error_table
from keyposes.selection import Selections, salient_poses

__all__ = ["Analysis", "analyze"]


@dataclass(frozen=True)
class Analysis:
    """Everything :func:`analyze` computed for one take.

    Attributes
    ----------
    table : ndarray of shape (N, N)
        The error table.
    selections : Selections
        Optimal keyframe sets for every k.
    diagram : SaliencyDiagram
        The saliency diagram.
    frames : ndarray of shape (N,), int64
        The take's own frame number of each row (``arange(N)`` for plain arrays; a Curve's
        ``frames`` when it was cut or subsampled from a file).
    """

    table: np.ndarray
    selections: Selections
    diagram: SaliencyDiagram
    frames: np.ndarray

    def keyposes(self, n: int | None = None, **kwargs) -> np.ndarray:
        """The take's frame numbers of the n most salient key poses, most salient first."""
        return self.frames[self.diagram.keyposes(n, **kwargs)]

    def keyframes(self, k: int) -> np.ndarray:
        """The take's frame numbers of the optimal k keyframes, in time order."""
        return self.frames[self.selections.keyframes(k)]


def analyze(
    positions,
    spheres: Sequence[np.ndarray] | None = None,
    *,
    weights: Sequence[float] | np.ndarray | None = None,
    error: str = "interp",
    time_weight: float = 0.0,
    k_max: int | None = None,
    fixed: Sequence[int] | np.ndarray = (),
    sigma: float = 2.0,
    k_range: Iterable[int] | None = None,
) -> Analysis:
    """Error table, Salient Poses for every k and the saliency diagram, in one call.

    Parameters
    ----------
    positions : array_like of shape (N, D), or None, or a Curve
        As in :func:`error_table`; a :class:`~keyposes.Curve` also gives spheres, weights
        and the file's frame numbers.
    spheres, weights, error, time_weight
        As in :func:`error_table`.
    k_max, fixed
        As in :func:`salient_poses` (``fixed`` in row indices 0..N-1).
    sigma, k_range
        As in :func:`saliency_diagram`.

    Returns
    -------
    Analysis
        ``.table``, ``.selections``, ``.diagram``, ``.frames``, ``.keyposes(n)``.

    Examples
    --------
    >>> import numpy as np, keyposes
    >>> t = np.linspace(0, 4 * np.pi, 200)
    >>> res = keyposes.analyze(np.column_stack([t, np.sin(t)]), sigma=2)
    >>> res.keyposes(3).tolist()
    [25, 75, 125]
    >>> res.keyframes(4).tolist()
    [0, 25, 50, 199]
    """
    E = error_table(positions, spheres, weights=weights, error=error, time_weight=time_weight)
    n = E.shape[0]
    frames = getattr(positions, "frames", None)
    if frames is None or isinstance(positions, np.ndarray):
        frames = np.arange(n, dtype=np.int64)
    else:
        frames = np.asarray(frames, dtype=np.int64)
        if frames.shape != (n,):
            raise ValueError(f"the curve's frames must have shape ({n},), got {frames.shape}")
    sel = salient_poses(E, k_max=k_max, fixed=fixed)
    diag = saliency_diagram(sel, sigma=sigma, k_range=k_range)
    return Analysis(E, sel, diag, frames)
