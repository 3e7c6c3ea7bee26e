"""The Mitsuba 3 translation (fredholm/adapters/mitsuba_scene.py) and Mitsuba's definitions (mitsuba_models.py)
without Mitsuba: the scene description each case becomes, the depth/roulette/emitter-sidedness mapping, Mitsuba's
roughconductor and roughdielectric definitions, and `coverage`.
Tests that render skip with one line where Mitsuba is absent."""

import json

import numpy as np
import pytest

import analytic_cases
from fredholm.adapters import Request
from fredholm.adapters import mitsuba_models as mm, mitsuba_scene as ms, mitsuba_xml as mx


def tr(case, variant="scalar_rgb", **p):
    return ms.translate(analytic_cases.get(case).scene(**p), 4, variant=variant)


def test_probes_become_sensors():
    d = tr("interior_point")
    sensors = [k for k in d if k.startswith("sensor_")]
    sc = analytic_cases.get("interior_point").scene()
    assert len(sensors) == len(sc.sensor.rays) and "sensor" not in d
    s0 = d["sensor_000"]
    assert s0["type"] == "radiancemeter" and s0["film"]["width"] == 1 and s0["origin"] == list(sc.sensor.rays[0].origin)
    assert np.allclose(s0["direction"], np.asarray(sc.sensor.rays[0].direction) / np.linalg.norm(sc.sensor.rays[0].direction))
    f = tr("form_factors")   # one radiance probe, one irradiance probe: a tiny null disk facing +z at the origin
    probe = f["probe_001"]
    m = np.asarray(probe["to_world"]["matrix"])
    assert probe["sensor"]["type"] == "irradiancemeter" and probe["bsdf"]["type"] == "null"
    assert np.allclose(m[:3, 2], [0, 0, 1]) and 0 < np.linalg.norm(m[:3, 0]) < 1e-4 and 0 < m[2, 3] < 1e-4


def test_cap_texture_selects_the_cap():
    """The checkerboard of a cap: Mitsuba's checkerboard is color0 where (u' mod 1 < ½) = (v' mod 1 < ½); with
    u' = ¼ that is v' < ½. The sphere's v = θ/π: v < acos(c)/π must map below ½, the rest to [½, 1)."""
    for c in (0.5, -0.9, 0.95, 0.0):
        t = ms.cap_texture("in", "out", c)
        M = np.asarray(t["to_uv"]["matrix3"])
        for theta in np.linspace(0, np.pi, 2001):
            u, v, _ = M @ [0.3, theta / np.pi, 1.0]
            inside = (u % 1 < 0.5) == (v % 1 < 0.5)
            if abs(np.cos(theta) - c) > 1e-9:
                assert inside == (np.cos(theta) >= c), (c, theta)
    d = tr("integrating_sphere")
    sh = d["shape_000"]
    # port (albedo 0) inside the cap about +z, the wall outside; the emission is the complement
    assert sh["bsdf"]["bsdf"]["reflectance"]["color0"]["value"] == [0.0] * 3
    assert sh["emitter"]["radiance"]["color0"]["value"] == 0.0 and sh["emitter"]["radiance"]["color1"]["value"] == 1.0
    cap = tr("interior_cap")["shape_000"]["emitter"]["radiance"]
    assert cap["color0"]["value"] == 2.0 and cap["color1"]["value"] == 0.0


def test_emitter_sidedness():
    """Mitsuba's area emitter is one-sided: a one-sided emitter keeps its normal, a two-sided one (the generalized
    furnace's disk) becomes two back-to-back copies EMITTER_GAP apart, each with its own front."""
    d = tr("generalized_furnace")
    backs = [k for k in d if k.endswith("_back")]
    assert len(backs) == 1
    front, back = np.asarray(d[backs[0][:-5]]["to_world"]["matrix"]), np.asarray(d[backs[0]]["to_world"]["matrix"])
    assert np.allclose(front[:3, 2], -back[:3, 2])
    assert 0 < np.linalg.norm(front[:3, 3] - back[:3, 3]) < 1e-3 and "emitter" in d[backs[0]]
    ff = tr("form_factors")
    em = [k for k, v in ff.items() if isinstance(v, dict) and "emitter" in v]
    assert em == ["shape_000"] and np.allclose(np.asarray(ff["shape_000"]["to_world"]["matrix"])[:3, 2], [0, 0, -1])


