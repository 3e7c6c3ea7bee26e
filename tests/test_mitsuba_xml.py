"""The Mitsuba 3 XML that `fredholm export` writes (fredholm/adapters/mitsuba_xml.py), for every case that
exports, at its default parameters: without Mitsuba, its structure against the plugins' documented parameters
(every property a known one of its plugin, no `id` property, ids as attributes, refs resolved, mesh files
present); with Mitsuba, that `mi.load_file` loads it (scalar_rgb, and scalar_spectral for the spectral cases)
and that a probe case rendered from it meets its expected value. The Mitsuba tests skip with one line where
Mitsuba is absent. Cost: the export of every case, once (~0.3 s after the imports); with Mitsuba the loads
(~0.3 s) and the probe render (~2 s)."""

from __future__ import annotations

import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pytest

import analytic_cases
from fredholm.adapters import mitsuba_scene as ms

# The parameters of each plugin the translation uses, from Mitsuba 3's plugin reference
# (https://mitsuba.readthedocs.io/en/stable/src/generated/plugins_*.html); a property a plugin does not take is
# what Mitsuba refuses as "unreferenced". "*" admits nested objects of any name (the moment integrator's).
PLUGINS = {
    ("scene", None): {"*"},
    ("integrator", "moment"): {"*"},
    ("integrator", "path"): {"max_depth", "rr_depth", "hide_emitters"},
    ("sensor", "perspective"): {"to_world", "fov", "fov_axis", "focal_length", "near_clip", "far_clip",
                                "principal_point_offset_x", "principal_point_offset_y", "srf"},
    ("sensor", "orthographic"): {"to_world", "near_clip", "far_clip", "srf"},
    ("sensor", "radiancemeter"): {"to_world", "origin", "direction", "srf"},
    ("sensor", "irradiancemeter"): {"srf"},
    ("film", "hdrfilm"): {"width", "height", "file_format", "pixel_format", "component_format", "crop_offset_x",
                          "crop_offset_y", "crop_width", "crop_height", "sample_border", "compensate"},
    ("sampler", "independent"): {"sample_count", "seed"},
    ("rfilter", "box"): set(),
    ("shape", "sphere"): {"center", "radius", "to_world", "flip_normals"},
    ("shape", "disk"): {"to_world", "flip_normals"},
    ("shape", "rectangle"): {"to_world", "flip_normals"},
    ("shape", "ply"): {"filename", "face_normals", "flip_tex_coords", "flip_normals", "to_world"},
    ("bsdf", "diffuse"): {"reflectance"},
    ("bsdf", "twosided"): {"*"},
    ("bsdf", "conductor"): {"material", "eta", "k", "specular_reflectance"},
    ("bsdf", "roughconductor"): {"material", "eta", "k", "specular_reflectance", "distribution", "alpha",
                                 "alpha_u", "alpha_v", "sample_visible"},
    ("bsdf", "dielectric"): {"int_ior", "ext_ior", "specular_reflectance", "specular_transmittance"},
    ("bsdf", "roughdielectric"): {"int_ior", "ext_ior", "specular_reflectance", "specular_transmittance",
                                  "distribution", "alpha", "alpha_u", "alpha_v", "sample_visible"},
    ("bsdf", "null"): set(),
    ("emitter", "area"): {"radiance"},
    ("emitter", "point"): {"position", "intensity", "to_world"},
    ("emitter", "constant"): {"radiance"},
    ("texture", "checkerboard"): {"color0", "color1", "to_uv"},
    ("spectrum", "irregular"): {"wavelengths", "values"},
}
# the objects each kind holds without a name (Mitsuba takes them by kind)
CHILDREN = {"scene": {"integrator", "sensor", "shape", "emitter"}, "sensor": {"film", "sampler"},
            "film": {"rfilter"}, "shape": {"bsdf", "emitter", "sensor"}, "bsdf": {"bsdf"}}
OBJECTS = {"scene", "integrator", "sensor", "film", "sampler", "rfilter", "shape", "bsdf", "emitter", "texture"}
PROPERTIES = {"float", "integer", "boolean", "string", "point", "vector", "rgb", "spectrum", "transform"}


