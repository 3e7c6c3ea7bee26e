"""The probe runs the tracer's own BSDF code of every registered model; a convex furnace image of each model; bad
parameters are errors."""

import numpy as np
import pytest

from brdfs.probe import Probe
from fredholm.brdf_suite import decide
from reference_renderer import bsdfs
from reference_renderer.errors import InputError


def test_every_model_documents_its_parameters():
    """Each registered model's twin names its parameters and their valid ranges in a table (the albedo row at
    least), and the registry found its .cl beside it."""
    for m in bsdfs.models():
        doc = (m.twin.__doc__ or "").lower()
        assert m.cl_file.is_file() and "valid range" in doc and "albedo" in doc, m.name
        assert all(p in doc for p in m.params), m.name


@pytest.mark.parametrize("name", bsdfs.names())
@pytest.mark.parametrize("precision", ["f32", "f64"])
def test_probe_runs_every_model(dev, name, precision):
    p = Probe(name, precision, dev)
    rec = p.record(0.8)
    rng = np.random.default_rng(0)
    wo = np.tile([0.3, 0.2, np.sqrt(1 - 0.13)], (1000, 1))
    wi, w, pdf, fl = p.sample(rec, wo, rng.random((1000, 3)))
    assert np.isfinite(w).all() and (w >= 0).all() and (pdf >= 0).all()
    assert p.eval(rec, wi, wo).shape == (1000, 3) and p.pdf(rec, wi, wo).shape == (1000,)


@pytest.mark.parametrize("name,bad", [("oren_nayar", {"roughness": 1.5}), ("phong", {"exponent": -1}),
                                      ("conductor", {"alpha": 0.0}), ("conductor", {"alpha": 2.0}),
                                      ("conductor", {"distribution": 0.5}), ("conductor", {"k": -1}),
                                      ("conductor", {"eta": 11}), ("dielectric", {"eta": 0.5}),
                                      ("dielectric", {"eta": float("nan")})])
def test_out_of_range_parameters_are_input_errors(dev, name, bad):
    with pytest.raises(InputError, match=list(bad)[0]):
        Probe(name, "f32", dev).record(0.5, **bad)


def test_scene_rejects_bad_material_parameter():
    from reference_renderer.scene import scene_from_dict

    d = {"materials": {"m": {"type": "conductor", "albedo": 1, "alpha": 0}},
         "shapes": [{"type": "sphere", "material": "m"}], "camera": {}}
    with pytest.raises(InputError, match="materials.m.alpha"):
        scene_from_dict(d)


# every furnace configuration that a registered model's plan declares (brdfs/plans.py, Furnace)
FURNACES = [(m.name, f.params, f.lossless) for m in bsdfs.models() for f in m.plan.furnace]


@pytest.mark.parametrize("name,kw,lossless", FURNACES, ids=[f"{n}{kw}" for n, kw, _ in FURNACES])
def test_convex_furnace_image_of_each_model(dev, name, kw, lossless):
    """A sphere of each model in a constant environment L = 0.7: lossless models (a(μ) = 1 at albedo 1: Lambert,
    the dielectric) show L, lossy ones less, never more (energy conservation), every pixel finite."""
    from reference_renderer.render import render
    from reference_renderer.scene import Camera, Environment, Integrator, Material, Scene, Sphere

    sc = Scene(sensor=Camera(type="orthographic", position=(0, 0, 3), look_at=(0, 0, 0), view_width=2.5,
                             width=12, height=12),
               materials={"m": Material(name, albedo=1.0, params=kw)}, shapes=[Sphere(radius=1.0, material="m")],
               environment=Environment(0.7), integrator=Integrator(nee=False, max_depth=64)).validate()
    r = render(sc, 64, seed=3, device=dev)
    assert np.isfinite(r.moments.mean).all()
    m, se = r.moments.image_mean()
    assert (m < 0.7 + 4 * se + 1e-6).all(), m
    if lossless:
        assert (np.abs(m - 0.7) < 4 * se + 2e-3).all(), m


def test_user_source_through_probe(dev):
    src = """
    INLINE spec mine_eval(const Bsdf* b, real3 wi, real3 wo) {
        return (wi.z * wo.z > 0) ? mul(mul(b->albedo, (real)INV_PI), b->p[0]) : spec_fill(0); }
    INLINE real mine_pdf(const Bsdf* b, real3 wi, real3 wo) { return (wi.z * wo.z > 0) ? fabs(wi.z) * (real)INV_PI : 0; }
    INLINE BsdfSample mine_sample(const Bsdf* b, real3 wo, real3 u) {
        BsdfSample s; s.wi = square_to_cosine_hemisphere(v2(u.x, u.y)); if (wo.z < 0) s.wi.z = -s.wi.z;
        s.pdf = mine_pdf(b, s.wi, wo); s.weight = mul(b->albedo, b->p[0]); s.flags = 0; return s; }
    """
    from brdfs import properties as P

    p = Probe.from_source("mine", src, "f32", device=dev, params=("scale",))
    rec = p.record(0.5, scale=1.0)
    assert P.consistency(p, rec).passed and P.reciprocity(p, rec).passed
    res = decide(P.albedo(p, rec, 0.5, known=0.5, n=20000)
                   + [P.chi2_sampling(p, rec, P.direction(0.5), n=50000, pdf_probe=Probe.from_source(
                       "mine", src, "f64", device=dev, params=("scale",)))])
    assert all(r.passed for r in res)
    bad = p.record(0.5, scale=1.02)   # energy gain: albedo 0.51 where 0.5 is promised
    assert not decide(P.albedo(p, bad, 0.5, known=0.5, n=20000))[1].passed
