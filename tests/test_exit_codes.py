"""`fredholm compare` and `fredholm report` exit non-zero when a renderer did not run: 4 when one failed or is not
available here (it outranks a finding, 1), through the command line as a CI job meets it (docs/cli.md).

The adapters registered here draw the closed form with a little Gaussian noise (no OpenCL), or raise; only the
Mitsuba test renders with the reference tracer (8x8 pixels, 4 and 16 spp).
"""

import importlib.util
import math
import os
import subprocess
import sys

import numpy as np
import pytest

import analytic_cases
from fredholm import adapters, cli, compare
from reference_renderer.moments import Moments


class Drawn(adapters.Adapter):
    """The closed form times ``scale`` plus Gaussian noise of per-sample variance 0.04, as moments of n samples."""

    fixed_output = False

    def __init__(self, name: str, scale: float = 1.0):
        self.name, self.scale = name, scale

    def render_request(self, req):
        e = analytic_cases.get(req.case).expected(**req.params)
        n, s2 = req.count, 0.04
        rng = np.random.default_rng(req.seed)
        mean = e * self.scale + rng.standard_normal(e.shape[:2])[..., None] * math.sqrt(s2 / n)
        z = np.zeros(e.shape, np.uint64)
        return adapters.Rendered(Moments(np.full(e.shape, n, np.uint64), mean, np.full(e.shape, s2 * (n - 1)),
                                         z, z.copy()), 1e-4 * n, 0.0, {"precision": "f32"})


class Crashes(Drawn):
    def render_request(self, req):
        raise RuntimeError("the renderer crashed")


class Absent(Drawn):
    def available(self):
        return False, "not installed here"


@pytest.fixture
def registered(monkeypatch):
    """--renderer drawn | biased | crashes | absent, through the adapter registry the command line reads."""
    for name, make in (("drawn", lambda a: Drawn("drawn")), ("biased", lambda a: Drawn("biased", 1.05)),
                       ("crashes", lambda a: Crashes("crashes")), ("absent", lambda a: Absent("absent"))):
        monkeypatch.setitem(adapters.REGISTRY, name, make)


ROWS = [compare.Row("cf", "convex_furnace", {"width": 8}, (4, 16))]


@pytest.mark.parametrize("renderers, code", [
    (["drawn"], 0),
    (["drawn", "biased"], compare.EXIT_FINDING),
    (["drawn", "crashes"], compare.EXIT_RENDERER_FAILED),
    (["drawn", "absent"], compare.EXIT_RENDERER_FAILED),
    (["biased", "crashes"], compare.EXIT_RENDERER_FAILED),     # a renderer that did not run outranks a finding
])
def test_exit_code_of_a_run(registered, renderers, code):
    rep = compare.run([adapters.get(r) for r in renderers], ROWS, seed=2, image_metrics=False)
    assert compare.exit_code(rep) == code
    assert compare.did_not_run(rep) == [r for r in renderers if r in ("crashes", "absent")]


@pytest.mark.parametrize("command, renderers, line", [
    ("compare", "biased,crashes", ("crashes", "failed: RuntimeError: the renderer crashed")),
    ("report", "drawn,absent", ("absent", "failed: not available here: not installed here")),
])
def test_cli_exits_4_when_a_renderer_did_not_run(registered, capsys, tmp_path, command, renderers, line):
    capsys.readouterr()
    rc = cli.main([command, "--renderer", renderers, "--set", "convex_furnace.width=8", "--counts", "4,16",
                   "--out", str(tmp_path / command), "--quiet"])
    out, err = capsys.readouterr()
    assert rc == 4, out + err
    rows = {x.split()[1]: x for x in out.splitlines() if x.startswith("convex_furnace")}
    assert line[1] in rows[line[0]], out
    if line[0] == "absent":
        assert "fredholm: skipping absent: not installed here" in err
    assert (tmp_path / command / "report.json").is_file()   # the report is written all the same


def test_codes_are_distinct_from_bad_input_and_platform():
    assert len({0, compare.EXIT_FINDING, 2, 3, compare.EXIT_RENDERER_FAILED, 130}) == 6


@pytest.mark.skipif(importlib.util.find_spec("mitsuba") is not None, reason="mitsuba is installed here")
def test_compare_with_mitsuba_absent(tmp_path):
    """The newcomer's run: the reference tracer beside a Mitsuba variant on a machine without Mitsuba."""
    p = subprocess.run([sys.executable, "-m", "fredholm", "compare", "--renderer",
                        "reference,mitsuba:scalar_rgb", "--set", "convex_furnace.width=8", "--counts", "4,16",
                        "--out", str(tmp_path / "cmp")], capture_output=True, text=True,
                       env={**os.environ, "OPENBLAS_NUM_THREADS": "1"}, cwd=tmp_path)
    assert p.returncode == compare.EXIT_RENDERER_FAILED == 4, p.stdout + p.stderr
    assert "Traceback" not in p.stderr
    row = [line for line in p.stdout.splitlines() if line.startswith("convex_furnace") and "mitsuba:" in line]
    assert len(row) == 1 and "failed: not available here: mitsuba is not installed" in row[0], p.stdout
    assert any(line.startswith("convex_furnace") and "reference" in line and "no bias detected" in line
               for line in p.stdout.splitlines()), p.stdout
