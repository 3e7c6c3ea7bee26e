"""Reports, metrics, adapters, scene export and the bias verdict (fredholm report / compare / export)."""

import json
import math
import os
import subprocess
import sys
import xml.etree.ElementTree as ET

import numpy as np
import pytest

import analytic_cases
from fredholm import adapters, compare, metrics
from fredholm.adapters import exr_dir
from reference_renderer.errors import InputError

FREDHOLM = [sys.executable, "-m", "fredholm"]


def run(*args):
    return subprocess.run(FREDHOLM + list(args), capture_output=True, text=True,
                          env={**os.environ, "OPENBLAS_NUM_THREADS": "1"})


# ---------------------------------------------------------------------------------------------------------------
# metrics against hand-computed values

X = np.array([1.0, 2.0, 3.0, 6.0]).reshape(1, 4, 1)
E = np.array([1.0, 2.0, 2.0, 4.0]).reshape(1, 4, 1)


def test_rmse_relmse_smape_psnr_efficiency_by_hand():
    # differences 0, 0, 1, 2: MSE = 5/4
    assert metrics.mse(X, E) == pytest.approx(1.25, rel=1e-15)
    assert metrics.rmse(X, E) == pytest.approx(math.sqrt(1.25), rel=1e-15)
    # relMSE = mean(d² / (e² + 0.01)) = (1/4.01 + 4/16.01) / 4
    assert metrics.relmse(X, E) == pytest.approx((1 / 4.01 + 4 / 16.01) / 4, rel=1e-14)
    # SMAPE = mean(2|d| / (|x| + |e|)) = (0 + 0 + 2/5 + 4/10) / 4
    assert metrics.smape(X, E) == pytest.approx(0.2, rel=1e-14)
    assert metrics.smape(np.zeros(3), np.zeros(3)) == 0.0  # x = e = 0 is an exact match
    # PSNR with the stated range R = max(e) − min(0, min(e)) = 4: 10 log10(16 / 1.25)
    assert metrics.data_range(E) == 4.0
    assert metrics.psnr(X, E) == pytest.approx(10 * math.log10(12.8), rel=1e-14)
    assert metrics.psnr(E, E) == math.inf
    # efficiency 1 / (MSE t) at t = 2 s
    assert metrics.efficiency(X, E, 2.0) == pytest.approx(0.4, rel=1e-15)


def test_non_finite_propagates_and_is_counted():
    x = X.copy()
    x[0, 1, 0] = np.nan
    assert math.isnan(metrics.rmse(x, E)) and math.isnan(metrics.smape(x, E))
    assert metrics.finite_count(x) == 1
    x[0, 2, 0] = np.inf
    assert metrics.finite_count(x) == 2


def test_ssim_of_constant_images_by_hand():
    # constant images a = 1 (expected), b = 1.1: σ = 0, so SSIM = (2ab + C1) / (a² + b² + C1), C1 = (0.01 R)², R = 1
    e = np.ones((8, 8, 3))
    x = np.full((8, 8, 3), 1.1)
    c1 = (0.01 * 1.0) ** 2
    assert metrics.ssim(x, e) == pytest.approx((2.2 + c1) / (2.21 + c1), rel=1e-9)
    assert metrics.ssim(e, e) == pytest.approx(1.0, rel=1e-12)
    assert metrics.ssim(np.ones((1, 5, 3)), np.ones((1, 5, 3))) is None  # a probe strip has no 7×7 window


def test_delta_e2000_of_a_lightness_difference_by_hand():
    # expected white Y = 1 → L* = 100; grey 0.18 → L* = 116·0.18^(1/3) − 16; a* = b* = 0 for both, so
    # ΔE00 = |ΔL*| / S_L with S_L = 1 + 0.015 (L̄ − 50)² / √(20 + (L̄ − 50)²) (Sharma et al. 2005, eq. 4-18)
    e = np.ones((2, 2, 3))
    x = np.full((2, 2, 3), 0.18)
    l1, l2 = 100.0, 116 * 0.18 ** (1 / 3) - 16
    lb = (l1 + l2) / 2
    sl = 1 + 0.015 * (lb - 50) ** 2 / math.sqrt(20 + (lb - 50) ** 2)
    assert metrics.delta_e2000(x, e) == pytest.approx((l1 - l2) / sl, rel=1e-4)
    assert metrics.delta_e2000(e, e) == pytest.approx(0.0, abs=1e-9)


