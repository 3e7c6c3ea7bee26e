import numpy as np

from analytic_cases import interior_sphere
from reference_renderer.features import detect
from reference_renderer.render import render
from reference_renderer.scene import Camera, Emission, Environment, Material, Mesh, PointLight, Rectangle, Scene


def test_sphere_scene_compiles_nothing_else(dev):
    f = detect(interior_sphere.scene())
    src = f.source()
    assert "HAS_SPHERES" in f.defines() and "BSDF_LAMBERT" in f.defines()
    for absent in ("HAS_MESHES", "HAS_DISKS", "HAS_RECTS", "NEE", "HAS_ENV", "POINT_LIGHTS", "REAL_FP64",
                   "SPECTRAL"):
        assert absent not in f.defines()
    # the files that define the absent features are not even included (their call sites are under #ifdef,
    # so the build would fail if any were reached)
    for code in ("INLINE int bvh_traverse(", "INLINE bool tri_intersect(", "INLINE bool disk_intersect(",
                 "INLINE bool rect_intersect("):
        assert code not in src
    assert "shape_mesh.cl" not in src and "shape_sphere.cl" in src
    assert "---- spectrum.cl" not in src and "---- film.cl" not in src and "INLINE spec sample_wavelengths(" not in src
    r = render(interior_sphere.scene(width=4, height=4), 2, device=dev)
    assert r.build.options == f.build_options()


def test_flags_follow_the_scene():
    sq = Mesh(vertices=np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0.]]), faces=np.array([[0, 1, 2]]))
    sc = Scene(sensor=Camera(type="orthographic"), materials={"default": Material()},
               shapes=[sq, Rectangle(emission=Emission(radiance=1))], point_lights=[PointLight()],
               environment=Environment()).validate()
    f = detect(sc, "f64")
    d = f.defines()
    for flag in ("HAS_MESHES", "HAS_RECTS", "POINT_LIGHTS", "HAS_ENV", "HAS_AREA_EMITTERS", "REAL_FP64",
                 "CAMERA_ORTHOGRAPHIC"):
        assert flag in d
    assert "NEE" not in d and "HAS_SPHERES" not in d
    assert "INLINE int bvh_traverse(" in f.source()
    # the numbers of analytic shapes and point lights are compile-time constants; triangles are not counted
    assert "N_RECTS=1" in d and "N_POINTS=1" in d
    assert not any(x.startswith(("N_SPHERES", "N_DISKS", "N_TRIS")) for x in d)


def test_shape_counts_are_compiled_in(dev):
    """Two spheres compile N_SPHERES=2 (a kernel of its own) and both are intersected: an emitting shell around a
    black occluder that fills the view gives black, the shell alone gives its radiance."""
    from reference_renderer.scene import Sphere

    def scene(with_occluder):
        shapes = [Sphere(radius=4.0, orientation="inward", material="w", emission=Emission(radiance=1.0))]
        if with_occluder:
            shapes.append(Sphere(center=(0, 0, -2.0), radius=1.5, material="b"))
        return Scene(sensor=Camera(width=4, height=4, fov=20.0), shapes=shapes,
                     materials={"w": Material("lambert", albedo=0.0), "b": Material("lambert", albedo=0.0)},
                     ).validate()
    one, two = scene(False), scene(True)
    assert "N_SPHERES=1" in detect(one).defines() and "N_SPHERES=2" in detect(two).defines()
    assert np.allclose(render(one, 4, device=dev).moments.mean, 1.0)
    assert np.allclose(render(two, 4, device=dev).moments.mean, 0.0)


def test_spectral_code_only_where_spectra_are():
    """A spectrum in the scene (or film.mode spectral) brings in spectrum.cl and film.cl with -DSPECTRAL; the
    same scene with an RGB film compiles neither."""
    from analytic_cases import spectral_sphere

    f = detect(spectral_sphere.scene())
    assert "SPECTRAL" in f.defines() and f.channels == 3
    src = f.source()
    assert "---- spectrum.cl" in src and "---- film.cl" in src and "INLINE spec sample_wavelengths(" in src
    g = detect(spectral_sphere.scene(film="rgb"))
    assert "SPECTRAL" not in g.defines() and "---- spectrum.cl" not in g.source()
    sc = spectral_sphere.scene()
    sc.film.bins = 10
    h = detect(sc.validate())
    assert "SPECTRAL_BINS=10" in h.defines() and h.channels == 13


def test_time_code_only_for_scenes_that_need_it():
    from analytic_cases import moving_box, time_emission

    still = interior_sphere.scene()
    still.sensor.shutter = (0.0, 1.0)  # a shutter alone: nothing depends on t
    f = detect(still.validate())
    assert not {"TIME", "MOTION", "EMIT_TIME"} & set(f.defines())
    assert "motion.cl" not in [p.name for p in f.files()] and "time.cl" not in [p.name for p in f.files()]
    box = detect(moving_box.scene())
    assert {"TIME", "MOTION"} <= set(box.defines()) and "EMIT_TIME" not in box.defines()
    assert [p.name for p in box.files()][5:7] == ["time.cl", "motion.cl"]
    lit = detect(time_emission.scene())
    assert {"TIME", "MOTION", "EMIT_TIME"} <= set(lit.defines())


def test_grey_scenes_carry_one_channel(monkeypatch):
    """A scene whose colours all have equal channels compiles with GREY (one real per path instead of RGB);
    an RGB colour, or a spectrum, turns it off. The grey kernel gives bitwise the image the RGB kernel gives."""
    import dataclasses

    import numpy as np

    import reference_renderer.render as R
    from analytic_cases import interior_sphere

    sc = interior_sphere.scene(rho=0.6, nee=True, width=8, height=8)
    assert "GREY" in detect(sc).defines()
    tinted = interior_sphere.scene(rho=0.6, width=8, height=8)
    next(iter(tinted.materials.values())).albedo = (0.6, 0.5, 0.6)
    assert "GREY" not in detect(tinted.validate()).defines()
    grey = R.render(sc, 16, seed=4)
    orig = R.detect
    monkeypatch.setattr(R, "detect", lambda s, p, **kw: dataclasses.replace(orig(s, p, **kw), grey=False))
    rgb = R.render(sc, 16, seed=4)
    assert "-DGREY" in grey.build.options and "-DGREY" not in rgb.build.options
    assert np.array_equal(grey.moments.mean, rgb.moments.mean) and np.array_equal(grey.moments.m2, rgb.moments.m2)


def test_layout_constants_reach_the_kernels_from_one_table():
    """Every constant the host and the kernels share is #defined once, by layout.prelude(), with the host's value,
    first in the program; no kernel file defines one of them again (a hand copy could drift from the host)."""
    import re

    from reference_renderer import layout
    from reference_renderer.features import KERNELS

    src = detect(interior_sphere.scene()).source()
    defined = dict(re.findall(r"^#define (\w+) (\S+)", src, re.M))
    for name in layout.SHARED:
        assert defined[name] == str(getattr(layout, name)), name
    assert src.startswith(layout.prelude())
    brdf_dir = KERNELS.parent.parent / "brdfs"
    for f in sorted(KERNELS.rglob("*.cl")) + sorted(brdf_dir.glob("*.cl")):
        again = set(re.findall(r"^\s*#define (\w+)", f.read_text(), re.M)) & set(layout.SHARED)
        assert not again, f"{f.name} defines {sorted(again)}, which layout.py gives every program"