def problems(text: str, base: Path) -> list[str]:
    """What Mitsuba would refuse in the XML scene `text` (mesh files relative to `base`), as lines; [] if none."""
    root = ET.fromstring(text)
    out, ids = [], set()
    if root.tag != "scene" or root.get("version") != "3.0.0":
        out.append(f"root <{root.tag} version={root.get('version')}>, not <scene version=3.0.0>")

    def walk(el, where):
        kind, plugin = el.tag, el.get("type")
        if el.get("id") is not None:
            if el.get("id") in ids:
                out.append(f"{where}: id {el.get('id')!r} twice")
            ids.add(el.get("id"))
        known = PLUGINS.get((kind, plugin), set())
        if (kind, plugin) not in PLUGINS:
            out.append(f"{where}: unknown plugin <{kind} type={plugin!r}>")
        for c in el:
            here = f"{where}/{c.tag}[{c.get('name') or c.get('type')}]"
            name = c.get("name")
            if c.tag == "ref":
                if c.get("id") not in ids:
                    out.append(f"{here}: ref to unknown id {c.get('id')!r}")
            elif c.tag in PROPERTIES and not (c.tag == "spectrum" and c.get("type")):
                if name == "id":
                    out.append(f"{here}: id as a property (an id is the tag's attribute)")
                elif name not in known:
                    out.append(f"{here}: {plugin} has no parameter {name!r}")
                if c.tag == "transform":
                    m = c.findall("matrix")
                    if len(c) != 1 or len(m) != 1 or len(m[0].get("value").split()) not in (9, 16):
                        out.append(f"{here}: not one 3x3 or 4x4 matrix")
                for attr in ("value", "x", "y", "z"):
                    v = c.get(attr)
                    if v is not None and c.tag in ("float", "point", "vector"):
                        float(v)
                if c.tag == "integer":
                    int(c.get("value"))
                if plugin == "ply" and name == "filename" and not (base / c.get("value")).is_file():
                    out.append(f"{here}: no file {c.get('value')}")
            elif c.tag in OBJECTS or c.tag == "spectrum":
                if name is None and c.tag not in CHILDREN.get(kind, set()):
                    out.append(f"{here}: an unnamed <{c.tag}> inside <{kind}>")
                if name is not None and name not in known and "*" not in known:
                    out.append(f"{here}: {plugin} has no parameter {name!r}")
                walk(c, here)
            else:
                out.append(f"{here}: unknown element <{c.tag}>")

    walk(root, "scene")
    return out


@pytest.fixture(scope="module")
def exported(tmp_path_factory):
    """(directory, manifest) of `fredholm export`'s API run on every case at its default parameters."""
    from fredholm import export

    out = tmp_path_factory.mktemp("export")
    return out, export.export([(c, c, {}) for c in analytic_cases.CASES], out)


def xmls(exported):
    """(label, path) of every XML file the export wrote."""
    out, man = exported
    return [(label, out / f) for label, e in man.items() if e["mitsuba_xml"] for f in e["mitsuba_sensors"]]


def test_every_case_exports_or_says_why(exported):
    """An XML per case that translates (Mitsuba's reason otherwise, `mitsuba_scene.why_not`'s): the probe cases
    among them."""
    _, man = exported
    for label, e in man.items():
        reason = ms.why_not(analytic_cases.get(e["case"]).scene(**e["parameters"]))
        assert (e["mitsuba_xml"] is None) == (reason is not None) and e.get("mitsuba_reason") == reason, label
    assert {"form_factors", "mirror_sphere", "interior_point", "mesh_furnace"} <= {k for k, _ in xmls(exported)}


def test_every_exported_xml_has_mitsubas_structure(exported):
    for label, path in xmls(exported):
        assert problems(path.read_text(), path.parent) == [], label
    # the probes' sensors: ids as attributes, one per probe; the irradiance probe in a file of its own (its
    # null-BSDF disk would occlude the radiance probe's light), the radiance probe's file without the disk
    files = exported[1]["form_factors"]["mitsuba_sensors"]
    assert files == {"form_factors.xml": ["sensor_000"], "form_factors_irradiance_001.xml": ["irradiance_001"]}
    for f, ids in files.items():
        root = ET.parse(exported[0] / f).getroot()
        assert [s.get("id") for s in root.iter("sensor")] == ids
    assert root.find("shape/sensor").get("type") == "irradiancemeter"
    assert ET.parse(exported[0] / "form_factors.xml").getroot().find("shape/sensor") is None
    assert ET.parse(exported[0] / "integrating_sphere.xml").getroot().find("shape/emitter/texture").get("type") == \
        "checkerboard"


