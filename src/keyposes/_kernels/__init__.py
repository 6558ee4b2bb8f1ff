"""Numba kernels. Private: callers validate, kernels trust their inputs."""
