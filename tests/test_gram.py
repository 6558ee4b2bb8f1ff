"""The Gram matrix (keyposes._kernels.gram.gram): up to GRAM_ONE_THREAD rows in the calling
thread (_kernels/gram.py: OpenBLAS's threads spin on after each product, and the segmented
variant makes hundreds); OpenBLAS's one-call X @ X.T segfaults on large takes, so beyond
GRAM_BLOCK rows it is built by blocks and mirrored. The block sizes are shrunk here so small
inputs take the blocked path."""

import math

import numpy as np
import pytest

import keyposes
import keyposes._prepared as prepared
from keyposes._kernels import gram as kg
from keyposes._lazy import lazy_salient_poses


@pytest.fixture
def small_blocks(monkeypatch):
    monkeypatch.setattr(kg, "GRAM_ONE_THREAD", 1)
    monkeypatch.setattr(kg, "GRAM_BLOCK", 7)
    monkeypatch.setattr(kg, "MIRROR_TILE", 3)


@pytest.mark.parametrize(("n", "d"), [(2, 1), (5, 3), (kg.TILE_ROWS + 1, 7),
                                      (kg.TILE_COLS + 3, 2), (2 * kg.TILE_COLS + 5, 11)])
def test_one_thread_gram_is_the_sums_and_symmetric(rng, n, d):
    X = np.cumsum(rng.standard_normal((n, d)), axis=0)
    G = kg.gram(X)
    assert np.array_equal(G, G.T)  # bitwise
    ref = np.array([[math.fsum(X[i] * X[j]) for j in range(n)] for i in range(n)])
    scale = (X * X).sum(axis=1)
    np.testing.assert_allclose(G, ref, rtol=0, atol=1e-13 * scale.max())
    assert np.array_equal(G, kg.gram_one_thread(X))  # the kernel, not BLAS, ran


def test_one_thread_gram_is_the_product(rng):
    """A window's size: the product to a few roundings (bitwise on this project's OpenBLAS,
    which sums the coordinates in the same order)."""
    X = rng.standard_normal((600, 93))
    np.testing.assert_allclose(kg.gram(X), X @ X.T, rtol=1e-13, atol=1e-12)


@pytest.mark.parametrize("n", [8, 21, 50])
def test_blocked_gram_is_symmetric_and_the_product(small_blocks, rng, n):
    X = rng.standard_normal((n, 5))
    G = kg.gram(X)
    assert np.array_equal(G, G.T)  # bitwise: the table kernel reads the lower triangle
    np.testing.assert_allclose(G, X @ X.T, rtol=1e-13, atol=1e-13)


def test_takes_between_the_thresholds_keep_the_one_product(monkeypatch, rng):
    monkeypatch.setattr(kg, "GRAM_ONE_THREAD", 10)
    X = rng.standard_normal((30, 4))
    assert np.array_equal(kg.gram(X), X @ X.T)


@pytest.mark.parametrize("error", ["interp", "line"])
def test_table_and_lazy_agree_on_the_blocked_gram(small_blocks, rng, error):
    X = np.cumsum(rng.standard_normal((60, 6)), axis=0)
    X[20:26] = X[20]  # a held pose: ties
    E = keyposes.error_table(X, error=error)
    ref = keyposes.salient_poses(E)
    sel = lazy_salient_poses(prepared.prepare(X, error=error))
    np.testing.assert_array_equal(sel.errors, ref.errors)
    for k in ref.ks:
        np.testing.assert_array_equal(sel.keyframes(k), ref.keyframes(k))


@pytest.mark.parametrize("n", [2, 7, 33, 301])
def test_spread_gram_is_the_one_thread_gram_bitwise(rng, n):
    # a table's Gram matrix by row bands on the kernel threads: the same tiles, the same bits
    X = rng.normal(size=(n, 11))
    assert np.array_equal(kg.gram(X, spread=True), kg.gram_one_thread(X))
    assert np.array_equal(kg.gram_threads(X), kg.gram_one_thread(X))
