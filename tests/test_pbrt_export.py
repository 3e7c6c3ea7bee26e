"""`fredholm export --format pbrt`: pbrt-v4 scene files, parsed back by a tokenizer of the syntax written
(https://pbrt.org/fileformat-v4: directives, then "type name" parameters with a value or a [ list ]), and the
mapping of camera, depth, materials and lights checked on the parsed structure. pbrt itself is not needed."""

import json
import re

import numpy as np
import pytest

import analytic_cases
from fredholm import cli
from fredholm.adapters import NotTranslatable
from fredholm.adapters import pbrt as pb
from reference_renderer.scene import Emission, Material, PointLight, Sphere

TOKEN = re.compile(r'\s*(?:(#[^\n]*)|("[^"]*")|(\[)|(\])|([^\s\[\]"#]+))')
DIRECTIVES = {"Scale", "LookAt", "Camera", "Film", "PixelFilter", "Sampler", "Integrator", "WorldBegin",
              "MakeNamedMaterial", "NamedMaterial", "AttributeBegin", "AttributeEnd", "AreaLightSource", "Translate",
              "Rotate", "ReverseOrientation", "Shape", "LightSource"}
TYPES = {"integer", "float", "point3", "rgb", "spectrum", "string", "bool"}


def tokens(text):
    pos, out = 0, []
    while text[pos:].strip():
        m = TOKEN.match(text, pos)
        assert m and m.end() > pos, f"cannot tokenize at {text[pos:pos + 40]!r}"
        pos = m.end()
        if m.group(1) or not m.group(0).strip():
            continue
        out.append(next(g for g in m.groups()[1:] if g is not None))
    return out


def value(tok, kind):
    if kind in ("string", "spectrum") and tok.startswith('"'):
        return tok[1:-1]
    if kind == "bool":
        assert tok in ("true", "false"), tok
        return tok == "true"
    if kind == "integer":
        assert re.fullmatch(r"-?\d+", tok), tok
        return int(tok)
    return float(tok)


def parse(text):
    """[(directive, [positional numbers/strings], {name: (type, [values])})] of a pbrt-v4 file."""
    toks, i, out = tokens(text), 0, []
    while i < len(toks):
        d = toks[i]
        assert d in DIRECTIVES, f"unknown directive {d!r}"
        i += 1
        args, params = [], {}
        while i < len(toks) and toks[i] not in DIRECTIVES:
            t = toks[i]
            if t.startswith('"') and " " in t:   # a parameter: "type name" then a value or a list
                kind, name = t[1:-1].split()
                assert kind in TYPES, kind
                assert name not in params, f"{d}: {name} twice"
                i += 1
                if toks[i] == "[":
                    j = toks.index("]", i)
                    vals = [value(x, kind) for x in toks[i + 1:j]]
                    i = j + 1
                else:
                    vals = [value(toks[i], kind)]
                    i += 1
                params[name] = (kind, vals)
            else:
                args.append(t[1:-1] if t.startswith('"') else float(t))
                i += 1
        out.append((d, args, params))
    return out


def one(parsed, name):
    found = [x for x in parsed if x[0] == name]
    assert len(found) == 1, f"{name}: {len(found)}"
    return found[0]


def export(tmp_path, *argv):
    assert cli.main(["export", "--format", "pbrt", "--out", str(tmp_path), *argv]) == 0
    return json.loads((tmp_path / "manifest.json").read_text())


