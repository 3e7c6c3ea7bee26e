"""The examples in the docstrings of fredholm/metrics.py and fredholm/stats.py run as doctests: each public
function shows a small exact example, and a wrong result fails here (a planted bug in `mse` is caught)."""

import doctest
import inspect

import pytest

from fredholm import metrics, stats

MODULES = (metrics, stats)


def failures(module) -> list[str]:
    """The examples of ``module`` that fail, as doctest reports them (name and the got/expected text)."""
    out = []
    runner = doctest.DocTestRunner(optionflags=doctest.ELLIPSIS)
    for test in doctest.DocTestFinder().find(module, module.__name__):
        runner.run(test, out=out.append)
    return out


def public_functions(module):
    return [f for n, f in inspect.getmembers(module, inspect.isfunction)
            if not n.startswith("_") and f.__module__ == module.__name__]


@pytest.mark.parametrize("module", MODULES, ids=lambda m: m.__name__)
def test_every_public_function_has_an_example_that_holds(module):
    bare = [f.__name__ for f in public_functions(module) if ">>>" not in (f.__doc__ or "")]
    assert not bare, f"{module.__name__}: no example in {bare}"
    assert failures(module) == []


def test_a_planted_bug_fails_its_example(monkeypatch):
    """An MSE 20 % low (0.4 where the examples' images give 0.5) fails the examples built on it."""
    monkeypatch.setattr(metrics, "mse", lambda x, e: 0.4)
    failed = "".join(failures(metrics))
    assert "in fredholm.metrics.efficiency" in failed and "Expected:\n    1.0\nGot:\n    1.25" in failed, failed
    assert "in fredholm.metrics.psnr" in failed and "in fredholm.metrics.all_metrics" in failed
