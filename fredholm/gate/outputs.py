"""The gate's reports of a run (the dict `run` returns): check.md (`markdown`), report.html (`html`: the summary
lines, the checks' table and the rest folded, built of the pieces compare's report uses), the CI log's
fixed-width summary within 120 columns (`console`) and JUnit XML (`junit`: one testcase per check, the variance
calibration, the convergence slope and each BRDF property, named as the pytest plugin names the same tests). A --cluster run
is described by fredholm.cluster.describe."""

from __future__ import annotations

import json
import math
import xml.etree.ElementTree as ET

from brdfs import oracles

from .. import calibration, cluster
from . import efficiency
from .. import report_html as H
from ..brdf_names import result_ids
from ..report_text import params_text


def _tail_text(t: dict) -> str:
    a = (t.get("tail") or {}).get("alpha")
    return "–" if a is None else ("∞" if a == math.inf else f"{a:.2f} ± {t['tail']['alpha_se']:.2f}")


def calibration_short(c: dict) -> str:
    """The console's line (fits a CI log's 120 columns): ratio, tiles, z, p, verdict."""
    if not c.get("dof"):
        return "variance calibration: no informative tiles"
    stat = "S/K" if c.get("method") == "halves" else "ratio R"
    return (f"variance calibration: {stat} {c['ratio']:.4f} over {c['dof']} tiles (1 when calibrated), "
            f"z {c['z']:+.2f}, p {c['p_value']:.2g}: {'pass' if c['passed'] else 'FAIL (variances miscalibrated)'}")


def by_count_lines(rep: dict, all_classes: bool = False) -> list[str]:
    """The sample-count classes of the variance calibration (fredholm.calibration.by_class): a head line, then
    the failing classes (every class with ``all_classes``)."""
    c = rep.get("variance_calibration_by_count")
    if not c or not c["classes"]:
        return []
    show = [x for x in c["classes"] if all_classes or not x["passed"]]
    return ([f"variance calibration by sample count: {len(c['classes'])} classes: "
             f"{'pass' if c['passed'] else 'FAIL'}"] + [calibration.class_short(x) for x in show])