def test_integrator_mapping():
    """max_depth k scattering events is Mitsuba's k + 1 (it counts the camera segment); roulette after the BSDF
    sample of the rr_start-th scattering event is Mitsuba's rr_depth rr_start; probes map the same way."""
    for k, rr_start in ((-1, 1), (3, 1), (5, 4)):
        nested = tr("interior_sphere", max_depth=k, rr_start=rr_start)["integrator"]["nested"]
        assert nested["max_depth"] == (k + 1 if k >= 0 else -1) and nested["rr_depth"] == rr_start
    assert tr("interior_sphere", max_depth=3, rr="off")["integrator"]["nested"]["rr_depth"] >= 1 << 30
    assert tr("interior_point", max_depth=2)["integrator"]["nested"]["max_depth"] == 3


def test_bsdfs():
    b = tr("bsdf_furnace")["shape_000"]["bsdf"]
    assert b["type"] == "twosided" and b["bsdf"]["type"] == "roughconductor" and b["bsdf"]["distribution"] == "ggx"
    assert b["bsdf"]["alpha"] == 0.3 and b["bsdf"]["sample_visible"]
    assert tr("mirror_sphere")["shape_000"]["bsdf"]["bsdf"]["type"] == "conductor"
    assert tr("bsdf_furnace", bsdf="dielectric", albedo=1.0)["shape_000"]["bsdf"]["type"] == "dielectric"
    for bad in ("oren_nayar", "phong", "compensated_conductor"):
        with pytest.raises(ms.NotTranslatable, match="no Mitsuba 3 plugin"):
            tr("bsdf_furnace", bsdf=bad)


def test_reasons():
    assert "motion" in ms.why_not(analytic_cases.get("moving_box").scene())
    assert "motion" in ms.why_not(analytic_cases.get("time_emission").scene(shift=0.0, angle=0.0)) or \
        "time-varying" in ms.why_not(analytic_cases.get("time_emission").scene(shift=0.0, angle=0.0))
    assert "point light" in ms.why_not(analytic_cases.get("closed_box").scene())
    s = tr("spectral_sphere", variant="scalar_spectral")
    assert s["sensor"]["film"]["pixel_format"] == "xyz"
    assert s["shape_000"]["bsdf"]["bsdf"]["reflectance"]["type"] == "irregular"
    assert tr("interior_sphere", variant="scalar_spectral")["shape_000"]["bsdf"]["bsdf"]["reflectance"] == \
        {"type": "uniform", "value": 0.5}


def test_roughconductor_definition():
    """Mitsuba's roughconductor albedo (separable G): at α → 0 it tends to F(μ) (G → 1), and separable G ≤
    height-correlated G₂ for GGX (G₁G₁ = 1/((1+Λi)(1+Λo)) ≤ 1/(1+Λi+Λo)) makes Mitsuba's albedo the smaller.
    The rule's error against twice the nodes at grazing (the hardest μ)."""
    from brdfs import conductor, microfacet as mf

    for mu in (1.0, 0.5, 0.02):
        a = mm.roughconductor_albedo(0, 1e-4, mu, 1.5, 0.0)
        assert abs(a - float(mf.fresnel_conductor(mu, 1.5, 0.0))) < 1e-3
        e_mi = mm.roughconductor_albedo(0, 0.5, mu, 1.5, 0.0)
        e_ours = float(np.ravel(conductor.albedo(1.0, (0.5, 0, 1.5, 0.0), mu))[0])
        assert e_mi <= e_ours + 1e-12
    # GGX: smooth integrand, < 1e-9; Beckmann: Mitsuba's G1 switches to 1 at a = 1.6, a kink the rule does not split
    # at (measured 1.07e-6 at mu = 0.02): a bound of 2e-6, far below any budget's detectable bias (~1e-3)
    for dist, bound in ((0, 1e-9), (1, 2e-6)):
        a, b = (mm.roughconductor_albedo(dist, 0.3, 0.02, 0.2, 3.0, n, m) for n, m in ((64, 32), (128, 64)))
        assert abs(a - b) < bound
    assert mm._g1_mitsuba(1, 0.3, np.array([0.0, 0.0, 1.0])) == 1.0
    e = mm.expected("bsdf_furnace", {})
    assert e.shape == analytic_cases.get("bsdf_furnace").expected().shape
    assert not np.allclose(e, analytic_cases.get("bsdf_furnace").expected())   # the definitions differ


