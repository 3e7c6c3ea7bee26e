"""Time: shutter sampling, keyframed motion (kernel against its numpy twin), the time cases' closed forms, the
zero-length shutter and the ended motion, scene validation and the compile-time specialization."""

import json
import subprocess
import sys

import numpy as np
import pytest
from scipy import integrate, stats

from analytic_cases import moving_box, time_emission
from fredholm import gate
from reference_renderer import layout, mutants
from reference_renderer.errors import InputError
from reference_renderer.features import KERNELS, detect
from reference_renderer.motion import Keyframe, Modulation, Motion, quat_axis_angle, quat_rotate, slerp
from reference_renderer.render import render
from reference_renderer.scene import scene_from_dict

# ---------------------------------------------------------------------------------------------------------------
# Kernel probes: the very .cl files the tracer compiles, on arrays.

PROBE_CL = r"""
__kernel void times(__global const real* tdata, uint seed, uint npix, __global real* out) {
    uint i = get_global_id(0);
    out[i] = shutter_time(tdata, i % npix, i / npix, seed);
}
/* world positions of object-space points x at times t, and the object-space ray of a world ray */
__kernel void poses(__global const real* m, __global const real* t, __global const real* x, __global real* out,
                    __global real* oray) {
    uint i = get_global_id(0);
    Pose p = motion_at(m, t[i]);
    real3 w = point_to_world(&p, load3(x + 3 * i));
    out[3 * i] = w.x; out[3 * i + 1] = w.y; out[3 * i + 2] = w.z;
    Ray r; r.o = w; r.d = vector_to_world(&p, v3(0, 0, 1)); r.skip = NO_PRIM;
    Ray o = ray_to_object(&p, &r);
    oray[6 * i] = o.o.x; oray[6 * i + 1] = o.o.y; oray[6 * i + 2] = o.o.z;
    oray[6 * i + 3] = o.d.x; oray[6 * i + 4] = o.d.y; oray[6 * i + 5] = o.d.z;
}
"""


def _program(dev, precision, mutant=None):
    import pyopencl as cl

    files = ["real.cl", "rng.cl", "frame.cl", "warp.cl", "hit.cl", "time.cl", "motion.cl"]
    src = layout.prelude() + "\n".join(mutants.apply(f, (KERNELS / f).read_text(), mutant) for f in files) + PROBE_CL
    opts = ["-DTIME", "-DMOTION"] + (["-DREAL_FP64", "-DACC_FP64"] if precision == "f64"
                                      else ["-cl-single-precision-constant"])
    return cl.Program(dev.context, src).build(options=opts)


def _run(dev, prg, name, n, *arrays, outs, precision="f64", scalars=()):
    import pyopencl as cl

    dt = np.float64 if precision == "f64" else np.float32
    mf = cl.mem_flags
    ins = [cl.Buffer(dev.context, mf.READ_ONLY | mf.COPY_HOST_PTR, hostbuf=np.ascontiguousarray(a, dt))
           for a in arrays]
    res = [np.empty(k * n, dt) for k in outs]
    bufs = [cl.Buffer(dev.context, mf.WRITE_ONLY, r.nbytes) for r in res]
    cl.Kernel(prg, name)(dev.queue, (n,), None, *ins, *scalars, *bufs)
    for r, b in zip(res, bufs):
        cl.enqueue_copy(dev.queue, r, b)
    dev.queue.finish()
    return [r.astype(np.float64) for r in res]


def _shutter_times(dev, prg, t0, t1, seed=3, npix=64, spp=1024, precision="f64"):
    return _run(dev, prg, "times", npix * spp, np.array([t0, t1]), outs=[1], precision=precision,
                scalars=(np.uint32(seed), np.uint32(npix)))[0]


@pytest.mark.parametrize("precision", ["f32", "f64"])
def test_shutter_times_are_uniform_over_the_shutter(dev, precision):
    prg = _program(dev, precision)
    t = _shutter_times(dev, prg, 0.25, 1.75, precision=precision)
    assert t.min() >= 0.25 and t.max() < 1.75
    # χ² over 64 equal bins, 65536 times: p < 1e-6 would be a false alarm once in 10⁶ runs
    counts = np.histogram(t, bins=64, range=(0.25, 1.75))[0]
    assert stats.chisquare(counts).pvalue > 1e-6
    # the time depends only on (seed, pixel, sample): the same numbers again, different ones for another seed
    assert np.array_equal(t, _shutter_times(dev, prg, 0.25, 1.75, precision=precision))
    assert not np.array_equal(t, _shutter_times(dev, prg, 0.25, 1.75, seed=4, precision=precision))
    # a zero-length shutter pins every time
    assert (_shutter_times(dev, prg, 0.6, 0.6, spp=8, precision=precision) == np.float32(0.6)
            if precision == "f32" else _shutter_times(dev, prg, 0.6, 0.6, spp=8) == 0.6).all()