def test_every_translatable_case_parses(tmp_path):
    man = export(tmp_path, *analytic_cases.CASES)
    written = {k: e for k, e in man.items() if e["pbrt"]}
    assert {e["case"] for e in written.values()} == {"interior_sphere", "convex_furnace", "generalized_furnace",
                                                    "mesh_furnace", "spectral_sphere", "narrowband_sphere",
                                                    "colorchecker_furnace"}
    for label, e in man.items():
        case = analytic_cases.get(e["case"])
        if not e["pbrt"]:
            assert e["reason"] and not (tmp_path / f"{label}.pbrt").exists()
            continue
        scene = case.scene(**e["parameters"])
        p = parse((tmp_path / e["pbrt"]).read_text())
        film = one(p, "Film")[2]
        assert film["filename"] == ("string", [f"{label}.exr"]) and e["expected_exr"] == f"{label}.exr"
        assert film["xresolution"][1] == [scene.width] and film["yresolution"][1] == [scene.height]
        assert film["savefp16"][1] == [False] and film["iso"][1] == [100.0] and film["whitebalance"][1] == [0.0]
        assert film["sensor"][1] == ["cie1931"] and one(p, "Film")[1] == ["rgb"]
        assert one(p, "PixelFilter")[1] == ["box"]
        integ = one(p, "Integrator")
        assert integ[1] == ["path"] and integ[2]["regularize"][1] == [False]
        assert integ[2]["maxdepth"][1] == [pb.maxdepth(scene.integrator.max_depth)] == [e["settings"]["maxdepth"]]
        names = [d for d, _, _ in p]
        assert names.index("WorldBegin") > names.index("Camera") and names.count("AttributeBegin") == \
            names.count("AttributeEnd") == len(scene.shapes)
        kinds = [a[0] for d, a, _ in p if d == "Shape"]
        assert len(kinds) == len(scene.shapes)
        for sh, k in zip(scene.shapes, kinds):
            assert k == {"Sphere": "sphere", "Disk": "disk", "Rectangle": "bilinearmesh",
                         "Mesh": "trianglemesh"}[type(sh).__name__]
        lights = [a for d, a, _ in p if d == "AreaLightSource"]
        assert len(lights) == sum(sh.emission is not None for sh in scene.shapes)
        assert ("LightSource" in names) == (scene.environment is not None)


def test_reasons_of_what_is_not_translated(tmp_path):
    man = export(tmp_path, "closed_box", "moving_box", "time_emission", "interior_cap", "convex_furnace")
    why = {e["case"]: e["reason"] for e in man.values() if not e["pbrt"]}
    assert "irradiance probes" in why["closed_box"] and "cap" in why["interior_cap"]
    assert "motion" in why["moving_box"] and "L_e(t)" in why["time_emission"]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["convex_furnace.pbrt", "manifest.json"]


def test_depth_mapping(tmp_path):
    """pbrt-v4 ends a path at `depth++ == maxDepth` after adding the emission found: maxdepth counts scattering
    events as our max_depth does (0 = emission only); unbounded becomes UNBOUNDED_DEPTH."""
    assert [pb.maxdepth(k) for k in (0, 1, 5, -1)] == [0, 1, 5, pb.UNBOUNDED_DEPTH]
    assert 0.999 ** (pb.UNBOUNDED_DEPTH + 1) < 1e-40
    for k in (0, 3, -1):
        d = tmp_path / str(k)
        man = export(d, "interior_sphere", "--set", f"max_depth={k}", *(["--set", "rr=off"] if k >= 0 else []))
        (e,) = man.values()
        integ = one(parse((d / e["pbrt"]).read_text()), "Integrator")
        assert integ[2]["maxdepth"][1] == [pb.maxdepth(k)]