# the XML of every exported case, its structure and its loading in Mitsuba: tests/test_mitsuba_xml.py


def test_coverage_matrix(capsys):
    """Derived by attempting translations: every case has a cell, each untranslated one a reason."""
    from fredholm.cli import main

    assert main(["coverage", "--renderer", "mitsuba:scalar_rgb,reference", "--json"]) == 0
    m = json.loads(capsys.readouterr().out)
    cases = {r["case"] for r in m["rows"]}
    assert cases == set(analytic_cases.CASES)
    for r in m["rows"]:
        c = r["cells"]["mitsuba:scalar_rgb"]
        assert c["translated"] or c["reason"]
        assert r["cells"]["reference"]["translated"]
    assert len(m["translated_cases"]["mitsuba:scalar_rgb"]) >= 13
    assert {"spectral_sphere", "narrowband_sphere", "colorchecker_furnace"} <= set(m["translated_cases"]["mitsuba:scalar_rgb"])
    assert "moving_box" not in m["translated_cases"]["mitsuba:scalar_rgb"]


def test_mitsuba_renders_probes_and_caps():
    pytest.importorskip("mitsuba", exc_type=ImportError)
    from fredholm import adapters

    ad = adapters.get("mitsuba:scalar_rgb")
    ok, why = ad.available()
    if not ok:
        pytest.skip(why)
    for case in ("interior_cap", "form_factors"):
        r = ad.render_request(Request(case, {}, spp=256, seed=3))
        e = mm.expected(case, {})
        m, se = r.moments.mean[..., 1], np.sqrt(r.moments.variance_of_mean[..., 1])
        assert m.shape == e[..., 1].shape and np.all(np.abs(m - e[..., 1]) < 6 * se + 1e-6), (case, m, e[..., 1])


# Mitsuba 3.9.1's mi.spectrum_list_to_srgb of the knots below (measured once, scalar_rgb): the RGB-mode values of
# the spectral sphere's default spectra. They pin the reduction rule: our integral (spectra.reflectance_to_rgb,
# white → exactly 1) or a rule without D65 would miss them by 1e-3 and more.
MI_E_EMISSION = (1.2048826, 0.9482289, 0.90926677)          # constant 1, emission: unweighted, unbounded
MI_STEP_REFLECTANCE = (0.0, 0.6085815, 0.95714206)          # 0.9 below 550 nm, 0.1 above: D65-weighted, R clamped
MI_GREY_D65 = (0.99898344, 0.9988723, 0.9988022)            # constant 1 through the reflectance rule


