"""The gate: it fails on every planted bug and passes on correct code across seeds."""

import pytest

from fredholm import gate
from reference_renderer.mutants import BY_NAME, CATALOGUE


# The check that catches each mutant first (the plan's order, stop_on_fail) and the verdict it gives. The
# variance mutants move no mean, so no check fails: the run's variance calibration catches them; capped roulette
# is unbiased, and its first catch is a heavy tail, not a bias. M2/n moves no mean either and is caught by the
# calibration's sample-count classes; hero offsets j/3 are unbiased and caught by the efficiency family (the
# check with the largest σ/σ_base named).
CAUGHT_BY = {
    "albedo_1pct_high": ("sphere_rho0.5_rr", "biased"),
    "rr_no_reweight": ("sphere_rho0.5_rr", "biased"),
    "emission_skipped_at_depth1": ("sphere_rho0.5_rr", "biased"),
    "mis_weight_one": ("sphere_rho0.8_nee", "biased"),
    "emission_double_counted": ("sphere_rho0.8_nee", "biased"),
    "nee_missing_cosine": ("sphere_rho0.8_nee", "biased"),
    "light_pdf_off_by_constant": ("sphere_rho0.8_nee", "biased"),
    "sphere_self_hit_epsilon": ("sphere_rho0.5_rr", "biased"),
    "light_pdf_missing_cos": ("sphere_rho0.8_nee", "biased"),
    "nan_weight": ("sphere_rho0.5_rr", "non-finite"),
    "nan_pdf": ("sphere_rho0.5_rr", "non-finite"),
    "variance_x2": ("variance_calibration", "miscalibrated"),
    "variance_x0.5": ("variance_calibration", "miscalibrated"),
    "variance_m2_over_n": ("variance_calibration_by_count", "miscalibrated"),
    "hero_offsets_thirds": ("efficiency", "spectral_step_D65_depth2"),
    "roulette_capped": ("sphere_rho0.99_stiff", "heavy-tailed"),
    "depth_off_by_one": ("sphere_rho0.7_depth3_nee", "biased"),
    "colour_records_bgr": ("sphere_rgb_nee_rr", "biased"),
    "lambda_pdf_weight": ("spectral_step", "biased"),
    "cmf_off_by_one": ("spectral_step", "biased"),
    "hero_not_rotated": ("spectral_step", "biased"),
    "rho_averaged_over_lambda": ("spectral_step", "biased"),
    "shutter_over_2t1": ("moving_box", "biased"),
    "nee_time_frozen": ("time_emission", "biased"),
    "rotation_wrong_sign": ("moving_box_ended_turn", "biased"),
    "translation_not_interpolated": ("moving_box", "biased"),
    "emission_phase_wrong": ("time_emission", "biased"),
    "rough_dielectric_missing_eta2": ("bsdf_furnace_rough_dielectric_disk", "biased"),
    "compensation_wrong_Eavg": ("bsdf_furnace_compensated_white", "biased"),
    "tri_enlarged": ("mesh_furnace_depth1", "biased"),
    "tri_shrunk": ("mesh_furnace_depth1", "biased"),
    "tri_shifted": ("mesh_furnace_depth1", "biased"),
    "tri_vertex_offset": ("mesh_furnace_depth1", "biased"),
    "nee_back_of_one_sided": ("ff_disk_away_nee", "biased"),
    # kernel and twin changed alike: no render can see it against the twin, only the oracles outside the model
    "oren_nayar_sigma_degrees": ("bsdf_oracles", "disagrees"),
}


def test_every_mutant_has_its_catcher():
    assert set(CAUGHT_BY) == {m.name for m in CATALOGUE}