def test_camera_frame_and_fov(tmp_path):
    man = export(tmp_path, "interior_sphere", "--set", "width=48", "--set", "height=16", "--spp", "9",
                 "--seed", "7")
    (e,) = man.values()
    scene = analytic_cases.get("interior_sphere").scene(**e["parameters"])
    p = parse((tmp_path / e["pbrt"]).read_text())
    assert [d for d, _, _ in p][:3] == ["Scale", "LookAt", "Camera"] and p[0][1] == [-1.0, 1.0, 1.0]
    eye, look, up = np.reshape(p[1][1], (3, 3))
    c = scene.sensor
    d = np.subtract(c.look_at, c.position)
    assert np.array_equal(eye, c.position) and np.allclose(np.cross(look - eye, d), 0, atol=1e-12)
    assert np.dot(look - eye, d) > 0 and np.allclose(np.cross(np.cross(d, c.up), np.cross(d, up)), 0, atol=1e-12)
    cam = one(p, "Camera")
    assert cam[1] == ["perspective"] and cam[2]["fov"][1] == [scene.sensor.fov]
    assert cam[2]["screenwindow"][1] == [-3.0, 3.0, -1.0, 1.0]   # fov stays vertical at aspect 3
    assert cam[2]["shutterclose"][1][0] - cam[2]["shutteropen"][1][0] == 1.0   # imaging ratio 1
    s = one(p, "Sampler")
    assert s[1] == ["independent"] and s[2]["pixelsamples"][1] == [9] and s[2]["seed"][1] == [7]
    man = export(tmp_path / "o", "convex_furnace")
    (e,) = man.values()
    cam = one(parse((tmp_path / "o" / e["pbrt"]).read_text()), "Camera")
    vw = analytic_cases.get("convex_furnace").scene(**e["parameters"]).sensor.view_width
    assert cam[1] == ["orthographic"] and cam[2]["screenwindow"][1] == [-vw / 2, vw / 2, -vw / 2, vw / 2]


def _look_at(pos, look, up):
    """pbrt-v4's LookAt (src/pbrt/util/transform.cpp): camera-from-world with rows right = up × dir, newUp =
    dir × right, dir (the rotation part; camera x is right)."""
    d = np.subtract(look, pos)
    d = d / np.linalg.norm(d)
    r = np.cross(np.asarray(up) / np.linalg.norm(up), d)
    r /= np.linalg.norm(r)
    return np.array([r, np.cross(d, r), d])


def _blocks(parsed):
    """The directives between each AttributeBegin and AttributeEnd."""
    blocks, cur = [], None
    for x in parsed:
        if x[0] == "AttributeBegin":
            cur = []
        elif x[0] == "AttributeEnd":
            blocks.append(cur)
            cur = None
        elif cur is not None:
            cur.append(x)
    return blocks


def test_image_orientation_and_surface_normals(tmp_path):
    """The composed Scale · LookAt of the file maps our image's +x (right = forward × up, reference_renderer/
    pack.py) to pbrt's camera +x and up to +y, so the image is not mirrored; the rectangles' bilinear patches
    (P = p00 p10 p01 p11, normal ∂p/∂u × ∂p/∂v), the mesh's triangles ((p1 − p0) × (p2 − p0)) and the disk's
    Rotate (object +z) carry our normals."""
    man = export(tmp_path, "generalized_furnace")
    (e,) = man.values()
    scene = analytic_cases.get("generalized_furnace").scene(**e["parameters"])
    p = parse((tmp_path / e["pbrt"]).read_text())
    c = scene.sensor
    m = np.diag(one(p, "Scale")[1]) @ _look_at(*np.reshape(one(p, "LookAt")[1], (3, 3)))
    f = np.subtract(c.look_at, c.position)
    right = np.cross(f, c.up)
    up = np.cross(right, f)
    np.testing.assert_allclose(m @ (right / np.linalg.norm(right)), [1, 0, 0], atol=1e-12)
    np.testing.assert_allclose(m @ (up / np.linalg.norm(up)), [0, 1, 0], atol=1e-12)
    unit = lambda v: np.asarray(v) / np.linalg.norm(v, axis=-1, keepdims=True)  # noqa: E731
    seen = set()
    for sh, block in zip(scene.shapes, _blocks(p)):
        (shape,) = [x for x in block if x[0] == "Shape"]
        kind = type(sh).__name__
        seen.add(kind)
        if kind == "Rectangle":
            P = np.reshape(shape[2]["P"][1], (4, 3))
            np.testing.assert_allclose(unit(np.cross(P[1] - P[0], P[2] - P[0])),
                                       unit(np.cross(sh.edge_u, sh.edge_v)), atol=1e-12)
        elif kind == "Mesh":
            P = np.reshape(shape[2]["P"][1], (-1, 3))[np.reshape(shape[2]["indices"][1], (-1, 3))]
            t = sh.triangles()
            np.testing.assert_allclose(unit(np.cross(P[:, 1] - P[:, 0], P[:, 2] - P[:, 0])),
                                       unit(np.cross(t[:, 1] - t[:, 0], t[:, 2] - t[:, 0])), atol=1e-12)
        elif kind == "Disk":
            (rot,) = [x for x in block if x[0] == "Rotate"]
            a, k = np.radians(rot[1][0]), np.asarray(rot[1][1:])
            z = np.array([0.0, 0, 1])
            turned = z * np.cos(a) + np.cross(k, z) * np.sin(a) + k * np.dot(k, z) * (1 - np.cos(a))   # Rodrigues
            np.testing.assert_allclose(turned, unit(sh.normal), atol=1e-12)
        assert any(x[0] == "ReverseOrientation" for x in block) == (getattr(sh, "orientation", "") == "inward")
    assert seen == {"Rectangle", "Mesh", "Disk", "Sphere"}


