"""Hypothesis strategies and comparison helpers shared by the test modules."""

import math

import numpy as np
from hypothesis import assume
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

# Magnitudes below 1e-30 are flushed to 0: hypothesis otherwise shrinks to curves whose every
# coordinate is ~1e-122, a data scale tested on its own (test_*_scale_extremes).
FLOATS = st.floats(-10.0, 10.0, allow_nan=False, allow_infinity=False, width=64).map(
    lambda x: 0.0 if abs(x) < 1e-30 else x
)
# Part weights; like FLOATS, magnitudes below 1e-30 become 0 (a weight of 1e-160 squares to a
# subnormal number in any evaluation of the definition, the oracle's included).
WEIGHTS = st.sampled_from([0.0, 0.5, 1.0, 3.0]) | st.floats(0.0, 5.0).map(
    lambda x: 0.0 if x < 1e-30 else x
)
UNIT = st.floats(-1.0, 1.0, allow_nan=False, allow_infinity=False, width=64)


@st.composite
def position_curves(draw, min_n=2, max_n=40, max_d=6, near_duplicates=True):
    """(N, D) float64 curves: random walks or raw noise, with offsets of 1e4, linear trends,
    scales from 1e-3 to 1e3 and (optionally) exact or near-duplicate frames."""
    n = draw(st.integers(min_n, max_n))
    d = draw(st.integers(1, max_d))
    steps = draw(arrays(np.float64, (n, d), elements=FLOATS))
    if near_duplicates:
        dup = draw(arrays(np.bool_, n))
        tiny = draw(st.sampled_from([0.0, 1e-12, 1e-9, 1e-6]))
        steps[dup] *= tiny
    walk = draw(st.booleans())
    if walk:
        X = np.cumsum(steps, axis=0)
    else:
        X = steps.copy()
        if near_duplicates:
            for f in np.flatnonzero(dup):
                if f > 0:
                    X[f] = X[f - 1] + steps[f]
    scale = draw(st.sampled_from([1.0, 1.0, 1e-3, 1e3]))
    trend = draw(st.sampled_from([0.0, 0.0, 5.0]))
    offset = draw(st.sampled_from([0.0, 0.0, 1e4, -1e4]))
    X = scale * X + trend * np.arange(n)[:, None] + offset * np.linspace(1.0, -0.5, d)[None, :]
    return X


def rotation_from_quaternion(q):
    q = np.asarray(q, dtype=np.float64)
    w, x, y, z = q / np.linalg.norm(q)
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
            [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
            [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
        ]
    )


@st.composite
def sphere_parts(draw, n, near_duplicates=True):
    """(N, 3) rows of constant norm r, all inside a cap of half-angle 80 degrees about a random
    axis: every pair of frames is at most 160 degrees apart, so no endpoints are (nearly)
    antipodal and no frame is near the antipode of an interpolated point (where the chord
    formula 2 asin(c/2) is ill-conditioned). Antipodes are tested separately."""
    v = draw(arrays(np.float64, (n, 2), elements=UNIT))
    if near_duplicates:
        dup = draw(arrays(np.bool_, n))
        tiny = draw(st.sampled_from([0.0, 1e-12, 1e-9, 1e-6]))
        for f in np.flatnonzero(dup):
            if f > 0:
                v[f] = np.clip(v[f - 1] + tiny * v[f], -1.0, 1.0)
    a = math.tan(math.radians(80.0)) / math.sqrt(2.0)
    P = np.column_stack([a * v[:, 0], a * v[:, 1], np.ones(n)])
    P /= np.linalg.norm(P, axis=1)[:, None]
    q = draw(arrays(np.float64, 4, elements=UNIT))
    assume(np.linalg.norm(q) > 0.1)
    P = P @ rotation_from_quaternion(q).T
    P /= np.linalg.norm(P, axis=1)[:, None]
    r = draw(st.sampled_from([1.0, 0.01, 7.5, 100.0]))
    return r * P


@st.composite
def curves(draw, max_n=40, max_spheres=2, positions=True, near_duplicates=True):
    """dict(positions=..., spheres=[...], weights=... or None) with at least one part."""
    X = draw(position_curves(max_n=max_n, near_duplicates=near_duplicates)) if positions else None
    n = X.shape[0] if X is not None else draw(st.integers(2, max_n))
    n_sph = draw(st.integers(0 if positions else 1, max_spheres))
    spheres = [draw(sphere_parts(n, near_duplicates=near_duplicates)) for _ in range(n_sph)]
    n_parts = n_sph + (X is not None)
    weights = draw(st.none() | st.lists(WEIGHTS, min_size=n_parts, max_size=n_parts))
    return {"positions": X, "spheres": spheres or None, "weights": weights}


