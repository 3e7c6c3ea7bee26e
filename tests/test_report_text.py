"""The words of the compare/report report (fredholm/report_text.py): a matrix cell says which test rejected,
one summary line per renderer counts its verdicts and names its worst row, a renderer's flags are stated once
(in its line, not in its cells), parameters read `key = value`. Fast: runs built by hand, nothing rendered."""

from fredholm import compare, report, report_text

FLAG = "variance miscalibrated (ratio 1.03)"


def _gate(rel=0.0, p=0.9, pixel_failures=0, pixel_tests=16):
    return {"expected_mean": 1.0, "measured_mean": 1.0 + rel, "stderr": 1e-4, "z": rel / 1e-4, "p_value": p,
            "level": 1e-5, "min_detectable_bias": 1e-3, "spp": 64, "pixel_failures": pixel_failures,
            "pixel_tests": pixel_tests}


def _run(renderer, label, verdict, gate=None, status="ok", flags=(), text=""):
    row = compare.Row(label, "convex_furnace", {"width": 32}, (64,))
    return compare.Run(renderer, row, status=status, gate=gate, verdict=verdict, flags=list(flags),
                       verdict_text=text or verdict, reason="" if status == "ok" else "no such thing")


def _rep():
    """cycles on five rows: two biased on the whole image (−8.9 %, +0.5 %), one biased on tiles only, one with no
    bias detected, one not translatable, each flagged miscalibrated; mitsuba not available here."""
    runs = [_run("cycles", "mirror_sphere", "biased", _gate(-0.089, 1e-12), flags=[FLAG]),
            _run("cycles", "convex_furnace", "biased", _gate(0.005, 1e-9), flags=[FLAG]),
            _run("cycles", "form_factors", "biased", _gate(0.0001, 0.5, 2), flags=[FLAG]),
            _run("cycles", "interior_cap", "no bias detected", _gate(), flags=[FLAG],
                 text=f"no bias detected: +0.000 %; {FLAG}: judged with variances the calibration rejects"),
            _run("cycles", "moving_box", "not translatable", status="not translatable", flags=[FLAG])]
    runs += [_run("mitsuba", r.row.label, "failed", status="skipped") for r in runs]
    return {"renderers": ["cycles", "mitsuba"], "rows": [r.row.label for r in runs[:5]], "runs": runs}


def test_renderer_summary_counts_verdicts_names_the_worst_and_states_flags_once():
    rep = _rep()
    assert report_text.renderer_summary(rep, "cycles") == (
        "3 of 5 rows biased (worst −8.900 % mirror_sphere); 1 no bias detected; 1 not translatable; " + FLAG)
    assert report_text.renderer_summary(rep, "mitsuba") == "not available here: no such thing"
    assert report_text.worst_verdict(rep, "cycles") == "biased"
    head, rows = report.matrix(rep)
    assert all(FLAG not in text for line in rows for text, _ in line)   # not in any cell
    cyc = [r for r in rep["runs"] if r.renderer == "cycles"]
    assert report_text.measured_text(cyc[3]) == "no bias detected: +0.000 %"
    assert all(FLAG not in line[-1] for line in report.headline(rep)[1])


def test_parameters_read_key_equals_value():
    assert report_text.params_text({"bsdf": "conductor", "alpha": 0.3, "nee": True, "size": [32, 16],
                                    "k": {"r": 1.0}}) == \
        "bsdf = conductor, alpha = 0.3, nee = true, size = [32, 16], k = {r = 1}"
    assert report_text.params_text({}) == "defaults"
    assert report_text.anchor("interior_sphere_rho0.5", "exr:/a b") == "interior_sphere_rho0.5--exr--a-b"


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
