"""Per-pixel variance from replicas (fredholm/replicas.py), shown with planted adapters: the false-alarm rate of
compare's verdict holds over many seeds with the Student-t reference (and fails with the normal one, the planted
bug), a 0.5 % bias is found at a --detect 0.5 % budget (the power is measured), and the pooling of uneven
per-pixel counts is the pooled sample mean."""

import numpy as np
import pytest
from scipy import stats

import analytic_cases
from fredholm import adapters, compare, gate, replicas
from fredholm.stats import sidak_level
from reference_renderer.moments import Moments

CASE, PARAMS = "interior_sphere", {"rho": 0.5, "width": 16, "height": 16}


class Planted(adapters.Adapter):
    """Pixel means of a renderer that gives no variance: each pixel's n samples (uneven: 57 %-147 % of the count,
    like LuxCore's SAMPLECOUNT) of per-sample standard deviation `sigma`, normal means, times (1 + bias)."""

    def __init__(self, R, bias=0.0, sigma=1.0, name="planted"):
        self.replicas, self.bias, self.sigma, self.name = R, bias, sigma, name

    def render_request(self, req):
        rng = np.random.default_rng(req.seed)
        e = analytic_cases.get(req.case).expected(**req.params)
        h, w, _ = e.shape
        n = np.maximum(2, (req.count * rng.uniform(0.57, 1.47, (h, w)))).astype(np.uint64)
        m = e[..., 1] * (1 + self.bias) + self.sigma * rng.standard_normal((h, w)) / np.sqrt(n.astype(float))
        mom = Moments(np.repeat(n[..., None], 3, -1), np.repeat(m[..., None], 3, -1), np.full(e.shape, np.nan),
                      np.zeros(e.shape, np.uint64), np.zeros(e.shape, np.uint64))
        return adapters.Rendered(mom, 1e-3, 0.0, {"renderer": "planted"})


def test_combine_weights_uneven_counts_as_the_pooled_sample_mean():
    rng = np.random.default_rng(1)
    samples = [rng.standard_normal(k) for k in (3, 10, 50)]
    parts = [Moments(np.full((1, 1, 1), len(s), np.uint64), np.full((1, 1, 1), s.mean()), np.full((1, 1, 1), np.nan),
                     np.zeros((1, 1, 1), np.uint64), np.zeros((1, 1, 1), np.uint64)) for s in samples]
    mom, dof = replicas.combine(parts)
    allx = np.concatenate(samples)
    assert mom.mean[0, 0, 0] == pytest.approx(allx.mean(), rel=1e-13) and mom.n[0, 0, 0] == 63 and dof[0, 0, 0] == 2
    s2 = sum(len(s) * (s.mean() - allx.mean()) ** 2 for s in samples) / 2
    assert mom.variance_of_mean[0, 0, 0] == pytest.approx(s2 / 63, rel=1e-12)


def test_between_replica_variance_is_unbiased_for_uneven_counts():
    """E[σ̂²] = σ² for fixed uneven counts (the ANOVA identity), over 20000 draws."""
    rng = np.random.default_rng(2)
    n = np.array([147, 375, 200, 260])
    m = rng.standard_normal((20000, 4)) * 2.0 / np.sqrt(n)
    mb = (n * m).sum(1) / n.sum()
    s2 = (n * (m - mb[:, None]) ** 2).sum(1) / 3
    assert s2.mean() == pytest.approx(4.0, rel=0.03)


def _verdicts(ad, seeds, level, detect=None, counts=(70000,)):
    row = compare.Row("planted", CASE, PARAMS, counts)
    return [compare.run_one(ad, row, s, level, image_metrics=False, detect=detect) for s in seeds]


