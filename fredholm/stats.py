"""Statistics of the gate: z-tests of a mean against its closed form, with a family-wise budget.

A run of m tests with a family-wise false-alarm budget α uses the Šidák level α_i = 1 − (1 − α)^{1/m} per test
(exact for independent tests, conservative for positively dependent ones). Each test is two-sided on
z = (x̄ − E)/σ̂ with σ̂ the standard error from the per-pixel variances (plus, in quadrature, a rounding floor
of 1e-5·|E| in fp32 and 1e-12·|E| in fp64, which matters only for zero-variance estimators); the smallest relative bias it detects
with probability ½ is z_{1−α_i/2} σ̂ / |E| (with probability 0.9: (z_{1−α_i/2} + z_{0.9}) σ̂ / |E|).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy import stats


ROUNDING = {"f32": 1e-5, "f64": 1e-12}


def sidak_level(alpha: float, m: int) -> float:
    return float(-np.expm1(np.log1p(-alpha) / max(m, 1)))


@dataclass
class ZTest:
    name: str
    estimate: float
    expected: float
    stderr: float
    level: float
    nan: int = 0
    inf: int = 0
    rounding: float = 0.0  # relative rounding floor of the working precision, added in quadrature

    @property
    def sigma(self) -> float:
        """Standard error with the rounding floor: a zero-variance estimator is still allowed its rounding."""
        return float(np.hypot(self.stderr, self.rounding * abs(self.expected)))

    @property
    def z(self) -> float:
        return (self.estimate - self.expected) / self.sigma if self.sigma > 0 else (
            0.0 if self.estimate == self.expected else float("inf"))

    @property
    def p(self) -> float:
        return float(2 * stats.norm.sf(abs(self.z)))

    @property
    def z_crit(self) -> float:
        return float(stats.norm.isf(self.level / 2))

    @property
    def detectable_bias(self) -> float:
        """Relative bias detected with probability 0.9 at this sample count."""
        return (self.z_crit + float(stats.norm.isf(0.1))) * self.sigma / abs(self.expected) if self.expected else \
            float("nan")

    @property
    def passed(self) -> bool:
        return self.nan == 0 and self.inf == 0 and np.isfinite(self.estimate) and self.p >= self.level

    def as_dict(self) -> dict:
        return {"name": self.name, "estimate": self.estimate, "expected": self.expected, "stderr": self.stderr,
                "z": self.z, "p": self.p, "level": self.level, "detectable_relative_bias": self.detectable_bias,
                "nan_count": self.nan, "inf_count": self.inf, "passed": self.passed}
