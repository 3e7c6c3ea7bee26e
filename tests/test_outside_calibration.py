"""The judge and the variance calibration serve `fredholm compare` and the pytest plugin too: another renderer's
own per-pixel variances are tested (fredholm.calibration.residuals, pooled per renderer), its tail histogram,
where it gives one, decides heavy-tailed, and its rows carry the gate's verdicts.

Planted renderers: the reference tracer's images with the variance it reports 2× too large, 2× too small, or
M2/n written for M2/(n − 1) (tests/sample_renderer/my_renderer.py: MiscalibratedReference), the same errors in
an exr:DIR directory, and the reference with roulette survival capped at 0.95 (unbiased, infinite variance).

Power for M2/n. The residual-spread ratio R = Σ(r − r̄)²/Σv is n/(n − 1) = 8/7 at 8 spp; over 4096 pixels its
standard error is about 0.025 (measured: z of one row of ROWS about 4.5 ± 1 under M2/n, 0 ± 1 with the right
variances), so Stouffer's Z over the four rows is about 9.5 ± 1 (8.5 to 10.4 in the seeds below) against the
two-sided critical value 3.86 at the run's Šidák level 1.1e-4 (α = 1e-3 over 4 × 2 + 1 tests): a miss needs a
5.6σ shortfall, probability below 1e-8. At 16 spp (R = 16/15) the same rows give Z ≈ 5.9, power about 0.98;
at the gate's own counts (256 spp and more, R ≤ 1.004) M2/n is out of reach, so the plugin's planted runs
use the factor-2 errors.
"""

import importlib.util
import math
from pathlib import Path

import numpy as np
import pytest

import analytic_cases
import brdfs.suite  # noqa: F401  (imported once here: pytester's in-process runs cannot reload numpy users)
import fredholm.brdf_suite  # noqa: F401
import fredholm.gate  # noqa: F401
import reference_renderer.render  # noqa: F401
from fredholm import adapters, compare, report, tails
from fredholm.adapters import exr_dir

SAMPLE = Path(__file__).parent / "sample_renderer"
_spec = importlib.util.spec_from_file_location("sample_my_renderer", SAMPLE / "my_renderer.py")
my_renderer = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(my_renderer)

SPP = 8
ROWS = [compare.Row("sphere_rho0.5", "interior_sphere", {"rho": 0.5, "width": 64, "height": 64}, (SPP,)),
        compare.Row("sphere_rho0.8_nee", "interior_sphere", {"rho": 0.8, "nee": True, "width": 64, "height": 64},
                    (SPP,)),
        compare.Row("generalized_furnace", "generalized_furnace", {"width": 64}, (SPP,)),
        compare.Row("convex_furnace", "convex_furnace", {"width": 64}, (SPP,))]
SEEDS = range(10)
PLANTED = [  # (adapter, expected ratio R)
    (my_renderer.MiscalibratedReference(variance_scale=2.0), 0.5),
    (my_renderer.MiscalibratedReference(variance_scale=0.5), 2.0),
    (my_renderer.MiscalibratedReference(m2_over_n=True), SPP / (SPP - 1)),
]
WORDS = {"non-finite", "heavy-tailed", "biased", "no bias detected"}


def _run(ad, rows=ROWS, seed=0):
    rep = compare.run([ad], rows, seed=seed, image_metrics=False)
    return rep, rep["variance_calibration"][ad.name]


def test_reference_variances_pass_calibration_over_seeds():
    """The unmodified reference adapter: its pooled calibration passes in every one of 10 seeds (0..9, fixed
    beforehand), with R within 3 standard errors of 1, and every row carries the gate's verdict, unflagged."""
    ad = adapters.ReferenceAdapter()
    for seed in SEEDS:
        rep, c = _run(ad, seed=seed)
        assert c["passed"] and c["checks"] == len(ROWS) and c["dof"] > 3 * 4096, (seed, c)
        assert abs(c["ratio"] - 1) < 0.05, (seed, c)  # 4 standard errors of the pooled R (0.025/√4)
        assert rep["miscalibrated_renderers"] == [] and rep["tests"] == 2 * len(ROWS) + 1
        assert all(r.verdict in WORDS and not r.flags for r in rep["runs"]), seed
        assert all(r.gate["tail"]["alpha"] > tails.HEAVY_TAIL_INDEX for r in rep["runs"])  # the tail is judged