def test_rgb_mode_reduction_rule():
    """Mitsuba's RGB-mode reduction (rgb_mode_reduction) against the values Mitsuba 3.9.1 gave, to 5e-5 relative
    (its float32 sum against our float64; measured 2e-5 at worst over the 24 ColorChecker patches, D65, A and the
    lines, tests below with Mitsuba); a constant reflectance stays its grey value (Mitsuba's `uniform`)."""
    from reference_renderer import spectra

    e = mm.rgb_mode_reduction(spectra.constant(1.0), "emission")
    assert np.allclose(e, MI_E_EMISSION, rtol=5e-5, atol=0)
    r = mm.rgb_mode_reduction(spectra.steps([550.0], [0.9, 0.1]), "reflectance")
    assert r[0] == 0.0 and np.allclose(r[1:], MI_STEP_REFLECTANCE[1:], rtol=5e-5, atol=0)
    w, v = ms.knots(spectra.constant(1.0))
    assert np.allclose(mm._srgb_of(np.array(w), np.array(v), True), MI_GREY_D65, rtol=5e-5, atol=0)
    assert np.all(mm.rgb_mode_reduction(spectra.constant(0.3), "reflectance") == 0.3)
    # the rule is not the exact integral: a planted "integral" reduction misses Mitsuba's values by > 1e-3
    assert np.max(np.abs(spectra.reflectance_to_rgb(spectra.constant(1.0)) - MI_GREY_D65)) > 1e-3
    # knots: jumps open by 1e-4 nm and the ends continue to 360 and 830 nm (Mitsuba's spectra are 0 outside)
    w, v = ms.knots(spectra.colorchecker(0))
    assert w[0] == 360.0 and w[-1] == 830.0 and np.all(np.diff(w) > 0) and v[0] == v[1] and v[-1] == v[-2]
    w, v = ms.knots(spectra.line(550.0, 3.0, 1.0))
    assert np.all(np.diff(w) > 0) and max(v) == 1.0


def test_spectral_cases_in_rgb_variants():
    """A spectral scene in an RGB variant: its spectra reach Mitsuba as knots to reduce (`srgb_of`, with the role
    that picks the rule), the film records XYZ (per-channel moments), the XML carries <spectrum λ:v …> for
    Mitsuba's parser, and the expected image is the per-channel closed form of the reduced spectra in XYZ."""
    import xml.etree.ElementTree as ET
    import analytic_cases.spectral_sphere as ss

    d = tr("spectral_sphere")
    sh = d["shape_000"]
    assert d["sensor"]["film"]["pixel_format"] == "xyz"
    assert sh["bsdf"]["bsdf"]["reflectance"]["type"] == "srgb_of" and sh["bsdf"]["bsdf"]["reflectance"]["role"] == \
        "reflectance"
    assert sh["emitter"]["radiance"] == {"type": "srgb_of", "wavelengths": [360.0, 830.0], "values": [1.0, 1.0],
                                         "role": "emission"}
    root = ET.fromstring(mx.to_xml(d))
    spec = root.find("shape/bsdf/bsdf/spectrum")
    assert spec.get("name") == "reflectance" and spec.get("value").startswith("360.0:0.9, 550.0:0.9, 550.0001:0.1")
    assert tr("interior_sphere")["sensor"]["film"]["pixel_format"] == "rgb"   # grey scenes keep RGB
    c = tr("colorchecker_furnace")
    assert c["environment"]["radiance"]["role"] == "emission" and c["sensor"]["film"]["pixel_format"] == "xyz"
    nb = tr("narrowband_sphere")["shape_000"]
    assert nb["bsdf"]["bsdf"]["reflectance"] == {"type": "uniform", "value": 0.5}
    # expected: depth 0 is the reduced emission; depth k the geometric series per sRGB channel; then XYZ
    le, rho = np.array(MI_E_EMISSION), np.array((0.0,) + MI_STEP_REFLECTANCE[1:])
    for k in (0, 1, 5):
        e = mm.expected("spectral_sphere", {"max_depth": k, "width": 2, "height": 2})
        want = mm.MI_SRGB_TO_XYZ @ (le * sum(rho ** j for j in range(k + 1)))
        assert e.shape == (2, 2, 3) and np.allclose(e, want, rtol=1e-4, atol=0)
    inf = mm.expected("spectral_sphere", {"width": 1, "height": 1})[0, 0]
    assert np.allclose(inf, mm.MI_SRGB_TO_XYZ @ (le / (1 - rho)), rtol=1e-4)
    assert not np.allclose(inf, ss.expected(width=1, height=1)[0, 0], rtol=1e-2)   # not our spectral answer
    # the narrow line: L_c = L_e,c/(1 − ρ); the ColorChecker furnace: L_c[(1 − c) + c ρ_c], c = 1 inside
    from reference_renderer import spectra
    lb = mm.rgb_mode_reduction(spectra.line(550.0, 3.0, 1.0), "emission")
    assert np.allclose(mm.expected("narrowband_sphere", {"width": 1, "height": 1})[0, 0],
                       mm.MI_SRGB_TO_XYZ @ (lb / 0.5), rtol=1e-12)
    d65 = mm.rgb_mode_reduction(spectra.illuminant("D65"), "emission")
    p0 = mm.rgb_mode_reduction(spectra.colorchecker(0), "reflectance")
    cc = mm.expected("colorchecker_furnace", {})
    assert np.allclose(cc[4, 4], mm.MI_SRGB_TO_XYZ @ (d65 * p0), rtol=1e-12)
    assert mm.model_definition("spectral_sphere", {}).startswith("Mitsuba RGB-mode reduction of the spectra")
    assert mm.model_definition("spectral_sphere", {}, "scalar_spectral").startswith("the case's closed form")
    assert np.array_equal(mm.expected("spectral_sphere", {}, "scalar_spectral"), ss.expected())


