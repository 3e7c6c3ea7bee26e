"""The Cycles adapter (fredholm/adapters/cycles.py): the settings mapping, the depth mapping and the scene
translation without Blender (always run), and renders where the Cycles environment of `make cycles` exists
(skipped with one line elsewhere)."""

import json
import subprocess
import sys

import numpy as np
import pytest

from fredholm import adapters
from fredholm.adapters import cycles as cy
from fredholm.adapters import scene_export as se
from fredholm.adapters import NotTranslatable
from fredholm.gate import Check, judge
from reference_renderer.errors import InputError


def test_spec_options_parse_and_bad_ones_name_the_fix():
    ad = adapters.get("cycles:pattern=blue_noise:light_tree=off:clamp_indirect=10")
    assert ad.options == {"pattern": "BLUE_NOISE", "light_tree": False, "clamp_indirect": 10.0}
    assert ad.name == "cycles:pattern=blue_noise:light_tree=off:clamp_indirect=10"
    with pytest.raises(InputError, match="unknown Cycles setting"):
        adapters.get("cycles:denoise=on")
    with pytest.raises(InputError, match="scrambling=.*give a number in"):
        adapters.get("cycles:scrambling=2")


def test_cli_rejects_a_bad_setting_in_one_line(tmp_path):
    p = subprocess.run([sys.executable, "-m", "fredholm", "compare", "--renderer", "cycles:pattern=sobol",
                        "interior_sphere", "--out", str(tmp_path / "o")], capture_output=True, text=True)
    assert p.returncode == 2 and "Traceback" not in p.stderr
    assert "pattern" in p.stderr and "tabulated_sobol" in p.stderr


def test_depth_mapping():
    """k scattering events = k − 1 Cycles bounces (the light connection at the last vertex is the k-th);
    unbounded = Cycles' maximum, 1024 bounces, whose 1025 events the expected value is truncated at."""
    assert [cy.bounces(k) for k in (1, 2, 5)] == [0, 1, 4]
    assert cy.bounces(-1) == cy.MAX_BOUNCES == 1024 and cy.effective_depth(-1) == 1025
    assert cy.effective_depth(3) == 3
    with pytest.raises(NotTranslatable, match="max_depth 0"):
        cy.bounces(0)


def job(case, spec="cycles", **params):
    return adapters.get(spec).translate(case, params)


def test_every_estimator_setting_is_explicit():
    j = job("interior_sphere", rho=0.9, max_depth=3)
    c = j["cycles"]
    for key in ("max_bounces", "diffuse_bounces", "glossy_bounces", "transmission_bounces",
                "transparent_max_bounces", "volume_bounces"):
        assert c[key] == 2, key
    assert c["sample_clamp_direct"] == 0 and c["sample_clamp_indirect"] == 0 and c["blur_glossy"] == 0
    assert c["use_denoising"] is False and c["use_adaptive_sampling"] is False
    assert c["use_light_tree"] is True and c["light_sampling_threshold"] == 0.01
    assert c["sampling_pattern"] == "TABULATED_SOBOL" and c["scrambling_distance"] == 1.0
    assert c["min_light_bounces"] == 0 and c["use_guiding"] is False
    assert c["pixel_filter_type"] == "BOX" and c["filter_width"] == 1.0
    assert j["view_settings"]["view_transform"] == "Standard"
    assert job("interior_sphere")["cycles"]["max_bounces"] == 1024
    # roulette off: none within the depth (Cycles' roulette starts past min_light_bounces)
    assert job("interior_sphere", rho=0.5, max_depth=7, rr="off")["cycles"]["min_light_bounces"] == 6
    v = job("interior_sphere", spec="cycles:pattern=blue_noise:light_tree=off:caustics=off")["cycles"]
    assert v["sampling_pattern"] == "BLUE_NOISE" and v["use_light_tree"] is False
    assert v["caustics_reflective"] is False and v["caustics_refractive"] is False


def test_scene_translation():
    j = job("interior_sphere", rho=0.5, width=8, height=8)
    cam = j["camera"]
    assert cam["kind"] == "perspective" and cam["fov_y"] == 90.0 and np.allclose(cam["forward"], [0, 0, -1])
    assert np.allclose(cam["up"], [0, 1, 0]) and np.allclose(cam["right"], [1, 0, 0])
    (sh,) = j["shapes"]
    assert sh["emission"] == {"radiance": [1.0, 1.0, 1.0], "two_sided": False}
    assert sh["emission_sampling"] == "FRONT" and sh["triangles"] == 5120
    assert j["materials"]["wall"]["node"] == "diffuse" and j["materials"]["wall"]["roughness"] == 0.0
    assert j["environment"] is None and j["world_sampling"] == "NONE"
    f = job("convex_furnace")
    assert f["camera"]["kind"] == "orthographic" and f["environment"] == [1.5, 1.5, 1.5]
    assert f["shapes"][0]["emission"] is None
    g = job("generalized_furnace")   # the disk emits on both sides
    assert [s["emission_sampling"] for s in g["shapes"]][-1] == "FRONT_BACK"


def test_spectra_are_sent_reduced_without_negative_channels():
    """spectral_sphere's albedo reduces to R < 0 (outside sRGB): sent as 0, and the expected value is the
    case's RGB-renderer closed form with that reduction."""
    from analytic_cases import spectral_sphere as mod

    raw = np.asarray(cy.scene_export.to_rgb(mod.albedo(mod.params()), "reflectance"))
    assert raw[0] < 0
    j = job("spectral_sphere")
    assert j["materials"]["wall"]["color"][0] == 0.0 and np.allclose(j["materials"]["wall"]["color"][1:], raw[1:])
    e = adapters.get("cycles").expected("spectral_sphere", {})
    p = {"max_depth": 1025}
    assert np.array_equal(e, mod.expected_reduced(cy.reduce_rgb, **p) @ cy.scene_export.srgb_to_xyz().T)


def test_spectral_rows_are_judged_in_xyz():
    """A spectral case's channels are X, Y, Z (its ΔE2000 check reads them so): Cycles' expected image is the
    reduced closed form in XYZ, close to the case's own XYZ where the reduction loses little (the ColorChecker
    patch lies inside sRGB), and far from it read as linear sRGB."""
    import analytic_cases
    from reference_renderer.spectra import xyz_to_srgb_matrix

    e = adapters.get("cycles").expected("colorchecker_furnace", {})
    own = analytic_cases.get("colorchecker_furnace").expected()
    assert np.allclose(e.mean(axis=(0, 1)), own.mean(axis=(0, 1)), rtol=0.03)
    rgb = e @ np.asarray(xyz_to_srgb_matrix()).T
    assert not np.allclose(rgb.mean(axis=(0, 1)), own.mean(axis=(0, 1)), rtol=0.03)