def test_shutter_check_fails_on_the_planted_bug(dev):
    prg = _program(dev, "f64", mutant="shutter_over_2t1")
    t = _shutter_times(dev, prg, 0.25, 1.75)
    counts = np.histogram(t, bins=64, range=(0.25, 1.75))[0]
    assert t.max() >= 1.75 or stats.chisquare(counts).pvalue <= 1e-6


def _motion():
    return Motion(pivot=(0.3, -0.2, 0.1), keys=[
        Keyframe(0.0, (0, 0, 0), (0, 0, 1), 0.0),
        Keyframe(0.4, (1.0, 0.5, -0.2), (1, 2, 0.5), 70.0),
        Keyframe(1.0, (-0.3, 0.2, 0.8), (0, 1, -1), 150.0),
    ])


def _pack_motion(m):
    from reference_renderer.motion import pack_time

    tdata, tmap = pack_time((0, 1), [[m], [], []], [], [])
    return tdata[int(tmap[tmap[0]]):]


@pytest.mark.parametrize("precision,tol", [("f64", 1e-12), ("f32", 2e-6)])
def test_motion_interpolation_matches_numpy(dev, precision, tol):
    m = _motion()
    rng = np.random.default_rng(5)
    n = 4096
    t = np.concatenate([rng.uniform(-0.5, 1.5, n - 5), [0.0, 0.4, 1.0, -3.0, 7.0]])  # keys, before, after
    x = rng.uniform(-1, 1, (n, 3))
    w, orays = _run(dev, _program(dev, precision), "poses", n, _pack_motion(m), t, x.ravel(), outs=[3, 6],
                    precision=precision)
    ref = np.array([m.to_world(xi, ti) for xi, ti in zip(x, t)])
    assert np.abs(w.reshape(n, 3) - ref).max() < tol * 4
    # the object-space ray of the world point is the object-space point again, and its direction is +z
    o = orays.reshape(n, 6)
    assert np.abs(o[:, :3] - x).max() < tol * 8
    assert np.abs(o[:, 3:] - [0, 0, 1]).max() < tol * 4


def test_motion_interpolation_check_fails_on_the_planted_bugs(dev):
    m = _motion()
    t = np.linspace(0.05, 0.95, 64)
    x = np.tile([0.5, 0.4, -0.3], (64, 1))
    ref = np.array([m.to_world(xi, ti) for xi, ti in zip(x, t)])
    for mut in ("rotation_wrong_sign", "translation_not_interpolated"):
        w = _run(dev, _program(dev, "f64", mut), "poses", 64, _pack_motion(m), t, x.ravel(), outs=[3, 6])[0]
        assert np.abs(w.reshape(64, 3) - ref).max() > 1e-3, mut


def test_slerp_is_constant_speed_about_one_axis():
    qa, qb = quat_axis_angle((0, 0, 1), 10.0), quat_axis_angle((1, 1, 0), 100.0)
    om = np.arccos(qa @ qb)
    for s in np.linspace(0, 1, 11):
        q = slerp(qa, qb, s)
        assert abs(np.linalg.norm(q) - 1) < 1e-14
        assert abs(np.arccos(np.clip(q @ qa, -1, 1)) - s * om) < 1e-12
    # a turn of θ about z takes x to (cos θ, sin θ, 0) (right-handed)
    v = quat_rotate(quat_axis_angle((0, 0, 1), 30.0), [1, 0, 0])
    assert np.allclose(v, [np.cos(np.pi / 6), np.sin(np.pi / 6), 0], atol=1e-15)


# ---------------------------------------------------------------------------------------------------------------
# Closed forms, in float64, against independent computations.