@pytest.mark.parametrize("mutant", [m.name for m in CATALOGUE])
def test_gate_catches_mutant(dev, mutant):
    # a mutant of spectral- or time-only code can only show in the cases that compile it: the gate runs those.
    # A variance mutant moves no mean, so no check fails and the whole plan would run to its end: the
    # calibration pools whatever checks run, and the interior sphere's ten (5504 tiles) read S/K ≈ 0.5 or 2 as
    # clearly as the plan's 8456 (docs/statistics.md)
    catcher = CAUGHT_BY[mutant][0]
    variance = catcher == "variance_calibration"
    if catcher == "bsdf_oracles":
        # the deterministic oracle check runs before any render and fails, naming the model; the renders that
        # would have followed cannot see the mutant (test_twin_mutant_invisible_to_the_furnace, slow)
        rep = gate.run(seed=11, device=dev, mutant=mutant, cases=list(BY_NAME[mutant].cases), stop_on_fail=True)
        orc = rep["bsdf_oracles"]
        assert not rep["passed"] and (orc["name"], orc["verdict"]) == CAUGHT_BY[mutant], (mutant, orc["verdict"])
        assert orc["failed_models"] == [BY_NAME[mutant].twin[0]] and rep["cases"] == []
        return
    cases = list(BY_NAME[mutant].cases) or (["interior_sphere"] if variance else None)
    whole = catcher in ("variance_calibration", "variance_calibration_by_count", "efficiency")
    rep = gate.run(seed=11, device=dev, mutant=mutant, cases=cases, stop_on_fail=not whole,
                   with_convergence=not whole)
    assert not rep["passed"], mutant
    failed = [(t["name"], t["verdict"]) for t in rep["cases"] if not t["passed"]]
    if catcher == "variance_calibration_by_count":
        # each launch's variance M2/n: the 16-spp class (8 samples a half, launches of 4) reads R ≈ 1.27, the
        # pooled χ² is not needed to see it
        bad = [c for c in rep["variance_calibration_by_count"]["classes"] if not c["passed"]]
        assert [c["spp"] for c in bad] == [16] and 1.14 < bad[0]["ratio"] < 1.4, bad
        return
    if catcher == "efficiency":
        # unbiased: no check reads biased; the efficiency family names the regressed checks (σ ×1.2–1.75 on Y:
        # the D65 row and the ColorChecker patches, whose σ grows most, are among them at every seed)
        eff = rep["efficiency"]
        assert not failed and not eff["passed"] and CAUGHT_BY[mutant][1] in eff["regressed"], (failed, eff)
        x = next(x for x in eff["checks"] if x["check"] == CAUGHT_BY[mutant][1])
        assert x["verdict"] == f"efficiency regressed ×{x['ratio']:.2g}" and x["ratio"] > 1.5, x
        return
    if variance:
        # the calibration rejects with the ratio the mutant sets (S/K ≈ ½ for M2 doubled, ≈ 2 for M2 halved) over
        # every check; doubled variances shrink each z by √2, so no check may fail, while halved ones inflate it
        # by √2, so a check may also read biased (at seed 11, sphere_rho0.8_nee's tiles do)
        cal = rep["variance_calibration"]
        assert not cal["passed"] and len(rep["cases"]) == len(gate.plan("quick", cases)), (mutant, cal)
        assert (cal["ratio"] < 0.6 if mutant == "variance_x2" else cal["ratio"] > 1.8), (mutant, cal["ratio"])
        assert not failed or mutant == "variance_x0.5", (mutant, failed)
        return
    assert failed[:1] == [CAUGHT_BY[mutant]], (mutant, failed[:3])


@pytest.mark.slow
@pytest.mark.parametrize("mutant", [m.name for m in CATALOGUE if m.twin])
def test_twin_mutant_invisible_to_the_furnace(dev, mutant):
    """A mutant made alike in a kernel and its twin moves every expected value the gate takes from the twin with
    the render: every bsdf_furnace row passes with it (35 s), and only the oracle check fails."""
    rep = gate.run(seed=11, device=dev, mutant=mutant, cases=list(BY_NAME[mutant].cases))
    assert not rep["passed"] and not rep["bsdf_oracles"]["passed"]
    assert all(t["passed"] for t in rep["cases"]), [t["name"] for t in rep["cases"] if not t["passed"]]


@pytest.mark.parametrize("seed", [100, pytest.param(101, marks=pytest.mark.slow),
                                  pytest.param(102, marks=pytest.mark.slow)])
def test_gate_passes_correct_code(dev, seed):
    """The whole quick gate passes on correct code: one seed in the default run (25 s), three with the slow
    tests; the false-alarm rate over 50 seeds is test_gate_false_alarm_rate_over_50_seeds (slow)."""
    rep = gate.run(seed=seed, device=dev)
    assert rep["passed"], [(t["name"], t["z"], t["pixel_failures"]) for t in rep["cases"] if not t["passed"]]


def test_rgb_checks_judge_three_channels():
    """The colour checks run the RGB kernel and are judged on R, G and B (six tests each in the Šidák split),
    against L_e,c(1 − ρ_c^{k+1})/(1 − ρ_c) per channel; the grey sphere checks stay on G alone."""
    from analytic_cases import interior_sphere
    from reference_renderer.features import detect

    rgb = [c for c in gate.QUICK if c.label.startswith("sphere_rgb")]
    assert len(rgb) == 2
    for c in rgb:
        assert "GREY" not in detect(interior_sphere.scene(**c.params)).defines()
        assert gate.judged_channels(c.case, c.params) == (0, 1, 2) and gate.tests_per_check(c) == 6
        e = interior_sphere.expected(**c.params)[0, 0]
        assert len(set(e)) == 3   # distinct channels, so a channel mix-up moves the image
        for ch, (r, le) in enumerate(zip(c.params["rho"], c.params["Le"])):
            assert e[ch] == interior_sphere.expected_value(r, le, c.params.get("max_depth", -1))
    grey = gate.QUICK[0]
    assert grey.case == "interior_sphere" and gate.judged_channels(grey.case, grey.params) == (1,)
    assert gate.tests_per_check(grey) == 2


