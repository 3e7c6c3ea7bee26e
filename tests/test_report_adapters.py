"""The adapters compare reports on: their specs, the reference tracer's moments and settings, an EXR directory's
layouts (exact moments, a NaN pixel, a missing file, a wrong resolution) and Mitsuba 3 where it is installed
(skipped with one line where not)."""

import numpy as np
import pytest

import analytic_cases
from fredholm import adapters, compare
from fredholm.adapters import exr_dir
from reference_renderer.errors import InputError

from test_report_verdicts import _verdicts

def test_adapter_specs():
    assert adapters.get("reference").name == "reference"
    assert adapters.get("reference:f64:nee").name == "reference:f64:nee"
    assert adapters.get("exr:/tmp").name == "exr:/tmp"
    for bad in ("nosuch", "reference:f16", "reference:f32:fast", "exr", "mitsuba:cuda_ad_rgb"):
        with pytest.raises(InputError):
            adapters.get(bad)


def test_reference_adapter_moments_and_settings():
    r = adapters.get("reference:f32:nee").render_request(
        adapters.Request("interior_sphere", {"rho": 0.5, "width": 8, "height": 8}, spp=64, seed=3))
    assert r.moments.shape == (8, 8, 3) and r.has_variance and r.render_seconds > 0
    assert "-DNEE" in r.info["build_options"]
    m, se = r.moments.image_mean()
    assert abs(m[1] - 2.0) < 6 * se[1]


def test_exr_dir_layouts_nan_and_missing(tmp_path):
    from reference_renderer import exr
    from reference_renderer.moments import Moments

    row = compare.plan(["interior_sphere"])[0]
    e = analytic_cases.get(row.case).expected(**row.params)
    # the tracer's own layout is read exactly
    n = np.full(e.shape, 100, np.uint64)
    m = Moments(n, e + 1e-3, np.full(e.shape, 99.0), np.zeros(e.shape, np.uint64), np.zeros(e.shape, np.uint64))
    exr.write(tmp_path / f"{row.label}.exr", m, {"precision": "f32"})
    got = adapters.get(f"exr:{tmp_path}").render_request(adapters.Request(row.case, row.params, row.label))
    # hi + lo float32 pairs carry ~48 bits
    assert np.allclose(got.moments.mean, m.mean, rtol=1e-13, atol=0) and np.allclose(got.moments.m2, m.m2, rtol=1e-12)
    # a NaN pixel is counted, and the verdict is "non-finite"
    mean = e.copy()
    mean[3, 4, :] = np.nan
    exr_dir.write_image(tmp_path / f"{row.label}.exr", mean, np.ones(e.shape), spp=64)
    v, rep = _verdicts(tmp_path, [row])
    assert v == ["non-finite"] and rep["runs"][0].gate["nan_count"] == 1
    # a missing file or a wrong resolution: one clear InputError
    with pytest.raises(InputError, match="convex_furnace"):
        adapters.get(f"exr:{tmp_path}").render_request(adapters.Request("convex_furnace"))
    exr_dir.write_image(tmp_path / "convex_furnace.exr", np.ones((4, 4, 3)))
    with pytest.raises(InputError, match="resolution"):
        adapters.get(f"exr:{tmp_path}").render_request(adapters.Request("convex_furnace"))


def test_mitsuba_missing_is_skipped_cleanly(monkeypatch):
    from fredholm.adapters import mitsuba as mt

    monkeypatch.setattr(mt, "mitsuba_version", lambda: None)
    monkeypatch.setattr(mt, "_AVAILABLE", {})
    ad = adapters.get("mitsuba:llvm_ad_rgb")
    ok, why = ad.available()
    assert not ok and "not installed" in why
    rep = compare.run([ad], compare.plan(["interior_sphere"]))
    assert rep["runs"][0].status == "skipped" and "not installed" in rep["runs"][0].reason


# the translation's scene and reasons, and the depth/roulette mapping: tests/test_mitsuba_translation.py


@pytest.mark.parametrize("case,params", [
    ("convex_furnace", {"width": 32}),
    ("interior_sphere", {"rho": 0.7, "nee": True, "rr_start": 3, "width": 32, "height": 32}),
])
def test_mitsuba_runs_the_same_estimator(case, params):
    """With NEE on, the translated scene makes Mitsuba's path tracer the same estimator as ours (power-heuristic
    MIS, uniform emitter choice, roulette on the max channel from the same vertex): the per-sample variances agree.
    The mean over 1024 pixels of each pixel's variance from 64 samples has a sampling error of a few per cent;
    a roulette one vertex later or earlier moves it by a factor (≈ 7 on the convex furnace, whose first-bounce
    roulette drops the BSDF-sampled environment), far outside ±15 %."""
    pytest.importorskip("mitsuba", exc_type=ImportError)
    mi = adapters.get("mitsuba:scalar_rgb")
    ok, why = mi.available()
    if not ok:
        pytest.skip(why)
    ref = adapters.ReferenceAdapter("f64")
    v_ref = ref.render_request(adapters.Request(case, params, spp=64, seed=1)).moments.variance[..., 1].mean()
    v_mi = mi.render_request(adapters.Request(case, params, spp=64, seed=1)).moments.variance[..., 1].mean()
    assert 0.85 < v_ref / v_mi < 1.15, (v_ref, v_mi)


def test_mitsuba_scalar_rgb_renders_moments():
    pytest.importorskip("mitsuba", exc_type=ImportError)
    ad = adapters.get("mitsuba:scalar_rgb")
    ok, why = ad.available()
    if not ok:
        pytest.skip(why)
    r = ad.render_request(adapters.Request("convex_furnace", {"width": 8}, spp=16, seed=1))
    assert r.moments.shape == (8, 8, 3) and r.has_variance
    e = analytic_cases.get("convex_furnace").expected(width=8)
    m, se = r.moments.image_mean()
    assert abs(m[1] - e[..., 1].mean()) < 6 * se[1] + 1e-6
    assert r.info["variant"] == "scalar_rgb"
