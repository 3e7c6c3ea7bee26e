"""The oracles outside the models (brdfs/oracles): every registered BSDF has one, every twin agrees with them,
the frozen values are reproduced by their derivation, a twin changed alike with its kernel is refused, and
each parameter's declared unit (brdfs/_params.Spec.unit) is read by every reader or refused."""

from __future__ import annotations

import math

import numpy as np
import pytest

from brdfs import oracles, oren_nayar
from brdfs._params import Spec
from reference_renderer import bsdfs, fields, mutants
from reference_renderer.scene import Material


def test_every_model_has_an_oracle():
    from brdfs.registry import MODELS

    assert {o.model for o in oracles.ORACLES} >= {m.NAME for m in MODELS}


def test_twins_agree_with_the_oracles():
    rep = oracles.judge()
    assert rep["passed"], [r for r in rep["rows"] if not r["passed"]]
    assert len(rep["rows"]) == len(oracles.ORACLES)


def test_closed_forms():
    """The closed forms by other routes: Brewster's R equals R_s/2 from the Fresnel amplitudes at tan θ = η,
    and the real-form conductor Fresnel meets R₀ at normal incidence and the dielectric's at k = 0."""
    eta = 1.5
    ti = math.atan(eta)
    tt = math.asin(math.sin(ti) / eta)
    rs = (math.cos(ti) - eta * math.cos(tt)) / (math.cos(ti) + eta * math.cos(tt))
    rp = (eta * math.cos(ti) - math.cos(tt)) / (eta * math.cos(ti) + math.cos(tt))
    assert abs(rp) < 1e-15 and rs * rs / 2 == pytest.approx(oracles._brewster(eta), abs=1e-15)
    f = oracles.fresnel_conductor_real
    assert float(f(1.0, 0.2, 3.0)) == pytest.approx(oracles._R0(0.2, 3.0), abs=1e-15)
    assert float(f(1.0, 1.5, 0.0)) == pytest.approx(0.04, abs=1e-15)


@pytest.mark.slow
def test_frozen_values_reproduced():
    """python -m brdfs.oracles.derive reproduces the frozen values within each value's bound (60 s)."""
    from brdfs.oracles import derive

    frozen = {(o.model, tuple(sorted(o.params.items())), o.mu): o for o in oracles.ORACLES}
    for model, params, mu, v, bound in derive.derive():
        o = frozen[(model, tuple(sorted(params.items())), mu)]
        assert abs(v - o.value) <= o.bound and bound <= o.bound, (model, params, mu, v, o.value, bound)


def test_twin_mutant_fails_the_oracles():
    """σ read as degrees in the twin (the tracer mutant's twin half): the oracle check fails on oren_nayar alone,
    and the registry is restored afterwards."""
    before = bsdfs.get("oren_nayar").twin
    with mutants.twin_planted("oren_nayar_sigma_degrees"):
        assert bsdfs.get("oren_nayar").twin is not before
        rep = oracles.judge()
        assert not rep["passed"] and rep["failed_models"] == ["oren_nayar"]
    assert bsdfs.get("oren_nayar").twin is before and oracles.judge(["oren_nayar"])["passed"]


def test_unit_declared_once(monkeypatch):
    """Declaring σ in degrees is seen by the record (the kernel's and the twin's input, radians), the scene's
    range check, the oracle check and both adapters that send σ; an unknown unit is refused where declared,
    and an adapter asking for an angle refuses a ratio."""
    from fredholm.adapters import cycles, luxcore, scene_export  # noqa: F401

    deg = Spec(math.degrees(0.5), 0.0, math.degrees(1.0), "Oren–Nayar σ", unit="deg")
    model = bsdfs.get("oren_nayar")
    monkeypatch.setitem(oren_nayar.PARAMS, "roughness", deg)
    monkeypatch.setitem(model.specs, "roughness", deg)
    m = Material("oren_nayar", albedo=0.5, params={"roughness": math.degrees(1.0)})
    assert model.pack(m) == pytest.approx([1.0], abs=1e-15)
    assert model.param_in("roughness", math.degrees(1.0), "rad") == pytest.approx(1.0, abs=1e-15)
    with pytest.raises(Exception, match="roughness"):
        model.check(Material("oren_nayar", albedo=0.5, params={"roughness": 60.0}), "material")
    assert oracles.judge(["oren_nayar"])["passed"]
    spec = scene_export.MaterialSpec("oren_nayar", 0.5, {"roughness": math.degrees(0.7)})
    assert cycles._oren_nayar("m", spec)["roughness"] == pytest.approx(0.7, rel=1e-7)   # float32, as sent
    assert luxcore.material_spec("m", spec)["sigma"] == pytest.approx(0.7, abs=1e-15)
    with pytest.raises(ValueError, match="unknown unit"):
        Spec(1.0, 0.0, 1.0, "x", unit="furlong")
    with pytest.raises(ValueError, match="cannot convert"):
        fields.convert(1.0, "1", "rad")
    assert fields.convert(180.0, "deg", "rad") == pytest.approx(math.pi)
    assert np.isclose(fields.convert(math.pi, "rad", "deg"), 180.0)


@pytest.mark.parametrize("model, old, new", [
    ("phong", "low = (n + 2) / np.pi", "low = (n + 1) / np.pi"),                     # normalisation of the lobe
    ("dielectric", "(F + (1 - F) / eta ** 2)", "(F + (1 - F))"),                     # the radiance scaling
    ("oren_nayar", "    sigma = params[0]\n", "    sigma = params[0] * np.pi / 180\n"),   # σ from degrees
])
def test_oracles_see_a_changed_twin(model, old, new):
    """A twin's error of the kinds the oracles stand for, planted as a change of its source: the oracle check
    fails on that model alone."""
    def change(text):
        assert text.count(old) == 1
        return text.replace(old, new)

    with bsdfs.twin_replaced(model, change):
        rep = oracles.judge([model])
    assert not rep["passed"] and rep["failed_models"] == [model]
