"""The renderer-neutral scene export (fredholm/adapters/scene_export.py): frames, meshing, and the expected values
for the meshes actually sent (the cases' tessellation hooks, applied by fredholm/adapters/model.py). No renderer
needed."""

import numpy as np
import pytest

import analytic_cases
from analytic_cases import convex_furnace, mesh_furnace
from fredholm.adapters import NotTranslatable, not_translatable
from fredholm.adapters import model
from fredholm.adapters import scene_export as se
from reference_renderer.scene import Camera, Emission, Material, Scene, Sphere


def test_look_at_matches_the_tracers_camera_axes():
    """right = forward × up and up' = right × forward, as reference_renderer/pack.py builds the camera."""
    o, t, up = np.array([1.9, 1.5, 1.1]), np.array([0.6, 0.5, 0.3]), np.array([0.0, 0.0, 1.0])
    m = se.look_at(o, t, up)
    fwd = (t - o) / np.linalg.norm(t - o)
    right = np.cross(fwd, up)
    right /= np.linalg.norm(right)
    assert np.allclose(m[:3, :3].T @ m[:3, :3], np.eye(3), atol=1e-14)
    assert np.allclose(m[:3, 2], fwd) and np.allclose(-m[:3, 0], right)
    assert np.allclose(m[:3, 1], np.cross(right, fwd)) and np.allclose(m[:3, 3], o)
    with pytest.raises(se.NotExportable, match="parallel"):
        se.look_at(o, o + up, up)


@pytest.mark.parametrize("n", [(0, 0, 1), (0, 0, -1), (0.3, -0.2, -1.0), (1, 0, 0)])
def test_tangent_frame_is_right_handed(n):
    t1, t2 = se.tangent_frame(n)
    assert np.allclose(np.cross(t1, t2), se.unit(n), atol=1e-14)
    assert abs(t1 @ t2) < 1e-14 and abs(np.linalg.norm(t1) - 1) < 1e-14


@pytest.mark.parametrize("inward", [False, True])
def test_icosphere_is_inscribed_and_faces_its_front(inward):
    c = np.array([0.3, -0.1, 0.2])
    v, f = se.icosphere(c, 2.0, inward, 3)
    assert len(f) == 20 * 4 ** 3
    assert np.allclose(np.linalg.norm(v - c, axis=1), 2.0, atol=1e-13)
    sh = se.Shape("sphere", v, f, "m", None, {"center": c, "radius": 2.0,
                                               "orientation": "inward" if inward else "outward"}, False)
    out = np.einsum("ij,ij->i", sh.face_normals, sh.triangles.mean(1) - c)
    assert np.all(out < 0) if inward else np.all(out > 0)
    assert se.inside_convex(sh, c) and not se.inside_convex(sh, c + 2.01 * np.array([1, 0, 0]))


def test_disk_polygon_area_and_normal():
    n = np.array([0.3, -0.2, -1.0])
    v, f = se.disk_polygon((1, 2, 3), n, 0.5, 64)
    sh = se.Shape("disk", v, f, "m", None, {}, False)
    assert np.allclose(sh.face_normals, se.unit(n), atol=1e-12)
    area = 0.5 * np.linalg.norm(np.cross(sh.triangles[:, 1] - sh.triangles[:, 0],
                                         sh.triangles[:, 2] - sh.triangles[:, 0]), axis=1).sum()
    assert area == pytest.approx(32 * 0.25 * np.sin(2 * np.pi / 64), rel=1e-12)


def test_rectangles_and_meshes_are_exact_with_their_winding():
    ex = se.export(analytic_cases.get("generalized_furnace").scene())
    rects = [s for s in ex.shapes if s.kind == "rectangle"]
    assert len(rects) == 6 and all(s.exact for s in rects)
    for s in rects:   # u × v points into the room
        u, w = s.analytic["edge_u"], s.analytic["edge_v"]
        assert np.allclose(s.face_normals, se.unit(np.cross(u, w)))
    disk = next(s for s in ex.shapes if s.kind == "disk")
    assert disk.emission.two_sided and not disk.exact
    assert isinstance(ex.sensor, se.View) and ex.sensor.fov_y == 70 and ex.max_depth == -1


