"""The Cycles adapter's renders, where the Cycles environment of `make cycles` exists (skipped with one line
elsewhere): directly seen emission, the depth mapping, image orientation, motion blur, the probe furnaces of
every BSDF row each with its planted definitions, replicas, and the point light's power convention."""

import json
import subprocess

import numpy as np
import pytest

from fredholm import adapters
from fredholm.adapters import cycles as cy
from fredholm.adapters import scene_export as se
from fredholm.gate import Check, judge

from cycles_common import _fresnel_dielectric, _point_lit_rectangle   # tests/ is on sys.path


# ---------------------------------------------------------------------------------------------------------------
# Renders (the Cycles environment)

def _cycles():
    ad = adapters.get("cycles")
    ok, why = ad.available()
    if not ok:
        pytest.skip(f"Cycles not available: {why}")
    return ad


def _verdict(ad, case, params, spp, seed, expected=None):
    r = adapters.render(ad, adapters.Request(case, params, spp=spp, seed=seed))
    e = ad.expected(case, params) if expected is None else expected
    res = judge(Check("t", case, params, "f32", spp), r.moments, 1e-3, r.render_seconds, per_pixel=False,
                expected=e)
    return res, r


def test_emission_one_seen_directly_is_exactly_one():
    ad = _cycles()
    r = adapters.render(ad, adapters.Request("interior_sphere", {"rho": 0.0, "width": 8, "height": 8}, spp=4,
                                             seed=3))
    assert np.array_equal(r.moments.mean, np.ones((8, 8, 3)))
    assert r.info["settings"]["cycles.sample_clamp_indirect"] == 0.0


def test_truncated_depth_lands_on_its_closed_form_and_an_off_by_one_is_found():
    """ρ = 0.9, max_depth 3: Cycles at 2 bounces lands on L_e(1 − ρ⁴)/(1 − ρ) = 3.439; the same render judged
    against depth 4 (4.0951, an off-by-one in the depth mapping) is rejected."""
    import analytic_cases

    ad = _cycles()
    p = {"rho": 0.9, "max_depth": 3, "width": 16, "height": 16}
    res, r = _verdict(ad, "interior_sphere", p, 64, 11)
    assert res.verdict == "no bias detected", res.as_dict()
    wrong = analytic_cases.get("interior_sphere").expected(**dict(p, max_depth=4))
    bad = judge(Check("t", "interior_sphere", p, "f32", 64), r.moments, 1e-3, 1.0, per_pixel=False, expected=wrong)
    assert bad.verdict == "biased"


def test_orthographic_image_orientation():
    """mesh_furnace's image is not symmetric. Without per-pixel variances the whole-image test sees only the
    mean, which a flip keeps, so the orientation is checked on the residuals: their RMS against the expected
    image is the noise (measured 0.0015 at 64 spp), against its flips and transpose the image's own structure
    (0.09)."""
    ad = _cycles()
    res, r = _verdict(ad, "mesh_furnace", {}, 64, 5)
    assert res.verdict == "no bias detected", res.as_dict()
    e = ad.expected("mesh_furnace", {})
    m = r.moments.mean
    rms = lambda x: float(np.sqrt(np.mean((m - x) ** 2)))  # noqa: E731
    for wrong in (e[::-1], e[:, ::-1], e.transpose(1, 0, 2)):
        assert rms(e) < 0.2 * rms(wrong)


def test_motion_blur_is_the_time_averaged_coverage():
    """moving_box: the whole image on its closed form, and the blur's profile per pixel: the residuals' RMS
    against the blurred image is the noise (measured 0.022 at 64 spp), against the still image at the shutter's
    opening the blur itself (0.3)."""
    import analytic_cases

    ad = _cycles()
    res, r = _verdict(ad, "moving_box", {}, 64, 7)
    assert res.verdict == "no bias detected", res.as_dict()
    m = r.moments.mean
    still = analytic_cases.get("moving_box").expected(t1=0.0)
    rms = lambda x: float(np.sqrt(np.mean((m - x) ** 2)))  # noqa: E731
    assert rms(ad.expected("moving_box", {})) < 0.2 * rms(still)