def markdown(rep: dict) -> str:
    n_tests = (sum(2 * max(1, len(t.get("channels", []))) for t in rep["cases"]) + ("convergence" in rep)
               + ("variance_calibration" in rep) + ("variance_calibration_by_count" in rep) + ("efficiency" in rep))
    lines = ["# fredholm check", "",
             f"Mode {rep['mode']}; family-wise false-alarm budget α = {rep['alpha']:g} over "
             f"{n_tests} tests (Šidák level {rep['level_per_test']:.2g} "
             f"each). Device: {rep['device'].get('platform', '?')} / {rep['device'].get('device', '?')}.", "",
             "| check | prec | spp | expected | measured | z | p | min detectable bias (90 %) | pixel tests "
             "(fail) | max pixel \\|z\\| | NaN | Inf | vertices/sample | s | tail index | verdict |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for t in rep["cases"]:
        lines.append(
            f"| {t['name']} | {t['precision']} | {t['spp']} | {t['expected_mean']:.6g} | {t['measured_mean']:.6g} | "
            f"{t['z']:+.2f} | {t['p_value']:.3g} | {100 * t['min_detectable_bias']:.3f} % | {t['pixel_tests']} "
            f"({t['pixel_failures']}) | {t['worst_pixel_z']:.2f} | {t['nan_count']} | {t['inf_count']} | "
            f"{t['vertices_per_sample']:.2f} | {t['seconds']:.2f} | {_tail_text(t)} | "
            f"{t['verdict'] if t['passed'] else '**' + t['verdict'] + '**'} |")
    de = [t for t in rep["cases"] if "delta_e" in t]
    if de:
        lines += ["", "ColorChecker in D65 against colour-science (ΔE2000 of the fully covered pixels; bound = "
                  "noise at the test's z + the fixed ASTM-E308-vs-exact gap):", "",
                  "| check | ΔE2000 | bound | of which method gap | verdict |", "|---|---|---|---|---|"]
        lines += [f"| {t['name']} | {t['delta_e']:.4f} | {t['delta_e_bound']:.4f} | {t['delta_e_method_gap']:.4f} | "
                  f"{'pass' if t['delta_e'] <= t['delta_e_bound'] else '**FAIL**'} |" for t in de]
    if rep.get("rgb_vs_spectral"):
        lines += ["", "RGB against spectral rendering of the same scene (report, not a check):", "",
                  "| scene | Y exact | Y spectral (rel) | Y RGB (rel) | xy exact | xy spectral | xy RGB |",
                  "|---|---|---|---|---|---|---|"]
        f2 = lambda v: f"({v[0]:.4f}, {v[1]:.4f})"  # noqa: E731
        lines += [f"| {r['scene']} | {r['Y_exact']:.4f} | {r['Y_spectral']:.4f} ({100 * r['rel_Y_spectral']:+.2f} %) | "
                  f"{r['Y_rgb']:.4f} ({100 * r['rel_Y_rgb']:+.2f} %) | {f2(r['xy_exact'])} | {f2(r['xy_spectral'])} | "
                  f"{f2(r['xy_rgb'])} |" for r in rep["rgb_vs_spectral"]]
    if "variance_calibration" in rep:
        lines += ["", calibration.describe(rep["variance_calibration"], of="check")]
    if "bsdf_oracles" in rep:
        lines += ["", oracles.describe(rep["bsdf_oracles"]) + "."]
    if rep.get("variance_calibration_by_count"):
        lines += ["", "Variance calibration by sample count (ratio of sums over pixels, 1 when calibrated):", ""]
        lines += [f"- {x}" for x in by_count_lines(rep, all_classes=True)[1:]]
    if "efficiency" in rep:
        lines += ["", efficiency.short(rep["efficiency"]) + "."]
    if "convergence" in rep:
        c = rep["convergence"]
        lines += ["", f"Convergence: log RMSE against log N over N = {c['counts']}: slope {c['slope']:+.3f} "
                  f"(expected −0.5, pass in [−0.6, −0.4]): {'pass' if c['passed'] else '**FAIL**'}."]
    if rep.get("cluster"):
        lines += ["", f"Rendered on a Dask cluster: {cluster.describe(rep['cluster'])}."]
    lines += ["", f"Verdict: **{'PASS' if rep['passed'] else 'FAIL'}** in {rep['seconds']:.1f} s.", ""]
    return "\n".join(lines)


def console(rep: dict) -> str:
    """The summary a CI log shows: a fixed-width table of the checks (no markdown), the failing BRDF properties,
    and the verdict. The full tables are in check.md."""
    head = ("check", "prec", "spp", "z", "p", "bias90", "px fail", "NaN/Inf", "s", "verdict")
    rows = [(t["name"], t["precision"], str(t["spp"]), f"{t['z']:+.2f}", f"{t['p_value']:.2g}",
             f"{100 * t['min_detectable_bias']:.2g}%", f"{t['pixel_failures']}/{t['pixel_tests']}",
             f"{t['nan_count']}/{t['inf_count']}", f"{t['seconds']:.1f}", "pass" if t["passed"] else "FAIL " + t["verdict"])
            for t in rep["cases"]]
    w = [max(len(r[i]) for r in [head] + rows) for i in range(len(head))]
    fmt = lambda r: "  ".join(c.ljust(w[i]) if i == 0 else c.rjust(w[i]) for i, c in enumerate(r))  # noqa: E731
    dev = rep.get("device") or {}
    lines = [f"fredholm check: {rep['mode']}, seed {rep['seed']}, family-wise alpha "
             f"{rep.get('alpha_run', rep['alpha']):g}, Sidak level {rep['level_per_test']:.2g} per test",
             f"device: {dev.get('platform', '?')} / {dev.get('device', '?')}"]
    if rep.get("cluster"):
        lines.append(f"cluster: {cluster.describe(rep['cluster'])}")
    lines += ["bias90: the smallest relative bias each check detects with probability 0.9", fmt(head),
              fmt(tuple("-" * x for x in w))] + [fmt(r) for r in rows]
    if "variance_calibration" in rep:
        lines.append(calibration_short(rep["variance_calibration"]))
    if "bsdf_oracles" in rep:
        lines.append(oracles.describe(rep["bsdf_oracles"]))
    lines += by_count_lines(rep)
    if "efficiency" in rep:
        lines.append(efficiency.short(rep["efficiency"]))
    if "convergence" in rep:
        c = rep["convergence"]
        lines.append(f"convergence slope {c['slope']:+.3f} (pass in [-0.6, -0.4]): {'pass' if c['passed'] else 'FAIL'}")
    if "brdfs" in rep:
        b = rep["brdfs"]
        res = b["results"]
        bad = [(i, r) for i, r in zip(result_ids(res), res) if not r["passed"]]
        lines.append(f"BRDF property suite: {len(res)} properties, {len(bad)} failed, {b['seconds']:.1f} s")
        for (model, prop), r in bad:
            lines.append(f"  FAIL {model}::{prop}: statistic {r['statistic']:.4g}, p {r['p_value']}, {r['worst']}")
    n_fail = sum(not t["passed"] for t in rep["cases"])
    tail = ""
    if "brdfs" in rep:
        tail = f"; {len(rep['brdfs']['results'])} BRDF properties, " \
               f"{sum(not r['passed'] for r in rep['brdfs']['results'])} failed"
    lines.append(f"verdict: {'PASS' if rep['passed'] else 'FAIL'} ({len(rep['cases'])} checks, {n_fail} failed{tail})")
    return "\n".join(lines)


def junit(rep: dict) -> str:
    suite = ET.Element("testsuite", name="fredholm.check", tests=str(len(rep["cases"]) + ("convergence" in rep)),
                       failures=str(sum(not t["passed"] for t in rep["cases"])
                                    + (0 if rep.get("convergence", {"passed": True})["passed"] else 1)),
                       time=f"{rep['seconds'] + rep.get('brdfs', {}).get('seconds', 0.0):.3f}")
    props = ET.SubElement(suite, "properties")
    dev = rep.get("device") or {}
    for k, v in (("mode", rep["mode"]), ("seed", rep["seed"]), ("alpha", rep.get("alpha_run", rep["alpha"])),
                 ("device", f"{dev.get('platform', '?')} / {dev.get('device', '?')}")):
        ET.SubElement(props, "property", name=k, value=str(v))
    for t in rep["cases"]:
        tc = ET.SubElement(suite, "testcase", classname=f"fredholm.{t['case']}", name=t["name"],
                           time=f"{t['seconds']:.3f}")
        if not t["passed"]:
            f = ET.SubElement(tc, "failure", message=f"{t['verdict']}: z = {t['z']:+.2f}, p = {t['p_value']:.3g}, "
                              f"pixel failures {t['pixel_failures']}, NaN {t['nan_count']}, Inf {t['inf_count']}")
            f.text = json.dumps(t, indent=1)
    if "variance_calibration" in rep:
        c = rep["variance_calibration"]
        tc = ET.SubElement(suite, "testcase", classname="fredholm.statistics", name="variance_calibration",
                           time="0.000")   # computed from the checks' renders: no time of its own
        if not c["passed"]:
            ET.SubElement(tc, "failure", message=calibration.describe(c, of="check"))
    if "bsdf_oracles" in rep:
        c = rep["bsdf_oracles"]
        tc = ET.SubElement(suite, "testcase", classname="fredholm.brdfs", name="bsdf_oracles",
                           time=f"{c['seconds']:.3f}")
        if not c["passed"]:
            ET.SubElement(tc, "failure", message=oracles.describe(c))
    if "variance_calibration_by_count" in rep:
        c = rep["variance_calibration_by_count"]
        tc = ET.SubElement(suite, "testcase", classname="fredholm.statistics", name="variance_calibration_by_count",
                           time="0.000")
        if not c["passed"]:
            ET.SubElement(tc, "failure", message="; ".join(by_count_lines(rep)[1:]))
    if "efficiency" in rep:
        tc = ET.SubElement(suite, "testcase", classname="fredholm.statistics", name="efficiency", time="0.000")
        if not rep["efficiency"]["passed"]:
            ET.SubElement(tc, "failure", message=efficiency.short(rep["efficiency"]))
    if "convergence" in rep:
        c = rep["convergence"]
        tc = ET.SubElement(suite, "testcase", classname="fredholm.interior_sphere", name="convergence_slope",
                           time=f"{c['seconds']:.3f}")
        if not c["passed"]:
            ET.SubElement(tc, "failure", message=f"slope {c['slope']:+.3f}")
    rows = rep.get("brdfs", {}).get("results", [])
    for r, (model, prop) in zip(rows, result_ids(rows)):
        # the name is the pytest plugin's test id of the same property: MODEL[params]::PROPERTY[qualifier]
        tc = ET.SubElement(suite, "testcase", classname=f"fredholm.brdfs.{r['brdf']}", name=f"{model}::{prop}")
        if not r["passed"]:
            ET.SubElement(tc, "failure", message=f"statistic {r['statistic']:.4g}, p {r['p_value']}, {r['worst']}")
    n = len(suite.findall("testcase"))
    suite.set("tests", str(n))
    suite.set("failures", str(len(suite.findall("testcase/failure"))))
    return ET.tostring(suite, encoding="unicode")


def _pass(ok: bool) -> str:
    return "pass" if ok else "FAIL"


def html(rep: dict, plots: dict[str, bytes] | None = None) -> str:
    """report.html of a gate run, in the style of compare's report (fredholm/report_html.py): the summary lines
    (the verdict, the checks, the variance calibration, the convergence slope, the BRDF suite), the checks'
    table above the fold, then folded the ΔE2000 and RGB-against-spectral tables, the calibration and the BRDF
    properties with the plots of failed χ² tests (`plots`: file name → PNG bytes)."""
    cases = rep["cases"]
    bad = [t for t in cases if not t["passed"]]
    dev = rep.get("device") or {}
    items = [("verdict", None, _pass(rep["passed"]),
              f"{'PASS' if rep['passed'] else 'FAIL'} in {rep['seconds']:.1f} s; mode {rep['mode']}, seed "
              f"{rep['seed']}, family-wise α = {rep.get('alpha_run', rep['alpha']):g}, Šidák level "
              f"{rep['level_per_test']:.2g} per test; device {dev.get('platform', '?')} / {dev.get('device', '?')}"),
             ("checks", None, _pass(not bad),
              f"{len(cases) - len(bad)} of {len(cases)} no bias detected"
              + (": " + ", ".join(f"{t['name']} {t['verdict']}" for t in bad) if bad else ""))]
    if "variance_calibration" in rep:
        c = rep["variance_calibration"]
        items.append(("variance calibration", None, _pass(c["passed"]), calibration_short(c).split(": ", 1)[-1]))
    if "bsdf_oracles" in rep:
        c = rep["bsdf_oracles"]
        items.append(("BSDF oracles", None, _pass(c["passed"]), oracles.describe(c).split(": ", 1)[-1]))
    if rep.get("variance_calibration_by_count"):
        items.append(("variance calibration by sample count", None,
                      _pass(rep["variance_calibration_by_count"]["passed"]), " ".join(by_count_lines(rep)[1:])))
    if "efficiency" in rep:
        items.append(("efficiency", None, _pass(rep["efficiency"]["passed"]),
                      efficiency.short(rep["efficiency"]).split(": ", 1)[-1]))
    if "convergence" in rep:
        c = rep["convergence"]
        items.append(("convergence", None, _pass(c["passed"]),
                      f"slope of log RMSE against log N {c['slope']:+.3f} over N = {c['counts']} (pass in [−0.6, −0.4])"))
    if "brdfs" in rep:
        res = rep["brdfs"]["results"]
        fails = [f"{m}::{p}" for (m, p), r in zip(result_ids(res), res) if not r["passed"]]
        items.append(("BRDF property suite", None, _pass(not fails),
                      f"{len(res)} properties, {len(fails)} failed" + (": " + ", ".join(fails[:8])
                                                                         + (" …" if len(fails) > 8 else "")
                                                                         if fails else "")))
    if rep.get("cluster"):
        items.append(("cluster", None, "", cluster.describe(rep["cluster"])))
    # the verdict beside the check's name, so that it reads at a normal width without scrolling sideways
    head = ["check", "verdict", "parameters", "prec", "spp", "expected", "measured", "z", "p",
            "min detectable bias (90 %)", "pixel tests (fail)", "max pixel |z|", "NaN / Inf", "vertices / sample", "s",
            "tail index"]
    rows = [[t["name"], t["verdict"], params_text(t.get("parameters") or {}), t["precision"], t["spp"],
             f"{t['expected_mean']:.6g}", f"{t['measured_mean']:.6g}", f"{t['z']:+.2f}", f"{t['p_value']:.3g}",
             f"{100 * t['min_detectable_bias']:.3f} %", f"{t['pixel_tests']} ({t['pixel_failures']})",
             f"{t['worst_pixel_z']:.2f}", f"{t['nan_count']} / {t['inf_count']}", f"{t['vertices_per_sample']:.2f}",
             f"{t['seconds']:.2f}", _tail_text(t)] for t in cases]
    body = ["<h1>fredholm check</h1>", H.summary_list(items), "<h2>Checks</h2>",
            H.table(head, rows, cls="checks", ids=[f"check-{t['name']}" for t in cases], verdict_col=1,
                    text_cols=(1, 2)),
            H.paragraph("Each check: the whole-image z-test of the mean against the closed form and the Holm–Šidák "
                        "per-pixel tests; no bias detected comes with the smallest relative bias the check "
                        "detects with probability 0.9 (not a proof of unbiasedness).", "note")]
    de = [t for t in cases if "delta_e" in t]
    if de:
        body.append(H.details("ColorChecker in D65 against colour-science (ΔE2000)", [
            H.paragraph("ΔE2000 of the fully covered pixels; bound = noise at the test's z + the fixed "
                        "ASTM-E308-vs-exact gap."),
            H.table(["check", "ΔE2000", "bound", "of which method gap", "verdict"],
                    [[t["name"], f"{t['delta_e']:.4f}", f"{t['delta_e_bound']:.4f}", f"{t['delta_e_method_gap']:.4f}",
                      _pass(t["delta_e"] <= t["delta_e_bound"])] for t in de], verdict_col=4)]))
    if rep.get("rgb_vs_spectral"):
        f2 = lambda v: f"({v[0]:.4f}, {v[1]:.4f})"  # noqa: E731
        body.append(H.details("RGB against spectral rendering of the same scene (report, not a check)", H.table(
            ["scene", "Y exact", "Y spectral (rel)", "Y RGB (rel)", "xy exact", "xy spectral", "xy RGB"],
            [[r["scene"], f"{r['Y_exact']:.4f}", f"{r['Y_spectral']:.4f} ({100 * r['rel_Y_spectral']:+.2f} %)",
              f"{r['Y_rgb']:.4f} ({100 * r['rel_Y_rgb']:+.2f} %)", f2(r["xy_exact"]), f2(r["xy_spectral"]),
              f2(r["xy_rgb"])] for r in rep["rgb_vs_spectral"]])))
    if "variance_calibration" in rep:
        body.append(H.details("Variance calibration", H.paragraph(
            calibration.describe(rep["variance_calibration"], of="check"))))
    if "brdfs" in rep:
        b = rep["brdfs"]
        res = b["results"]
        brows = [[f"{m}::{p}", "pass" if r["passed"] else "FAIL", f"{r['statistic']:.4g}",
                  "" if r["p_value"] is None else f"{r['p_value']:.3g}", r["worst"]]
                 for (m, p), r in zip(result_ids(res), res)]
        brows.sort(key=lambda x: x[1] != "FAIL")   # the failures first
        inner = [H.paragraph(f"{len(res)} properties, {sum(not r['passed'] for r in res)} failed, family-wise "
                             f"α = {b['alpha']:g} (one Holm–Šidák step-down), {b['seconds']:.1f} s."),
                 H.table(["property", "verdict", "statistic", "p", "worst"], brows, verdict_col=1, text_cols=(4,))]
        inner += [f"<h3>{H.esc(name)}</h3>" + H.img(name, data) for name, data in (plots or {}).items()]
        body.append(H.details(f"BRDF property suite ({len(res)} properties)", inner))
    return H.page("fredholm check", body)