def _brute_coverage(p, k=24, nt=200):
    """Pixel coverage by a (k × k) sub-pixel grid × nt shutter times: the box at each time, in world space."""
    W, V = p["width"], p["view"]
    c = (np.arange(W * k) + 0.5) / (W * k) * V - V / 2
    X, Y = np.meshgrid(c[::-1], c[::-1], indexing="ij")   # image row ↔ x from the top, column ↔ y from the left
    m = moving_box.scene(**{q: p[q] for q in p}).shapes[0].motion
    ts = [p["t0"]] if p["t1"] == p["t0"] else p["t0"] + (np.arange(nt) + 0.5) / nt * (p["t1"] - p["t0"])
    acc = np.zeros_like(X)
    for t in ts:
        q, T = m.at(t)
        # the world point back to object space: R^T (x − T)
        P = np.stack([X - T[0], Y - T[1], np.zeros_like(X) - T[2]], -1)
        u = -np.asarray(q[:3])                              # the conjugate: R^T
        cc = np.cross(u, P)
        o = P + 2 * (q[3] * cc + np.cross(u, cc))
        acc += (o[..., 0] >= p["a"]) & (o[..., 0] <= p["b"]) & (o[..., 1] >= p["c"]) & (o[..., 1] <= p["d"])
    return (acc / len(ts)).reshape(W, k, W, k).mean((1, 3)), 1.0 / k + 1.0 / nt


@pytest.mark.parametrize("over", [dict(), dict(t0=0.37, t1=0.37), dict(k0=-2.0, k1=-1.0, theta=90.0, D=0.3),
                                  dict(k0=-2.0, k1=-1.0, theta=-90.0, D=0.3), dict(t0=-0.5, t1=0.6),
                                  dict(t0=0.5, t1=1.5, D=-0.7)])
def test_moving_box_coverage_against_brute_force(over):
    p = moving_box.params(width=8, **over)
    exact = moving_box.coverage(**p)
    brute, err = _brute_coverage(p)
    # the grid's error: a box edge crossing a pixel misclassifies ≤ one sub-pixel column per edge, and the time
    # grid's midpoint rule is off by ≤ 1/nt of the sweep
    assert np.abs(brute - exact).max() < 2 * err, over
    assert np.isclose(exact.sum() * (p["view"] / 8) ** 2, brute.sum() * (p["view"] / 8) ** 2, atol=0.02)


def test_trapezoid_profile():
    """Along the motion a point's coverage is a trapezoid in time; mean_overlap integrates it exactly."""
    f = lambda s: moving_box.overlap(0.0, 0.1, -0.3 + s, -0.05 + s)  # noqa: E731
    val, err = integrate.quad(f, 0.0, 0.6, points=[0.05, 0.15, 0.3, 0.4], epsabs=1e-14)
    assert abs(moving_box.mean_overlap(0.0, 0.1, -0.3, -0.05, 0.0, 0.6) - val / 0.6) < 1e-13


def test_modulation_shutter_mean_by_quadrature():
    m = Modulation(0.8, 1.3, 0.7)
    for t0, t1 in ((0.0, 0.8), (-0.4, 2.2), (1.0, 1.0 + 1.3), (0.2, 0.2000001)):
        q, err = integrate.quad(lambda t: float(m.factor(t)), t0, t1, epsabs=1e-13)
        assert abs(m.shutter_mean(t0, t1) - q / (t1 - t0)) < 1e-7 if t1 - t0 < 1e-5 else 1e-12
    assert abs(m.shutter_mean(1.0, 2.3) - 1) < 1e-14   # a whole period averages out
    assert m.shutter_mean(0.3, 0.3) == pytest.approx(1 + 0.8 * np.sin(2 * np.pi * 0.3 / 1.3 + 0.7), abs=1e-15)


# ---------------------------------------------------------------------------------------------------------------
# Renders: zero-length shutter, ended motion, fast motion, Scene.scaled, both precisions.


def _still_box_scene(**over):
    sc = moving_box.scene(D=0.0, **over)
    sc.shapes[0].motion = None
    return sc


@pytest.mark.parametrize("precision", ["f32", "f64"])
def test_zero_shutter_equals_the_still_render(dev, precision):
    """A zero-length shutter at t is the still scene posed at t. With the same seed the two renders use the same
    random numbers (the time takes a block of its own), and the moving one only computes the same geometry in the
    box's object space (o − T instead of the corner + T): the images agree to rounding at the box's edges — bitwise
    on PoCL here — and the still one passes its closed form."""
    z = moving_box.scene(t0=0.25, t1=0.25, D=0.8, width=16)
    still = _still_box_scene(width=16)
    still.shapes[0].corner = (still.shapes[0].corner[0] + 0.2, *still.shapes[0].corner[1:])
    still.validate()
    a = render(z, 256, seed=5, precision=precision, device=dev)
    b = render(still, 256, seed=5, precision=precision, device=dev)
    assert "MOTION" in a.features.defines() and "TIME" not in b.features.defines()
    differ = a.moments.mean != b.moments.mean
    assert differ.mean() <= 0.01
    se = np.sqrt(a.moments.variance_of_mean + b.moments.variance_of_mean)
    assert (np.abs(a.moments.mean - b.moments.mean) <= 6 * se + 1e-6).all()
    lvl = 1e-4
    res = gate.judge(gate.Check("zero", "moving_box", dict(t0=0.25, t1=0.25, D=0.8, width=16), precision, 256),
                     a.moments, lvl, 0.0)
    assert res.passed, res


