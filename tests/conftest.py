"""Shared test configuration: the hypothesis profile and a seeded random generator."""

import os
import sys
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, settings

# tests/naive.py is imported as a plain module by the test files.
sys.path.insert(0, str(Path(__file__).parent))

# First calls compile Numba kernels (or load them from the cache), so no deadline.
settings.register_profile(
    "keyposes",
    deadline=None,
    max_examples=40,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large],
)
settings.register_profile("thorough", parent=settings.get_profile("keyposes"), max_examples=400)
# CI: the same examples on every run, so a submission's result does not depend on luck.
settings.register_profile("keyposes-ci", parent=settings.get_profile("keyposes"),
                          derandomize=True, database=None)
settings.load_profile(
    os.environ.get("HYPOTHESIS_PROFILE", "keyposes-ci" if os.environ.get("CI") else "keyposes")
)


@pytest.fixture
def rng():
    """A seeded generator, so non-hypothesis random tests are reproducible."""
    return np.random.default_rng(20191119)