def test_probe_furnace_lambert_and_a_planted_expected_value():
    """bsdf_furnace with Lambert through the probe cameras: 16 × 4 spp lands on the tessellation's expected
    value; judged against the case's own closed form (ρ at the grazing probe, which the mesh sent does not
    reach: the sphere's value, not the icosphere's) the same render is biased."""
    from fredholm import replicas

    ad = _cycles()
    p = {"bsdf": "lambert"}
    r = replicas.render(ad, adapters.Request("bsdf_furnace", p, spp=64, seed=4), ad.replicas)
    chk = Check("t", "bsdf_furnace", p, "f32", 64)
    ok = judge(chk, r.moments, 1e-3, 1.0, dof=r.dof, expected=ad.expected("bsdf_furnace", p))
    assert ok.verdict == "no bias detected", ok.as_dict()
    import analytic_cases

    bad = judge(chk, r.moments, 1e-3, 1.0, dof=r.dof, expected=analytic_cases.get("bsdf_furnace").expected(**p))
    assert bad.verdict == "biased", bad.as_dict()


def test_first_sample_of_every_pixel_sits_at_its_centre():
    """Cycles' finding behind the grazing probe's excess (docs/renderers.md): the first sample of every pixel is
    taken at the pixel's centre at every seed (Blender 5.0, kernel/integrator/init_from_camera.h: the filter's
    random pair is (0.5, 0.5) at sample 0), so an N-sample render's pixel expects (f(centre) + (N − 1) box)/N, not
    the box mean. A black icosphere in the white furnace reads 0 or 1 per sample: at 1 spp the grazing probe
    reads exactly the fraction of its 16 pixel centres beside the mesh (0.75), at every seed, where the box mean
    of its footprint is 0.7002; a jittered first sample would spread over seeds around 0.7002."""
    ad = _cycles()
    p = {"bsdf": "lambert", "albedo": 0.0, "probes": 4}
    ex = ad.export("bsdf_furnace", p)
    view = cy.probe_views(ex)[0]
    sh = ex.shapes[0]
    rel = sh.triangles - view.origin
    tri = np.stack([rel @ view.right, rel @ view.up], axis=-1)[sh.face_normals @ view.forward < 0]
    a = view.width / cy.PROBE_PIXELS
    centres = np.array([[-view.width / 2 + (i + 0.5) * a, -view.width / 2 + (j + 0.5) * a]
                        for i in range(cy.PROBE_PIXELS) for j in range(cy.PROBE_PIXELS)])

    def inside(t):   # the centres inside one projected triangle (same side of its three edges)
        e = [t[(k + 1) % 3] - t[k] for k in range(3)]
        s = [e[k][0] * (centres[:, 1] - t[k][1]) - e[k][1] * (centres[:, 0] - t[k][0]) for k in range(3)]
        return np.all(np.array(s) > 0, axis=0) | np.all(np.array(s) < 0, axis=0)

    covered = np.any([inside(t) for t in tri], axis=0).mean()
    assert covered == 0.25 and abs((1 - view.covered) - 0.7002) < 1e-4
    rs = ad.render_replicas(adapters.Request("bsdf_furnace", p, spp=1, seed=1), 1, [1, 2, 3])
    assert [float(r.moments.mean[0, 0, 0]) for r in rs] == [1 - covered] * 3