def test_not_translatable_reasons():
    ad = adapters.get("cycles")
    for case, words in (("closed_box", "irradiance probes"), ("time_emission", "L_e"), ("interior_cap", "cap"),
                        ("mirror_sphere", "one convex mesh seen from outside"),
                        ("interior_point", "one convex mesh seen from outside")):
        with pytest.raises(NotTranslatable, match=words):
            ad.translate(case, {})


def _point_lit_rectangle(n=8, rho=0.5, intensity=2.0, src=(0.2, -0.1, 0.5)):
    """A Lambertian square [−1, 1]² at z = 0 under a point source, seen orthographically from above, depth 1
    (direct light only), and its closed form per pixel: the pixel mean of (ρ/π) I cos θ/d² = (ρ/π) I h/d³
    (16 × 16 Gauss–Legendre per pixel; the integrand is smooth, error < 1e-12)."""
    from reference_renderer.scene import Integrator, Material, PointLight, Rectangle, Scene
    from reference_renderer.sensors import Camera

    sc = Scene(name="point_lit", sensor=Camera(type="orthographic", position=(0, 0, 3), look_at=(0, 0, 0),
                                               up=(0, 1, 0), width=n, height=n, view_width=2.0),
               materials={"w": Material("lambert", albedo=rho)},
               shapes=[Rectangle(corner=(-1, -1, 0), edge_u=(2, 0, 0), edge_v=(0, 2, 0), material="w")],
               point_lights=[PointLight(tuple(src), intensity)], integrator=Integrator(max_depth=1)).validate()
    x, w = np.polynomial.legendre.leggauss(16)
    e = np.zeros((n, n))
    for r in range(n):
        for c in range(n):
            X, Y = np.meshgrid(-1 + 2 * (c + (x + 1) / 2) / n, 1 - 2 * (r + (x + 1) / 2) / n)
            d = np.sqrt((X - src[0]) ** 2 + (Y - src[1]) ** 2 + src[2] ** 2)
            e[r, c] = np.sum(np.outer(w, w) / 4 * rho / np.pi * intensity * src[2] / d ** 3)
    return sc, e


def test_point_light_translation():
    """An isotropic point source of intensity I becomes a Blender point light of radius 0 with Power 4πI (Blender's
    strength = colour × Power; Cycles' eval_fac = 1/(4π) for a radius-0 normalized point light) and colour I/max I;
    a scene without point lights sends none."""
    sc, _ = _point_lit_rectangle()
    j = cy.translate_export(se.export(sc, motion=True))
    assert j["point_lights"] == [{"location": [0.2, -0.1, 0.5], "power": 8 * np.pi, "color": [1.0, 1.0, 1.0]}]
    assert cy.point_light((0, 0, 0), (1.0, 2.0, 0.5)) == {"location": [0.0, 0.0, 0.0], "power": 8 * np.pi,
                                                          "color": [0.5, 1.0, 0.25]}
    assert job("interior_sphere")["point_lights"] == []


def test_probe_footprint_coverage_is_exact():
    """The clipped area of a convex polygon in the probe's square: a triangle holding the square covers all of
    it, a half-plane through its centre half, a triangle beside it nothing."""
    h = 0.5
    assert se.polygon_area(se.clip_square(np.array([[-5.0, -5.0], [5.0, -5.0], [0.0, 5.0]]), h)) == 1.0
    half = se.clip_square(np.array([[0.0, -5.0], [5.0, -5.0], [5.0, 5.0], [0.0, 5.0]]), h)
    assert abs(se.polygon_area(half) - 0.5) < 1e-15
    assert se.polygon_area(se.clip_square(np.array([[1.0, 1.0], [2.0, 1.0], [1.0, 2.0]]), h)) == 0.0


def test_radiance_probes_become_tiny_orthographic_cameras():
    """bsdf_furnace with Lambert: one 2×2-pixel orthographic camera per probe along its ray; the expected value
    is the tessellation's: ρ L_env where the footprint lies on the icosphere (the case's own value), L_env beside
    it, and the exact coverage mix for the grazing probe, whose footprint crosses the icosphere's silhouette
    (the sphere's μ = 0.02 point lies outside the inscribed polyhedron)."""
    from analytic_cases import bsdf_furnace

    p = {"bsdf": "lambert"}
    j = job("bsdf_furnace", **p)
    cams = j["probe_cameras"]
    scene = bsdf_furnace.scene(**p)
    assert len(cams) == len(scene.sensor.rays) == 26 and (j["width"], j["height"]) == (4, 4)   # Blender's minimum
    ex = adapters.get("cycles").export("bsdf_furnace", p)
    for cam, ray in zip(cams, scene.sensor.rays):
        assert cam["kind"] == "orthographic" and np.allclose(cam["origin"], ray.origin)
        assert np.allclose(cam["forward"], ray.direction) and cam["view_width"] == cy.PROBE_FOOTPRINT * ex.size
        assert np.allclose(np.cross(cam["up"], cam["right"]), cam["forward"])
    views = cy.probe_views(ex)
    e = adapters.get("cycles").expected("bsdf_furnace", p)[0, :, 0]
    own = bsdf_furnace.expected(**p)[0, :, 0]
    full = [i for i, v in enumerate(views) if v.faces and abs(sum(c for _, c, _ in v.faces) - 1) < 1e-12]
    assert len(full) == 23 and np.allclose(e[full], own[full], rtol=1e-14, atol=0)   # the mix rounds
    assert np.array_equal(e[24:], [1.0, 1.0]) and not views[24].faces
    c0 = sum(c for _, c, _ in views[0].faces)
    assert 0.2 < c0 < 0.4 and abs(e[0] - (1 - c0 + 0.8 * c0)) < 1e-15
    # the probe at μ = 1 lies on an edge of the icosahedron: two faces, half each
    assert [round(c, 12) for _, c, _ in views[23].faces] == [0.5, 0.5]


def test_motion_becomes_linear_keyframes_and_a_shutter():
    j = job("moving_box", t0=0.25, t1=0.75)
    (sh,) = j["shapes"]
    assert [k["frame"] for k in sh["motion"]] == [1.0, 2.0]
    assert sh["motion"][0]["location"] == [0, 0, 0] and np.allclose(sh["motion"][1]["location"], [1.1, 0, 0])
    assert j["render"]["use_motion_blur"] and j["render"]["motion_blur_shutter"] == 0.5
    assert (j["frame"], j["subframe"]) == (1, 0.25) and j["render"]["motion_blur_position"] == "START"
    assert j["cycles"]["max_bounces"] == 0   # depth 0 on a black box: nothing to scatter
    with pytest.raises(NotTranslatable, match="key inside the shutter"):
        job("moving_box", t0=0.5, t1=1.5)
    still = job("moving_box", theta=90.0, t0=1.5, t1=2.0)["shapes"][0]["motion"][1]   # the turned last pose
    assert np.allclose(still["rotation_quaternion"], [np.cos(np.pi / 4), 0, 0, np.sin(np.pi / 4)])