@pytest.mark.parametrize("ad, ratio", PLANTED, ids=["variance_x2", "variance_x0.5", "m2_over_n"])
def test_planted_variance_errors_are_told(ad, ratio):
    """Each planted variance error fails the calibration in every seed, with R near its value (½, 2, 8/7) and
    its meaning; the rows keep their verdicts as measured, each flagged `variance miscalibrated (ratio R)`."""
    for seed in SEEDS:
        rep, c = _run(ad, seed=seed)
        assert not c["passed"] and rep["miscalibrated_renderers"] == [ad.name], (seed, c)
        assert abs(c["ratio"] / ratio - 1) < 0.05, (seed, c["ratio"], ratio)
        flag = f"variance miscalibrated (ratio {c['ratio']:.3g})"
        for r in rep["runs"]:
            assert r.verdict in WORDS and r.flags == [flag] and flag in r.verdict_text, (seed, r.verdict_text)
        assert ("too large" if ratio < 1 else "too small") in c["text"]
    if 1 < ratio < 1.5:
        assert "M2/n written for M2/(n − 1)" in c["text"]


def test_miscalibration_in_the_report(tmp_path):
    """compare's report names the miscalibrated renderer: the Markdown and HTML calibration line and the flag
    beside each verdict, report.json's variance_calibration per renderer; exit status 1 from the CLI path."""
    import json

    good, bad = adapters.ReferenceAdapter(), PLANTED[0][0]
    rep = compare.run([good, bad], ROWS[:2], seed=3)
    assert rep["miscalibrated_renderers"] == [bad.name] and rep["tests"] == 2 * (2 * 2 + 1)
    paths = report.write(rep, tmp_path, "fredholm compare")
    md, page = paths["md"].read_text(), paths["html"].read_text()
    js = json.loads(paths["json"].read_text())
    assert f"**Variance miscalibrated: {bad.name}.**" in md and "## Variance calibration" in md
    assert f"- {bad.name}: variance calibration: ratio" in md and "FAIL, variance miscalibrated (ratio" in md
    assert f"- {good.name}: variance calibration: ratio" in md and ": pass, no miscalibration detected" in md
    assert "variance miscalibrated (ratio" in page and "Variance calibration" in page
    cal = js["variance_calibration"]
    assert cal[good.name]["passed"] and not cal[bad.name]["passed"] and abs(cal[bad.name]["ratio"] - 0.5) < 0.05
    runs = {(r["renderer"], r["row"]): r for r in js["runs"]}
    assert runs[(bad.name, ROWS[0].label)]["flags"] and not runs[(good.name, ROWS[0].label)]["flags"]
    assert runs[(bad.name, ROWS[0].label)]["gate"]["calibration"]["method"] == "residuals"


def _exr_dir(path, rows, var_factor, seed, variance=True, s2=0.25):
    """One EXR per row: the closed form plus normal noise of per-sample variance s2 at SPP samples, with the
    variance written var_factor · s2 (None: no variance channels)."""
    rng = np.random.default_rng(seed)
    path.mkdir(parents=True, exist_ok=True)
    for row in rows:
        e = analytic_cases.get(row.case).expected(**row.params)
        mean = e + rng.standard_normal(e.shape[:2])[..., None] * math.sqrt(s2 / SPP)
        exr_dir.write_image(path / f"{row.label}.exr", mean, np.full(e.shape, var_factor * s2) if variance else None,
                            spp=SPP)
    return path


@pytest.mark.parametrize("factor, ratio", [(1.0, 1.0), (2.0, 0.5), (0.5, 2.0), ((SPP - 1) / SPP, SPP / (SPP - 1))],
                         ids=["right", "x2", "x0.5", "m2_over_n"])
def test_exr_directory_with_wrong_variance_is_caught(tmp_path, factor, ratio):
    """exr:DIR images whose var.* channels are off by a factor are caught (R ≈ 1/factor); right ones pass, in
    each of 10 noise seeds; images without var.* give no term (not checked, no flag)."""
    for seed in SEEDS:
        d = _exr_dir(tmp_path / f"s{seed}", ROWS, factor, seed)
        rep, c = _run(adapters.get(f"exr:{d}"))
        assert c["passed"] is (ratio == 1.0), (seed, c)
        assert abs(c["ratio"] / ratio - 1) < 0.05, (seed, c["ratio"])
        assert all(bool(r.flags) is (ratio != 1.0) for r in rep["runs"])
    d = _exr_dir(tmp_path / "novar", ROWS, factor, 0, variance=False)
    rep, c = _run(adapters.get(f"exr:{d}"))
    assert c["passed"] and c["checks"] == 0 and "not checked" in c["text"]
    assert all(r.gate["calibration"] is None and not r.flags for r in rep["runs"])