def test_probe_furnace_ggx_metallic_and_planted_roughness_and_fresnel(monkeypatch):
    """bsdf_furnace's default row (GGX conductor) through Cycles' Metallic BSDF, 16 × 32 spp: no bias detected
    against Blender's definition; the same render judged against a wrong roughness mapping (α = Roughness, not
    Roughness²) or against Cycles' pre-4.2 approximate conductor Fresnel ((n² + k²)cos² − 2n cos + 1)/(…), which
    differs from the exact one by 30–40 % in a(μ) at n = 1.5, is biased: the render itself says which definition
    bpy 5.0.1 has. (At 4 spp per replica the same row reads +1.8 %, z ≈ 5.6: reports/renderers/evidence.md.)"""
    from fredholm import replicas
    from fredholm.adapters import cycles_models as cm
    from brdfs import microfacet as mf

    ad = _cycles()
    p = {}
    r = replicas.render(ad, adapters.Request("bsdf_furnace", p, spp=512, seed=2), ad.replicas)
    chk = Check("t", "bsdf_furnace", p, "f32", 512)

    def verdict():
        cm._conductor_albedo.cache_clear()
        return judge(chk, r.moments, 1e-3, 1.0, dof=r.dof, expected=ad.expected("bsdf_furnace", p)).verdict

    assert verdict() == "no bias detected"
    albedo = cm.albedo
    with monkeypatch.context() as m:
        m.setattr(cm, "albedo", lambda node, mu: albedo(node, mu, alpha_of=lambda x: x))
        assert verdict() == "biased"

    def approximate(c, n, k):
        c = np.clip(c, 0, 1)
        t = (n * n + k * k) * c * c
        return ((t - 2 * n * c + 1) / (t + 2 * n * c + 1)
                + (n * n + k * k - 2 * n * c + c * c) / (n * n + k * k + 2 * n * c + c * c)) / 2

    with monkeypatch.context() as m:
        m.setattr(mf, "fresnel_conductor", approximate)
        assert verdict() == "biased"
    assert verdict() == "no bias detected"


@pytest.mark.slow
def test_replicas_give_per_pixel_tests_that_find_a_depth_off_by_one_and_a_half_percent_scale():
    """16 replicas of 64 spp (1024 in all) of the interior sphere at ρ = 0.9, max_depth 3, 32 × 32: the row passes
    with per-pixel tests (16 tiles of 64 pixels, Student t with Welch–Satterthwaite dof) and a calibrated
    variance; the same render judged against depth 4 (an off-by-one in the depth mapping) or against the closed
    form × 1.005 (a planted 0.5 % scale) is biased in the whole image and fails per-pixel tests."""
    import analytic_cases
    from fredholm import replicas

    ad = _cycles()
    p = {"rho": 0.9, "max_depth": 3, "width": 32, "height": 32}
    r = replicas.render(ad, adapters.Request("interior_sphere", p, spp=1024, seed=21), ad.replicas)
    assert r.has_variance and r.info["replicas"]["R"] == 16 and np.all(r.dof == 15)
    chk = Check("t", "interior_sphere", p, "f32", 1024)
    e = ad.expected("interior_sphere", p)
    ok = judge(chk, r.moments, 1e-3, 1.0, dof=r.dof, expected=e)
    assert ok.verdict == "no bias detected" and ok.pixel_tests == 16 and ok.pixel_failures == 0, ok.as_dict()
    assert abs(ok.calibration["z"]) < 3.29, ok.calibration   # the two-sided 1e-3 quantile
    deeper = analytic_cases.get("interior_sphere").expected(**dict(p, max_depth=4))
    for wrong in (deeper, 1.005 * e):
        bad = judge(chk, r.moments, 1e-3, 1.0, dof=r.dof, expected=wrong)
        assert bad.verdict == "biased" and bad.pixel_failures > 0, bad.as_dict()


def test_probe_furnace_oren_nayar_and_the_multiscatter_reading(monkeypatch):
    """bsdf_furnace with Oren–Nayar σ = 1, ρ = 0.8 through Cycles' Diffuse BSDF, 16 × 32 spp on 8 probes: no bias
    detected against Blender's closed form with the multiple-scattering lobe carrying c³ (c² in the lobe times
    the closure weight c: the source read literally); the same render judged against the lobe with c² (EON's
    own ρ_ms, 1–4 % lower) or against fredholm's Oren–Nayar without the lobe is biased (measured z = −1.1 and
    −44 at seed 2; seeds 1 and 3: −1.4 / −39, +1.0 / −32)."""
    from fredholm import replicas
    from fredholm.adapters import cycles_models as cm
    import analytic_cases

    ad = _cycles()
    p = {"bsdf": "oren_nayar", "roughness": 1.0, "probes": 8}
    r = replicas.render(ad, adapters.Request("bsdf_furnace", p, spp=512, seed=2), ad.replicas)
    chk = Check("t", "bsdf_furnace", p, "f32", 512)

    def verdict(e=None):
        e = ad.expected("bsdf_furnace", p) if e is None else e
        return judge(chk, r.moments, 1e-3, 1.0, dof=r.dof, expected=e).verdict

    assert verdict() == "no bias detected"
    with monkeypatch.context() as m:
        m.setattr(cm, "OREN_NAYAR_MS_POWER", 2)
        assert verdict() == "biased"
    assert verdict(analytic_cases.get("bsdf_furnace").expected(**p)) == "biased"
    assert verdict() == "no bias detected"


