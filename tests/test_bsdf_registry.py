"""Adding a BSDF is two files and one registration (docs/adding-a-bsdf.md): a throwaway model written to a
temporary directory, a copy of Lambert under another name, renders the same image as Lambert, takes part in
scenes and the BRDF suite through its own plan, and the suite catches a bug planted in its .cl."""

import importlib.util

import numpy as np
import pytest

from brdfs import HERE
from fredholm import brdf_suite
from reference_renderer import bsdfs
from reference_renderer.errors import InputError
from reference_renderer.render import render
from reference_renderer.scene import Camera, Environment, Integrator, Material, Scene, Sphere, scene_from_dict

NAME = "lambert_copy"

TWIN = '''"""Lambert under another name (a test's throwaway model).

========  =======  ============  ==========
name      default  valid range   meaning
========  =======  ============  ==========
albedo    0.5      [0, 1] RGB    rho
========  =======  ============  ==========
"""
import numpy as np

from brdfs import plans

NAME = "lambert_copy"
PARAMS = ()
DEPS = ()


def check(material, path):
    return None


def pack(material):
    return []


def eval(albedo, params, wi, wo):
    same = (np.asarray(wi)[..., 2] * np.asarray(wo)[..., 2]) > 0
    return np.where(same[..., None], np.asarray(albedo, np.float64) / np.pi, 0.0)


def pdf(params, wi, wo):
    same = (np.asarray(wi)[..., 2] * np.asarray(wo)[..., 2]) > 0
    return np.where(same, np.abs(np.asarray(wi)[..., 2]) / np.pi, 0.0)


def albedo(rho, params, mu):
    return np.broadcast_to(np.asarray(rho, np.float64), np.shape(mu) + np.shape(rho))


PLAN = plans.Plan(configs=(plans.Config({}),), properties=lambda c: plans.reflection(c, known=lambda mu: 1.0),
                  furnace=(plans.Furnace({}, lossless=True),))
'''


@pytest.fixture(scope="module")
def model(tmp_path_factory):
    d = tmp_path_factory.mktemp("bsdf")
    (d / f"{NAME}.cl").write_text((HERE / "lambert.cl").read_text().replace("lambert_", f"{NAME}_"))
    (d / f"{NAME}.py").write_text(TWIN)
    spec = importlib.util.spec_from_file_location(NAME, d / f"{NAME}.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    m = bsdfs.register(mod)
    yield m
    bsdfs.unregister(NAME)


def _furnace(typ):
    return Scene(sensor=Camera(type="orthographic", position=(0, 0, 3), look_at=(0, 0, 0), view_width=2.5,
                               width=12, height=12),
                 materials={"m": Material(typ, albedo=(0.9, 0.6, 0.3))}, shapes=[Sphere(radius=1.0, material="m")],
                 environment=Environment(0.7), integrator=Integrator(nee=False, max_depth=16)).validate()


def test_registered_model_gets_the_next_id_and_a_dispatch_case(model):
    assert model.type_id == len(bsdfs.names()) - 1 and bsdfs.names()[-1] == NAME
    prelude = bsdfs.dispatch_prelude([NAME])
    assert f"#define BSDF_ID_LAMBERT_COPY {model.type_id}" in prelude
    assert f"X({NAME}, BSDF_ID_LAMBERT_COPY)" in prelude and "X(lambert," not in prelude
    with pytest.raises(ValueError, match="twice"):
        bsdfs.register(model.twin)


def test_throwaway_model_renders_the_image_of_lambert(dev, model):
    a, b = render(_furnace("lambert"), 32, seed=5, device=dev), render(_furnace(NAME), 32, seed=5, device=dev)
    assert f"-DBSDF_{NAME.upper()}" in b.build.options and "-DBSDF_LAMBERT" not in b.build.options
    assert np.array_equal(a.moments.mean, b.moments.mean) and np.array_equal(a.moments.m2, b.moments.m2)
    assert a.vertices == b.vertices and (a.moments.mean < 0.7).all()


def test_scene_json_takes_the_model_and_names_it_when_unknown(model):
    d = {"materials": {"m": {"type": NAME, "albedo": 0.5}}, "shapes": [{"type": "sphere", "material": "m"}],
         "camera": {}}
    assert scene_from_dict(d).materials["m"].type == NAME
    d["materials"]["m"]["type"] = "lambert_kopie"
    with pytest.raises(InputError, match=f"materials.m.type.*{NAME}"):
        scene_from_dict(d)


def test_suite_runs_the_models_own_plan_and_catches_a_planted_bug(dev, model):
    res = brdf_suite.results([NAME], quick=True, seed=0)
    mine = [r for r in res if r.brdf == NAME]
    assert mine and all(r.passed for r in res), [(r.property, r.worst) for r in res if not r.passed]
    assert {r.property for r in mine} >= {"finite_nonnegative", "consistency", "reciprocity", "twin_agreement",
                                          "albedo_le_1", "albedo_known", "chi2_sampling"}
    bug = {f"{NAME}.cl": lambda t: t.replace("b->albedo * (real)INV_PI", "b->albedo")}   # f π times too large
    failed = {r.property for r in brdf_suite.results([NAME], quick=True, seed=0, transforms=bug) if not r.passed}
    assert failed & {"consistency", "twin_agreement"}, failed


def test_an_install_without_the_entry_point_says_how_to_fix_it(monkeypatch):
    """An environment whose metadata predates the fredholm.bsdfs entry point (or a tree used from sys.path
    without installing it) knows no model: one line names the group and the fix, instead of every scene
    failing on "unknown value 'lambert'"."""
    import pytest

    from reference_renderer import bsdfs
    from reference_renderer.errors import InputError

    monkeypatch.setattr(bsdfs, "_LOADED", False)
    monkeypatch.setattr(bsdfs, "_MODELS", {})
    monkeypatch.setattr(bsdfs.metadata, "entry_points", lambda group: [])
    with pytest.raises(InputError, match="no BSDF model is installed.*reinstall fredholm"):
        bsdfs.names()
