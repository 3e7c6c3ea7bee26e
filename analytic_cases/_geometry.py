"""Probe geometry shared by the sphere cases, in float64."""

from __future__ import annotations

import numpy as np


def fibonacci_directions(n: int) -> np.ndarray:
    """n unit vectors spread evenly over the sphere (a Fibonacci lattice: z uniform, golden-angle azimuths)."""
    i = np.arange(n) + 0.5
    z = 1 - 2 * i / n
    phi = np.pi * (1 + 5 ** 0.5) * i
    r = np.sqrt(1 - z * z)
    return np.stack([r * np.cos(phi), r * np.sin(phi), z], 1)


def sphere_exit(x0: np.ndarray, d: np.ndarray, R: float) -> np.ndarray:
    """The point where each ray x₀ + t d (|d| = 1) from inside a sphere of radius R at the origin meets it."""
    b = d @ x0
    t = -b + np.sqrt(b * b - x0 @ x0 + R * R)
    return x0 + t[:, None] * d