def test_probe_furnace_sharp_glass_is_invisible_and_a_planted_definition():
    """bsdf_furnace with the smooth dielectric (η = 1.5) through Cycles' Glass BSDF, 16 × 32 spp on 8 probes: no
    bias detected against L_env (measured z = −0.77 at seed 2: every probe but the grazing one reads exactly 1,
    each path's weight being 1); judged against each facet's Fresnel reflectance alone (the refraction lost) or
    against L_env × 0.995 (z = +317) the same render is biased."""
    from fredholm import replicas

    ad = _cycles()
    p = {"bsdf": "dielectric", "albedo": 1.0, "probes": 8}
    r = replicas.render(ad, adapters.Request("bsdf_furnace", p, spp=512, seed=2), ad.replicas)
    chk = Check("t", "bsdf_furnace", p, "f32", 512)
    e = ad.expected("bsdf_furnace", p)
    verdict = lambda x: judge(chk, r.moments, 1e-3, 1.0, dof=r.dof, expected=x).verdict  # noqa: E731
    assert verdict(e) == "no bias detected"
    ex = ad.export("bsdf_furnace", p)
    reflected = se.probe_expected("bsdf_furnace", ex, lambda name, mu: _fresnel_dielectric(mu, 1.5) * np.ones(3),
                                  "Cycles")
    assert verdict(reflected) == "biased" and verdict(0.995 * e) == "biased"


def test_probe_furnace_rough_glass_and_planted_definitions(monkeypatch):
    """The disk of rough glass (α = 0.3, η = 1.5, tint 1) through Cycles' Glass BSDF GGX, 16 × 32 spp on 4 probes
    each side: no bias detected against Blender's definition (measured z = −1.3 at seed 2); the same render judged
    against fredholm's rough dielectric (its radiance albedo, with the 1/e² scaling) or against α = Roughness is
    biased."""
    from fredholm import replicas
    from fredholm.adapters import cycles_models as cm
    import analytic_cases

    ad = _cycles()
    p = {"bsdf": "rough_dielectric", "geometry": "disk", "albedo": 1.0, "probes": 4}
    r = replicas.render(ad, adapters.Request("bsdf_furnace", p, spp=512, seed=2), ad.replicas)
    chk = Check("t", "bsdf_furnace", p, "f32", 512)

    def verdict(e=None):
        cm._glass_albedo.cache_clear()
        e = ad.expected("bsdf_furnace", p) if e is None else e
        return judge(chk, r.moments, 1e-3, 1.0, dof=r.dof, expected=e).verdict

    assert verdict() == "no bias detected"
    assert verdict(analytic_cases.get("bsdf_furnace").expected(**p)) == "biased"
    albedo = cm.albedo
    with monkeypatch.context() as m:
        m.setattr(cm, "albedo", lambda node, mu: albedo(node, mu, alpha_of=lambda x: x))
        assert verdict() == "biased"
    assert verdict() == "no bias detected"