def test_replicas_setting_and_the_job_of_several_seeds(tmp_path):
    """Per-pixel variance from replicas: 16 by default, `replicas=R` sets it, 1 turns it off (the between-pixel
    spread); the job renders one EXR per seed in one Blender process, each seed set explicitly."""
    assert adapters.get("cycles").replicas == cy.REPLICAS == 16
    assert adapters.get("cycles:replicas=8").replicas == 8 and adapters.get("cycles:replicas=1").replicas is None
    assert "replicas" not in job("interior_sphere", spec="cycles:replicas=8")["cycles"]
    with pytest.raises(InputError, match="replicas=0"):
        adapters.get("cycles:replicas=0")
    ad = adapters.get("cycles")
    ex = ad.export("interior_sphere", {"width": 4, "height": 4})
    path = cy.write_job(cy.translate_export(ex), ex, tmp_path, 8, [7, 2 ** 31 + 5])
    j = json.loads(path.read_text())
    assert j["seeds"] == [7, 5] and j["cycles"]["samples"] == 8 and "seed" not in j["cycles"]
    assert [p.rsplit("/", 1)[-1] for p in j["outputs"]] == ["render_000.exr", "render_001.exr"]
    assert "camera_seeds" not in j


def test_probe_cameras_draw_their_own_random_numbers(tmp_path):
    """Each probe camera of a replica renders with its own seed (the same 4 × 4 pixels with one seed would draw
    the same random numbers: correlated probes); camera 0 keeps the replica's seed, and no two seeds repeat."""
    ad = adapters.get("cycles")
    ex = ad.export("bsdf_furnace", {"bsdf": "lambert", "probes": 6})
    path = cy.write_job(cy.translate_export(ex), ex, tmp_path, 8, [7, 11])
    j = json.loads(path.read_text())
    k = len(j["probe_cameras"])
    assert [len(s) for s in j["camera_seeds"]] == [k, k] and [s[0] for s in j["camera_seeds"]] == [7, 11]
    flat = [s for row in j["camera_seeds"] for s in row]
    assert len(set(flat)) == len(flat) and all(0 <= s < 2 ** 31 for s in flat)
    assert cy.camera_seeds(7, k) == j["camera_seeds"][0]


def test_unavailable_says_how_to_get_it(monkeypatch, tmp_path):
    monkeypatch.setenv(cy.ENV_VAR, str(tmp_path / "no-python"))
    ok, why = adapters.get("cycles").available()
    assert not ok and "make cycles" in why


def _blender_ggx_albedo(alpha, n, k, mu, nodes=1200, F=None):
    """a(μ) of Cycles' GGX Metallic BSDF transcribed from Blender 5.0's source (closure/bsdf_microfacet.h:
    eval = F(ω_view·h) D/(4 cos θ_view) / (1 + Λ_view + Λ_light), bsdf_D, bsdf_lambda; closure/bsdf_util.h:
    fresnel_conductor_polarized's u, v form), integrated directly over light directions (a tensor Gauss–Legendre
    rule in cos θ and φ): a rule independent of brdfs/microfacet.py's quadrature over normals."""
    a2 = alpha * alpha
    lam = lambda c: 0.5 * (np.sqrt(1 + a2 * np.maximum(1 / (c * c) - 1, 0)) - 1)  # noqa: E731

    def fresnel(c):
        t1 = n * n - k * k - (1 - c * c)
        t2 = np.sqrt(t1 * t1 + (2 * n * k) ** 2)
        u, v2 = np.sqrt(np.maximum(0.5 * (t2 + t1), 0)), np.maximum(0.5 * (t2 - t1), 0)
        rs = ((c - u) ** 2 + v2) / ((c + u) ** 2 + v2)
        t3, t4 = (n * n - k * k) * c, 2 * n * k * c
        rp = ((t3 - u) ** 2 + (t4 - np.sqrt(v2)) ** 2) / ((t3 + u) ** 2 + (t4 + np.sqrt(v2)) ** 2)
        return (rs + rp) / 2

    view = np.array([np.sqrt(1 - mu * mu), 0.0, mu])
    x, w = np.polynomial.legendre.leggauss(nodes)
    C, P = np.meshgrid((x + 1) / 2, np.pi * (x + 1), indexing="ij")
    W = np.outer(w / 2, w * np.pi)
    s = np.sqrt(1 - C * C)
    light = np.stack([s * np.cos(P), s * np.sin(P), C], -1)
    h = light + view
    h /= np.linalg.norm(h, axis=-1, keepdims=True)
    D = a2 / (np.pi * (1 - h[..., 2] ** 2 + a2 * h[..., 2] ** 2) ** 2)
    fresnel = fresnel if F is None else F
    return float(np.sum(fresnel(h @ view) * D / (4 * mu) / (1 + lam(mu) + lam(C)) * W))


def test_metallic_ggx_is_blenders_definition_to_the_error_bound():
    """bsdf_furnace's default (the GGX conductor, α = 0.3, n = 1.5, k = 0, tint 0.8) becomes Cycles' Metallic BSDF:
    GGX, physical conductor, Roughness = √α in float32. cycles_models.albedo (fredholm's conductor quadrature
    at α = Roughness²) matches Blender's eval transcribed and integrated independently within ERROR_BOUND at the
    hardest μ of the facets sent (the most grazing one), and at a metal and at normal incidence."""
    from fredholm.adapters import cycles_models as cm

    p = {}
    (node,) = job("bsdf_furnace", **p)["materials"].values()
    assert (node["node"], node["distribution"], node["fresnel"]) == ("metallic", "GGX", "PHYSICAL_CONDUCTOR")
    assert node["roughness"] == float(np.float32(np.sqrt(0.3))) and node["weight"] == 0.8
    assert node["ior"] == [1.5] * 3 and node["extinction"] == [0.0] * 3 and node["thin_film"] == 0.0
    ex = adapters.get("cycles").export("bsdf_furnace", p)
    mus = [mu for v in cy.probe_views(ex) for _, _, mu in v.faces]
    hardest = min(mus)
    alpha = cm.metallic_alpha(node["roughness"])
    assert abs(alpha - 0.3) < 1e-7
    for mu, n, k in ((hardest, 1.5, 0.0), (hardest, 0.2, 3.0), (1.0, 1.5, 0.0)):
        got = cm.albedo(dict(node, ior=[n] * 3, extinction=[k] * 3, weight=1.0), mu)
        ref = _blender_ggx_albedo(alpha, n, k, mu)
        assert np.all(np.abs(got - ref) < cm.ERROR_BOUND), (mu, n, k, got, ref)
    # the planted mapping α = Roughness moves a(μ) by far more than any render's error
    wrong = cm.albedo(node, hardest, alpha_of=lambda r: r)
    assert np.all(np.abs(wrong / cm.albedo(node, hardest) - 1) > 0.1)


