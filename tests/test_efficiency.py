"""The variance calibration's sample-count classes and the efficiency family (no rendering: synthetic moments and
reports). The gate's own catches are tests/test_gate.py's (variance_m2_over_n, hero_offsets_thirds)."""

import math

import numpy as np
import pytest

from fredholm import calibration
from fredholm.gate import efficiency
from reference_renderer.moments import Moments


def _half(x, m2_scale=1.0):
    """Moments of samples x (pixels, n) as a (pixels, 1, 3) image, M2 scaled (a planted miscalibration)."""
    n = x.shape[1]
    mean = x.mean(1)
    m2 = ((x - mean[:, None]) ** 2).sum(1) * m2_scale
    shape = (x.shape[0], 1, 3)
    rep = lambda a: np.repeat(a[:, None, None], 3, 2).reshape(shape)  # noqa: E731
    z = np.zeros(shape, np.uint64)
    return Moments(np.full(shape, n, np.uint64), rep(mean), rep(m2), z, z)


def _terms(rng, law, pixels=65536, n=8, m2_scale=1.0):
    draw = {"normal": lambda: rng.normal(1.0, 1.0, (pixels, n)),
            "lognormal": lambda: rng.lognormal(0.0, 1.5, (pixels, n))}[law]
    t = calibration.halves(_half(draw(), m2_scale), _half(draw(), m2_scale), 1)
    t["check"] = law
    return t


@pytest.mark.parametrize("law", ["normal", "lognormal"])
def test_class_ratio_is_one_when_calibrated_whatever_the_law(law):
    """R = Σ q / Σ v has expectation 1 exactly (E q = E v), even for a skewed law of high kurtosis (lognormal,
    σ = 1.5, 8 samples a half) where the tiles' χ², E[d²/v], need not be 1; |z| stays small over seeds."""
    zs = []
    for s in range(6):
        c = calibration.by_class([_terms(np.random.default_rng(s), law)], 1e-6)["classes"][0]
        # the lognormal class has too few effective terms ((Σq)²/Σq² < MIN_CLASS_TERMS) to be judged
        assert c["n"] == 8 and c["spp"] == 16 and c["pixels"] == 65536 and c["judged"] == (law == "normal")
        zs.append(c["z"])
    assert max(abs(z) for z in zs) < 4.0, zs


def test_class_resolves_m2_over_n_at_16_spp():
    """M2/n for M2/(n − 1) at 8 samples a half reads R = 8/7, rejected at a per-test level of 1e-6; the class
    states the ratio it resolves with probability 0.9, below 8/7."""
    rng = np.random.default_rng(3)
    c = calibration.by_class([_terms(rng, "normal", m2_scale=7 / 8)], 1e-6)["classes"][0]
    assert not c["passed"] and abs(c["ratio"] - 8 / 7) < 0.03 and c["resolves"] < 8 / 7, c
    assert "FAIL" in calibration.class_short(c) and "1.143" in calibration.class_short(c)


def test_classes_split_their_share_by_sidak():
    rng = np.random.default_rng(4)
    a, b = _terms(rng, "normal", pixels=16384, n=8), _terms(rng, "normal", pixels=16384, n=32)
    r = calibration.by_class([a, b, None], 1e-4)
    assert [c["n"] for c in r["classes"]] == [8, 32] and r["passed"] and all(c["judged"] for c in r["classes"])
    assert math.isclose(r["classes"][0]["level"], 1 - (1 - 1e-4) ** 0.5)


def _case(name, sigma, spp=16):
    return {"name": name, "case": "c", "parameters": {}, "precision": "f32", "spp": spp,
            "efficiency": {"channel": "Y", "samples": 1000, "sigma": sigma}}


def _base(*entries):
    return {"checks": {n: {"key": efficiency.key(_case(n, 1.0)), "sigma": s, "log_sd": sd, "seeds": 8}
                       for n, s, sd in entries}}


def test_efficiency_names_the_regression_and_its_factor():
    base = _base(("a", 1.0, 0.01), ("b", 2.0, 0.01), ("noisy", 1.0, 0.2), ("det", 0.0, 0.0))
    cases = [_case("a", 1.6), _case("b", 2.1), _case("noisy", 3.0), _case("det", 0.0), _case("new", 1.0)]
    e = efficiency.judge(cases, 1e-4, base)
    assert not e["passed"] and e["regressed"] == ["a"] and e["judged"] == 2 and e["baselined"] == 4
    a = next(x for x in e["checks"] if x["check"] == "a")
    assert a["verdict"] == "efficiency regressed ×1.6" and "efficiency regressed ×1.6" in efficiency.short(e)
    noisy = next(x for x in e["checks"] if x["check"] == "noisy")
    assert not noisy["judged"] and not noisy["regressed"]   # its σ spreads too much to be judged at this level
    assert e["false_alarm_bound"] <= e["level"]


def test_efficiency_false_alarm_is_bounded_by_its_share():
    """A judged check's false alarm at r = 1 is Φ̄(log F / (s⁺ √(1 + 1/k))), within the family's Šidák share;
    a changed row (another key) is not judged against an old baseline."""
    base = _base(*[(f"c{i}", 1.0, 0.02) for i in range(50)])
    e = efficiency.judge([_case(f"c{i}", 1.0) for i in range(50)], 1e-5, base)
    assert e["passed"] and e["judged"] == 50 and 0 < e["false_alarm_bound"] <= 1e-5
    changed = efficiency.judge([_case("c0", 2.0, spp=32)], 1e-5, base)
    assert changed["passed"] and changed["baselined"] == 0


def test_committed_baseline_covers_the_spectral_checks():
    """The committed baseline (python -m fredholm.gate.baseline) holds the plan's spectral rows with their
    current keys, so that the efficiency family judges them."""
    from fredholm import gate

    base = efficiency.load()["checks"]
    spectral = [c for c in gate.plan("quick") if c.case in ("spectral_sphere", "narrowband_sphere",
                                                             "colorchecker_furnace")]
    for c in spectral:
        t = {"case": c.case, "parameters": c.params, "precision": c.precision, "spp": c.spp}
        assert c.label in base and base[c.label]["key"] == efficiency.key(t), c.label


def test_a_class_of_few_effective_pixels_is_not_judged():
    """A class whose (Σq)²/Σq² is below MIN_CLASS_TERMS is reported, not judged, whatever its ratio."""
    rng = np.random.default_rng(5)
    c = calibration.by_class([_terms(rng, "normal", pixels=256, m2_scale=0.5)], 1e-6)["classes"][0]
    assert not c["judged"] and c["passed"] and c["effective"] < calibration.MIN_CLASS_TERMS
    assert "not judged" in calibration.class_short(c)
