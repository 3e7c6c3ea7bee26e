"""Emitters from both sides: form_factors with the emitter turned away (``facing``), two-sided, and the two
probes that look at the emitter from either side (``emitter_probes``); the judge's exact test of a pixel whose
closed form is exactly 0; and how the outside renderers' translations carry sidedness and orientation. No
renderer is run: the gate rows themselves are rendered by tests/test_gate.py (the mutant) and the gate."""

import numpy as np
import pytest

import analytic_cases
from analytic_cases import form_factors as ff
from fredholm.adapters import NotTranslatable
from fredholm.gate import checks
from fredholm.gate.judging import judge, zero_pixel_failures
from reference_renderer.moments import Moments
from reference_renderer.scene import Camera

GEOMETRIES = ("disk", "parallel_rect", "perpendicular_rect")


def emitter(scene):
    (em,) = [s for s in scene.shapes if s.emission is not None]
    return em


def normal_of(sh) -> np.ndarray:
    n = np.asarray(sh.normal if hasattr(sh, "normal") else np.cross(sh.edge_u, sh.edge_v), float)
    return n / np.linalg.norm(n)


@pytest.mark.parametrize("geometry", GEOMETRIES)
def test_closed_forms_of_each_side(geometry):
    """E = πLF where the receiver's side of the emitter emits, exactly 0 where it does not; the same F from either
    side of a two-sided emitter; the emitter probes read L or 0 by the side they see."""
    L = 2.0
    F = ff.form_factor(ff.params(geometry=geometry))
    for facing, two, (inner, outer) in (("receiver", False, (L, 0.0)), ("away", False, (0.0, L)),
                                        ("receiver", True, (L, L)), ("away", True, (L, L))):
        e = ff.expected(geometry=geometry, facing=facing, two_sided=two, emitter_probes=True)[0, :, 1]
        E = np.pi * L * F if inner else 0.0
        assert np.array_equal(e, [0.7 * E / np.pi, inner, outer, E]), (facing, two, e)
    # the default image is the two probes of before
    assert ff.expected(geometry=geometry).shape == (1, 2, 3)


@pytest.mark.parametrize("geometry", GEOMETRIES)
def test_scene_turns_the_emitter_and_aims_the_probes(geometry):
    """facing away reverses the emitter's normal (the same surface); the emitter probes start on either side of
    the emitter's plane and look at its centre, which lies on the emitter."""
    front = ff.scene(geometry=geometry, emitter_probes=True)
    back = ff.scene(geometry=geometry, facing="away", two_sided=True, emitter_probes=True)
    assert np.allclose(normal_of(emitter(front)), -normal_of(emitter(back)))
    assert emitter(back).emission.two_sided and not emitter(front).emission.two_sided
    centre, inner = ff._emitter_frame(ff.params(geometry=geometry))
    assert np.allclose(normal_of(emitter(front)), inner)
    rays = front.sensor.rays
    assert len(rays) == 3 and len(front.sensor.irradiance) == 1
    for r, side in zip(rays[1:], (1, -1)):
        o, d = np.asarray(r.origin), np.asarray(r.direction)
        assert side * (o - centre) @ inner > 0 and np.allclose(o + d * np.linalg.norm(centre - o), centre)
        assert o[2] > 0   # above the receiver plane


def moments(values, n=4096, var=None):
    v = np.asarray(values, float)[None, :, None].repeat(3, axis=2)
    m2 = np.zeros_like(v) if var is None else np.asarray(var, float)[None, :, None].repeat(3, axis=2) * n * (n - 1)
    z = np.zeros(v.shape, np.uint64)
    return Moments(np.full(v.shape, n, np.uint64), v, m2, z, z.copy())


def test_exact_zero_is_a_verdict_both_ways():
    """A pixel whose closed form is exactly 0 and whose samples are all 0 passes (z = 0, not NaN); one nonzero
    sample among 4096 there (mean x/n, its z near 1) fails as biased, counted as a pixel failure."""
    chk = checks.Check("t", "form_factors", {"facing": "away", "emitter_probes": True}, "f32", 4096)
    exp = analytic_cases.get("form_factors").expected(**chk.params)
    r = judge(chk, moments(exp[0, :, 1]), 1e-4, 0.0)
    assert r.verdict == "no bias detected" and r.zero_pixel_failures == 0 and np.isfinite(r.z)
    x, n = 3.0, 4096
    stray = exp[0, :, 1].copy()
    stray[3] = x / n                                   # one sample of x in the irradiance probe
    var = np.zeros(4)
    var[3] = (x * x / n - (x / n) ** 2) / (n - 1)      # its variance of the mean
    bad = judge(chk, moments(stray, n, var), 1e-4, 0.0)
    assert bad.verdict == "biased" and bad.zero_pixel_failures == 1 and bad.pixel_failures >= 1
    assert np.isfinite(bad.z) and abs(bad.z) < 3       # the z-test alone would not see it
    assert bad.as_dict()["zero_pixel_failures"] == 1
    # light where the closed form is 0 with a mean of 0 (samples of both signs) fails too; NaN is not this test's
    assert zero_pixel_failures(np.zeros(2), np.zeros(2), np.array([0.0, 1e-6])) == 1
    assert zero_pixel_failures(np.zeros(2), np.array([np.nan, 0.0]), np.zeros(2)) == 0