def _mitsuba(variant="scalar_rgb"):
    pytest.importorskip("mitsuba", exc_type=ImportError)
    from fredholm import adapters

    ad = adapters.get(f"mitsuba:{variant}")
    ok, why = ad.available()
    if not ok:
        pytest.skip(why)
    import mitsuba as mi

    mi.set_variant(variant)
    return ad, mi


def test_rgb_mode_reduction_is_mitsubas():
    """Our float64 rule against Mitsuba's own spectrum_list_to_srgb (reflectance: D65, bounded; emission: neither)
    over the spectra the cases use, and against what Mitsuba's XML parser makes of a <spectrum> in RGB mode."""
    _, mi = _mitsuba()
    from reference_renderer import spectra

    sp = [spectra.constant(1.0), spectra.steps([550.0], [0.9, 0.1]), spectra.line(550.0, 3.0, 1.0),
          spectra.line(360.5, 1.0, 1.0), spectra.illuminant("D65"), spectra.illuminant("A")]
    sp += [spectra.colorchecker(i) for i in range(24)]
    for s in sp:
        for role in ("reflectance", "emission"):
            w, v = ms.knots(s)
            refl = role == "reflectance"
            m = np.array(mi.spectrum_list_to_srgb(w, v, refl, refl), np.float64)
            ours = mm._srgb_of(np.array(w), np.array(v), refl)
            assert np.all(np.abs(m - ours) <= 5e-5 * np.maximum(np.abs(m), 1e-2)), (s.source, role, m, ours)
    xml = mx.to_xml(tr("spectral_sphere"))
    sc = mi.load_string(xml)
    params = mi.traverse(sc.shapes()[0].bsdf())
    refl = np.array(params[next(k for k in params.keys() if k.endswith("reflectance.value"))], np.float64)
    assert np.allclose(refl, MI_STEP_REFLECTANCE, rtol=1e-6, atol=1e-7)


def test_mitsuba_renders_the_reduced_spectra():
    """At depth 0 the spectral sphere's pixel is Mitsuba's reduced emission: the render meets it per X, Y, Z
    (the emission reduction, and the XYZ film of an RGB variant)."""
    ad, _ = _mitsuba()
    p = {"max_depth": 0, "width": 4, "height": 4}
    r = ad.render_request(Request("spectral_sphere", p, spp=64, seed=3))
    e = ad.expected("spectral_sphere", p)
    assert r.moments.mean.shape == e.shape
    assert np.allclose(r.moments.mean, e, rtol=2e-4, atol=0), (r.moments.mean[0, 0], e[0, 0])


# The rough dielectric disk of bsdf_furnace (4 probes a side: μ_j = 0.02 … 1 above, −μ_j below).
ROUGH_DISK = {"bsdf": "rough_dielectric", "geometry": "disk", "albedo": 1.0, "alpha": 0.3, "eta": 1.5, "probes": 4}