def test_heavy_tails_told_from_bias_in_compare():
    """Capped roulette on the stiff sphere (ρ = 0.99: weights grow as (0.99/0.95)^k): heavy-tailed, with its
    tail index, and not biased; the correct tracer on the same row has a light tail and no bias detected."""
    row = compare.Row("sphere_rho0.99", "interior_sphere", {"rho": 0.99, "width": 32, "height": 32}, (64,))
    good, bad = adapters.ReferenceAdapter(), adapters.ReferenceAdapter(mutant="roulette_capped")
    for seed in range(3):
        rep = compare.run([good, bad], [row], seed=seed, image_metrics=False)
        v = {r.renderer: r for r in rep["runs"]}
        assert v[bad.name].verdict == "heavy-tailed", (seed, v[bad.name].verdict_text)
        assert v[bad.name].gate["tail"]["alpha"] < tails.HEAVY_TAIL_INDEX
        assert v[bad.name].verdict_text.startswith("heavy-tailed: tail index")
        assert v[good.name].verdict == "no bias detected" and v[good.name].gate["tail"]["alpha"] > 4
        assert rep["heavy_tailed_renderers"] == [bad.name] and rep["biased_renderers"] == []


# ---------------------------------------------------------------------------------------------------------------
# the pytest plugin

CAL = "fredholm::variance_calibration"


def _outcomes(rec):
    passed, skipped, failed = rec.listoutcomes()
    return [r.nodeid for r in passed], [r.nodeid for r in failed]


@pytest.mark.parametrize("spec, ratio", [("variance_x2", 0.5), ("variance_x0.5", 2.0)])
def test_plugin_fails_the_calibration_item_of_a_miscalibrated_renderer(project, spec, ratio):
    """The plugin's one variance_calibration item fails for a renderer whose variances are 2× off, with the
    ratio and what it means, and the terminal summary flags the checks' verdicts; the checks themselves keep
    their verdicts (the convex furnace's means are right)."""
    rec = project.inline_run("-p", "no:cacheprovider", "--fredholm-renderer", spec, "--fredholm-cases",
                             "convex_furnace", "--fredholm-only")
    passed, failed = _outcomes(rec)
    assert failed == [CAL], (failed, passed)
    msg = str(rec.matchreport("variance_calibration", when="call").longrepr)
    assert msg.startswith("variance calibration: ratio") and "FAIL, variance miscalibrated (ratio" in msg
    got = float(msg.split("ratio ", 1)[1].split(" ", 1)[0])
    assert abs(got / ratio - 1) < 0.05, msg
    assert ("too large" if ratio < 1 else "too small") in msg
    # the item is one test of the Šidák split: 4 checks × 2 tests + 1
    from fredholm.stats import sidak_level

    props = dict(rec.matchreport("furnace_f64", when="call").user_properties)
    assert props["level"] == pytest.approx(sidak_level(1e-3, 9), rel=1e-12)
    r = project.runpytest_inprocess("-p", "no:cacheprovider", "--fredholm-renderer", spec, "--fredholm-cases",
                                    "convex_furnace", "--fredholm-only")
    assert any("variance miscalibrated (ratio" in x and "judged with per-pixel variances" in x for x in r.outlines)


def test_plugin_exr_directory_with_wrong_variance(project, tmp_path):
    """exr:DIR images with the variance written 2× too large fail the calibration item (R ≈ ½), not the checks."""
    from fredholm import gate

    rng = np.random.default_rng(11)
    n = 1024
    for c in gate.plan("quick", ["convex_furnace"]):
        e = analytic_cases.get(c.case).expected(**c.params)
        sd = 0.5 * e + 0.05
        mean = e + rng.normal(size=e.shape) * sd / np.sqrt(n)
        exr_dir.write_image(tmp_path / f"{c.label}.exr", mean, 2 * sd ** 2, spp=n)
    rec = project.inline_run("-p", "no:cacheprovider", "--fredholm-renderer", f"exr:{tmp_path}",
                             "--fredholm-cases", "convex_furnace", "--fredholm-only")
    passed, failed = _outcomes(rec)
    assert failed == [CAL] and len(passed) == 4, (failed, passed)
    msg = str(rec.matchreport("variance_calibration", when="call").longrepr)
    assert abs(float(msg.split("ratio ", 1)[1].split(" ", 1)[0]) - 0.5) < 0.05, msg


def test_plugin_heavy_tailed_check(project):
    """The capped-roulette reference through the plugin: the stiff sphere's check fails as heavy-tailed, with
    its tail index; the calibration item runs beside it (its outcome is not the point here)."""
    rec = project.inline_run("-p", "no:cacheprovider", "--fredholm-renderer", "roulette_capped",
                             "--fredholm-cases", "sphere_rho0.99_stiff", "--fredholm-only", "-k", "not convergence")
    passed, failed = _outcomes(rec)
    assert "fredholm::interior_sphere::sphere_rho0.99_stiff" in failed, (failed, passed)
    msg = str(rec.matchreport("sphere_rho0.99_stiff", when="call").longrepr)
    assert msg.startswith("heavy-tailed: interior_sphere") and "tail index" in msg, msg
