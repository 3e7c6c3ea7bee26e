"""compare's bias verdict: planted images 1 % high are named biased and unbiased noisy ones are not, with and
without per-pixel variances; the reference tracer's planted 1 % mutant is named biased and the tracer is not."""

import math

import numpy as np
import pytest

import analytic_cases
from fredholm import adapters, compare
from fredholm.adapters import exr_dir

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