def _separable(alpha):
    from brdfs import microfacet as mf

    return lambda w, v: mf.G1(mf.GGX, alpha, w) * mf.G1(mf.GGX, alpha, v)


def _rough_disk_plants():
    """Wrong definitions of the row, (name, expected image): fredholm's own (height-correlated G₂), and Mitsuba's
    lobes with the refracted lobe's radiance scaling dropped (its importance mode: the power albedo) or flipped
    (e² for 1/e²: from a = R + T/e² and the power albedo P = R + T, T = (P − a)/(1 − 1/e²), flipped = R + T e²)."""
    from brdfs import rough_dielectric as rd

    mod = analytic_cases.get("bsdf_furnace")
    mus = [s * x for s in (1.0, -1.0) for x in mod.module.mus(mod.params(**ROUGH_DISK))]
    a = np.array([mm.roughdielectric_albedo(0.3, 1.5, mu) for mu in mus])
    P = np.array([float(np.ravel(rd.power_albedo(1.0, [0.3, 1.5], mu, masking=_separable(0.3)))[0]) for mu in mus])
    e2 = np.array([1.5 ** 2 if mu > 0 else 1.5 ** -2 for mu in mus])
    T = (P - a) / (1 - 1 / e2)
    img = lambda v: np.repeat(np.asarray(v)[None, :, None], 3, axis=2)  # noqa: E731
    return {"fredholm's G2": mod.expected(**ROUGH_DISK), "no radiance scaling": img(P),
            "scaling flipped": img(a - T / e2 + T * e2)}


def test_rough_dielectric_becomes_roughdielectric():
    """The disk's rough dielectric becomes Mitsuba's roughdielectric (GGX, α, int_ior η over ext_ior 1, visible
    normals; a tint on both lobes); η = 1 (the pass-through) is refused, Mitsuba refuses int_ior = ext_ior. The
    expected image is Mitsuba's definition (separable G): equal to ours at normal incidence from above (G₁(ω_o) =
    1 there makes G₁G₁ = G₂), 15 % below it at the grazing probe above and 10 % below, and far from the planted
    definitions the renders are judged against."""
    import xml.etree.ElementTree as ET

    d = tr("bsdf_furnace", **ROUGH_DISK)
    assert d["shape_000"]["type"] == "disk"
    assert d["shape_000"]["bsdf"] == {"type": "roughdielectric", "distribution": "ggx", "alpha": 0.3,
                                      "int_ior": 1.5, "ext_ior": 1.0, "sample_visible": True}
    tinted = tr("bsdf_furnace", **dict(ROUGH_DISK, albedo=0.5))["shape_000"]["bsdf"]
    assert tinted["specular_reflectance"] == tinted["specular_transmittance"] == {"type": "rgb", "value": [0.5] * 3}
    root = ET.fromstring(mx.to_xml(d))
    assert root.find("shape/bsdf").get("type") == "roughdielectric"
    with pytest.raises(ms.NotTranslatable, match="int_ior = ext_ior"):
        tr("bsdf_furnace", bsdf="rough_dielectric", eta=1.0, albedo=1.0)
    assert "separable Smith G" in mm.model_definition("bsdf_furnace", ROUGH_DISK)
    e = mm.expected("bsdf_furnace", ROUGH_DISK)[0, :, 1]
    ours = analytic_cases.get("bsdf_furnace").expected(**ROUGH_DISK)[0, :, 1]
    assert abs(e[3] - ours[3]) < 1e-12
    assert -0.16 < e[0] / ours[0] - 1 < -0.15 and -0.11 < e[4] / ours[4] - 1 < -0.10
    assert np.all(e <= ours + 1e-12)   # G₁G₁ = 1/((1 + Λ)(1 + Λ_o)) ≤ 1/(1 + Λ + Λ_o)
    assert np.allclose(mm.expected("bsdf_furnace", dict(ROUGH_DISK, albedo=0.5)), 0.5 * mm.expected(
        "bsdf_furnace", ROUGH_DISK), rtol=1e-15)
    for name, bad in _rough_disk_plants().items():
        assert np.max(np.abs(bad[0, :, 1] / e - 1)) > 0.09, name


