"""The gate: it fails on every planted bug and passes on correct code across seeds."""

import pytest

from fredholm import gate
from reference_renderer.mutants import BY_NAME, CATALOGUE


@pytest.mark.parametrize("mutant", [m.name for m in CATALOGUE])
def test_gate_catches_mutant(dev, mutant):
    # a mutant of spectral- or time-only code can only show in the cases that compile it: the gate runs those
    cases = list(BY_NAME[mutant].cases) or None
    rep = gate.run(seed=11, device=dev, mutant=mutant, cases=cases, stop_on_fail=True)
    assert not rep["passed"], mutant
    caught_by = [t["name"] for t in rep["cases"] if not t["passed"]] or ["convergence_slope"]
    print(f"{mutant}: caught by {caught_by[0]}")


def test_gate_passes_correct_code(dev):
    for seed in range(100, 103):
        rep = gate.run(seed=seed, device=dev)
        assert rep["passed"], [(t["name"], t["z"], t["pixel_failures"]) for t in rep["cases"] if not t["passed"]]


def test_holm_sidak():
    import numpy as np

    assert gate.holm_sidak(np.array([0.5, 0.2, 0.9]), 0.05) == 0
    assert gate.holm_sidak(np.array([1e-9, 0.2, 0.9]), 0.05) == 1
    assert gate.holm_sidak(np.array([1e-9, 1e-9, 1e-9]), 0.05) == 3


@pytest.mark.slow
def test_gate_false_alarm_rate_over_50_seeds(dev):
    """With α = 1e-3 per run, 50 runs of the quick gate raise any false alarm with probability ≤ 5 %."""
    fails = [s for s in range(50) if not gate.run(seed=1000 + s, device=dev)["passed"]]
    assert not fails, fails


def test_nan_samples_are_counted_not_hidden(dev):
    from analytic_cases import interior_sphere
    from reference_renderer.render import render

    sc = interior_sphere.scene(rho=0.5, width=16, height=16)
    r = render(sc, 64, seed=2, device=dev, mutant="nan_weight")
    n_nan = r.moments.nan[..., 0].sum()
    total = 16 * 16 * 64
    # each sample scatters at least once, so about 1 % or more of the samples are NaN
    assert 0.005 * total < n_nan < 0.05 * total
    assert (r.moments.n[..., 0] + r.moments.nan[..., 0] == 64).all()
    assert r.moments.inf_count == 0