def test_flip_is_zero_on_identity_and_grows_with_error():
    rng = np.random.default_rng(0)
    e = np.ones((16, 16, 3))
    small = e * (1 + 0.01 * rng.standard_normal(e.shape))
    large = e * (1 + 0.3 * rng.standard_normal(e.shape)).clip(0)
    assert metrics.flip(e, e) == pytest.approx(0.0, abs=1e-7)
    assert 0 < metrics.flip(small, e) < metrics.flip(large, e) <= 1
    assert metrics.flip(np.ones((1, 4, 3)), np.ones((1, 4, 3))) is None


def test_convergence_slope_by_hand():
    n = np.array([1.0, 4.0, 16.0, 64.0])
    assert metrics.convergence_slope(n, 3 / np.sqrt(n)) == pytest.approx(-0.5, abs=1e-12)
    assert metrics.convergence_slope(n, np.full(4, 0.1)) == pytest.approx(0.0, abs=1e-12)  # a bias plateau


# ---------------------------------------------------------------------------------------------------------------
# adapters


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


def _planted_dir(tmp_path, rows, factor, seed, variance=True, spp=256, s2=0.25):
    """One EXR per row: the closed-form image × factor plus Gaussian noise of per-sample variance s2 at spp."""
    rng = np.random.default_rng(seed)
    tmp_path.mkdir(parents=True, exist_ok=True)
    for row in rows:
        e = analytic_cases.get(row.case).expected(**row.params)
        mean = e * factor + rng.standard_normal(e.shape[:2])[..., None] * math.sqrt(s2 / spp)
        exr_dir.write_image(tmp_path / f"{row.label}.exr", mean, np.full(e.shape, s2) if variance else None,
                            spp=spp, render_seconds=0.5)
    return tmp_path


def _verdicts(directory, rows, seed=1):
    rep = compare.run([adapters.get(f"exr:{directory}")], rows, seed=seed, image_metrics=False)
    return [r.verdict for r in rep["runs"]], rep


ROWS = [r for r in compare.plan(["interior_sphere", "convex_furnace"]) if r.label != "interior_sphere_rho0.9"]


@pytest.mark.parametrize("variance", [True, False], ids=["with_variance", "no_variance"])
def test_bias_verdict_on_planted_images(tmp_path, variance):
    """Images 1 % high are named biased; unbiased noisy ones are not, over 20 noise seeds each (fixed seeds
    0..19; with variance the per-pixel tests run too, without it the between-pixel spread is used)."""
    for seed in range(20):
        v, rep = _verdicts(_planted_dir(tmp_path / f"b{seed}", ROWS, 1.01, seed, variance), ROWS)
        assert v == ["biased"] * len(ROWS), (seed, [r.verdict_text for r in rep["runs"]])
        assert rep["biased_renderers"] == [f"exr:{tmp_path / f'b{seed}'}"]
        g = rep["runs"][0].gate
        assert (g["measured_mean"] / g["expected_mean"] - 1) == pytest.approx(0.01, abs=0.004)
        v, rep = _verdicts(_planted_dir(tmp_path / f"u{seed}", ROWS, 1.0, seed, variance), ROWS)
        assert v == ["no bias detected"] * len(ROWS), (seed, [r.verdict_text for r in rep["runs"]])
        assert rep["runs"][0].has_variance is variance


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


def test_reference_mutant_is_named_biased():
    """The planted BSDF weight 1 % high (reference_renderer/mutants.py) is named biased; correct code is not."""
    rows = [compare.Row("sphere", "interior_sphere", {"rho": 0.5, "width": 32, "height": 32}, (64, 256))]
    good = adapters.ReferenceAdapter("f32")
    bad = adapters.ReferenceAdapter("f32", mutant="albedo_1pct_high")
    rep = compare.run([good, bad], rows, seed=4)
    v = {r.renderer: r for r in rep["runs"]}
    assert v[good.name].verdict == "no bias detected"
    assert v[bad.name].verdict == "biased" and "biased: +" in v[bad.name].verdict_text
    assert rep["biased_renderers"] == [bad.name]
    assert v[bad.name].info["efficiency_ratio_vs_reference"] > 0  # variance dominates the MSE at 256 spp
    assert v[good.name].info["efficiency_ratio_vs_reference"] == 1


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


# ---------------------------------------------------------------------------------------------------------------
# scene export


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


# ---------------------------------------------------------------------------------------------------------------
# the commands