def test_roughdielectric_eval_is_the_definition():
    """Mitsuba 3.9.1's own roughdielectric eval (scalar_rgb, radiance mode; wi the viewer, wo the light, the value
    f |cos θ_o|) on 4000 random direction pairs, against the readings of roughdielectric.cpp: separable G with the
    1/e² radiance scaling of the refracted lobe fits within 1e-4 on the pairs float32 conditions well
    (rough_dielectric.well_conditioned; measured 6.5e-5); fredholm's height-correlated G₂, and the scaling
    dropped or flipped, miss by more than 10 %. Both give the same support (zero on the same pairs)."""
    from brdfs import microfacet as mf, rough_dielectric as rd

    _, mi = _mitsuba()
    a, eta = 0.3, 1.5
    b = mi.load_dict(mx.to_mitsuba({"b": tr("bsdf_furnace", **ROUGH_DISK)["shape_000"]["bsdf"]})["b"])
    ctx = mi.BSDFContext()
    rng = np.random.default_rng(1)
    V, L = (x / np.linalg.norm(x, axis=1, keepdims=True) for x in rng.normal(size=(2, 4000, 3)))
    got = []
    for v, l in zip(V, L):
        si = mi.SurfaceInteraction3f()
        si.wi, si.sh_frame = mi.Vector3f(*v), mi.Frame3f(mi.Vector3f(0, 0, 1))
        got.append(float(b.eval(ctx, si, mi.Vector3f(*l))[0]))
    got = np.array(got)
    ours = rd.eval([1.0], [a, eta], L, V)[:, 0] * np.abs(L[:, 2])   # ours: ω_i the light, ω_o the viewer
    sep = ours * _separable(a)(L, V) / mf.G2(mf.GGX, a, L, V)
    e2 = np.where(L[:, 2] * V[:, 2] < 0, np.where(V[:, 2] > 0, eta, 1 / eta) ** 2, 1.0)
    wc = rd.well_conditioned([a, eta], L, V) & (sep > 0)
    assert np.array_equal(got > 0, sep > 0)
    rel = lambda c: np.max(np.abs(got[wc] - c[wc]) / c[wc])  # noqa: E731
    assert rel(sep) < 1e-4
    for bad in (ours, sep * e2, sep * e2 * e2):
        assert rel(bad) > 0.1


def test_mitsuba_renders_the_rough_dielectric_disk():
    """scalar_rgb, 16384 spp per probe (0.1–0.4 s): no bias detected against Mitsuba's definition (seed 2;
    measured z over seeds 1–4 in reports/renderers/evidence.md); the same render judged against each planted definition
    (fredholm's G₂; the radiance scaling dropped or flipped) is biased."""
    from fredholm.gate import Check, judge

    ad, _ = _mitsuba()
    r = ad.render_request(Request("bsdf_furnace", ROUGH_DISK, spp=16384, seed=2))
    chk = Check("t", "bsdf_furnace", ROUGH_DISK, "f32", 16384)
    res = judge(chk, r.moments, 1e-3, 1.0, expected=ad.expected("bsdf_furnace", ROUGH_DISK))
    assert res.verdict == "no bias detected", res.as_dict()
    for name, bad in _rough_disk_plants().items():
        assert judge(chk, r.moments, 1e-3, 1.0, expected=bad).verdict == "biased", name


def _no_temporary_files(monkeypatch, path):
    """Temporary files go to `path` (tempfile's directory and TMPDIR, for child processes too)."""
    import tempfile

    monkeypatch.setattr(tempfile, "tempdir", str(path))
    monkeypatch.setenv("TMPDIR", str(path))