def _scene_with(material: Material, **kw):
    scene = analytic_cases.get("interior_sphere").scene(width=4, height=4)
    scene.materials["wall"] = material
    for k, v in kw.items():
        setattr(scene, k, v)
    return scene


def test_material_mapping():
    def mat(m):
        p = parse(pb.translate(_scene_with(m)))
        (d,) = [x for x in p if x[0] == "MakeNamedMaterial"]
        return d[2]

    d = mat(Material("lambert", (0.3, 0.3, 0.3)))
    assert d["type"][1] == ["diffuse"] and d["reflectance"] == ("rgb", [0.3, 0.3, 0.3])
    d = mat(Material("mirror", (1.0, 1.0, 1.0), {"eta": 0.2, "k": 3.0}))
    assert d["type"][1] == ["conductor"] and d["roughness"][1] == [0.0]
    assert d["eta"] == ("spectrum", [360.0, 0.2, 830.0, 0.2]) and d["k"] == ("spectrum", [360.0, 3.0, 830.0, 3.0])
    d = mat(Material("conductor", (1.0, 1.0, 1.0), {"alpha": 0.25, "distribution": 0, "eta": 1.5, "k": 0.5}))
    assert d["uroughness"][1] == d["vroughness"][1] == [0.25] and d["remaproughness"][1] == [False]
    d = mat(Material("dielectric", (1.0, 1.0, 1.0), {"eta": 1.33}))
    assert d["type"][1] == ["dielectric"] and d["eta"][1] == [1.33] and d["roughness"][1] == [0.0]
    for m, why in ((Material("conductor", (1, 1, 1), {"distribution": 1}), "Beckmann"),
                   (Material("conductor", (0.8, 0.8, 0.8), {}), "tinted"),
                   (Material("dielectric", (0.9, 0.9, 0.9), {}), "tinted"),
                   (Material("oren_nayar", (0.5, 0.5, 0.5), {}), "Oren-Nayar"),
                   (Material("rough_dielectric", (1, 1, 1), {}), "rough"),
                   (Material("lambert", (0.5, 0.4, 0.5)), "colour")):
        with pytest.raises(NotTranslatable, match=why):
            pb.translate(_scene_with(m))


def test_light_mapping():
    scene = _scene_with(Material("lambert", (0.5, 0.5, 0.5)))
    scene.point_lights = [PointLight((0.1, 0.2, 0.3), (2.0, 2.0, 2.0))]
    scene.shapes.append(Sphere((0.0, 0.0, 0.2), 0.1, "outward", "wall", Emission((3.0, 3.0, 3.0), two_sided=True)))
    p = parse(pb.translate(scene))
    areas = [x for x in p if x[0] == "AreaLightSource"]
    assert [a[1] for a in areas] == [["diffuse"]] * 2
    assert [a[2]["L"][1] for a in areas] == [[1.0] * 3, [3.0] * 3]
    assert [a[2]["twosided"][1] for a in areas] == [[False], [True]]
    (pt,) = [x for x in p if x[0] == "LightSource"]
    assert pt[1] == ["point"] and pt[2]["I"] == ("rgb", [2.0] * 3) and pt[2]["from"][1] == [0.1, 0.2, 0.3]
    # the inward sphere reverses its orientation (emission faces the centre), the outward one does not
    assert [any(x[0] == "ReverseOrientation" for x in b) for b in _blocks(p)] == [True, False]
    scene.shapes[1].emission = Emission((1.0, 1.0, 1.0), profile="cap", cos_theta=0.5)
    with pytest.raises(NotTranslatable, match="partial sphere"):
        pb.translate(scene)