def test_report_and_compare_cli(tmp_path):
    out = tmp_path / "rep"
    p = run("report", "interior_sphere", "--counts", "4,16", "--renderer", "reference", "--out", str(out), "--quiet")
    assert p.returncode == 0, p.stderr
    for f in ("report.html", "report.md", "report.json", "error_vs_time.png", "images_interior_sphere_rho0.5.png"):
        assert (out / f).is_file(), f
    d = json.loads((out / "report.json").read_text())
    env = d["environment"]
    assert env["device"]["platform"] and env["pocl"] and env["packages"]["numpy"]
    r0 = d["runs"][0]
    assert [p["spp"] for p in r0["points"]] == [4, 16] and r0["gate"]["min_detectable_bias"] > 0
    assert r0["info"]["precision"] == "f32" and r0["info"]["build_options"]
    for k in ("rmse", "relmse", "smape", "psnr", "ssim", "flip", "delta_e2000", "efficiency"):
        assert k in r0["points"][0]["metrics"]
    page = (out / "report.html").read_text()
    assert "data:image/png;base64," in page and 'src="http' not in page
    # compare: a planted biased EXR directory is named biased, exit 1
    planted = _planted_dir(tmp_path / "exr", compare.plan(["interior_sphere"]), 1.01, 0)
    p = run("compare", "interior_sphere", "--renderer", f"reference,exr:{planted}", "--counts", "16,64",
            "--out", str(tmp_path / "cmp"), "--quiet")
    assert p.returncode == 1, p.stderr
    assert f"exr:{planted}" in p.stdout and "biased: +" in p.stdout
    md = (tmp_path / "cmp" / "report.md").read_text()
    assert "Biased: exr:" in md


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


@pytest.mark.slow
def test_compare_reference_unbiased_over_seeds():
    """The reference tracer is never named biased on the standard cases over 20 seeds (family-wise α = 1e-3
    per run), and the 1 % mutant always is."""
    good = adapters.ReferenceAdapter("f32")
    for seed in range(100, 120):
        rep = compare.run([good], compare.STANDARD, seed=seed, image_metrics=False)
        assert rep["biased_renderers"] == [], (seed, [r.verdict_text for r in rep["runs"]])
    bad = adapters.ReferenceAdapter("f32", mutant="albedo_1pct_high")
    rows = [compare.Row("sphere", "interior_sphere", {"rho": 0.5, "width": 32, "height": 32}, (64, 256))]
    for seed in range(100, 120):
        assert compare.run([bad], rows, seed=seed, image_metrics=False)["biased_renderers"] == [bad.name], seed


def test_renders_wait_for_mitsubas_thread_pool(monkeypatch):
    """settle() returns at once when Mitsuba has not rendered, and otherwise waits until SETTLE_SECONDS have
    passed since its last render (its thread pool spins for a while and would slow the next renderer)."""
    import time

    from fredholm.adapters import mitsuba

    monkeypatch.setattr(mitsuba, "_LAST_END", -float("inf"))
    t0 = time.perf_counter()
    mitsuba.settle()
    assert time.perf_counter() - t0 < 0.05
    monkeypatch.setattr(mitsuba, "_LAST_END", time.perf_counter())
    mitsuba.settle()
    assert time.perf_counter() - mitsuba._LAST_END >= mitsuba.SETTLE_SECONDS


def test_matrix_cell_names_the_test_that_rejected():
    """A biased cell says which test rejected: the whole image (bias ± s.e.), only the per-pixel tiles, or only
    the ΔE2000 check of colorchecker_furnace (before, the last read 'biased locally (0 of 0 tiles)')."""
    from fredholm import report

    row = compare.plan(["colorchecker_furnace"])[0]
    gate = {"expected_mean": 1.0, "measured_mean": 1.0, "stderr": 1e-4, "z": 0.1, "p_value": 0.9, "level": 1e-5,
            "min_detectable_bias": 1e-3, "spp": 64, "pixel_failures": 0, "pixel_tests": 0, "delta_e": 23.4,
            "delta_e_bound": 0.0037}
    run_ = compare.Run("cycles", row, gate=gate, verdict="biased")
    assert report.cell(run_) == "biased: ΔE2000 23.4 above its bound 0.0037"
    run_.gate = {**gate, "pixel_failures": 2, "pixel_tests": 16, "delta_e": None, "delta_e_bound": None}
    assert report.cell(run_) == "biased locally (2 of 16 tiles)"
    run_.gate = {**gate, "measured_mean": 1.01, "p_value": 1e-9}
    assert report.cell(run_) == "biased +1.000 % ± 0.010 %"
    head, rows = report.matrix({"renderers": ["cycles"], "rows": [row.label], "runs": [run_]})
    assert head == ["row", "cycles"] and rows == [[(row.label, ""), ("biased +1.000 % ± 0.010 %", "biased")]]