def test_probe_furnace_beckmann_metallic_and_planted_definitions(monkeypatch):
    """bsdf_furnace's Beckmann conductor (α = 0.3, n = 1.5, tint 0.8) through Cycles' Metallic BSDF Beckmann, 16 × 32
    spp on 8 probes: no bias detected against Blender's definition (measured z = 2.60, 1.66, 2.67, 1.86 at seeds
    2, 1, 3, 4: the grazing probe, whose footprint crosses the silhouette, reads 0.1–0.2 % high in every row of
    this furnace, Lambert's included); against α = Roughness or the GGX distribution it is biased (z = 263, 237).
    Our exact-Λ Beckmann and the sampler's reading (visible normals of the exact Λ weighted with the fitted one)
    differ from the definition by ≤ 0.2 % and only at grazing: this row cannot tell them apart (z = 3.00 and 2.75
    at seed 2)."""
    from fredholm import replicas
    from fredholm.adapters import cycles_models as cm

    ad = _cycles()
    p = {"distribution": 1, "probes": 8}
    r = replicas.render(ad, adapters.Request("bsdf_furnace", p, spp=512, seed=2), ad.replicas)
    chk = Check("t", "bsdf_furnace", p, "f32", 512)

    def verdict():
        cm._beckmann_albedo.cache_clear()
        return judge(chk, r.moments, 1e-3, 1.0, dof=r.dof, expected=ad.expected("bsdf_furnace", p)).verdict

    assert verdict() == "no bias detected"
    albedo = cm.albedo
    for planted in (lambda node, mu: albedo(node, mu, alpha_of=lambda x: x),
                    lambda node, mu: albedo(dict(node, distribution="GGX"), mu)):
        with monkeypatch.context() as m:
            m.setattr(cm, "albedo", planted)
            assert verdict() == "biased"
    assert verdict() == "no bias detected"


def test_probe_furnace_multiscatter_ggx_and_planted_definitions(monkeypatch):
    """bsdf_furnace's compensated conductor at n = k = 0 (α = 0.3, tint 0.8) through Cycles' Glossy BSDF,
    Multiscatter GGX, 16 × 32 spp on 8 probes: no bias detected against Blender's albedo scaling with its table
    computed here (measured z = −0.005, −0.79, +0.60, +0.22 at seeds 2, 1, 3, 4); without the compensation it is
    biased (z = +257). Our exact E in place of the table (fredholm's Kulla–Conty albedo) differs by ≤ 0.12 % per
    probe with cancelling signs: this row does not tell it apart (z = −0.18; reports/renderers/evidence.md)."""
    from fredholm import replicas
    from fredholm.adapters import cycles_models as cm

    ad = _cycles()
    p = {"bsdf": "compensated_conductor", "eta": 0.0, "k": 0.0, "probes": 8}
    r = replicas.render(ad, adapters.Request("bsdf_furnace", p, spp=512, seed=2), ad.replicas)
    chk = Check("t", "bsdf_furnace", p, "f32", 512)

    def verdict():
        return judge(chk, r.moments, 1e-3, 1.0, dof=r.dof, expected=ad.expected("bsdf_furnace", p)).verdict

    assert verdict() == "no bias detected"
    with monkeypatch.context() as m:
        m.setattr(cm, "albedo", lambda node, mu: np.asarray(node["color"]) * cm._conductor_albedo(
            node["roughness"] ** 2, 0.0, 0.0, float(mu)))
        assert verdict() == "biased"
    assert verdict() == "no bias detected"


def test_probe_furnace_mirror_and_planted_fresnel():
    """bsdf_furnace's mirror (tint 0.8, n = 1.5) through the singular Metallic BSDF, 16 × 32 spp: no bias detected
    against tint · F(μ) (measured z = 2.2 at seed 2; every probe but the grazing one is exact to float32); the
    Glossy BSDF's reading F ≡ 1, Cycles' pre-4.2 approximate conductor Fresnel, or the definition × 0.99 are
    biased."""
    from fredholm import replicas

    ad = _cycles()
    p = {"bsdf": "mirror", "probes": 8}
    r = replicas.render(ad, adapters.Request("bsdf_furnace", p, spp=512, seed=2), ad.replicas)
    chk = Check("t", "bsdf_furnace", p, "f32", 512)
    e = ad.expected("bsdf_furnace", p)
    verdict = lambda x: judge(chk, r.moments, 1e-3, 1.0, dof=r.dof, expected=x).verdict  # noqa: E731
    assert verdict(e) == "no bias detected"
    ex = ad.export("bsdf_furnace", p)

    def approximate(c, n=1.5):
        t = n * n * c * c
        return ((t - 2 * n * c + 1) / (t + 2 * n * c + 1) + (n * n - 2 * n * c + c * c) / (n * n + 2 * n * c + c * c)) / 2

    for a in (lambda name, mu: 0.8 * np.ones(3), lambda name, mu: 0.8 * approximate(mu) * np.ones(3)):
        assert verdict(se.probe_expected("bsdf_furnace", ex, a, "Cycles")) == "biased"
    assert verdict(0.99 * e) == "biased"


