"""`fredholm export`: the JSON scene round trip and the Mitsuba XML (loaded in Mitsuba 3 where it is installed),
and its command line with bad input."""

import json
import xml.etree.ElementTree as ET

import numpy as np
import pytest

import analytic_cases

def _same(a, b, path):
    if isinstance(a, dict):
        assert isinstance(b, dict) and set(a) == set(b), path
        for k in a:
            _same(a[k], b[k], f"{path}.{k}")
    elif isinstance(a, list):
        assert isinstance(b, list) and len(a) == len(b), path
        for i, (x, y) in enumerate(zip(a, b)):
            _same(x, y, f"{path}[{i}]")
    elif isinstance(a, float) and isinstance(b, float):
        assert abs(a - b) <= 2 * np.spacing(max(abs(a), abs(b))), (path, a, b)
    else:
        assert a == b and type(a) is type(b), (path, a, b)


def test_export_round_trip(tmp_path):
    from fredholm import export
    from reference_renderer.scene import load_scene

    man = export.export([("gf", "generalized_furnace", {}), ("cap", "interior_cap", {}),
                         ("sphere", "interior_sphere", {"rho": 0.3})], tmp_path / "a")
    assert (tmp_path / "a" / "meshes" / "gf_mesh_006.obj").is_file()
    for label, entry in man.items():
        text = (tmp_path / "a" / entry["json"]).read_text()
        scene = load_scene(tmp_path / "a" / entry["json"])
        again = export.scene_json(scene, tmp_path / "b", label)
        # JSON → Scene → JSON gives the same JSON (directions are re-normalised on loading: within 2 ulp)
        _same(again, json.loads(text), label)
        orig = analytic_cases.get(entry["case"]).scene(**entry["parameters"])
        for s0, s1 in zip(orig.shapes, scene.shapes):
            if hasattr(s0, "triangles"):
                assert np.array_equal(s0.triangles(), s1.triangles())
    assert man["cap"]["mitsuba_xml"] == "cap.xml"   # probes are radiancemeters, the cap a checkerboard texture
    root = ET.parse(tmp_path / "a" / "gf.xml" if man["gf"]["mitsuba_xml"] else tmp_path / "a" / "sphere.xml").getroot()
    assert root.tag == "scene"
    sph = ET.parse(tmp_path / "a" / "sphere.xml").getroot()
    assert sph.find("integrator").get("type") == "moment"
    assert sph.find("shape/bsdf/bsdf/rgb").get("value").startswith("0.3")   # diffuse inside twosided


def test_export_xml_loads_in_mitsuba(tmp_path):
    mi = pytest.importorskip("mitsuba", exc_type=ImportError)
    from fredholm import export

    export.export([("sphere", "interior_sphere", {"width": 4, "height": 4})], tmp_path)
    mi.set_variant("scalar_rgb")
    scene = mi.load_file(str(tmp_path / "sphere.xml"))
    img = np.asarray(mi.render(scene, spp=4))
    assert img.shape[:2] == (4, 4) and np.isfinite(img).all()


def test_export_cli_and_bad_input(tmp_path, capsys):
    from fredholm import cli

    assert cli.main(["export", "interior_sphere", "closed_box", "--out", str(tmp_path / "x")]) == 0
    assert (tmp_path / "x" / "interior_sphere_rho0.5.xml").is_file() and (tmp_path / "x" / "closed_box.json").is_file()
    capsys.readouterr()
    for args, field in ((("report", "--counts", "64,16", "--out", str(tmp_path / "r")), "--counts"),
                        (("compare", "--renderer", "povray", "--out", str(tmp_path / "r")), "--renderer"),
                        (("compare", "nosuch", "--renderer", "reference", "--out", str(tmp_path / "r")), "CASES"),
                        (("export", "interior_sphere", "--set", "rho=2", "--out", str(tmp_path / "y")), "rho")):
        assert cli.main(list(args)) == 2, args
        err = capsys.readouterr().err
        assert len(err.strip().splitlines()) == 1 and field in err and "Traceback" not in err, err
    assert not (tmp_path / "r").exists() and not (tmp_path / "y").exists()