def _blender_beckmann_albedo(alpha, n, k, mu, nodes=400, F=None):
    """a(μ) of Cycles' Beckmann Metallic BSDF transcribed from Blender 5.0's source (closure/bsdf_microfacet.h:
    bsdf_D's Beckmann, bsdf_lambda_from_sqr_alpha_tan_n's rational Λ cut to 0 below α² tan²θ = 0.39, the same
    eval as GGX; the exact conductor Fresnel in complex form), integrated directly over light directions: tensor
    Gauss–Legendre in (cos θ, φ) with cos θ split at the cut, where G₂ has its kink (an independent rule, over
    light directions, not brdfs/microfacet.py's over normals)."""
    a2 = alpha * alpha

    def lam(c):
        s = a2 * np.maximum(1 / (c * c) - 1, 0)
        with np.errstate(divide="ignore", invalid="ignore"):
            a = 1 / np.sqrt(s)
            v = ((0.396 * a - 1.259) * a + 1) / ((2.181 * a + 3.535) * a)
        return np.where(s < 0.39, 0.0, v)

    def fresnel(c):
        eta = n + 1j * k
        s = np.sqrt(eta * eta - (1 - c * c) + 0j)
        rs, rp = (c - s) / (c + s), (eta * eta * c - s) / (eta * eta * c + s)
        return (abs(rs) ** 2 + abs(rp) ** 2) / 2

    fresnel = fresnel if F is None else F
    view = np.array([np.sqrt(1 - mu * mu), 0.0, mu])
    x, w = np.polynomial.legendre.leggauss(nodes)
    cut = alpha / np.sqrt(a2 + 0.39)
    total = 0.0
    for c0, c1 in ((0.0, cut), (cut, 1.0)):
        for p0, p1 in ((0.0, np.pi / 2), (np.pi / 2, np.pi)):   # φ ∈ [0, π], doubled (even in φ)
            C, P = np.meshgrid(c0 + (c1 - c0) * (x + 1) / 2, p0 + (p1 - p0) * (x + 1) / 2, indexing="ij")
            W = 2 * np.outer(w * (c1 - c0) / 2, w * (p1 - p0) / 2)
            s = np.sqrt(1 - C * C)
            h = np.stack([s * np.cos(P), s * np.sin(P), C], -1) + view
            h /= np.linalg.norm(h, axis=-1, keepdims=True)
            z2 = h[..., 2] ** 2
            D = np.exp(-(1 - z2) / (z2 * a2)) / (np.pi * a2 * z2 * z2)
            total += np.sum(fresnel(h @ view) * D / (4 * mu) / (1 + lam(mu) + lam(C)) * W)
    return float(total)


def test_metallic_beckmann_is_blenders_definition_to_the_error_bound():
    """bsdf_furnace's conductor with distribution=1 becomes Cycles' Metallic BSDF, Beckmann, physical conductor,
    Roughness √α in float32. cycles_models.albedo (our conductor's quadrature over normals with Blender's Λ and
    the cut as a breakpoint) matches Blender's eval transcribed and integrated over light directions within
    ERROR_BOUND at the grazing facet sent (where Λ is largest), a metal, and normal incidence (measured 4e-13).
    The substitution leaves our own numbers alone (Λ passed as our exact Λ gives the same float, bit for bit);
    our exact-Λ Beckmann conductor differs by 0.2 % at the grazing facet, α = Roughness or GGX by far more."""
    from fredholm.adapters import cycles_models as cm
    from brdfs import conductor, microfacet as mf

    p = {"distribution": 1, "probes": 8}
    node = job("bsdf_furnace", **p)["materials"]["m"]
    assert node == dict(node, node="metallic", distribution="BECKMANN", fresnel="PHYSICAL_CONDUCTOR", weight=0.8,
                        ior=[1.5] * 3, extinction=[0.0] * 3, thin_film=0.0)
    assert node["roughness"] == float(np.float32(np.sqrt(0.3)))
    ex = adapters.get("cycles").export("bsdf_furnace", p)
    hardest = min(mu for v in cy.probe_views(ex) for _, _, mu in v.faces)
    alpha = cm.metallic_alpha(node["roughness"])
    for mu, n, k in ((hardest, 1.5, 0.0), (hardest, 0.2, 3.0), (1.0, 1.5, 0.0)):
        got = cm.albedo(dict(node, ior=[n] * 3, extinction=[k] * 3, weight=1.0), mu)
        ref = _blender_beckmann_albedo(alpha, n, k, mu)
        assert np.all(np.abs(got - ref) < cm.ERROR_BOUND), (mu, n, k, got, ref)
    F = lambda c: mf.fresnel_conductor(c, 1.5, 0.0)  # noqa: E731
    own = mf.single_scatter_albedo(mf.BECKMANN, alpha, hardest, F)
    assert mf.single_scatter_albedo(mf.BECKMANN, alpha, hardest, F, lam=lambda w: mf.lam(1, alpha, w)) == own
    assert own == float(np.ravel(conductor.albedo(1.0, (alpha, 1, 1.5, 0.0), hardest))[0])
    blender = cm.albedo(node, hardest)[0] / 0.8
    assert 1e-3 < blender / own - 1 < 4e-3   # measured 2.3e-3
    assert abs(cm.beckmann_sampled_albedo(alpha, 1.5, 0.0, hardest) / blender - 1) < 4e-3
    for wrong in (cm.albedo(node, hardest, alpha_of=lambda r: r), cm.albedo(dict(node, distribution="GGX"), hardest)):
        assert np.all(np.abs(wrong / cm.albedo(node, hardest) - 1) > 0.1)