def test_point_light_power_convention(tmp_path):
    """The point-lit square (fredholm's point source I = 2 sent as Power 4πI, radius 0, soft falloff off, normalize
    on, all read back) at depth 1, 64 spp: the image mean lands on the closed form (measured ratio 1.0002 at 256
    spp), far from Power = πI's reading (normalize off: 4× brighter) or from Power = I (4π× darker)."""
    _cycles()
    sc, e = _point_lit_rectangle()
    ex = se.export(sc, motion=True)
    path = cy.write_job(cy.translate_export(ex, {"threads": 2}), ex, tmp_path, 64, [3])
    p = subprocess.run([adapters.get("cycles").python(), str(cy.JOB_SCRIPT), str(path)], capture_output=True,
                       text=True)
    line = next(x for x in p.stdout.splitlines() if x.startswith('{"fredholm_cycles"'))
    got = json.loads(line)["fredholm_cycles"]["settings"]
    assert got["point_000.use_soft_falloff"] is False and got["point_000.shadow_soft_size"] == 0.0
    assert got["point_000.normalize"] is True
    img = cy.read_rgb(tmp_path / "render_000.exr")
    assert np.allclose(img[..., 0], img[..., 1]) and np.allclose(img[..., 0], img[..., 2])
    ratio = img[..., 0] / e
    assert abs(ratio.mean() - 1) < 3e-3 and np.all(np.abs(ratio - 1) < 0.03), (ratio.mean(), ratio.min(), ratio.max())


def _furnace(ad, p, seed=2):
    from fredholm import replicas

    r = replicas.render(ad, adapters.Request("bsdf_furnace", p, spp=512, seed=seed), ad.replicas)
    chk = Check("t", "bsdf_furnace", p, "f32", 512)
    return lambda e: judge(chk, r.moments, 1e-3, 1.0, dof=r.dof, expected=e).verdict


def test_probe_furnace_glossy_conductor_and_planted_definitions(monkeypatch):
    """bsdf_furnace's conductor row as the Glossy BSDF (cycles:conductor_node=glossy), 16 × 32 spp on 8 probes:
    no bias detected against Blender's Glossy definition (F ≡ 1; measured z = +0.05 for GGX, −0.31 for Beckmann
    at seed 2); the same render judged against the Metallic BSDF's definition (the row's n = 1.5 Fresnel), or
    against α = Roughness, or (Beckmann) against the GGX distribution, is biased."""
    from fredholm.adapters import cycles_models as cm

    base = _cycles()
    ad = adapters.get("cycles:conductor_node=glossy")
    albedo = cm.albedo
    for p in ({"probes": 8}, {"distribution": 1, "probes": 8}):
        verdict = _furnace(ad, p)
        e = ad.expected("bsdf_furnace", p)
        assert verdict(e) == "no bias detected"
        assert verdict(base.expected("bsdf_furnace", p)) == "biased"
        planted = [lambda node, mu: albedo(node, mu, alpha_of=lambda x: x)]
        if p.get("distribution"):
            planted.append(lambda node, mu: albedo(dict(node, distribution="GGX"), mu))
        for wrong in planted:
            with monkeypatch.context() as m:
                m.setattr(cm, "albedo", wrong)
                assert verdict(ad.expected("bsdf_furnace", p)) == "biased"
        assert verdict(ad.expected("bsdf_furnace", p)) == "no bias detected"