def test_ended_motion_has_no_blur(dev):
    """Keys at −2 and −1, shutter [0, 1]: the box rests at its last pose (turned by 90°, shifted by 0.3)."""
    over = dict(k0=-2.0, k1=-1.0, theta=90.0, D=0.3, width=16)
    r = render(moving_box.scene(**over), 1024, seed=9, device=dev)
    e = moving_box.expected(**over)
    assert set(np.unique(np.round(e[..., 1], 12))) - {1.0, 3.0}  # partial pixels at the edges only
    res = gate.judge(gate.Check("ended", "moving_box", over, "f32", 1024), r.moments, 1e-4, 0.0)
    assert res.passed, res
    # no blur: every pixel is fully in, fully out, or cut by a still edge — the same image as a still render
    still = _still_box_scene(width=16)
    sh = still.shapes[0]
    sh.corner, sh.edge_u, sh.edge_v = (-0.29 + 0.3, -1.23, 0.0), (0.76, 0, 0), (0, 0.62, 0)
    s = render(still.validate(), 1024, seed=9, device=dev)
    assert np.abs(s.moments.mean - r.moments.mean).max() <= 6 * np.sqrt(
        (s.moments.variance_of_mean + r.moments.variance_of_mean).max()) + 1e-6


def test_time_cases_scaled(dev):
    """Scene.scaled carries the motion (translations and pivot scale, angles and times do not)."""
    for s in (1e-3, 1e3):
        sc = time_emission.scene(width=8).scaled(s)
        assert sc.shapes[0].motion.keys[1].translate[0] == pytest.approx(0.4 * s)
        r = render(sc, 512, seed=21, device=dev)
        res = gate.judge(gate.Check("scaled", "time_emission", dict(width=8), "f32", 512), r.moments, 1e-4, 0.0)
        assert res.passed, (s, res.z)


# ---------------------------------------------------------------------------------------------------------------
# Scenes: JSON, validation, specialization.

SCENE = {
    "sensor": {"type": "orthographic", "position": [0, 0, 3], "look_at": [0, 0, 0], "up": [0, 1, 0],
               "view_width": 2, "width": 8, "height": 8, "shutter": [0, 1]},
    "materials": {"k": {"type": "lambert", "albedo": 0}},
    "shapes": [{"type": "disk", "center": [-0.5, 0, 0], "radius": 0.3, "material": "k",
                "emission": {"radiance": 2, "modulation": {"amplitude": 0.5, "period": 1, "phase": 0.2}},
                "motion": {"pivot": [0, 0, 0],
                           "keys": [{"t": 0, "translate": [0, 0, 0]},
                                    {"t": 1, "translate": [1, 0, 0], "rotate": {"axis": [0, 0, 1], "angle": 45}}]}},
               {"type": "sphere", "center": [0, 0.5, 0], "radius": 0.2, "material": "k"}],
    "lights": [{"type": "environment", "radiance": 1}],
    "integrator": {"max_depth": 0, "rr": "off"},
}


def test_scene_json_round_trip_and_flags():
    sc = scene_from_dict(json.loads(json.dumps(SCENE)))
    again = scene_from_dict(json.loads(json.dumps(sc.to_dict())))
    assert again.to_dict() == sc.to_dict()
    assert again.sensor.shutter == (0.0, 1.0) and again.shapes[0].motion.keys[1].angle == 45.0
    d = detect(sc).defines()
    for flag in ("TIME", "MOTION", "EMIT_TIME"):
        assert flag in d
    # a shutter alone needs no time code: nothing in the scene depends on t
    still = json.loads(json.dumps(SCENE))
    del still["shapes"][0]["motion"], still["shapes"][0]["emission"]["modulation"]
    f = detect(scene_from_dict(still))
    assert not {"TIME", "MOTION", "EMIT_TIME"} & set(f.defines())
    src = f.source()
    assert "---- time.cl" not in src and "---- motion.cl" not in src and "INLINE Pose motion_at(" not in src
    assert "---- time.cl" in detect(sc).source() and "---- motion.cl" in detect(sc).source()


