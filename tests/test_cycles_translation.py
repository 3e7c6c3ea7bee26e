"""The Cycles adapter (fredholm/adapters/cycles.py) without Blender (always run): the settings mapping, the depth
mapping and the scene translation — cameras, probes, lights, spectra, motion, replicas, refusals, coverage and the
node settings."""

import json
import subprocess
import sys

import numpy as np
import pytest

import analytic_cases
from fredholm import adapters
from fredholm.adapters import cycles as cy
from fredholm.adapters import scene_export as se
from fredholm.adapters import NotTranslatable
from reference_renderer.errors import InputError

from cycles_common import _point_lit_rectangle, job   # tests/ is on sys.path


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



def test_clip_planes_bracket_the_scene_at_every_scale():
    """clip_start and clip_end (scene_export.clip_planes, clip_start at least Blender's 1e-6) for the camera and
    every probe camera; Blender's defaults (0.1, 1000) would cut generalized_furnace at scale 1e-4 and 1e4."""
    for scale in (1e-4, 1.0, 1e4):
        sc = analytic_cases.get("generalized_furnace").scene(scale=scale, width=4)
        ex = se.export(sc)
        cam = cy.translate_export(ex)["camera"]
        assert (cam["clip_start"], cam["clip_end"]) == ex.clip_planes(sc.sensor.position, cy.CLIP_START_MIN)
        assert cam["clip_start"] >= cy.CLIP_START_MIN
    ex = se.export(analytic_cases.get("bsdf_furnace").scene(bsdf="lambert"))
    views = cy.translate_export(ex)["probe_cameras"]
    assert [(v["clip_start"], v["clip_end"]) for v in views] == [ex.clip_planes(o, cy.CLIP_START_MIN)
                                                                  for o, _ in ex.sensor.rays]


def test_light_sampling_values_are_blenders_enum_items():
    """`light_sampling=` maps to the items of scene.cycles.direct_light_sampling_type as Blender 5.0 defines them
    (intern/cycles/blender/addon/properties.py, enum_direct_light_sampling_type): bpy refuses any other string
    (diagnose's nee_off and mis_off controls send `forward` and `nee`)."""
    from fredholm.adapters import cycles as cy

    prop, parse = cy.SETTINGS["light_sampling"]
    assert prop == "direct_light_sampling_type"
    got = {parse(v) for v in ("mis", "forward", "nee")}
    assert got == {"MULTIPLE_IMPORTANCE_SAMPLING", "FORWARD_PATH_TRACING", "NEXT_EVENT_ESTIMATION"}