def test_disk_facing_down_turns_half_way(tmp_path):
    scene = analytic_cases.get("generalized_furnace").scene()
    (disk,) = [sh for sh in scene.shapes if type(sh).__name__ == "Disk"]
    for n, rot in (((0.0, 0.0, 1.0), []), ((0.0, 0.0, -1.0), [[180.0, 1.0, 0.0, 0.0]])):
        disk.normal = n
        block = _blocks(parse(pb.translate(scene)))[scene.shapes.index(disk)]
        assert [x[1] for x in block if x[0] == "Rotate"] == rot


@pytest.mark.parametrize("argv, field", [
    (["--format", "povray"], "--format"),
    (["--format", "pbrt", "--spp", "0"], "--spp"),
    (["--spp", "16"], "--spp"),
    (["--format", "pbrt", "--seed", "-1"], "--seed"),
    (["--format", "pbrt", "no_such_case"], "CASE"),
    (["--format", "pbrt", "interior_sphere", "--set", "rho=2"], "rho"),
])
def test_bad_input_exits_2_with_one_line_and_no_file(tmp_path, capsys, argv, field):
    out = tmp_path / "x"
    assert cli.main(["export", "--out", str(out), *argv]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and field in err[0], err
    assert not out.exists() or not any(out.iterdir())


def test_exr_dir_reads_pbrt_output(tmp_path):
    """pbrt-v4's rgb film writes R G B and the header attributes samplesPerPixel (int) and renderTimeSeconds
    (float) (src/pbrt/util/image.cpp): exr:DIR reads them as the count and the time, under the manifest's label."""
    import OpenEXR

    from fredholm.adapters import Request, get, render

    man = export(tmp_path, "interior_sphere", "--set", "width=8", "--set", "height=8")
    (label, e), = man.items()
    img = np.full((8, 8), 2.0, np.float32)
    img[0, 0] = np.nan
    header = {"compression": OpenEXR.ZIP_COMPRESSION, "type": OpenEXR.scanlineimage,
              "samplesPerPixel": 256, "renderTimeSeconds": 1.25}
    OpenEXR.File(header, {c: img.copy() for c in "RGB"}).write(str(tmp_path / e["expected_exr"]))
    r = render(get(f"exr:{tmp_path}"), Request(e["case"], e["parameters"], label))
    assert r.info["spp"] == 256 and r.render_seconds == 1.25 and not r.has_variance
    assert r.moments.nan[0, 0].tolist() == [1, 1, 1] and np.all(r.moments.mean[1:] == 2.0)


def test_spectra_mapping(tmp_path):
    """A spectral case: reflectance spectra inline (a jump opened over JUMP_NM about its wavelength, the nodes
    extended to [360, 830] with the end values), emission spectra with the `scale` that undoes pbrt's luminance
    rescaling, and the manifest's rgb_to_xyz (pbrt's sRGB) that exr:DIR applies."""
    from reference_renderer import spectra

    man = export(tmp_path, "spectral_sphere", "narrowband_sphere")
    by_case = {e["case"]: e for e in man.values()}
    e = by_case["spectral_sphere"]
    p = parse((tmp_path / e["pbrt"]).read_text())
    (mat,) = [x for x in p if x[0] == "MakeNamedMaterial"]
    h = pb.JUMP_NM / 2
    assert mat[2]["reflectance"] == ("spectrum", [360.0, 0.9, 550 - h, 0.9, 550 + h, 0.1, 830.0, 0.1])
    (area,) = [x for x in p if x[0] == "AreaLightSource"]
    assert area[2]["L"] == ("spectrum", [360.0, 1.0, 830.0, 1.0])
    assert area[2]["scale"][1][0] == pytest.approx(1.0, abs=1e-6)   # Σ ȳ over 1-nm nodes = ∫ ȳ to 1e-6
    e = by_case["narrowband_sphere"]
    (area,) = [x for x in parse((tmp_path / e["pbrt"]).read_text()) if x[0] == "AreaLightSource"]
    lam, cmf = spectra.cmf_table()
    line = np.isin(lam, [549.0, 550.0, 551.0])   # the 1-nm nodes inside the 548.5-551.5 nm line
    assert area[2]["scale"][1][0] == pytest.approx(cmf[line, 1].sum() / spectra.y_integral(), rel=1e-12)
    M = np.asarray(e["rgb_to_xyz"])
    np.testing.assert_allclose(M @ [1, 1, 1] / (M @ [1, 1, 1])[1], [0.95047, 1, 1.08883], atol=2e-4)   # D65 white
    np.testing.assert_allclose(M, [[0.4124, 0.3576, 0.1805], [0.2126, 0.7152, 0.0722], [0.0193, 0.1192, 0.9505]],
                               atol=2e-4)   # IEC 61966-2-1's sRGB matrix, to its 4 decimals


def test_exr_dir_turns_pbrt_srgb_into_xyz(tmp_path):
    """exr:DIR applies the manifest's rgb_to_xyz: an image of M⁻¹·expected reads back as the expected XYZ."""
    import OpenEXR

    from fredholm.adapters import Request, get, render

    man = export(tmp_path, "spectral_sphere", "interior_sphere", "--set", "width=8", "--set", "height=8")
    for label, e in man.items():
        exp = analytic_cases.get(e["case"]).expected(**e["parameters"])
        M = np.asarray(e.get("rgb_to_xyz", np.eye(3)))
        rgb = (exp @ np.linalg.inv(M).T).astype(np.float32)
        OpenEXR.File({"compression": OpenEXR.ZIP_COMPRESSION, "type": OpenEXR.scanlineimage},
                     {c: np.ascontiguousarray(rgb[..., i]) for i, c in enumerate("RGB")}).write(
            str(tmp_path / e["expected_exr"]))
        r = render(get(f"exr:{tmp_path}"), Request(e["case"], e["parameters"], label))
        np.testing.assert_allclose(r.moments.mean, exp, rtol=1e-6)
        assert ("rgb_to_xyz" in r.info["layout"]) == ("rgb_to_xyz" in e)


# --- the round trip by hand, as a new user makes it (docs/pbrt.md): each defect reproduced at the command line


def _write_rgb(path, rgb, spp=None):
    import OpenEXR

    header = {"compression": OpenEXR.ZIP_COMPRESSION, "type": OpenEXR.scanlineimage}
    if spp is not None:
        header["samplesPerPixel"] = int(spp)
    OpenEXR.File(header, {c: np.ascontiguousarray(rgb[..., i].astype(np.float32)) for i, c in enumerate("RGB")}
                 ).write(str(path))


def _compare(tmp_path, renderer, *argv):
    out = tmp_path / "report"
    rc = cli.main(["compare", "--renderer", renderer, "--out", str(out), *argv])
    return rc, json.loads((out / "report.json").read_text())


def test_second_export_merges_into_the_manifest(tmp_path, capsys):
    """Two exports into one directory: the first's rows keep their manifest entries, so that a correct spectral
    render exported first is still judged in XYZ (with the manifest overwritten it read biased −161 %)."""
    d = tmp_path / "scenes"
    export(d, "spectral_sphere")
    man = export(d, "interior_sphere")
    assert {e["case"] for e in man.values()} == {"spectral_sphere", "interior_sphere"}
    e = man["spectral_sphere"]
    exp = analytic_cases.get("spectral_sphere").expected(**e["parameters"])
    _write_rgb(d / e["expected_exr"], exp @ np.linalg.inv(np.asarray(e["rgb_to_xyz"])).T, spp=256)
    capsys.readouterr()
    rc, rep = _compare(tmp_path, f"exr:{d}", "spectral_sphere")
    (run,) = rep["runs"]
    assert rc == 0 and run["verdict"] == "no bias detected", run["verdict_text"]


def test_export_refuses_to_mix_formats_or_change_a_rendered_row(tmp_path, capsys):
    d = tmp_path / "scenes"
    assert cli.main(["export", "--out", str(d), "interior_sphere"]) == 0
    before = sorted(p.name for p in d.iterdir())
    capsys.readouterr()
    assert cli.main(["export", "--format", "pbrt", "--out", str(d), "convex_furnace"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--out" in err[0] and "--format fredholm" in err[0], err
    assert sorted(p.name for p in d.iterdir()) == before
    p = tmp_path / "pbrt"
    man = export(p, "convex_furnace")
    (label,) = man
    export(p, "convex_furnace")                       # the same row again: merged, nothing changes
    _write_rgb(p / f"{label}.exr", np.ones((4, 4, 3)))
    capsys.readouterr()
    assert cli.main(["export", "--format", "pbrt", "--spp", "16", "--out", str(p), "convex_furnace"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and f"{label}.exr" in err[0] and "move the image away" in err[0], err
    assert json.loads((p / "manifest.json").read_text())[label]["settings"]["pixelsamples"] == 256   # unchanged


def test_export_of_nothing_translatable_exits_2_and_writes_nothing(tmp_path, capsys):
    d = tmp_path / "scenes"
    assert cli.main(["export", "--format", "pbrt", "--out", str(d), "interior_cap", "moving_box"]) == 2
    out, err = capsys.readouterr()
    err = err.strip().splitlines()
    assert len(err) == 1 and "CASE" in err[0] and "interior_cap" in err[0] and "moving_box" in err[0], err
    assert "render" not in out and (not d.exists() or not any(d.iterdir()))


def test_exr_dir_gives_the_manifests_reason(tmp_path, capsys):
    """A row the export could not translate reads "not translatable" with the manifest's reason, not a missing
    image (which once read `no interior_cap.exr or interior_cap.exr`); a row the manifest lacks says so."""
    d = tmp_path / "scenes"
    man = export(d, "interior_sphere", "interior_cap")
    reason = next(e["reason"] for e in man.values() if e["case"] == "interior_cap")
    capsys.readouterr()
    label = next(k for k, e in man.items() if e["case"] == "interior_cap")
    rc, rep = _compare(tmp_path, f"exr:{d}", "interior_cap")
    (run,) = rep["runs"]
    assert run["label"] == label and run["status"] == "not translatable" and reason in run["reason"], run
    assert cli.main(["compare", "--renderer", f"exr:{d}", "convex_furnace", "--out", str(tmp_path / "r2")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "manifest.json has no row convex_furnace" in err[0], err
    assert "convex_furnace.exr or" not in err[0]


def test_detect_on_a_finished_image_says_the_count_it_needs(tmp_path, capsys):
    """--detect on exr:DIR: the image cannot be rendered further, so the row says the count the target needs
    (from the image's own detectable bias: ∝ 1/√n) and is flagged as short of it; an image that reaches the
    target is not flagged."""
    from fredholm.compare import SHORT_FLAG

    d = tmp_path / "scenes"
    man = export(d, "convex_furnace")
    (label, e), = man.items()
    exp = analytic_cases.get("convex_furnace").expected(**e["parameters"])
    noise = np.random.default_rng(5).standard_normal(exp.shape[:2])[..., None]
    _write_rgb(d / e["expected_exr"], exp * (1 + 0.05 * noise), spp=64)
    capsys.readouterr()
    rc, rep = _compare(tmp_path, f"exr:{d}", "convex_furnace", "--detect", "0.1%")
    (run,) = rep["runs"]
    b = run["budget"]
    assert b["short"] and SHORT_FLAG in run["flags"] and b["spp"] == 64, run
    reached = run["gate"]["min_detectable_bias"]
    assert reached > 0.001 and b["needed"] >= 64 * (reached / 0.001) ** 2   # the 1/√n law, with its margin
    assert f"{b['needed']} spp" in run["verdict_text"]
    md = (tmp_path / "report" / "report.md").read_text()
    assert f"needs about {b['needed']} spp" in md
    rc, rep = _compare(tmp_path, f"exr:{d}", "convex_furnace", "--detect", "20%")
    (run,) = rep["runs"]
    assert not run["budget"]["short"] and SHORT_FLAG not in run["flags"], run


def test_probe_cases_export_one_file_per_probe_camera(tmp_path, capsys):
    """bsdf_furnace (a Lambert sphere) exports one pbrt-v4 file per probe camera (a 2×2-pixel orthographic film
    over the probe's footprint, the sphere as the triangle mesh the expected values are of), the manifest gives
    the images and the expected values, and exr:DIR judges the probes' image means against them."""
    d = tmp_path / "scenes"
    man = export(d, "bsdf_furnace", "--set", "bsdf=lambert", "--set", "probes=2")
    (label, e), = man.items()
    assert e["pbrt"] == [f"{label}_probe_{j:03d}.pbrt" for j in range(4)] and len(e["probe_images"]) == 4
    seeds = set()
    for name, image in zip(e["pbrt"], e["probe_images"]):
        p = parse((d / name).read_text())
        film, cam = one(p, "Film")[2], one(p, "Camera")
        assert film["filename"][1] == [image] and film["xresolution"][1] == film["yresolution"][1] == [2]
        assert cam[1] == ["orthographic"] and [a[0] for d_, a, _ in p if d_ == "Shape"] == ["trianglemesh"]
        seeds.add(one(p, "Sampler")[2]["seed"][1][0])
    assert len(seeds) == 4
    exp = np.asarray(e["expected"])
    assert exp.shape == (1, 4, 3) and np.allclose(exp[0, 1], 0.8) and np.allclose(exp[0, 2:], 1.0)
    rng = np.random.default_rng(1)
    for j, image in enumerate(e["probe_images"]):
        _write_rgb(d / image, np.full((2, 2, 3), exp[0, j]) * (1 + 1e-3 * rng.standard_normal((2, 2, 1))), spp=256)
    capsys.readouterr()
    rc, rep = _compare(tmp_path, f"exr:{d}", "--set", "bsdf_furnace.bsdf=lambert", "--set", "bsdf_furnace.probes=2")
    (run,) = rep["runs"]
    assert run["verdict"] == "no bias detected" and "probe cameras" in run["model"], run["verdict_text"]
    for j, image in enumerate(e["probe_images"]):   # a planted −1 % on every probe
        _write_rgb(d / image, np.full((2, 2, 3), 0.99 * exp[0, j]) * (1 + 1e-3 * rng.standard_normal((2, 2, 1))),
                   spp=256)
    rc, rep = _compare(tmp_path, f"exr:{d}", "--set", "bsdf_furnace.bsdf=lambert", "--set", "bsdf_furnace.probes=2")
    assert rep["runs"][0]["verdict"] == "biased", rep["runs"][0]["verdict_text"]


def test_probe_expected_of_each_translated_material_is_the_cases_where_it_has_one():
    """pbrt-v4's probe values against the case's own closed form: the lossless smooth dielectric sphere is
    invisible (every probe L_env, whatever the footprint's facets), Lambert's is the coverage mix of ρ. A
    one-scattering albedo for the dielectric (F + (1 − F)/η²) would read 0.658 here, not 1."""
    base = {"albedo": 1.0, "probes": 6, "L_env": 1.0}
    e = pb.probe_expected("bsdf_furnace", {**base, "bsdf": "dielectric", "eta": 1.5})
    assert e.shape[0] == 1 and e.shape[2] == 3 and np.abs(e - 1.0).max() < 1e-12
    lam = pb.probe_expected("bsdf_furnace", {**base, "bsdf": "lambert"})
    assert np.abs(lam - 1.0).max() < 1e-12   # a white Lambertian sphere: a(μ) = 1 too
    grey = pb.probe_expected("bsdf_furnace", {**base, "bsdf": "lambert", "albedo": 0.5})
    assert 0.5 <= grey.min() and grey.max() <= 1.0 and (grey < 1.0).any()   # probes off the sphere see L_env
