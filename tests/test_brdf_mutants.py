"""Each planted BSDF bug is caught by the property meant to catch it; the real code passes across seeds."""

import pytest

from brdfs import mutants
from fredholm import brdf_suite


# a mutant made alike in the twin is caught by the deterministic oracle alone (tests/test_oracles.py shows that
# in the default run): its probe run is slow-only
@pytest.mark.parametrize("m", [pytest.param(m, marks=pytest.mark.slow) if m.twin else m for m in mutants.CATALOGUE],
                         ids=lambda m: m.name)
def test_mutant_is_caught(dev, m):
    caught = brdf_suite.caught(m, seed=0)
    assert caught & set(m.catches), (m.name, sorted(caught))


# the real model of each distinct (model, parameters, grid) of the catalogue, once
_REAL = list({(m.model, tuple(sorted(m.params.items())), m.width): m for m in mutants.CATALOGUE}.values())


@pytest.mark.parametrize("seed", [1, 2])
@pytest.mark.parametrize("m", _REAL, ids=lambda m: m.name)
def test_real_model_passes(dev, m, seed):
    res = brdf_suite.mutant_results(m, seed=seed, mutated=False)
    assert all(r.passed for r in res), [(r.property, r.statistic, r.worst) for r in res if not r.passed]


@pytest.mark.slow
@pytest.mark.parametrize("seed", range(3, 8))
def test_mutants_caught_across_seeds(dev, seed):
    assert all(brdf_suite.caught(m, seed=seed) & set(m.catches) for m in mutants.CATALOGUE)
