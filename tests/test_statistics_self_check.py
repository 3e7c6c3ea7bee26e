"""The gate's own statistics: the variance calibration, the tail index and the verdicts they give.

Unit tests on samples whose laws are known (the tests can fail: each is shown to reject a planted
miscalibration or a planted heavy tail at the sizes the gate uses), then the tracer's own renders."""

import math

import numpy as np
import pytest

from fredholm import calibration, gate, tails
from reference_renderer.moments import Moments


def _moments(x: np.ndarray) -> Moments:
    """Moments of samples x of shape (H, W, n) on channel 1 (channels 0 and 2 copies)."""
    n = x.shape[-1]
    m = x.mean(-1)
    m2 = ((x - m[..., None]) ** 2).sum(-1)
    rep = lambda a: np.repeat(a[..., None], 3, axis=-1)  # noqa: E731
    z = np.zeros(m.shape + (3,), np.uint64)
    return Moments(rep(np.full(m.shape, n, np.uint64)), rep(m), rep(m2), z, z.copy())


def _halves_term(rng, scale=1.0, shape=(64, 64), n=256, law="exp"):
    x = rng.exponential(1.0, shape + (n,)) if law == "exp" else rng.normal(2.0, 1.0, shape + (n,))
    a, b = _moments(x[..., : n // 2]), _moments(x[..., n // 2:])
    a.m2 *= scale
    b.m2 *= scale
    return calibration.halves(a, b, 1)


def test_calibration_passes_right_variances_over_seeds():
    """Skewed (exponential) and normal samples with right variances: the pooled test passes at the gate's
    level in each of 40 seeds, and S/K stays within a few of its standard errors √(2/K) of 1."""
    level = 1e-5
    for s in range(40):
        rng = np.random.default_rng(s)
        terms = [_halves_term(rng, law=law) for law in ("exp", "normal") for _ in range(3)]
        pooled = calibration.pooled(terms, level)
        assert pooled["passed"], (s, pooled)
        assert abs(pooled["ratio"] - 1) < 5 * math.sqrt(2 / pooled["dof"])


@pytest.mark.parametrize("scale, expect", [(2.0, 0.5), (0.5, 2.0)])
def test_calibration_rejects_variance_k_times_off(scale, expect):
    """M2 doubled or halved: S/K ≈ 1/k, rejected far beyond the level (the gate's mutants variance_x2 and
    variance_x0.5 do the same inside the kernel)."""
    rng = np.random.default_rng(7)
    pooled = calibration.pooled([_halves_term(rng, scale) for _ in range(4)], 1e-5)
    assert not pooled["passed"] and abs(pooled["ratio"] - expect) < 0.1 * expect


def test_residual_calibration_sees_m2_over_n():
    """A renderer that writes M2/n for M2/(n − 1) at 8 spp: variances (n − 1)/n too small, R ≈ 8/7,
    rejected over 8 rows of 64 × 64 (residual-spread form: no second render); right variances pass."""
    n, level = 8, 1e-4
    for wrong in (False, True):
        terms = []
        for s in range(8):
            rng = np.random.default_rng(100 + s)
            x = rng.exponential(1.0, (64, 64, n))
            m = _moments(x)
            if wrong:
                m.m2 *= (n - 1) / n   # the variance then reads M2/n instead of M2/(n − 1)
            terms.append(calibration.residuals(m.mean, m.variance_of_mean, np.ones((64, 64, 3)), 1))
        pooled = calibration.pooled(terms, level)
        assert pooled["passed"] != wrong, pooled
        if wrong:
            assert abs(pooled["ratio"] - n / (n - 1)) < 0.05


def test_calibration_zero_variance_tiles():
    """A deterministic tile (no spread, no difference) says nothing; one whose halves differ while both claim
    zero variance cannot be calibrated: an infinite term, rejected."""
    same = calibration.chi2_term(np.zeros(4), np.zeros(4))
    assert same["dof"] == 0
    bad = {"method": "halves", **calibration.chi2_term(np.array([0.0, 1e-3]), np.array([0.0, 0.0]))}
    assert bad["S"] == math.inf and not calibration.pooled([bad], 1e-3)["passed"]


def _hist(x: np.ndarray) -> np.ndarray:
    """The kernel's histogram (render.cl): bin 1 + ilogb|x| + 63, bin 0 the zeros."""
    h = np.zeros(128, np.uint64)
    x = np.abs(x)
    h[0] = np.count_nonzero(x == 0)
    e = np.frexp(x[x > 0])[1] - 1      # ilogb
    np.add.at(h, 1 + np.clip(e + 63, 0, 126), 1)
    return h


@pytest.mark.parametrize("alpha", [1.2, 1.8, 3.0, 5.0])
def test_tail_index_of_pareto_samples(alpha):
    """Pareto samples of index α: the binned Hill estimate is within 4 of its standard errors of α (over 20
    seeds), and below HEAVY_TAIL_INDEX exactly for the infinite-variance indices."""
    for s in range(20):
        x = np.random.default_rng(s).pareto(alpha, 400_000) + 1.0
        t = tails.tail_index(_hist(x))
        assert abs(t["alpha"] - alpha) < 4 * t["alpha_se"] + 0.05 * alpha, (s, t)
        assert tails.heavy(t) == (alpha < 2), (s, t)


def test_tail_index_of_light_tails():
    """Light tails read as light: bounded samples (∞), exponential ones (roulette path lengths) far above the
    heavy-tail index, normal ones higher still."""
    rng = np.random.default_rng(3)
    assert tails.tail_index(_hist(rng.uniform(0.5, 1.9, 10 ** 5)))["alpha"] == math.inf
    assert tails.tail_index(_hist(rng.exponential(100.0, 10 ** 6)))["alpha"] > 5
    assert tails.tail_index(_hist(np.abs(rng.normal(3.0, 1.0, 10 ** 6))))["alpha"] > 5
    assert tails.tail_index(_hist(np.ones(10)))["alpha"] is None   # too few samples to say


def test_tail_histogram_counts_every_finite_sample(dev):
    """The kernel's histogram holds every finite sample of the render, once, in the bin of its magnitude."""
    from analytic_cases import interior_sphere
    from reference_renderer.render import render

    r = render(interior_sphere.scene(rho=0.5, max_depth=0, width=8, height=8), 16, seed=1, device=dev)
    assert int(r.tail.sum()) == 8 * 8 * 16
    # at depth 0 every sample is L_e = 1 exactly: bin 1 + ilogb(1) + 63 = 64
    assert int(r.tail[64]) == 8 * 8 * 16


def test_heavy_tailed_is_told_from_biased(dev):
    """Capped roulette (unbiased, infinite variance at ρ = 0.99) is judged heavy-tailed, not biased, and fails;
    a 1 % albedo bias is judged biased, with a light tail (on the ρ = 0.5 sphere: at ρ = 0.99 the mutant's albedo
    0.9999 makes paths 10⁴ bounces long); the same checks read no bias detected without a mutant."""
    from analytic_cases import interior_sphere
    from reference_renderer.render import render

    stiff = next(x for x in gate.QUICK if x.label == "sphere_rho0.99_stiff")
    half = next(x for x in gate.QUICK if x.label == "sphere_rho0.5_rr")
    for seed in (21, 22):
        for c, mutant, verdict in ((stiff, "roulette_capped", "heavy-tailed"), (stiff, None, "no bias detected"),
                                   (half, "albedo_1pct_high", "biased"), (half, None, "no bias detected")):
            r = render(interior_sphere.scene(**c.params), c.spp, seed=seed, device=dev, mutant=mutant)
            row = gate.judge(c, r.moments, 1e-5, 0.0, tail=r.tail)
            assert row.verdict == verdict, (c.label, mutant, row.verdict, row.tail, row.z)
            assert (row.tail["alpha"] < 2) == (mutant == "roulette_capped"), (mutant, row.tail)


def test_nan_pdf_is_counted(dev):
    """A NaN pdf from the BSDF sampler (mutant nan_pdf, 1 % of samples) is counted as NaN, not taken for an
    absorbed path: about 1 % or more of the samples are NaN, and the check's verdict is non-finite."""
    from analytic_cases import interior_sphere
    from reference_renderer.render import render

    r = render(interior_sphere.scene(rho=0.5, width=16, height=16), 64, seed=2, device=dev, mutant="nan_pdf")
    n_nan = int(r.moments.nan[..., 0].sum())
    assert 0.005 * 16 * 16 * 64 < n_nan < 0.05 * 16 * 16 * 64
    res = gate.judge(gate.Check("x", "interior_sphere", {"rho": 0.5, "width": 16, "height": 16}, "f32", 64),
                     r.moments, 1e-3, 0.0, tail=r.tail)
    assert res.verdict == "non-finite" and not res.passed