def test_probe_furnace_glossy_mirror_and_the_metallic_reading():
    """The mirror row as the Glossy BSDF at Roughness 0, 16 × 32 spp: no bias detected against the colour
    (measured z = +1.79 at seed 2: every probe but the grazing one reads 0.8 to float32); judged against the
    Metallic reading tint · F(μ) or against 0.99 × the colour it is biased."""
    _cycles()
    ad = adapters.get("cycles:conductor_node=glossy")
    p = {"bsdf": "mirror", "probes": 8}
    verdict = _furnace(ad, p)
    e = ad.expected("bsdf_furnace", p)
    assert verdict(e) == "no bias detected"
    assert verdict(adapters.get("cycles").expected("bsdf_furnace", p)) == "biased"
    assert verdict(0.99 * e) == "biased"


def test_probe_furnace_fresnel_mix_glass_is_invisible_and_a_refraction_with_fresnel_is_not():
    """The smooth dielectric as Mix(Fresnel; Refraction, Glossy) (cycles:glass_node=mix), 16 × 32 spp on 8 probes:
    no bias detected against L_env (measured z = −2.03, −0.77, −1.29, −0.77 at seeds 2, 1, 3, 4; the Glass BSDF
    row −0.77, −0.77, 0.00, −0.77: only the grazing probe varies). A furnace reads R + T at each event, not F
    itself (any factor in [0, 1] mixes to 1 where the light refracts, and a sphere's internal angle never
    reaches total internal reflection), so what this row tests is that the two closures add to a lossless
    interface: the reading where the Refraction BSDF carries its own 1 − F (then (1 − F)² + F per crossing, the
    sphere reading F + (1 − F)³ per facet, approximately for the facets) and L_env × 0.995 are biased."""
    _cycles()
    ad = adapters.get("cycles:glass_node=mix")
    p = {"bsdf": "dielectric", "albedo": 1.0, "probes": 8}
    verdict = _furnace(ad, p)
    e = ad.expected("bsdf_furnace", p)
    assert verdict(e) == "no bias detected"
    ex = ad.export("bsdf_furnace", p)

    def double_fresnel(name, mu):
        F = _fresnel_dielectric(mu, 1.5)
        return (F + (1 - F) ** 3) * np.ones(3)

    assert verdict(se.probe_expected("bsdf_furnace", ex, double_fresnel, "Cycles")) == "biased"
    assert verdict(0.995 * e) == "biased"


def test_probe_furnace_refraction_bsdf_and_planted_definitions(monkeypatch):
    """The rough dielectric disk as the Refraction BSDF alone (cycles:glass_node=refraction), 16 × 32 spp on 4
    probes each side: no bias detected against Blender's definition (measured z = −0.05 at seed 2); judged
    against Walter's transmission lobe with its Fresnel factor (1 − F), against the Glass BSDF's albedo, or
    against α = Roughness, it is biased."""
    from fredholm.adapters import cycles_models as cm
    from brdfs import rough_dielectric as rd

    _cycles()
    ad = adapters.get("cycles:glass_node=refraction")
    p = {"bsdf": "rough_dielectric", "geometry": "disk", "albedo": 1.0, "probes": 4}
    verdict = _furnace(ad, p)

    def expected():
        cm._refraction_albedo.cache_clear()
        return ad.expected("bsdf_furnace", p)

    assert verdict(expected()) == "no bias detected"
    ex = ad.export("bsdf_furnace", p)
    alpha = cm.metallic_alpha(cy.material("m", ex.materials["m"], ad.options)["roughness"])
    with_fresnel = lambda name, mu: np.ravel(rd.transmission_albedo(1.0, (alpha, 1.5), mu)) * np.ones(3)  # noqa: E731
    assert verdict(se.probe_expected("bsdf_furnace", ex, with_fresnel, "Cycles")) == "biased"
    assert verdict(adapters.get("cycles").expected("bsdf_furnace", p)) == "biased"
    albedo = cm.albedo
    with monkeypatch.context() as m:
        m.setattr(cm, "albedo", lambda node, mu: albedo(node, mu, alpha_of=lambda x: x))
        assert verdict(expected()) == "biased"
    assert verdict(expected()) == "no bias detected"