def test_gate_rows_cover_both_sides_fp32_fp64_nee_on_and_off():
    rows = [c for c in checks.QUICK if c.case == "form_factors" and c.params.get("emitter_probes")]
    assert {c.precision for c in rows} == {"f32", "f64"}
    assert {c.params.get("nee", True) for c in rows} == {True, False}
    one = [c for c in rows if not c.params.get("two_sided")]
    two = [c for c in rows if c.params.get("two_sided")]
    assert one and two and all(c.params["facing"] == "away" for c in one)
    assert all(ff.expected(**c.params)[0, 3, 1] == 0 for c in one)
    assert {c.precision for c in one} == {"f32", "f64"} and {c.params.get("nee", True) for c in one} == {True, False}


def test_compare_plans_the_rows_of_both_sides():
    from fredholm import compare

    rows = [r for r in compare.plan(["form_factors"])]
    ps = [r.params for r in rows]
    assert {} in ps or any(not p for p in ps)
    assert any(p.get("facing") == "away" and not p.get("two_sided") for p in ps)
    assert any(p.get("two_sided") for p in ps)


CAMERA = Camera(position=(0.0, 0.0, 3.0), look_at=(0.0, 0.0, 0.0), width=4, height=4)
SIDES = [dict(facing="away", emitter_probes=True), dict(facing="away", two_sided=True, emitter_probes=True),
         dict(two_sided=True, emitter_probes=True)]


@pytest.mark.parametrize("p", SIDES)
def test_mitsuba_translation_keeps_the_side(p):
    """Mitsuba's area emitter is one-sided: the turned emitter keeps its reversed normal; a two-sided one becomes
    two back-to-back copies."""
    from fredholm.adapters import mitsuba_scene as ms

    scene = ff.scene(**p)
    d = ms.translate(scene, 4, variant="scalar_rgb")
    em = [k for k, v in d.items() if isinstance(v, dict) and "emitter" in v]
    z = np.asarray(d["shape_000"]["to_world"]["matrix"])[:3, 2]
    assert np.allclose(z / np.linalg.norm(z), normal_of(emitter(scene)))
    assert sorted(em) == (["shape_000", "shape_000_back"] if p.get("two_sided") else ["shape_000"])
    assert len([k for k in d if k.startswith("sensor_")]) == 3


@pytest.mark.parametrize("p", SIDES)
def test_cycles_and_luxcore_translations_keep_the_side(p):
    """Cycles: one-sided emission is FRONT (× (1 − Backfacing)), two-sided FRONT_BACK; LuxCore: the emitter's
    triangles face its normal, two-sided as two back-to-back copies. Both refuse the case's irradiance probe,
    with the reason, so compare's rows read `not translatable` for them."""
    from fredholm.adapters import cycles as cy, luxcore, scene_export as se
    from fredholm import adapters

    for name in ("cycles", "luxcore"):
        with pytest.raises(NotTranslatable, match="irradiance|probe"):
            adapters.get(name).translate("form_factors", p)
    scene = ff.scene(**p)
    scene.sensor = CAMERA   # a camera in place of the probes: each renderer's shapes and emission
    ex = se.export(scene)
    i = scene.shapes.index(emitter(scene))
    assert np.allclose(ex.shapes[i].face_normals, normal_of(emitter(scene)))
    sh = cy.translate_export(ex)["shapes"][i]
    assert sh["emission_sampling"] == ("FRONT_BACK" if p.get("two_sided") else "FRONT")
    job = luxcore.translate(ex, luxcore.DEFAULTS, 16, 1)
    assert (f"s{i:03d}_1" in job["meshes"]) == bool(p.get("two_sided"))


@pytest.mark.parametrize("p", SIDES)
def test_pbrt_translation_keeps_the_side(p):
    """pbrt-v4's diffuse area light: `twosided` as given, and the turned emitter's orientation (a disk turned by
    Rotate, a rectangle's triangles wound by its edges). Its probes are not exported, with the reason."""
    from fredholm.adapters import pbrt as pb

    scene = ff.scene(**p)
    with pytest.raises(NotTranslatable, match="probe"):
        pb.translate(scene)
    scene.sensor = CAMERA
    text = pb.translate(scene)
    assert ('"bool twosided" true' in text) == bool(p.get("two_sided"))
    turned = ff.scene(**{**p, "facing": "receiver" if p.get("facing") == "away" else "away"})
    turned.sensor = scene.sensor
    assert pb.translate(turned) != text   # the orientation reaches the file (the disk's half turn)