def test_mirror_becomes_the_singular_metallic_bsdf():
    """Our mirror (tint 0.8, n = 1.5, k = 0) becomes Cycles' Metallic BSDF at Roughness 0, physical conductor:
    a singular closure weighted by the exact conductor Fresnel, so the expected value per facet is the mirror's
    own a(μ) = tint F(μ) (the case's closed form where the footprint lies on one facet); a coloured tint is
    refused."""
    from analytic_cases import bsdf_furnace

    p = {"bsdf": "mirror", "probes": 8}
    node = job("bsdf_furnace", **p)["materials"]["m"]
    assert node == dict(node, node="metallic", fresnel="PHYSICAL_CONDUCTOR", roughness=0.0, weight=0.8,
                        ior=[1.5] * 3, extinction=[0.0] * 3)
    ex = adapters.get("cycles").export("bsdf_furnace", p)
    views = cy.probe_views(ex)
    e = adapters.get("cycles").expected("bsdf_furnace", p)[0, :, 0]
    for j, v in enumerate(views):
        if len(v.faces) == 1 and abs(v.faces[0][1] - 1) < 1e-12:
            mu = v.faces[0][2]
            assert abs(e[j] - 0.8 * _fresnel_dielectric(mu, 1.5)) < 1e-12   # k = 0: the dielectric's F
    assert not np.allclose(e, bsdf_furnace.expected(**p)[0, :, 0], rtol=1e-3)   # the facets' μ, not the sphere's
    ex.materials["m"].albedo = (0.8, 0.7, 0.6)
    with pytest.raises(NotTranslatable, match="coloured mirror tint"):
        cy.material("m", ex.materials["m"])


def _blender_oren_nayar_albedo(color, sigma, mu, nodes=400):
    """a(μ) of Cycles' Oren–Nayar transcribed from Blender 5.0's source (closure/bsdf_oren_nayar.h:
    bsdf_oren_nayar_get_intensity and bsdf_oren_nayar_param; svm/closure.h: weight = Color), integrated directly
    over light directions: tensor Gauss–Legendre in (cos θ_l, φ) on the pieces where the integrand is smooth
    (cos θ_l split at μ, where t = max(μ_l, μ_v) switches; φ split at ±π/2, where s changes sign)."""
    a = 1 / (np.pi + sigma * (np.pi / 2 - 2 / 3))
    b = sigma * a

    def G(c):
        s = np.sqrt(1 - c * c)
        th = np.arccos(c)
        return s * (th - 2 / 3 - s * c) + 2 / 3 * (s / c) * (1 - s ** 3)

    Eavg = a * np.pi + (2 * np.pi - 5.6) / 3 * b
    Ems = color ** 2 * (Eavg / (1 - Eavg)) / (1 - color * (1 - Eavg)) / np.pi
    ms = Ems * (1 - (a * np.pi + b * G(mu)))
    x, w = np.polynomial.legendre.leggauss(nodes)
    total = 0.0
    for c0, c1 in ((0.0, mu), (mu, 1.0)):
        for p0, p1 in ((-np.pi / 2, np.pi / 2), (np.pi / 2, 3 * np.pi / 2)):
            C, P = np.meshgrid(c0 + (c1 - c0) * (x + 1) / 2, p0 + (p1 - p0) * (x + 1) / 2, indexing="ij")
            W = np.outer(w * (c1 - c0) / 2, w * (p1 - p0) / 2)
            s = np.sqrt(1 - C * C) * np.sqrt(1 - mu * mu) * np.cos(P)   # ω_l·ω_v − μ_l μ_v
            t = np.where(s > 0, s / np.maximum(C, mu), s)
            f_cos = C * (a + b * t + ms * (1 - (a * np.pi + b * G(C))))
            total += np.sum(color * f_cos * W)
    return float(total)


def test_oren_nayar_is_blenders_definition_in_closed_form():
    """bsdf_furnace with Oren–Nayar becomes Cycles' Diffuse BSDF with Roughness σ. cycles_models' closed form
    a(μ) = c [E(μ) + c² Ē (1 − E(μ))/(1 − c(1 − Ē))] matches Blender's eval transcribed and integrated directly
    (2-D quadrature) to 1e-9 at grazing, middle and normal μ; Blender's Ē = aπ + b(2π − 5.6)/3 is the exact
    cosine-weighted mean 2∫E(μ)μ dμ (a 1-D Gauss–Legendre rule in θ, smooth there, agrees to 1e-14). The
    planted definitions — fredholm's own Oren–Nayar (no multiple-scattering lobe) and the lobe with c² instead
    of c³ — are far from it."""
    from fredholm.adapters import cycles_models as cm
    from brdfs import oren_nayar

    p = {"bsdf": "oren_nayar", "roughness": 1.0}
    (node,) = job("bsdf_furnace", **p)["materials"].values()
    assert node == dict(node, node="diffuse", color=[0.8] * 3, roughness=1.0)
    for sigma in (0.3, 1.0):
        a, b = cm.oren_nayar_AB(sigma)
        x, w = np.polynomial.legendre.leggauss(64)
        th = np.pi / 4 * (x + 1)
        quad = 2 * np.sum(w * np.pi / 4 * (a * np.pi + b * oren_nayar.G(np.cos(th))) * np.cos(th) * np.sin(th))
        assert abs(quad - cm.oren_nayar_mean_albedo(sigma)) < 1e-14
        for mu in (0.02, 0.5, 1.0):
            for c in (0.8, 1.0):
                got = cm.albedo(dict(node, color=[c] * 3, roughness=sigma), mu)
                ref = _blender_oren_nayar_albedo(c, sigma, mu)
                assert np.all(np.abs(got - ref) < 1e-9), (sigma, mu, c, got, ref)
    assert np.allclose(cm.albedo(dict(node, color=[1.0] * 3), 0.3), 1.0, rtol=0, atol=1e-15)   # energy kept
    own = float(np.ravel(oren_nayar.albedo(0.8, [1.0], 1.0))[0])
    got = cm.albedo(node, 1.0)[0]
    assert got - own > 0.1 and got - float(cm.oren_nayar_albedo(0.8, 1.0, 1.0, power=2)) < -0.02
    # roughness 0 (below Blender's 1e-5) is Lambert
    assert job("bsdf_furnace", bsdf="oren_nayar", roughness=0.0)["materials"]["m"]["roughness"] == 0.0


