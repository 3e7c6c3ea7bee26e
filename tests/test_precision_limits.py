"""Inputs the working precision cannot represent are refused at input (reference_renderer/limits.py).

Both sides of each limit on the interior sphere (L = L_e/(1 − ρ) at any radius): a length just inside fp32's
[2^-63, 2^62] renders right, one just outside is refused with one line naming the field, the limit and
--precision f64, and fp64 renders the refused scene right. Without the check fp32 renders the sphere of radius
1e-30 as 0 (its r² underflows), which the judge rejects: the refusal is what keeps that image from being shown.
"""

import pytest

from analytic_cases import interior_sphere
from fredholm import gate
from fredholm.stats import sidak_level
from reference_renderer import limits
from reference_renderer.errors import InputError
from reference_renderer.render import render

SMALL = dict(width=4, height=4)
RENDERS = [("radius", 1.1e-19, "f32"), ("radius", 1e-19, "f64"), ("radius", 1e-30, "f64"),
           ("radius", 4.5e18, "f32"), ("radius", 5e18, "f64"), ("Le", 1.1e-19, "f32"), ("Le", 1e-20, "f64")]
LEVEL = sidak_level(1e-3, 2 * len(RENDERS))


def _judge(p, precision, spp=64, seed=3):
    chk = gate.Check("limits", "interior_sphere", p, precision, spp)
    r = render(interior_sphere.scene(**p), spp, seed=seed, precision=precision)
    return gate.judge(chk, r.moments, LEVEL, r.render_seconds)


def test_limits_follow_from_the_precisions_exponent_range():
    import numpy as np

    for prec, dt in (("f32", np.float32), ("f64", np.float64)):
        lo, hi = limits.LIMITS[prec]
        fi = np.finfo(dt)
        assert dt(lo) * dt(lo) >= fi.smallest_normal and dt(lo / 2) * dt(lo / 2) < fi.smallest_normal
        assert np.isfinite(dt(3) * (dt(2 * hi) * dt(2 * hi)))   # |f|² of a difference of two extreme points


@pytest.mark.parametrize("field, value, precision", RENDERS)
def test_inside_the_limits_renders_right(field, value, precision):
    p = dict(SMALL, **{field: value})
    res = _judge(p, precision)
    assert res.passed, res.as_dict()
    assert res.expected_mean > 0


@pytest.mark.parametrize("field, value, name", [("radius", 1e-19, "shapes[0].radius"),
                                                ("radius", 1e-30, "shapes[0].radius"),
                                                ("radius", 5e18, "shapes[0].radius"),
                                                ("Le", 1e-20, "shapes[0].emission.radiance"),
                                                ("Le", 5e18, "shapes[0].emission.radiance")])
def test_outside_the_limits_is_refused_in_f32(field, value, name):
    with pytest.raises(InputError) as e:
        render(interior_sphere.scene(**dict(SMALL, **{field: value})), 4, precision="f32")
    msg = str(e.value)
    assert e.value.field == name and "\n" not in msg and "f32" in msg and "--precision f64" in msg, msg


def test_refused_scene_would_render_wrong(monkeypatch):
    """The planted bug: with the check off, fp32 renders the radius-1e-30 sphere black and the judge fails."""
    monkeypatch.setattr(limits, "check", lambda scene, precision: None)
    res = _judge(dict(SMALL, radius=1e-30), "f32")
    assert not res.passed and res.measured_mean == 0.0


def test_cli_refuses_with_exit_2(tmp_path):
    import subprocess
    import sys

    r = subprocess.run([sys.executable, "-m", "fredholm", "render", "interior_sphere", "--set", "radius=1e-30",
                        "--spp", "4", "--out", str(tmp_path / "a.exr")], capture_output=True, text=True)
    assert r.returncode == 2 and r.stderr.count("\n") == 1 and "--precision f64" in r.stderr, r.stderr
    assert not (tmp_path / "a.exr").exists()
