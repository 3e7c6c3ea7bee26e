"""A non-editable install carries every OpenCL source the tracer, the BRDFs and the bench kernels read.

The package data of pyproject.toml lists the .cl files by glob; a directory the globs miss (kernels/bench/ was
one) installs without its kernels and fails only on a machine that runs from a wheel. The test installs the
project into a fresh directory from a copy of the source (so that no build output lands in the working tree):
with pip install --target (no dependencies, no build isolation, offline) where the environment's setuptools can
build a wheel, else with setuptools' build_py, the step that fills a wheel's library tree with the packages and
their package data (setuptools < 70.1 without the `wheel` package, as in a fresh Python 3.11 venv, has no
bdist_wheel). It compares the installed .cl files with the source's, then builds the bench kernels and runs
`fredholm bench` from the installed copy alone.
"""

import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
PACKAGES = ("reference_renderer", "brdfs", "analytic_cases", "fredholm")


def _can_build_wheel() -> bool:
    import importlib.util

    import setuptools

    major, minor = (int(x) for x in setuptools.__version__.split(".")[:2])
    return importlib.util.find_spec("wheel") is not None or (major, minor) >= (70, 1)


def _cl_files(base: Path) -> set[str]:
    return {str(p.relative_to(base)) for pkg in PACKAGES for p in (base / pkg).rglob("*.cl")}


@pytest.fixture(scope="module")
def installed(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("wheel")
    src, site = tmp / "src", tmp / "site"
    ignore = shutil.ignore_patterns("__pycache__", "*.pyc", "*.egg-info")
    for pkg in PACKAGES:
        shutil.copytree(ROOT / pkg, src / pkg, ignore=ignore)
    for f in ("pyproject.toml", "README.md"):
        shutil.copy2(ROOT / f, src / f)
    if _can_build_wheel():
        cmd = [sys.executable, "-m", "pip", "install", "--no-deps", "--no-build-isolation", "--no-index",
               "--disable-pip-version-check", "-q", "--target", str(site), str(src)]
    else:
        cmd = [sys.executable, "-c", "import setuptools; setuptools.setup()", "-q", "build_py", "-d", str(site)]
    r = subprocess.run(cmd, capture_output=True, text=True, timeout=300, cwd=src)
    assert r.returncode == 0, r.stderr
    return site


def _run_installed(site: Path, args: list[str], cwd: Path, timeout=300):
    # -P and a neutral cwd keep the source tree off sys.path; PYTHONPATH puts the installed copy ahead of the
    # environment's editable install (whose finder is appended after the path-based one)
    env = dict(os.environ, PYTHONPATH=str(site))
    return subprocess.run([sys.executable, "-P", *args], capture_output=True, text=True, timeout=timeout, env=env,
                          cwd=cwd)


def test_install_holds_every_cl_file(installed):
    source = _cl_files(ROOT)
    assert any(s.startswith("reference_renderer/kernels/bench/") for s in source)
    missing = source - _cl_files(installed)
    assert not missing, f"not installed: {sorted(missing)}"


def test_bench_runs_from_the_install(installed, tmp_path):
    r = _run_installed(installed, ["-c", "import fredholm, reference_renderer; "
                                   "print(fredholm.__file__); print(reference_renderer.__file__)"], tmp_path)
    assert r.returncode == 0, r.stderr
    assert all(line.startswith(str(installed)) for line in r.stdout.split()), r.stdout
    out = tmp_path / "bench.json"
    r = _run_installed(installed, ["-m", "fredholm", "bench", "--runs", "1", "--spp", "2", "--json", str(out)],
                       tmp_path, timeout=600)
    assert r.returncode == 0, r.stderr
    rows = {row["scene"] for row in json.loads(out.read_text())["rows"]}
    assert {"plain_sphere (yardstick)", "lockstep_sphere (vectorised yardstick)"} <= rows
    # the NEE bound kernels of `bench --against` are built from the same directory
    r = _run_installed(installed, ["-c", "from fredholm import bench; from reference_renderer.device import "
                                   "select_device; d = select_device(); "
                                   "[bench.lockstep_kernel(d, n) for n in ('lockstep_interior', 'lockstep_furnace')]; "
                                   "print(bench.PLAIN)"], tmp_path)
    assert r.returncode == 0, r.stderr
    assert r.stdout.strip().startswith(str(installed))