def test_the_structure_check_fails_on_planted_faults(exported):
    """Each fault Mitsuba refuses, planted into a good XML, is named: an id written as a property (the writer's
    former output: Mitsuba 3.9.1's "unreferenced property ... string "id""), a parameter the plugin lacks, a
    dangling ref, an id used twice, a missing mesh file."""
    base = exported[0]
    text = (base / "form_factors.xml").read_text()
    irr = (base / "form_factors_irradiance_001.xml").read_text()
    plant = {
        "id as a property": (text, '<sensor type="radiancemeter" id="sensor_000">',
                             '<sensor type="radiancemeter">\n<string name="id" value="sensor_000"/>'),
        "has no parameter 'radius'": (text, '<shape type="disk">',
                                      '<shape type="disk">\n<float name="radius" value="1.0"/>'),
        "ref to unknown id": (irr, '<bsdf type="null">', '<bsdf type="null">\n<ref id="nowhere"/>'),
        "twice": (irr, '<bsdf type="null">', '<bsdf type="null" id="irradiance_001">'),
        "unknown plugin": (irr, '<bsdf type="null">', '<bsdf type="nul">'),
    }
    for what, (good, old, new) in plant.items():
        assert old in good and problems(good, base) == [], what
        assert any(what in p for p in problems(good.replace(old, new, 1), base)), what
    mesh = (base / "mesh_furnace.xml").read_text()
    assert any("no file" in p for p in problems(mesh, base / "meshes"))


def _mitsuba():
    return pytest.importorskip("mitsuba", reason="Mitsuba is not installed (pip install 'fredholm[mitsuba]')",
                               exc_type=ImportError)


def test_every_exported_xml_loads_in_mitsuba(exported):
    mi = _mitsuba()
    for label, path in xmls(exported):
        variants = ["scalar_rgb"] + (["scalar_spectral"] if analytic_cases.get(label).spectral else [])
        for v in variants:
            mi.set_variant(v)
            scene = mi.load_file(str(path))
            assert len(scene.sensors()) >= 1, (label, v)
    mi.set_variant("scalar_rgb")
    for f, ids in exported[1]["form_factors"]["mitsuba_sensors"].items():
        assert [s.id() for s in mi.load_file(str(exported[0] / f)).sensors()] == ids


def test_a_probe_case_renders_from_its_xml(exported):
    """form_factors (one radiance probe, one irradiance probe) from its XML files, scalar_rgb: R = 8 renders of
    1024 samples per sensor with distinct seeds, pooled with their between-render variance (fredholm.replicas) and
    judged against Mitsuba's expected value (`mitsuba_models.expected`) by the gate's `judge` with Student t:
    no bias detected; the same renders against the value 20 % high are biased (the irradiance probe's samples,
    π·L of a Bernoulli-like L, make its standard error ~2.5 % of the image mean at 8192 samples). The two probes
    in one scene, as the XML had them, read 0 at the radiance probe."""
    mi = _mitsuba()
    from reference_renderer.moments import Moments

    from fredholm.adapters import mitsuba_models
    from fredholm.gate import Check, check_seed, judge
    from fredholm.replicas import combine

    mi.set_variant("scalar_rgb")
    scenes = [mi.load_file(str(exported[0] / f)) for f in exported[1]["form_factors"]["mitsuba_sensors"]]
    R, spp = 8, 1024
    parts = []
    for r in range(R):
        px = np.zeros((1, 2, 3))
        for scene in scenes:
            for i, s in enumerate(scene.sensors()):
                img = np.asarray(mi.render(scene, sensor=i, spp=spp, seed=check_seed(1, f"xml/{s.id()}", r)))
                px[0, int(s.id().rsplit("_", 1)[1])] = img[0, 0, :3]   # a probe's id ends in its column
        ones = np.ones(px.shape, np.uint64)
        parts.append(Moments(ones * spp, px, np.zeros(px.shape), ones * 0, ones * 0))
    mom, dof = combine(parts)
    e = mitsuba_models.expected("form_factors", {})
    chk = Check("form_factors_xml", "form_factors", {}, "f32", R * spp)
    assert np.all(np.isfinite(mom.mean)) and mom.mean.shape == e.shape
    res = judge(chk, mom, 1e-3, 1.0, per_pixel=True, expected=e, dof=dof)
    assert res.verdict == "no bias detected", res.as_dict()
    assert judge(chk, mom, 1e-3, 1.0, per_pixel=True, expected=1.2 * e, dof=dof).verdict == "biased"