def test_multiscatter_ggx_is_blenders_table_definition():
    """The compensated conductor at n = k = 0 becomes Cycles' Glossy BSDF, Multiscatter GGX, Color ρ, Roughness
    √α. Blender's table (cycles_precompute.cpp: ggx_E, ggx_Eavg) computed from its definition: nodes computed at
    clamp(i/31, 1e-4, 1) and read at i/31, the singular node 0 (α = 1e-8) exactly 1, Ē = 2∫E μ dμ, read with
    lookup_table_read's linear interpolation. With the table exact, Blender's multiplicative scaling
    ρE(1 + F_ms(1 − E)/E) is Kulla–Conty's additive albedo ρE + F_ms' (1 − E): fredholm's compensated conductor
    to its own table's bound; Blender's albedo differs from it by its table's interpolation only."""
    from brdfs import compensated_conductor as cc, microfacet as mf
    from fredholm.adapters import cycles_models as cm

    ad = adapters.get("cycles")
    node = ad.translate("bsdf_furnace", {"bsdf": "compensated_conductor", "eta": 0.0, "k": 0.0, "alpha": 0.3,
                                         "albedo": 0.6})["materials"]["m"]
    assert (node["node"], node["distribution"], node["color"]) == ("glossy", "MULTI_GGX", [0.6] * 3)
    assert node["roughness"] == float(np.float32(np.sqrt(0.3)))
    assert [cm.ggx_table_coordinate(i) for i in (0, 1, 31)] == [1e-4, 1 / 31, 1.0]
    assert cm.ggx_E_node(0, 5) == 1.0 and cm.ggx_Eavg_node(0) == 1.0
    assert cm.ggx_E_node(17, 9) == mf.single_scatter_albedo(mf.GGX, (17 / 31) ** 2, 9 / 31)
    # Ē by an independent rule (μ = u², 200 Gauss–Legendre nodes in u): the graded rule agrees to 1e-9
    u, w = np.polynomial.legendre.leggauss(200)
    u, w = (u + 1) / 2, w / 2
    eavg = sum(wi * 2 * ui * 2 * ui ** 2 * mf.single_scatter_albedo(mf.GGX, 1.0, ui ** 2) for ui, wi in zip(u, w))
    assert abs(cm.ggx_Eavg_node(31) - eavg) < 1e-9
    # the lookup: node values at the nodes, linear between, saturated outside
    assert cm.ggx_E_table(1.0, 1.0) == cm.ggx_E_node(31, 31) and abs(cm.ggx_E_table(17 / 31, 1.0) - cm.ggx_E_node(17, 31)) < 1e-7
    t = float(np.float32(0.3)) * 31 - 9
    mid = (1 - t) * cm.ggx_E_node(17, 9) + t * cm.ggx_E_node(17, 10)
    assert abs(cm.ggx_E_table(17 / 31, 0.3) - mid) < 1e-6 and cm.ggx_E_table(2.0, -1) == cm.ggx_E_node(31, 0)
    r, mus = node["roughness"], (0.02, 0.3, 0.7, 1.0)
    for rho in (1.0, 0.6):
        params = cc.pack(_cc_material(rho))
        for mu in mus:
            e = cm._conductor_albedo(r * r, 0.0, 0.0, mu)
            exact = float(cm.multi_ggx_albedo([rho], r, mu, table=lambda r_, m_: (e, 1 - cc.table(r * r)[1]))[0])
            ours = float(np.ravel(cc.albedo(rho, params, mu))[0])
            assert abs(exact - ours) <= cc.bound_at(r * r, mu)
    # Blender's albedo at ρ = 1 is E/E_t: off 1 by its table's interpolation, most at grazing
    a = [float(cm.albedo(dict(node, color=[1.0] * 3), mu)[0]) for mu in mus]
    assert a[0] < 0.9975 and all(abs(x - 1) < 3e-4 for x in a[1:])
    assert abs(cm.multi_ggx_albedo([1.0], 0.1, 0.02)[0] - 1) > 0.05   # α = 0.01: −5.7 % at the grazing probe


def _cc_material(rho):
    from reference_renderer.scene import Material
    return Material("compensated_conductor", albedo=rho, params={"alpha": 0.3, "eta": 0.0, "k": 0.0})


def test_metallic_refusals_name_the_reason():
    ad = adapters.get("cycles")
    with pytest.raises(NotTranslatable, match="not derived"):
        from fredholm.adapters import cycles_models as cm

        cm.albedo({"node": "metallic", "distribution": "MULTI_GGX", "fresnel": "PHYSICAL_CONDUCTOR"}, 0.5)
    with pytest.raises(NotTranslatable, match="F82 fit"):
        ad.translate("bsdf_furnace", {"bsdf": "compensated_conductor"})   # the case's default n = 1.5


def test_coverage_lists_the_translated_cases():
    p = subprocess.run([sys.executable, "-m", "fredholm", "coverage", "--renderer", "cycles", "--json"],
                       capture_output=True, text=True, check=True)
    cases = json.loads(p.stdout)["translated_cases"]["cycles"]
    assert {"interior_sphere", "convex_furnace", "generalized_furnace", "mesh_furnace", "spectral_sphere",
            "narrowband_sphere", "colorchecker_furnace", "moving_box", "bsdf_furnace"} <= set(cases)


def test_node_settings_parse_and_stay_out_of_the_integrator():
    """conductor_node and glass_node choose the node a row is sent as: parsed by options.parse_spec_settings like
    every setting, never sent as a scene.cycles property, named in the adapter (so in the report); a bad value
    names the choices; a row whose BSDF the setting does not fit, or a plan row's table that sets one (it would
    reach the render and not the expected value), is refused with the reason."""
    ad = adapters.get("cycles:conductor_node=glossy:glass_node=mix")
    assert ad.options == {"conductor_node": "glossy", "glass_node": "mix"}
    assert ad.name == "cycles:conductor_node=glossy:glass_node=mix"
    j = ad.translate("bsdf_furnace", {"probes": 4})
    assert "conductor_node" not in j["cycles"] and "glass_node" not in j["cycles"]
    assert j["cycles"] == job("bsdf_furnace", probes=4)["cycles"]
    with pytest.raises(InputError, match="conductor_node=.*give one of metallic, glossy"):
        adapters.get("cycles:conductor_node=rough")
    with pytest.raises(InputError, match="glass_node=.*give one of glass, mix, refraction"):
        adapters.get("cycles:glass_node=fresnel")
    with pytest.raises(NotTranslatable, match="glass_node=refraction is defined for the rough dielectric"):
        job("bsdf_furnace", "cycles:glass_node=refraction", bsdf="dielectric", albedo=1.0)
    with pytest.raises(NotTranslatable, match="glass_node=mix is defined for the smooth dielectric"):
        job("bsdf_furnace", "cycles:glass_node=mix", bsdf="rough_dielectric", geometry="disk", albedo=1.0)
    req = adapters.Request("bsdf_furnace", {}, spp=4, seed=1, settings={"conductor_node": "glossy"})
    with pytest.raises(InputError, match="renderer spec instead: --renderer cycles:conductor_node=glossy"):
        adapters.get("cycles").render_replicas(req, 4, [1])