@pytest.mark.parametrize("path,value,field", [
    ("sensor.shutter", [1, 0], "sensor.shutter"),
    ("sensor.shutter", [0], "sensor.shutter"),
    ("shapes[0].motion.keys[1].t", 0, "shapes[0].motion.keys[1].t"),
    ("shapes[0].motion.keys[1].rotate.axis", [0, 0, 0], "shapes[0].motion.keys[1].rotate.axis"),
    ("shapes[0].motion.keys[1].rotate.angle", 180, "shapes[0].motion.keys[1].rotate.angle"),
    ("shapes[0].motion.keys", [], "shapes[0].motion.keys"),
    ("shapes[0].motion.speed", 1, "shapes[0].motion.speed"),
    ("shapes[0].emission.modulation.amplitude", 1.5, "shapes[0].emission.modulation.amplitude"),
    ("shapes[0].emission.modulation.period", 0, "shapes[0].emission.modulation.period"),
])
def test_bad_time_fields_name_the_field(path, value, field):
    from reference_renderer.scene import set_path

    d = json.loads(json.dumps(SCENE))
    set_path(d, path, value)
    with pytest.raises(InputError) as e:
        scene_from_dict(d)
    assert str(e.value).startswith(field + ":")


def test_cli_renders_a_moving_scene_and_refuses_bad_input(tmp_path):
    p = tmp_path / "moving.json"
    p.write_text(json.dumps(SCENE))
    out = tmp_path / "m.exr"
    fh = [sys.executable, "-m", "fredholm"]
    r = subprocess.run(fh + ["render", str(p), "--spp", "16", "--out", str(out), "--json"], capture_output=True,
                       text=True)
    assert r.returncode == 0, r.stderr
    info = json.loads(r.stdout)
    assert {"-DTIME", "-DMOTION", "-DEMIT_TIME"} <= set(info["build_options"])
    from reference_renderer import exr

    m, meta = exr.read(out)
    assert m.shape[:2] == (8, 8) and int(m.n[..., 1].min()) == 16 and m.nan_count == 0
    bad = tmp_path / "bad.exr"
    r = subprocess.run(fh + ["render", str(p), "--set", "sensor.shutter=[2,1]", "--spp", "4", "--out", str(bad)],
                       capture_output=True, text=True)
    assert r.returncode == 2 and not bad.exists()
    assert r.stderr.strip().count("\n") == 0 and r.stderr.startswith("fredholm: error: sensor.shutter:")


@pytest.mark.parametrize("precision", ["f32", "f64"])
def test_moving_mesh_box_closed_form(dev, precision):
    """The box as a two-triangle mesh, moving the other way: its own BVH, traversed in object space."""
    over = dict(shape="mesh", D=-0.9, a=0.7, b=1.3, width=16)
    r = render(moving_box.scene(**over), 1024, seed=31, precision=precision, device=dev)
    res = gate.judge(gate.Check("mesh", "moving_box", over, precision, 1024), r.moments, 1e-4, 0.0)
    assert res.passed, res


def test_extremely_fast_motion(dev):
    """16,000 pixels per shutter: the box crosses the view in 0.2 % of the shutter; no NaN/Inf, closed form."""
    over = dict(D=1000.0, a=-500.0, b=-499.7, width=16)
    r = render(moving_box.scene(**over), 4096, seed=13, device=dev)
    assert r.moments.nan_count == 0 and r.moments.inf_count == 0
    res = gate.judge(gate.Check("fast", "moving_box", over, "f32", 4096), r.moments, 1e-4, 0.0)
    assert res.passed and res.expected_mean > 1.0, res


@pytest.mark.slow
def test_moving_emissive_mesh_nee(dev):
    """A moving, modulated emissive icosphere enclosure with NEE: the closed form holds, and NEE sampling the
    emitter at the shutter's opening instead of the path's time is caught."""
    over = dict(shape="mesh", width=8)
    c = gate.Check("mesh_nee", "time_emission", over, "f32", 2048)
    r = render(time_emission.scene(**over), 2048, seed=41, device=dev)
    assert gate.judge(c, r.moments, 1e-4, 0.0).passed
    bad = render(time_emission.scene(**over), 2048, seed=41, device=dev, mutant="nee_time_frozen")
    assert not gate.judge(c, bad.moments, 1e-4, 0.0).passed
