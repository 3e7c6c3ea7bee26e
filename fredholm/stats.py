"""Statistics shared by the gate.

A run of m tests with a family-wise false-alarm budget α uses the Šidák level α_i = 1 − (1 − α)^{1/m} per test
(exact for independent tests, conservative for positively dependent ones). Each test is two-sided on
z = (x̄ − E)/σ with σ the standard error from the per-pixel variances plus, in quadrature, a rounding floor of
ROUNDING[precision]·|E|, which matters only for zero-variance estimators. The smallest relative bias a test
detects with probability 0.9 is (z_{1−α_i/2} + z_{0.9}) σ / |E|.
"""

from __future__ import annotations

import numpy as np

# relative rounding floor of the working precision (about 84 ulp in fp32; 4500 ulp in fp64)
ROUNDING = {"f32": 1e-5, "f64": 1e-12}


def sidak_level(alpha: float, m: int) -> float:
    """Per-test level 1 − (1 − α)^{1/m}, computed without cancellation."""
    return float(-np.expm1(np.log1p(-alpha) / max(m, 1)))
