import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
# flip-evaluator parallelises each small filter pass with OpenMP; on a busy machine the thread hand-offs cost
# ~0.3 s a call against ~0.2 ms on one thread (the tests' images are tiny)
os.environ.setdefault("OMP_NUM_THREADS", "1")

import pytest  # noqa: E402

pytest_plugins = ["pytester"]  # tests/test_pytest_plugin.py runs a sample project through fredholm's plugin

# a renderer's project in miniature, run by tests/test_pytest_plugin.py inside pytester, never collected here
collect_ignore = ["sample_renderer"]


@pytest.fixture(scope="session")
def dev():
    from reference_renderer.device import select_device

    return select_device()


@pytest.fixture
def project(pytester):
    """tests/sample_renderer/ copied into a pytester directory: a renderer's project meeting fredholm's plugin."""
    import shutil
    from pathlib import Path

    for f in (Path(__file__).parent / "sample_renderer").glob("*.py"):
        shutil.copy(f, pytester.path / f.name)
    pytester.syspathinsert()
    return pytester