def test_false_alarm_rate_holds_with_the_t_reference_and_not_with_the_normal():
    """R = 4 replicas of 70000 samples (one pixel per tile: 3 degrees of freedom each), 300 seeds, the family
    level 0.05 over the whole-image and per-pixel tests: the t reference holds it; the normal reference (the
    planted bug: judge without dof) fires on most seeds."""
    level = sidak_level(0.05, 2)
    runs = _verdicts(Planted(4), range(300), level)
    fa = sum(r.verdict == "biased" for r in runs)
    assert fa <= 300 * 0.05 + 3 * np.sqrt(300 * 0.05 * 0.95), fa
    assert all(r.gate["pixel_tests"] == 256 for r in runs)
    bad = 0
    for s in range(40):
        r = replicas.render(Planted(4), adapters.Request(CASE, PARAMS, spp=70000, seed=s), 4)
        chk = gate.Check("planted", CASE, PARAMS, "f32", 70000)
        bad += gate.judge(chk, r.moments, level, 0.0).verdict == "biased"
    assert bad >= 30, bad


def test_a_half_percent_bias_is_found_at_a_half_percent_budget():
    """--detect 0.5 % chooses the count whose detectable bias (power 0.9) is 0.5 %: over 60 seeds the biased
    planted adapter is named biased on at least 80 % (measured power), the unbiased one on at most 3 seeds."""
    level = sidak_level(1e-3, 3)
    biased = _verdicts(Planted(16, bias=0.005), range(60), level, detect=0.005, counts=(16,))
    power = np.mean([r.verdict == "biased" for r in biased])
    assert power >= 0.8, power
    assert all(r.budget["reached"] <= 0.0052 for r in biased)
    clean = _verdicts(Planted(16), range(60), level, detect=0.005, counts=(16,))
    assert sum(r.verdict == "biased" for r in clean) <= 3


class HiddenReference(adapters.ReferenceAdapter):
    """The reference tracer with its variance hidden (and optionally a relative bias): a renderer without
    per-pixel variance, judged through replicas."""

    def __init__(self, R, bias=0.0):
        super().__init__()
        self.replicas, self.bias, self.name = R, bias, f"hidden-reference{'+bias' if bias else ''}"

    def render_request(self, req):
        r = super().render_request(req)
        m = r.moments
        r.moments = Moments(m.n, m.mean * (1 + self.bias), np.full(m.mean.shape, np.nan), m.nan, m.inf)
        r.tail = None
        return r


@pytest.mark.parametrize("bias,expect", [(0.0, "no bias detected"), (0.005, "biased")])
def test_hidden_variance_reference_through_compare(bias, expect):
    level = sidak_level(1e-3, 3)
    row = compare.Row("hidden", CASE, {"rho": 0.5, "width": 32, "height": 32}, (16,))
    r = compare.run_one(HiddenReference(16, bias), row, 3, level, image_metrics=False, detect=0.005)
    assert r.verdict == expect, r.verdict_text
    assert r.info["replicas"]["R"] == 16 and r.gate["pixel_tests"] > 0


@pytest.mark.slow
def test_hidden_variance_reference_false_alarms_and_power_over_seeds():
    """20 seeds each: the hidden-variance reference tracer is never named biased at the run's level 1e-3/3, the
    0.5 % biased one on at least 16 (measured power)."""
    level = sidak_level(1e-3, 3)
    row = compare.Row("hidden", CASE, {"rho": 0.5, "width": 32, "height": 32}, (16,))
    clean = [compare.run_one(HiddenReference(16), row, s, level, image_metrics=False, detect=0.005)
             for s in range(20)]
    assert sum(r.verdict == "biased" for r in clean) <= 1
    biased = [compare.run_one(HiddenReference(16, 0.005), row, s, level, image_metrics=False, detect=0.005)
              for s in range(20)]
    assert sum(r.verdict == "biased" for r in biased) >= 16


def test_satterthwaite_of_equal_pixels_is_their_sum():
    v = np.full(10, 0.3)
    assert gate.satterthwaite(v, np.full(10, 15.0)) == pytest.approx(150.0)
    assert stats.t.isf(5e-8, 15) == pytest.approx(9.483, abs=1e-3) and stats.norm.isf(5e-8) < 5.33