def test_glossy_conductor_row_is_blenders_glossy_definition():
    """cycles:conductor_node=glossy sends bsdf_furnace's conductor (α = 0.3, tint 0.8) as the Glossy BSDF: the
    row's distribution, Roughness √α in float32, colour = the tint. Blender's Glossy has no Fresnel (closure.h:
    bsdf_microfacet_ggx/beckmann_setup leave MicrofacetFresnel::NONE, reflectance 1), so a(μ) is the tint times
    the F ≡ 1 single-scattering albedo: within ERROR_BOUND of Blender's eval with F = 1 integrated directly over
    light directions at the grazing facet and at normal incidence, GGX (exact Λ) and Beckmann (the fitted Λ).
    The row's n and k play no part (the model text says so); the Metallic BSDF's value (with F) is far off."""
    from fredholm.adapters import cycles_models as cm

    one = lambda c: np.ones_like(c)  # noqa: E731
    for dist, name, direct in ((0, "GGX", _blender_ggx_albedo), (1, "BECKMANN", _blender_beckmann_albedo)):
        p = {"distribution": dist, "probes": 8}
        ad = adapters.get("cycles:conductor_node=glossy")
        node = ad.translate("bsdf_furnace", p)["materials"]["m"]
        assert node == dict(node, node="glossy", distribution=name, color=[0.8] * 3,
                            roughness=float(np.float32(np.sqrt(0.3))))
        assert "n and k are ignored" in ad.model_definition("bsdf_furnace", p)
        ex = ad.export("bsdf_furnace", p)
        hardest = min(mu for v in cy.probe_views(ex) for _, _, mu in v.faces)
        alpha = cm.metallic_alpha(node["roughness"])
        for mu in (hardest, 1.0):
            got = cm.albedo(node, mu) / 0.8
            ref = direct(alpha, 1.5, 0.0, mu, F=one)
            assert np.all(np.abs(got - ref) < cm.ERROR_BOUND), (name, mu, got, ref)
        metallic = adapters.get("cycles").expected("bsdf_furnace", p)
        assert np.all(ad.expected("bsdf_furnace", dict(p, eta=3.0, k=2.0)) == ad.expected("bsdf_furnace", p))
        assert np.max(np.abs(metallic / ad.expected("bsdf_furnace", p) - 1)) > 0.5


def test_glossy_mirror_row_is_the_colour():
    """The mirror row under conductor_node=glossy: the Glossy BSDF at Roughness 0 (singular, F ≡ 1), a(μ) =
    colour at every facet."""
    ad = adapters.get("cycles:conductor_node=glossy")
    p = {"bsdf": "mirror", "probes": 8}
    node = ad.translate("bsdf_furnace", p)["materials"]["m"]
    assert node == dict(node, node="glossy", roughness=0.0, color=[0.8] * 3)
    ex = ad.export("bsdf_furnace", p)
    e = ad.expected("bsdf_furnace", p)[0, :, 0]
    for j, v in enumerate(cy.probe_views(ex)):
        if all(mu > 0 for _, _, mu in v.faces) and abs(sum(c for _, c, _ in v.faces) - 1) < 1e-12:
            assert abs(e[j] - 0.8) < 1e-12


def test_fresnel_mix_glass_translation_and_its_closed_form():
    """cycles:glass_node=mix sends the lossless smooth dielectric as a Mix Shader (Fac = Fresnel node, IOR η) of
    a Refraction BSDF and a Glossy BSDF, both Roughness 0: Blender's Fresnel node (svm/fresnel.h) is
    fresnel_dielectric_cos(ω_i·N, η), with 1/η on a back face and N the shading normal turned towards the
    viewer, the exact dielectric F on both sides (1 at total internal reflection, where the Refraction closure is
    0); the sharp Refraction BSDF has no Fresnel of its own and the Glossy F ≡ 1, so each event has weights F
    and 1 − F: the lossless glass, the closed icosphere invisible. On a disk it is refused, as the Glass BSDF."""
    ad = adapters.get("cycles:glass_node=mix")
    p = {"bsdf": "dielectric", "albedo": 1.0, "eta": 1.5, "probes": 8}
    j = ad.translate("bsdf_furnace", p)
    assert j["materials"]["m"] == dict(j["materials"]["m"], node="fresnel_mix", roughness=0.0, ior=1.5)
    assert j["cycles"]["max_bounces"] == 1024
    assert np.array_equal(ad.expected("bsdf_furnace", p), np.ones((1, 10, 3)))
    ex = ad.export("bsdf_furnace", p)
    ex.shapes[0].kind = "disk"
    with pytest.raises(NotTranslatable, match="closed mesh"):
        cy.probe_expected("bsdf_furnace", p, ex, ad.options)


