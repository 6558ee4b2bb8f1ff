"""Which joints drive each key pose: one stacked bar of joint shares per key pose."""

from __future__ import annotations

import numpy as np

from keyposes.plot._axes import new_ax


def plot_joint_shares(shares, *, labels=None, top: int = 6, ax=None):
    """Stacked horizontal bars: each key pose's largest joint (or locator) shares.

    Parameters
    ----------
    shares : JointShares
        From :func:`keyposes.joint_shares`.
    labels : sequence of str, optional
        One label per key pose (default "frame F").
    top : int
        Joints shown by name: the ``top`` with the largest mean share over the key poses;
        the rest are summed as "others".
    ax : matplotlib Axes, optional

    Returns
    -------
    matplotlib Axes

    Examples
    --------
    >>> import numpy as np, keyposes
    >>> from keyposes.plot.joints import plot_joint_shares
    >>> t = np.linspace(0, 2 * np.pi, 60)
    >>> X = np.column_stack([t, np.sin(t), 0 * t, t, 0.2 * np.cos(t), 0 * t])
    >>> res = keyposes.analyze(X)
    >>> s = keyposes.joint_shares(res.selections, X, res.keyposes(2), names=["a", "b"])
    >>> ax = plot_joint_shares(s)
    >>> [t.get_text() for t in ax.get_legend().get_texts()]
    ['a', 'b']
    """
    if not hasattr(shares, "shares") or not hasattr(shares, "names"):
        raise TypeError(f"shares must be a JointShares (from keyposes.joint_shares), got "
                        f"{type(shares).__name__}")
    if isinstance(top, bool) or not isinstance(top, int | np.integer) or top < 1:
        raise ValueError(f"top must be an int >= 1, got {top!r}")
    S = np.nan_to_num(np.asarray(shares.shares, dtype=float), nan=0.0)
    n = S.shape[0]
    if labels is None:
        labels = [f"frame {int(f)}" for f in shares.frames]
    elif len(labels) != n:
        raise ValueError(f"labels must be {n} labels (one per key pose), got {len(labels)}")
    order = np.argsort(-S.mean(axis=0), kind="stable")[:top]
    ax = new_ax(ax, figsize=(8, 0.45 * n + 1.2))
    import matplotlib

    cmap = matplotlib.colormaps["tab10"]
    left = np.zeros(n)
    y = np.arange(n)[::-1]
    for c, g in enumerate(order):
        ax.barh(y, S[:, g], left=left, color=cmap(c % 10), label=shares.names[g])
        left += S[:, g]
    rest = 1.0 - left
    if (rest > 1e-9).any():
        ax.barh(y, rest, left=left, color="#d0d4d9", label="others")
    ax.set_yticks(y, labels)
    ax.set_xlim(0, 1)
    ax.set_xlabel("share of the error that dropping the key pose adds")
    ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.35 if n < 4 else -0.12),
              ncol=min(len(order) + 1, 4), fontsize=8, frameon=False)
    return ax
