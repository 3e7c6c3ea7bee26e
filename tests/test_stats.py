"""fredholm.stats: the Šidák split, the Holm–Šidák step-down, the z-test and its power, against closed forms."""

import math

import numpy as np
import pytest
from scipy import stats as st

from fredholm import stats


def test_sidak_level_without_cancellation():
    """−expm1(log1p(−α)/m) against the series α/m + (m − 1)α²/(2m²) + O(α³): at α = 1e-12 the direct
    1 − (1 − α)^{1/m} is wrong in the second digit (1 − α keeps only ~4 digits of α); the split keeps 15."""
    for alpha, m in ((1e-12, 1000), (1e-15, 7), (1e-9, 65536)):
        series = alpha / m + (m - 1) * alpha ** 2 / (2 * m * m)
        assert stats.sidak_level(alpha, m) == pytest.approx(series, rel=1e-14)
    naive = 1 - (1 - 1e-12) ** (1 / 1000)
    assert abs(naive / (1e-15) - 1) > 1e-5   # the form the split does not use
    # at one test the level is the budget; the split of m tests brings back α: 1 − (1 − α_i)^m = α
    assert stats.sidak_level(1e-3, 1) == pytest.approx(1e-3, rel=1e-15)
    assert stats.sidak_level(1e-3, 0) == stats.sidak_level(1e-3, 1)   # m < 1 counts as one test
    for m in (2, 91, 4096):
        assert -math.expm1(m * math.log1p(-stats.sidak_level(1e-3, m))) == pytest.approx(1e-3, rel=1e-12)


def test_holm_sidak_thresholds_and_rejections():
    """The i-th smallest p is compared with the Šidák level over the m − i hypotheses left; the last is α."""
    t = stats.holm_sidak_thresholds(5, 0.05)
    assert list(t) == [stats.sidak_level(0.05, 5 - i) for i in range(5)]
    assert t[-1] == pytest.approx(0.05, rel=1e-15) and (np.diff(t) > 0).all()
    assert stats.holm_sidak(np.array([0.5, 0.2, 0.9]), 0.05) == 0
    assert stats.holm_sidak(np.array([1e-9, 0.2, 0.9]), 0.05) == 1
    assert stats.holm_sidak(np.array([1e-9, 1e-9, 1e-9]), 0.05) == 3
    assert stats.holm_sidak(np.array([]), 0.05) == 0
    # step-down: p = 0.02 is above the first level (0.0170 of 3) but, once 1e-9 is rejected, below the second
    # (0.0253 of 2); the plain split rejects only 1e-9
    assert stats.holm_sidak(np.array([0.02, 1e-9, 0.9]), 0.05) == 2
    assert int((np.array([0.02, 1e-9, 0.9]) <= stats.sidak_level(0.05, 3)).sum()) == 1
    assert stats.holm_sidak(np.array([0.02, 1e-9, 0.03]), 0.05) == 3
    # stops at the first p above its level even when a later one is below its own
    assert stats.holm_sidak(np.array([0.018, 0.03, 1.0]), 0.05) == 0


def test_z_test():
    assert stats.z_test(1.1, 1.0, 0.05) == pytest.approx((2.0, 2 * st.norm.sf(2.0)), rel=1e-12)
    assert stats.z_test(0.9, 1.0, 0.05)[0] == pytest.approx(-2.0)
    assert stats.z_test(1.0, 1.0, 0.0) == (0.0, 1.0)          # an exact estimator on its closed form
    assert stats.z_test(1.0 + 1e-9, 1.0, 0.0) == (math.inf, 0.0)
    assert stats.z_test(math.nan, 1.0, 0.1)[1] == 0.0         # a NaN image rejects
    assert stats.p_value(-math.inf) == 0.0
    assert list(stats.p_values(np.array([0.0, math.inf]))) == [1.0, 0.0]


def test_min_detectable_bias_is_the_power_0_9_bias():
    """At b_{0.9} the test rejects with probability 0.9 (up to the far tail Φ(−d − z_c)); at no bias with its
    level; the power is the exact two-sided rejection probability of a shifted normal."""
    level, sigma, e = 1e-4, 0.002, 2.0
    mdb = stats.min_detectable_bias(sigma, e, level)
    zc = st.norm.isf(level / 2)
    assert mdb == pytest.approx((zc + st.norm.isf(0.1)) * sigma / e, rel=1e-15)
    assert stats.min_detectable_bias(sigma, 0.0, level) == pytest.approx(mdb * e)   # absolute where E = 0
    assert stats.min_detectable_bias(sigma, -e, level) == mdb
    assert stats.power_at(mdb, mdb, level) == pytest.approx(0.9, abs=1e-9)
    assert stats.power_at(0.0, mdb, level) == pytest.approx(level, rel=1e-9)
    assert stats.power_at(-mdb, mdb, level) == pytest.approx(0.9, abs=1e-9)
    b = 0.5 * mdb
    d = b * e / sigma
    assert stats.power_at(b, mdb, level) == pytest.approx(st.norm.sf(zc - d) + st.norm.cdf(-zc - d), rel=1e-12)
    assert math.isnan(stats.power_at(0.01, 0.0, level)) and math.isnan(stats.power_at(0.01, math.inf, level))
    assert stats.detection_floor(level, 1e-5) == pytest.approx(stats.min_detectable_bias(1e-5, 1.0, level))


def test_power_by_simulation():
    """The rejection rate of the z-test on normal draws at a bias of b_{0.9}: 0.9 within 4 standard errors."""
    rng = np.random.default_rng(7)
    level, sigma = 1e-3, 1.0
    mdb = stats.min_detectable_bias(sigma, 1.0, level)
    z = (1.0 + mdb + sigma * rng.standard_normal(200000) - 1.0) / sigma
    rate = float(np.mean(stats.p_values(z) < level))
    assert abs(rate - 0.9) < 4 * math.sqrt(0.9 * 0.1 / z.size)