def test_translation_leaves_no_temporary_directory(tmp_path, monkeypatch):
    """why_not and the adapter's translate (what `coverage` runs over every case) write no file; `translated`
    writes a mesh scene's PLY files into a temporary directory that is gone after the block, after an exception
    in it too."""
    from pathlib import Path

    from fredholm import adapters

    _no_temporary_files(monkeypatch, tmp_path)
    for case in ("mesh_furnace", "generalized_furnace", "bsdf_furnace", "moving_box"):
        ms.why_not(analytic_cases.get(case).scene())
    adapters.get("mitsuba:scalar_rgb").translate("mesh_furnace", {})
    assert list(tmp_path.iterdir()) == []
    scene = analytic_cases.get("mesh_furnace").scene()
    with ms.translated(scene) as (desc, base):
        ply = [v["filename"] for v in desc.values() if isinstance(v, dict) and v.get("type") == "ply"]
        assert ply and all((Path(base) / f).is_file() for f in ply) and Path(base).parent == tmp_path
    assert list(tmp_path.iterdir()) == []
    with pytest.raises(RuntimeError, match="planted"):
        with ms.translated(scene):
            raise RuntimeError("planted: a load that fails")
    assert list(tmp_path.iterdir()) == []


def test_a_render_leaves_no_temporary_directory(tmp_path, monkeypatch):
    """A render of a mesh scene removes its meshes' directory, when it succeeds and when Mitsuba fails (planted
    failures of the load and of the render)."""
    ad, mi = _mitsuba()
    _no_temporary_files(monkeypatch, tmp_path)
    p = {"width": 4}
    assert ad.render_request(Request("mesh_furnace", p, spp=4, seed=1)).moments.mean.shape == (4, 4, 3)
    assert list(tmp_path.glob("fredholm-*")) == []

    def boom(*a, **k):
        raise RuntimeError("planted")

    for name in ("load_dict", "render"):
        with monkeypatch.context() as m:
            m.setattr(mi, name, boom)
            with pytest.raises(RuntimeError, match="planted"):
                ad.render_request(Request("mesh_furnace", p, spp=4, seed=1))
        assert list(tmp_path.glob("fredholm-*")) == [], name


def test_irradiance_probe_variance_is_calibrated():
    """The irradiance probe's reported variance against the spread of independent renders (form_factors, 16
    renders of 64 samples, seeds 1-16): the ratio of the between-render variance of the probe's mean to its
    mean reported variance of the mean is 1 up to χ²₁₅/15 (within [0.25, 2.5] with probability > 0.998). The
    irradiancemeter weights its rays by π and the moment AOVs are of the unweighted radiance: a variance
    without the π² (a planted factor) puts the ratio near 10."""
    ad, _ = _mitsuba()
    renders = [ad.render_request(Request("form_factors", {}, spp=64, seed=seed)) for seed in range(1, 17)]
    means = np.array([r.moments.mean[0, 1, 1] for r in renders])
    reported = np.array([r.moments.variance_of_mean[0, 1, 1] for r in renders])
    ratio = means.var(ddof=1) / reported.mean()
    assert 0.25 < ratio < 2.5, ratio
    assert not 0.25 < means.var(ddof=1) / (reported.mean() / np.pi ** 2) < 2.5


@pytest.mark.parametrize("scale", [1e-4, 1.0, 1e4])
def test_clip_planes_are_sent(scale):
    """The camera's near_clip and far_clip bracket the scene (scene_export.clip_planes; Mitsuba's defaults, 0.01
    and 10⁴, would cut generalized_furnace at scale 1e-4 and 1e4), in the description and its XML."""
    from fredholm.adapters import scene_export as se

    scene = analytic_cases.get("generalized_furnace").scene(scale=scale, width=4)
    d = ms.translate(scene, 4)
    want = se.clip_planes(se.scene_box(scene), se.scene_size(scene), scene.sensor.position)
    assert (d["sensor"]["near_clip"], d["sensor"]["far_clip"]) == want
    xml = mx.to_xml(d)
    assert f'name="near_clip" value="{want[0]!r}"' in xml or f'name="near_clip" value="{want[0]}"' in xml, xml[:800]
    o = ms.translate(analytic_cases.get("convex_furnace").scene(width=4), 4)["sensor"]
    assert o["type"] == "orthographic" and 0 < o["near_clip"] < o["far_clip"]
