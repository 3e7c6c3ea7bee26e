"""Adding a case is one module (docs/adding-a-case.md): a throwaway case written to a temporary directory is
discovered by the same code that discovers analytic_cases/, and is then a case everywhere — the CLI renders and
judges it, the gate judges it from a plan row — while a case module that breaks the protocol is refused."""

from __future__ import annotations

import json
import sys
import textwrap

import pytest

import analytic_cases
from fredholm import cli, gate
from reference_renderer.render import render

# A uniform environment L_env seen past nothing: every pixel is L_env exactly (depth 0, no surface hit).
CASE = '''
"""An empty scene in a uniform environment of radiance L_env: each camera ray escapes and returns L_env, so the
image is L_env everywhere (the rendering equation with no surface: L = L_e of the environment)."""

import numpy as np

from analytic_cases.case import Param, resolve
from reference_renderer.scene import Camera, Environment, Integrator, Scene

NAME = "throwaway_sky"
PARAMETERS = {"L_env": Param(0.75, float, "environment radiance", 0.0, None),
              "width": Param(8, int, "image width", 1, None), "height": Param(8, int, "image height", 1, None)}


def params(**overrides):
    return resolve(NAME, PARAMETERS, overrides)


def scene(**overrides):
    p = params(**overrides)
    return Scene(sensor=Camera(fov=30.0, width=p["width"], height=p["height"]),
                 environment=Environment((p["L_env"],) * 3), integrator=Integrator(max_depth=0, rr="off"))


def expected(**overrides):
    p = params(**overrides)
    return np.full((p["height"], p["width"], 3), p["L_env"], np.float64)
'''


@pytest.fixture
def throwaway(tmp_path, monkeypatch):
    pkg = tmp_path / "throwaway_cases"
    pkg.mkdir()
    (pkg / "__init__.py").write_text("")
    (pkg / "sky.py").write_text(textwrap.dedent(CASE))
    (pkg / "_helpers.py").write_text("NAME = 'not a case: private modules are skipped'\n")
    monkeypatch.syspath_prepend(str(tmp_path))
    saved = dict(analytic_cases.CASES)
    found = analytic_cases.discover(pkg, "throwaway_cases")
    yield found
    analytic_cases.CASES.clear()
    analytic_cases.CASES.update(saved)
    for m in [m for m in sys.modules if m.startswith("throwaway_cases")]:
        del sys.modules[m]


def test_a_new_module_is_a_case(throwaway, capsys, tmp_path):
    assert [c.NAME for c in throwaway] == ["throwaway_sky"]
    case = analytic_cases.get("throwaway_sky")
    assert case.per_pixel and case.channels() == (1,) and case.delta_e is None   # the protocol's defaults
    assert cli.main(["cases", "--json"]) == 0
    listed = {c["name"]: c for c in json.loads(capsys.readouterr().out)}
    assert listed["throwaway_sky"]["summary"].startswith("An empty scene in a uniform environment")
    assert cli.main(["render", "throwaway_sky", "--spp", "4", "--json", "--out", str(tmp_path / "sky.exr")]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["case"] == "throwaway_sky" and (tmp_path / "sky.exr").is_file()


def test_the_gate_judges_it_from_a_plan_row(throwaway):
    case = analytic_cases.get("throwaway_sky")
    check = gate.Check("sky", "throwaway_sky", {"L_env": 0.75}, "f32", 16)
    r = render(case.scene(L_env=0.75), 16, seed=3)
    assert gate.judge(check, r.moments, 1e-3, 0.0).passed
    planted = render(case.scene(L_env=0.76), 16, seed=3)          # 1.3 % too bright: no variance to hide in
    assert not gate.judge(check, planted.moments, 1e-3, 0.0).passed


def test_a_module_that_breaks_the_protocol_is_refused(tmp_path, monkeypatch):
    pkg = tmp_path / "broken_cases"
    pkg.mkdir()
    (pkg / "__init__.py").write_text("")
    (pkg / "half.py").write_text('"""Half a case."""\nNAME = "half"\nPARAMETERS = {}\n')
    monkeypatch.syspath_prepend(str(tmp_path))
    saved = dict(analytic_cases.CASES)
    try:
        with pytest.raises(TypeError, match="lacks params, scene, expected"):
            analytic_cases.discover(pkg, "broken_cases")
    finally:
        analytic_cases.CASES.clear()
        analytic_cases.CASES.update(saved)
        sys.modules.pop("broken_cases.half", None)
        sys.modules.pop("broken_cases", None)
