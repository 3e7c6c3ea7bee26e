"""The quick gate: it fails on every planted bug and passes on correct code across seeds."""

import pytest

from fredholm import gate
from reference_renderer.mutants import CATALOGUE


@pytest.mark.parametrize("mutant", [m.name for m in CATALOGUE])
def test_gate_catches_mutant(dev, mutant):
    rep = gate.run(seed=11, device=dev, mutant=mutant)
    assert not rep["passed"], mutant


def test_gate_passes_correct_code(dev):
    for seed in range(100, 104):
        rep = gate.run(seed=seed, device=dev)
        assert rep["passed"], [(t["name"], t["z"]) for t in rep["tests"]]


@pytest.mark.slow
def test_gate_false_alarm_rate_over_50_seeds(dev):
    """With α = 1e-3 per run, 50 runs give any false alarm with probability ≤ 5 %."""
    fails = sum(not gate.run(seed=1000 + s, device=dev)["passed"] for s in range(50))
    assert fails == 0