def test_interior_furnace_keeps_its_closed_form_and_the_camera_inside():
    p = {"rho": 0.9, "width": 8, "height": 8}
    ex = se.export(analytic_cases.get("interior_sphere").scene(**p))
    (sh,) = ex.shapes
    assert sh.kind == "sphere" and not sh.exact and sh.emission is not None and not sh.emission.two_sided
    assert np.array_equal(model.tessellated("interior_sphere", p, ex),
                          analytic_cases.get("interior_sphere").expected(**p))
    assert "any closed enclosure" in analytic_cases.get("interior_sphere").tessellation
    # a camera inside the sphere but outside its inscribed polyhedron cannot see the enclosure from inside
    d = se.unit(sh.triangles[0].mean(0))   # towards a face's centre, just inside the sphere, beyond the face
    s = Scene(sensor=Camera(position=tuple(0.9999 * d), look_at=(0, 0, 0)), materials={"w": Material()},
              shapes=[Sphere(orientation="inward", material="w", emission=Emission())])
    with pytest.raises(se.NotExportable, match="outside its icosphere"):
        se.export(s)


def test_convex_furnace_expected_is_the_icospheres_coverage():
    """The mesh's coverage, not the disk's: its total is the projected hull's area (a polygon inside the disk)."""
    p = {"width": 32}
    ex = se.export(convex_furnace.scene(**p), subdivisions=2)
    e = model.tessellated("convex_furnace", p, ex)
    q = convex_furnace.params(**p)
    c = (q["L_env"] - e[..., 1]) / (q["L_env"] * (1 - q["rho"]))
    h = q["view"] / q["width"]
    hull = mesh_furnace.convex_hull(ex.shapes[0].vertices[:, :2])
    assert c.sum() * h * h == pytest.approx(mesh_furnace.shoelace(hull), rel=1e-12)
    assert mesh_furnace.shoelace(hull) < np.pi   # inscribed: less than the disk
    disk = convex_furnace.coverage(q["width"], q["view"], q["radius"])
    assert np.all(c <= disk + 1e-12) and (disk - c).max() > 1e-3   # the rim pixels lose coverage
    # finer meshes move towards the disk
    ex4 = se.export(convex_furnace.scene(**p), subdivisions=4)
    c4 = (q["L_env"] - model.tessellated("convex_furnace", p, ex4)[..., 1]) / (q["L_env"] * (1 - q["rho"]))
    assert np.abs(c4 - disk).sum() < np.abs(c - disk).sum() / 10


def test_exact_meshes_keep_the_cases_closed_form():
    ex = se.export(mesh_furnace.scene())
    assert np.array_equal(model.tessellated("mesh_furnace", {}, ex), mesh_furnace.expected())


@pytest.mark.parametrize("case,why", [("moving_box", "motion"), ("time_emission", "motion blur"),
                                      ("interior_cap", "cap"), ("integrating_sphere", "cap")])
def test_why_not_gives_the_reason(case, why):
    sc = analytic_cases.get(case).scene()
    assert why in se.why_not(sc)
    with pytest.raises(se.NotExportable) as exc:
        se.export(sc)
    assert not_translatable(exc.value) and isinstance(exc.value, NotTranslatable)


def test_no_closed_form_for_a_tessellated_probe_scene():
    ex = se.export(analytic_cases.get("mirror_sphere").scene())
    with pytest.raises(se.NotExportable, match="analytic sphere"):
        model.tessellated("mirror_sphere", {}, ex)


def test_the_cases_hooks_decide_what_survives_the_tessellation():
    """No table of case names: a copy of interior_sphere without its TESSELLATION argument is not exportable,
    with it the closed form is kept, and a `tessellated` hook's NoClosedForm is the reason given."""
    import types

    from analytic_cases.case import NoClosedForm
    from analytic_cases import interior_sphere

    mod = types.ModuleType("interior_sphere_copy", interior_sphere.__doc__)
    mod.__dict__.update({k: getattr(interior_sphere, k) for k in ("PARAMETERS", "params", "expected")})
    mod.NAME = "interior_sphere_copy"
    mod.scene = interior_sphere.scene
    analytic_cases.register(mod)
    try:
        p = {"width": 4, "height": 4}
        ex = se.export(interior_sphere.scene(**p))
        with pytest.raises(se.NotExportable, match="analytic sphere"):
            model.tessellated("interior_sphere_copy", p, ex)
        mod.TESSELLATION = "any enclosure"
        assert np.array_equal(model.tessellated("interior_sphere_copy", p, ex), interior_sphere.expected(**p))

        def refuse(expected, ex, **o):
            raise NoClosedForm("the copy refuses")

        mod.tessellated = refuse
        with pytest.raises(se.NotExportable, match="the copy refuses"):
            model.tessellated("interior_sphere_copy", p, ex)
    finally:
        del analytic_cases.CASES["interior_sphere_copy"]