def test_refraction_bsdf_is_walters_transmission_without_fresnel():
    """cycles:glass_node=refraction sends the rough dielectric disk (α = 0.3, η = 1.5) as the Refraction BSDF
    alone (GGX, Roughness √α, IOR η): Blender's closure has MicrofacetFresnel::NONE (transmittance 1, 0 where
    the microfacet reflects totally) and no reflection lobe, so a(±μ) is rough_dielectric's refracted lobe
    without (1 − F) and without 1/e² (transmission_albedo(fresnel=False)): within 1e-4 (the direct rule's
    accuracy) of Blender's eval integrated directly over the valid pairs, from above and below. With the
    Fresnel factor it is 4-10 % lower; the full Glass albedo is far from it at grazing."""
    from fredholm.adapters import cycles_models as cm
    from brdfs import rough_dielectric as rd

    ad = adapters.get("cycles:glass_node=refraction")
    p = {"bsdf": "rough_dielectric", "geometry": "disk", "albedo": 1.0, "probes": 4}
    node = ad.translate("bsdf_furnace", p)["materials"]["m"]
    assert node == dict(node, node="refraction", distribution="GGX", ior=1.5, color=[1.0] * 3,
                        roughness=float(np.float32(np.sqrt(0.3))))
    alpha = cm.metallic_alpha(node["roughness"])
    for mu in (1.0, 0.5, -0.5):
        got = cm.albedo(node, mu)
        ref = _blender_glass_albedo(alpha, 1.5 if mu > 0 else 1 / 1.5, abs(mu), refraction_only=True)
        assert np.all(np.abs(got - ref) < 1e-4), (mu, got, ref)
        with_fresnel = float(np.ravel(rd.transmission_albedo(1.0, (alpha, 1.5), mu))[0])
        ref_f = _blender_glass_albedo(alpha, 1.5 if mu > 0 else 1 / 1.5, abs(mu), refraction_only=True,
                                      fresnel_t=True)
        assert abs(with_fresnel - ref_f) < 1e-4, (mu, with_fresnel, ref_f)
        assert 0.03 < 1 - with_fresnel / ref < 0.2, (mu, with_fresnel, ref)   # measured 0.047, 0.094, 0.070
    parts = [float(np.ravel(f(1.0, (alpha, 1.5), 0.5))[0]) for f in (rd.transmission_albedo, rd.power_albedo)]
    assert 0 < parts[0] < parts[1] < 1   # the refracted part of the power albedo, a reflection added
    with pytest.raises(NotTranslatable, match="singular pass-through"):   # the sphere's only closed form, η = 1
        job("bsdf_furnace", "cycles:glass_node=refraction", bsdf="rough_dielectric", eta=1.0, albedo=1.0)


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
    bpy 5.0.1 has. (At 4 spp per replica the same row reads +1.8 %, z ≈ 5.6: docs/renderers.md.)"""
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


def test_sharp_glass_translation_and_its_closed_form():
    """The lossless smooth dielectric becomes Cycles' Glass BSDF (Roughness 0, IOR η, white, thin film 0), sent at
    1024 bounces; the closed icosphere is invisible (L_env at every probe, the grazing one across the silhouette
    included); smooth glass on an open mesh has no such closed form and is refused."""
    p = {"bsdf": "dielectric", "albedo": 1.0, "eta": 1.5, "probes": 8}
    j = job("bsdf_furnace", **p)
    assert j["materials"]["m"] == dict(j["materials"]["m"], node="glass", roughness=0.0, ior=1.5, color=[1.0] * 3,
                                       thin_film=0.0)
    assert j["cycles"]["max_bounces"] == j["cycles"]["transmission_bounces"] == 1024
    assert np.array_equal(adapters.get("cycles").expected("bsdf_furnace", p), np.ones((1, 10, 3)))
    ex = adapters.get("cycles").export("bsdf_furnace", p)
    ex.shapes[0].kind = "disk"
    with pytest.raises(NotTranslatable, match="closed mesh"):
        cy.probe_expected("bsdf_furnace", p, ex)


def _fresnel_dielectric(c, eta):
    ct = np.sqrt(np.maximum(1 - (1 - c * c) / eta ** 2, 0))
    rs, rp = (c - eta * ct) / (c + eta * ct), (eta * c - ct) / (eta * c + ct)
    return (rs * rs + rp * rp) / 2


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


def _blender_glass_albedo(alpha, ior, mu, valid_only=True, nodes=1000, refraction_only=False, fresnel_t=False):
    """a(μ) of Cycles' GGX Glass BSDF transcribed from Blender 5.0's source (closure/bsdf_microfacet.h
    bsdf_microfacet_eval: reflection F D/(4 μ_v), refraction (1 − F) D ior²|h·ω_v||h·ω_l|/(μ_v |ior ω_l + ω_v|²),
    both over 1 + Λ_v + Λ_l; bsdf_util.h fresnel_dielectric_cos), view at cos θ = μ > 0 and ior relative to its
    side, integrated directly over light directions on both hemispheres (tensor Gauss–Legendre in cos θ and φ,
    kinks not split: about 1e-4). valid_only keeps the refraction pairs whose microfacet faces the view and
    not the light (Walter's); Blender's eval does not check that (a TODO in its source). refraction_only: the
    Refraction BSDF's eval instead (microfacet_fresnel's NONE case: transmittance 1, 0 where the microfacet
    reflects totally; no reflection lobe); with fresnel_t the glass's refracted lobe alone (1 − F)."""
    a2 = alpha * alpha
    lam = lambda c: 0.5 * (np.sqrt(1 + a2 * np.maximum(1 / (c * c) - 1, 0)) - 1)  # noqa: E731

    def fresnel(c):
        c = np.abs(c)
        g2 = ior * ior - 1 + c * c
        g = np.sqrt(np.maximum(g2, 0))
        A, B = (g - c) / (g + c), (c * (g + c) - 1) / (c * (g - c) + 1)
        return np.where(g2 < 0, 1.0, 0.5 * A * A * (1 + B * B))

    wi = np.array([np.sqrt(1 - mu * mu), 0.0, mu])
    x, w = np.polynomial.legendre.leggauss(nodes)
    C, P = np.meshgrid((x + 1) / 2, np.pi * (x + 1), indexing="ij")
    W = np.outer(w / 2, w * np.pi)
    total = 0.0
    for sign in ((-1.0,) if refraction_only else (1.0, -1.0)):
        s = np.sqrt(1 - C * C)
        wo = np.stack([s * np.cos(P), s * np.sin(P), sign * C], -1)
        H = -(ior * wo + wi) if sign < 0 else wo + wi
        L = np.linalg.norm(H, axis=-1)
        H = H / L[..., None]
        D = a2 / (np.pi * (1 + (a2 - 1) * H[..., 2] ** 2) ** 2)
        hi, ho = H @ wi, np.sum(H * wo, -1)
        if sign > 0:
            val = fresnel(hi) * D / (4 * mu)
        else:
            T = np.where(fresnel(hi) == 1.0, 0.0, 1.0) if refraction_only and not fresnel_t else 1 - fresnel(hi)
            val = T * D / mu * (ior / L) ** 2 * np.abs(hi * ho)
            if valid_only:
                m = H * np.sign(H[..., 2:3])
                val = np.where((m @ wi > 0) & (np.sum(m * wo, -1) < 0), val, 0.0)
        total += np.sum(val / (1 + lam(mu) + lam(C)) * W)
    return float(total)


def test_rough_glass_is_walters_without_the_radiance_scaling():
    """bsdf_furnace's disk with the rough dielectric (α = 0.3, η = 1.5) becomes Cycles' Glass BSDF, GGX,
    Roughness √α in float32, IOR η; cycles_models.albedo (rough_dielectric's power-albedo quadrature: the lobes
    without 1/e²) matches Blender's eval transcribed and integrated directly over the valid pairs within the
    direct rule's 1e-4, from above and below; over all pairs (Blender's eval as written) it would be 2–9 %
    higher, and fredholm's radiance albedo (with 1/e²) is far from both. The sphere is refused."""
    from fredholm.adapters import cycles_models as cm
    from brdfs import rough_dielectric as rd

    p = {"bsdf": "rough_dielectric", "geometry": "disk", "albedo": 1.0, "probes": 4}
    node = job("bsdf_furnace", **p)["materials"]["m"]
    assert node == dict(node, node="glass", distribution="GGX", ior=1.5, color=[1.0] * 3, thin_film=0.0)
    assert node["roughness"] == float(np.float32(np.sqrt(0.3)))
    alpha = cm.metallic_alpha(node["roughness"])
    for mu in (1.0, 0.5, -0.5):
        got = cm.albedo(node, mu)
        ior = 1.5 if mu > 0 else 1 / 1.5
        ref = _blender_glass_albedo(alpha, ior, abs(mu))
        assert np.all(np.abs(got - ref) < 1e-4), (mu, got, ref)
        assert _blender_glass_albedo(alpha, ior, abs(mu), valid_only=False) - ref > 0.015   # measured 0.020, 0.089, 0.028
        assert abs(float(np.ravel(rd.albedo(1.0, [alpha, 1.5], mu))[0]) - ref) > 0.1
    with pytest.raises(NotTranslatable, match="geometry=disk"):
        job("bsdf_furnace", bsdf="rough_dielectric", eta=1.0, albedo=1.0)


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
    probe with cancelling signs: this row does not tell it apart (z = −0.18; docs/renderers.md)."""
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
