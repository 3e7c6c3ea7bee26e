"""The image metrics of the compare/report report (fredholm/metrics.py) against values computed by hand."""

import math

import numpy as np
import pytest

from fredholm import metrics

X = np.array([1.0, 2.0, 3.0, 6.0]).reshape(1, 4, 1)
E = np.array([1.0, 2.0, 2.0, 4.0]).reshape(1, 4, 1)


def test_rmse_relmse_smape_psnr_efficiency_by_hand():
    # differences 0, 0, 1, 2: MSE = 5/4
    assert metrics.mse(X, E) == pytest.approx(1.25, rel=1e-15)
    assert metrics.rmse(X, E) == pytest.approx(math.sqrt(1.25), rel=1e-15)
    # relMSE = mean(d² / (e² + 0.01)) = (1/4.01 + 4/16.01) / 4
    assert metrics.relmse(X, E) == pytest.approx((1 / 4.01 + 4 / 16.01) / 4, rel=1e-14)
    # SMAPE = mean(2|d| / (|x| + |e|)) = (0 + 0 + 2/5 + 4/10) / 4
    assert metrics.smape(X, E) == pytest.approx(0.2, rel=1e-14)
    assert metrics.smape(np.zeros(3), np.zeros(3)) == 0.0  # x = e = 0 is an exact match
    # PSNR with the stated range R = max(e) − min(0, min(e)) = 4: 10 log10(16 / 1.25)
    assert metrics.data_range(E) == 4.0
    assert metrics.psnr(X, E) == pytest.approx(10 * math.log10(12.8), rel=1e-14)
    assert metrics.psnr(E, E) == math.inf
    # efficiency 1 / (MSE t) at t = 2 s
    assert metrics.efficiency(X, E, 2.0) == pytest.approx(0.4, rel=1e-15)


def test_non_finite_propagates_and_is_counted():
    x = X.copy()
    x[0, 1, 0] = np.nan
    assert math.isnan(metrics.rmse(x, E)) and math.isnan(metrics.smape(x, E))
    assert metrics.finite_count(x) == 1
    x[0, 2, 0] = np.inf
    assert metrics.finite_count(x) == 2


def test_ssim_of_constant_images_by_hand():
    # constant images a = 1 (expected), b = 1.1: σ = 0, so SSIM = (2ab + C1) / (a² + b² + C1), C1 = (0.01 R)², R = 1
    e = np.ones((8, 8, 3))
    x = np.full((8, 8, 3), 1.1)
    c1 = (0.01 * 1.0) ** 2
    assert metrics.ssim(x, e) == pytest.approx((2.2 + c1) / (2.21 + c1), rel=1e-9)
    assert metrics.ssim(e, e) == pytest.approx(1.0, rel=1e-12)
    assert metrics.ssim(np.ones((1, 5, 3)), np.ones((1, 5, 3))) is None  # a probe strip has no 7×7 window


def test_delta_e2000_of_a_lightness_difference_by_hand():
    # expected white Y = 1 → L* = 100; grey 0.18 → L* = 116·0.18^(1/3) − 16; a* = b* = 0 for both, so
    # ΔE00 = |ΔL*| / S_L with S_L = 1 + 0.015 (L̄ − 50)² / √(20 + (L̄ − 50)²) (Sharma et al. 2005, eq. 4-18)
    e = np.ones((2, 2, 3))
    x = np.full((2, 2, 3), 0.18)
    l1, l2 = 100.0, 116 * 0.18 ** (1 / 3) - 16
    lb = (l1 + l2) / 2
    sl = 1 + 0.015 * (lb - 50) ** 2 / math.sqrt(20 + (lb - 50) ** 2)
    assert metrics.delta_e2000(x, e) == pytest.approx((l1 - l2) / sl, rel=1e-4)
    assert metrics.delta_e2000(e, e) == pytest.approx(0.0, abs=1e-9)


def test_flip_is_zero_on_identity_and_grows_with_error():
    rng = np.random.default_rng(0)
    e = np.ones((16, 16, 3))
    small = e * (1 + 0.01 * rng.standard_normal(e.shape))
    large = e * (1 + 0.3 * rng.standard_normal(e.shape)).clip(0)
    assert metrics.flip(e, e) == pytest.approx(0.0, abs=1e-7)
    assert 0 < metrics.flip(small, e) < metrics.flip(large, e) <= 1
    assert metrics.flip(np.ones((1, 4, 3)), np.ones((1, 4, 3))) is None


def test_convergence_slope_by_hand():
    n = np.array([1.0, 4.0, 16.0, 64.0])
    assert metrics.convergence_slope(n, 3 / np.sqrt(n)) == pytest.approx(-0.5, abs=1e-12)
    assert metrics.convergence_slope(n, np.full(4, 0.1)) == pytest.approx(0.0, abs=1e-12)  # a bias plateau
