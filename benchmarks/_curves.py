"""Synthetic motion for benchmarks: a smooth curve of 31 joints x 3 coordinates."""

import numpy as np


def smooth_curve(n_frames: int, n_joints: int = 31, seed: int = 0) -> np.ndarray:
    """(n_frames, 3 * n_joints) float64: each coordinate a sum of three random sinusoids,
    about one cycle of the slowest every 300 frames (like 2.5 s of motion at 120 fps)."""
    rng = np.random.default_rng(seed)
    t = np.arange(n_frames) / 300.0 * 2 * np.pi
    D = 3 * n_joints
    X = np.zeros((n_frames, D))
    for h in (1, 2, 3):
        amp = rng.normal(size=D) / h
        freq = rng.uniform(0.5, 1.5, size=D) * h
        phase = rng.uniform(0, 2 * np.pi, size=D)
        X += amp * np.sin(np.outer(t, freq) + phase)
    return 10.0 * X
