"""fredholm installed from a wheel works as a user meets it: every package and data file is in the wheel, and the
CLI and the pytest plugin run from a fresh virtual environment, outside the repository.

The wheel is built with `pip wheel --no-deps` from a copy of the source (so that no build output lands in the
working tree): offline (`--no-build-isolation --no-index`) where this environment can build wheels (the `wheel`
package of the test extra, or setuptools >= 70.1), else with pip's build isolation. What it must hold is read
from the source tree, not listed here: every directory with an ``__init__.py`` under the four top-level packages
and every file that is not Python source (the OpenCL kernels, the BSDFs' .cl files).

The fresh environment (`python -m venv --without-pip`) gets the wheel by this environment's pip
(`pip --python`) and its dependencies from this environment's site-packages through one .pth line. That line
adds the directory to sys.path without running the .pth files in it, so the editable install of the repository
(a ``__editable__`` finder started from such a file) stays out; the test asserts it: fredholm, reference_renderer,
brdfs and analytic_cases import from the fresh environment, and no editable finder is on sys.meta_path.
"""

import importlib.util
import os
import shutil
import subprocess
import sys
import sysconfig
import zipfile
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
PACKAGES = ("reference_renderer", "brdfs", "analytic_cases", "fredholm")
IGNORE = shutil.ignore_patterns("__pycache__", "*.pyc", "*.egg-info")


def _offline_build() -> bool:
    import setuptools

    major, minor = (int(x) for x in setuptools.__version__.split(".")[:2])
    return importlib.util.find_spec("wheel") is not None or (major, minor) >= (70, 1)


def source_files() -> tuple[set[str], set[str]]:
    """(packages as dotted names, data files as wheel paths) of the source tree."""
    pkgs, data = set(), set()
    for top in PACKAGES:
        for p in (ROOT / top).rglob("*"):
            if "__pycache__" in p.parts or not p.is_file() or p.suffix == ".pyc":
                continue
            rel = p.relative_to(ROOT)
            if p.name == "__init__.py":
                pkgs.add(".".join(rel.parent.parts))
            elif p.suffix != ".py":
                data.add(rel.as_posix())
    return pkgs, data


@pytest.fixture(scope="module")
def wheel(tmp_path_factory) -> Path:
    tmp = tmp_path_factory.mktemp("wheel")
    src, dist = tmp / "src", tmp / "dist"
    for pkg in PACKAGES:
        shutil.copytree(ROOT / pkg, src / pkg, ignore=IGNORE)
    for f in ("pyproject.toml", "README.md"):
        shutil.copy2(ROOT / f, src / f)
    offline = ["--no-build-isolation", "--no-index"] if _offline_build() else []
    r = subprocess.run([sys.executable, "-m", "pip", "wheel", "--no-deps", *offline, "--disable-pip-version-check",
                        "-q", "-w", str(dist), str(src)], capture_output=True, text=True, timeout=600, cwd=tmp)
    assert r.returncode == 0, r.stdout + r.stderr
    (whl,) = dist.glob("fredholm-*.whl")
    return whl


def test_wheel_holds_every_package_and_data_file(wheel):
    pkgs, data = source_files()
    assert "reference_renderer.shapes" in pkgs and "reference_renderer/kernels/bench/plain_sphere.cl" in data
    names = set(zipfile.ZipFile(wheel).namelist())
    missing = sorted({p for p in pkgs if p.replace(".", "/") + "/__init__.py" not in names} | (data - names))
    assert not missing, f"not in the wheel: {missing}"
    assert not [n for n in names if n.startswith("tests/")]


@pytest.fixture(scope="module")
def fresh(wheel, tmp_path_factory) -> Path:
    """A new virtual environment with the wheel installed and this environment's packages as its dependencies."""
    env = tmp_path_factory.mktemp("venv") / "env"
    subprocess.run([sys.executable, "-m", "venv", "--without-pip", str(env)], check=True, timeout=120)
    py = env / "bin" / "python"
    site = Path(subprocess.run([py, "-c", "import sysconfig; print(sysconfig.get_paths()['purelib'])"],
                               capture_output=True, text=True, check=True).stdout.strip())
    deps = {sysconfig.get_paths()[k] for k in ("purelib", "platlib")}
    (site / "_fredholm_test_deps.pth").write_text("".join(d + "\n" for d in sorted(deps)))
    r = subprocess.run([sys.executable, "-m", "pip", "--python", str(py), "install", "--no-deps", "--no-index",
                        "--disable-pip-version-check", "-q", str(wheel)], capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stdout + r.stderr
    return env


def _run(env: Path, args: list, cwd: Path, timeout: int = 600):
    e = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "VIRTUAL_ENV", "PYTEST_ADDOPTS")}
    e["PATH"] = f"{env / 'bin'}{os.pathsep}{e.get('PATH', '')}"
    return subprocess.run([str(a) for a in args], capture_output=True, text=True, timeout=timeout, cwd=cwd, env=e)


@pytest.mark.slow
def test_cli_and_plugin_from_a_fresh_venv(fresh, tmp_path):
    """From a directory outside the repository: the imports resolve to the fresh environment, `fredholm cases`
    lists the cases, `fredholm check convex_furnace` renders and passes, the plugin runs a check as a test, and
    `fredholm bench` builds its kernels from the installed package data."""
    work = tmp_path / "elsewhere"
    work.mkdir()
    r = _run(fresh, [fresh / "bin" / "python", "-c",
                     "import sys, fredholm, reference_renderer, brdfs, analytic_cases, reference_renderer.shapes\n"
                     "for m in (fredholm, reference_renderer, brdfs, analytic_cases): print(m.__file__)\n"
                     "print('finders', [type(f).__name__ for f in sys.meta_path if 'editable' in repr(f).lower()])"],
             work)
    assert r.returncode == 0, r.stderr
    *files, finders = r.stdout.splitlines()
    assert all(Path(f).is_relative_to(fresh) for f in files), files
    assert finders == "finders []", finders

    r = _run(fresh, ["fredholm", "cases"], work)
    assert r.returncode == 0, r.stderr
    import analytic_cases

    listed = [line.split(":")[0] for line in r.stdout.splitlines() if line and not line.startswith(" ")]
    assert listed == list(analytic_cases.CASES)

    r = _run(fresh, ["fredholm", "check", "convex_furnace", "--out", work / "gate"], work)
    assert r.returncode == 0, r.stdout + r.stderr
    assert "verdict: PASS (4 checks, 0 failed)" in r.stdout and (work / "gate" / "check.json").is_file()

    (work / "test_own.py").write_text("def test_own():\n    pass\n")
    r = _run(fresh, [fresh / "bin" / "python", "-m", "pytest", "-v", "-p", "no:cacheprovider", "-p", "no:randomly",
                     "--fredholm-renderer", "reference", "--fredholm-cases", "furnace_white_invisible"], work)
    assert r.returncode == 0, r.stdout + r.stderr
    passed = {line.split()[0] for line in r.stdout.splitlines() if " PASSED" in line}
    assert passed == {"test_own.py::test_own", "fredholm::convex_furnace::furnace_white_invisible",
                      "fredholm::variance_calibration"}, r.stdout

    out = work / "bench.json"
    r = _run(fresh, ["fredholm", "bench", "--runs", "1", "--spp", "2", "--json", out], work)
    assert r.returncode == 0, r.stderr
    import json

    rows = {row["scene"] for row in json.loads(out.read_text())["rows"]}
    assert {"plain_sphere (yardstick)", "lockstep_sphere (vectorised yardstick)"} <= rows