@st.composite
def tables(draw, min_n=2, max_n=40, integer=None):
    """Synthetic error tables: non-negative, zero on and below the diagonal, and mostly zero on
    the first superdiagonal too (E[i][i+1] = 0, as error tables are). Integer-valued ones have
    many exact ties. They need not satisfy the inclusion bound, so a DP that prunes must notice
    and stay exact."""
    n = draw(st.integers(min_n, max_n))
    if integer is None:
        integer = draw(st.booleans())
    if integer:
        hi = draw(st.sampled_from([1, 3, 10]))
        E = draw(arrays(np.int64, (n, n), elements=st.integers(0, hi))).astype(np.float64)
    else:
        E = draw(arrays(np.float64, (n, n), elements=st.floats(0.0, 100.0)))
    # the DP is defined on any table; E[i][i+1] is 0 for error tables, but a user's own
    # table may put a cost on adjacent frames
    return np.triu(E, 1 if draw(st.booleans()) and n < 12 else 2)


# ----------------------------------------------------------------------------------------------
# tolerances
# ----------------------------------------------------------------------------------------------


def part_weights(curve):
    n_parts = (curve["positions"] is not None) + len(curve["spheres"] or [])
    w = curve["weights"]
    return [1.0] * n_parts if w is None else [float(x) for x in w]


def detrend(X):
    """X minus its least-squares line in the frame number (interpolation residuals do not
    change under X + p + f v, so this is the scale that matters for their rounding)."""
    X = np.asarray(X, dtype=np.float64)
    f = np.arange(X.shape[0], dtype=np.float64)
    A = np.column_stack([np.ones_like(f), f - f.mean()])
    coef, *_ = np.linalg.lstsq(A, X, rcond=None)
    return X - A @ coef


def interp_atol(curve):
    """Absolute tolerance for an interpolation-error table: 1e-9 of each part's extent
    (bounding-box diagonal of a detrended position part, the diameter 2r of a sphere part),
    plus the
    float64 rounding of the input itself (a few ulps of its largest coordinate, e.g. for an
    offset of 1e4), each weighted like its part."""
    w = part_weights(curve)
    atol = 0.0
    parts = []
    if curve["positions"] is not None:
        parts.append(("pos", curve["positions"]))
    parts += [("sph", u) for u in curve["spheres"] or []]
    for (kind, a), wp in zip(parts, w, strict=True):
        if kind == "pos":
            extent = float(np.linalg.norm(np.ptp(detrend(a), axis=0)))
            mag = float(np.max(np.abs(a))) * math.sqrt(a.shape[1])
            atol += wp * (1e-9 * extent + 1e-14 * mag)
        else:
            r = float(np.mean(np.linalg.norm(a, axis=1)))
            atol += wp * 1e-9 * 2.0 * r
    return atol


def line_atol(X, time_weight=0.0):
    """Elementwise (N, N) tolerance for a line-error table on X (with the time coordinate).

    The line through X_i and X_j is ill-conditioned when |X_j - X_i| is tiny but not zero:
    rounding of the input (a few ulps of its largest coordinate) turns the direction by about
    ulps / |v|, which moves a frame at distance L from X_i by L * ulps / |v|. That conditioning
    term is added; for |v| = 0 exactly (distance to the point) it is not needed."""
    X = np.asarray(X, dtype=np.float64)
    if time_weight:
        X = np.column_stack([X, time_weight * np.arange(X.shape[0])])
    extent = float(np.linalg.norm(np.ptp(X, axis=0)))
    ulps = 1e-14 * float(np.max(np.abs(X))) * math.sqrt(X.shape[1])
    v = np.linalg.norm(X[None, :, :] - X[:, None, :], axis=2)
    with np.errstate(divide="ignore", invalid="ignore"):
        cond = np.where(v > 0, extent * ulps * 1e3 / v, 0.0)
    return 1e-9 * extent + ulps + cond


def assert_table_close(E, ref, atol, rtol=1e-9):
    """|E - ref| <= rtol |ref| + atol everywhere, with the worst entry in the message."""
    E = np.asarray(E)
    assert E.shape == ref.shape, f"shape {E.shape} != {ref.shape}"
    excess = np.abs(E - ref) - (rtol * np.abs(ref) + atol)
    if np.any(excess > 0) or not np.all(np.isfinite(E)):
        i, j = np.unravel_index(np.nanargmax(np.where(np.isfinite(E), excess, np.inf)), E.shape)
        tol = (rtol * np.abs(ref) + np.broadcast_to(atol, ref.shape))[i, j]
        raise AssertionError(
            f"E[{i}, {j}] = {E[i, j]!r}, naive {ref[i, j]!r}, |diff| = "
            f"{abs(E[i, j] - ref[i, j]):.3e} > tol {tol:.3e}"
        )


def assert_table_layout(E, n):
    """float64 (N, N), finite, non-negative, zero on and below the first superdiagonal."""
    assert isinstance(E, np.ndarray)
    assert E.dtype == np.float64
    assert E.shape == (n, n)
    assert np.all(np.isfinite(E))
    assert np.all(E >= 0.0)
    assert np.all(np.tril(E, 1) == 0.0), "E must be zero for j <= i + 1"