def test_spectra_reduce_by_the_tracers_rule():
    from reference_renderer import spectra

    assert se.to_rgb(0.5) == (0.5, 0.5, 0.5) and se.to_rgb((0.1, 0.2, 0.3)) == (0.1, 0.2, 0.3)
    d65 = spectra.illuminant("D65")
    assert se.to_rgb(d65, "emission") == tuple(spectra.radiance_to_rgb(d65))
    # the tracer's white: 1 to the 4 decimals of the sRGB matrix
    assert np.allclose(se.to_rgb(spectra.constant(1.0), "reflectance"), 1.0, atol=3e-4)


def test_every_shape_kind_has_its_triangle_form_and_bounds():
    """The neutral description covers the shape registry: a kind added to reference_renderer.shapes.KINDS without
    an entry here fails this test instead of a render."""
    from fredholm.adapters import scene_export, tessellate
    from reference_renderer.shapes import KINDS

    assert set(tessellate.MESHES) == set(KINDS) == set(scene_export._CORNERS)


def _case_name_literals(source: str) -> list[str]:
    """The string constants of `source` that are exactly a case's name (docstrings and messages that mention a
    case in a sentence are not names)."""
    import ast

    return [n.value for n in ast.walk(ast.parse(source))
            if isinstance(n, ast.Constant) and isinstance(n.value, str) and n.value in analytic_cases.CASES]


def test_no_table_of_case_names_outside_the_cases():
    """What an outside renderer is judged against, compare's rows and coverage's rows come from the cases' hooks:
    no module of the harness's model path names a case (the adapters' own *_models.py and the Mitsuba adapter,
    whose models are split out separately, aside). The finder itself catches a planted table."""
    from pathlib import Path

    import fredholm

    root = Path(fredholm.__file__).parent
    files = [root / "compare.py", root / "coverage.py"] + [
        f for f in sorted((root / "adapters").glob("*.py"))
        if not f.stem.endswith("_models")]
    found = {f.name: _case_name_literals(f.read_text()) for f in files}
    assert not any(found.values()), found
    assert _case_name_literals('NOTES = {"convex_furnace": "planted"}\n"""a docstring naming convex_furnace"""') == \
        ["convex_furnace"]


# the scale sweep of the cross-renderer report (reports/renderers/plan.toml) and the probe case beside it
SCALES = (1e-4, 1e-2, 1.0, 1e2, 1e4)


def _cameras_of(scene):
    """Each camera's origin: the scene's camera, or every radiance probe's (a probe camera sits at its origin)."""
    s = scene.sensor
    if isinstance(s, Camera):
        return [np.asarray(s.position, np.float64)]
    return [np.asarray(r.origin, np.float64) for r in s.rays]


def _nearest_and_farthest(scene, o):
    """The distance from o to the nearest surface sent (the triangles of the export, and an analytic sphere's
    own surface) and to the farthest point of any shape."""
    import trimesh.triangles

    ex = se.export(scene)
    tri = np.concatenate([sh.triangles for sh in ex.shapes])
    near = float(np.min(np.linalg.norm(trimesh.triangles.closest_point(tri, np.repeat(o[None], len(tri), 0)) - o,
                                       axis=1)))
    far = float(np.max(np.linalg.norm(tri.reshape(-1, 3) - o, axis=1)))
    for sh in scene.shapes:
        if type(sh).__name__ == "Sphere":
            d = float(np.linalg.norm(np.subtract(sh.center, o)))
            near, far = min(near, abs(d - sh.radius)), max(far, d + sh.radius)
    return near, far


@pytest.mark.parametrize("case, params", [("generalized_furnace", {"scale": s}) for s in SCALES] +
                         [(c, {}) for c in ("interior_sphere", "convex_furnace", "mesh_furnace", "spectral_sphere",
                                            "bsdf_furnace", "colorchecker_furnace")])
def test_clip_planes_bracket_the_scene(case, params):
    """The camera clip planes the adapters send (scene_export.clip_planes) lie in front of the nearest surface
    and beyond the farthest at every scale of the sweep, where Mitsuba's defaults (0.01, 10⁴) do not."""
    scene = analytic_cases.get(case).scene(**params)
    ex = se.export(scene)
    for o in _cameras_of(scene):
        near, far = ex.clip_planes(o)
        lo, hi = _nearest_and_farthest(scene, o)
        assert 0 < near < lo and far > hi, (case, params, near, lo, far, hi)
    if case == "generalized_furnace" and params["scale"] in (1e-4, 1e4):
        lo, hi = _nearest_and_farthest(scene, _cameras_of(scene)[0])
        assert not (0.01 < lo and 1e4 > hi)   # Mitsuba's defaults cut this scene: the planes must be sent