def test_rgb_mutant_invisible_to_grey_scenes(dev):
    """colour_records_bgr changes RGB-only code: a grey scene (-DGREY) renders bitwise the same image with it,
    so only the checks with distinct channels can catch it (test_gate_catches_mutant shows that they do)."""
    import numpy as np

    from analytic_cases import interior_sphere
    from reference_renderer.render import render

    sc = interior_sphere.scene(rho=0.6, nee=True, width=8, height=8)
    a = render(sc, 16, seed=4, device=dev)
    b = render(sc, 16, seed=4, device=dev, mutant="colour_records_bgr")
    assert "-DGREY" in b.build.options
    assert np.array_equal(a.moments.mean, b.moments.mean) and np.array_equal(a.moments.m2, b.moments.m2)


def test_holm_sidak():
    import numpy as np

    assert gate.holm_sidak(np.array([0.5, 0.2, 0.9]), 0.05) == 0
    assert gate.holm_sidak(np.array([1e-9, 0.2, 0.9]), 0.05) == 1
    assert gate.holm_sidak(np.array([1e-9, 1e-9, 1e-9]), 0.05) == 3


def test_check_seeds_follow_labels_not_places():
    """A check's seed is a function of the run's seed and its label: a row inserted at the front of the plan, or
    a selection of cases, leaves every other check's seed; distinct labels, runs and series get distinct seeds."""
    full = gate.plan("quick")
    seeds = {c.label: gate.check_seed(1, c.label) for c in full}
    assert len(set(seeds.values())) == len(full) and all(0 <= s < 2 ** 32 for s in seeds.values())
    assert len({c.label for c in full + gate.FULL_EXTRA}) == len(full) + len(gate.FULL_EXTRA)   # labels unique
    inserted = [gate.Check("new_row", "convex_furnace", {}, "f32", 16)] + full
    assert {c.label: gate.check_seed(1, c.label) for c in inserted[1:]} == seeds
    assert all(gate.check_seed(1, c.label) == seeds[c.label] for c in gate.plan("quick", ["closed_box"]))
    assert gate.check_seed(2, "cap") != seeds["cap"] and gate.check_seed(1, "cap", 1) != seeds["cap"]
    assert gate.CONVERGENCE not in seeds   # the convergence series has its own seeds
    # the function itself is fixed (SHA-256 of "seed/label/series"): the same images on every platform
    assert gate.check_seed(1, "cap") == 3419380402


def test_the_runs_render_at_check_seed(monkeypatch):
    """The convergence series (the gate's and the pytest plugin's, through convergence_slope) renders its i-th
    count at check_seed(seed, CONVERGENCE, i), the seed the one formula gives, whatever that formula is."""
    import numpy as np

    asked = []

    def spy(seed, label, series=0):
        asked.append((seed, label, series))
        return 12345

    monkeypatch.setattr(gate.checks, "check_seed", spy)
    seen = []
    cv = gate.convergence_slope(lambda n, s: seen.append(s) or np.zeros((32, 32, 3)), 7)
    assert seen == [12345] * 4 and asked == [(7, gate.CONVERGENCE, i) for i in range(4)]
    assert cv["name"] == gate.CONVERGENCE


@pytest.mark.slow
def test_gate_false_alarm_rate_over_50_seeds(dev):
    """With α = 1e-3 per run, 50 runs of the quick gate raise any false alarm with probability ≤ 5 %."""
    fails = [s for s in range(50) if not gate.run(seed=1000 + s, device=dev)["passed"]]
    assert not fails, fails


def test_nan_samples_are_counted_not_hidden(dev):
    from analytic_cases import interior_sphere
    from reference_renderer.render import render

    sc = interior_sphere.scene(rho=0.5, width=16, height=16)
    r = render(sc, 64, seed=2, device=dev, mutant="nan_weight")
    n_nan = r.moments.nan[..., 0].sum()
    total = 16 * 16 * 64
    # each sample scatters at least once, so about 1 % or more of the samples are NaN
    assert 0.005 * total < n_nan < 0.05 * total
    assert (r.moments.n[..., 0] + r.moments.nan[..., 0] == 64).all()
    assert r.moments.inf_count == 0
