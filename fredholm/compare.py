"""Renderer comparison: every renderer faces the same cases, the same closed forms and the same statistics.

For each row of the plan (a case at one setting) and each renderer (an adapter spec, fredholm/adapters):

1. render at a geometric series of sample counts, with independent seeds (an EXR directory gives one image);
   the render and build seconds are recorded apart;
2. compute the image metrics of fredholm/metrics.py at every count (RMSE, relMSE, SMAPE, PSNR, SSIM, FLIP,
   ΔE2000, efficiency 1/(MSE·t)) and the convergence slope of log RMSE against log N and against log t;
3. run the gate's tests (fredholm.gate.judge) on the largest count: the whole-image z-test of the mean against
   the closed form and the Holm–Šidák per-pixel tests, with one family-wise false-alarm budget α for the whole
   run split by Šidák over all its tests (two per judged channel of each row and renderer, plus one variance
   calibration per renderer). A renderer that gives no variance is judged on the between-pixel spread of its
   residuals (whole-image test only, said in the row); one that counts its samples by order of magnitude
   (the reference tracer: Rendered.tail) has its tail index estimated (fredholm.tails);
4. the verdict, the gate's own (gate.Result.verdict): **non-finite** on any NaN or Inf, **heavy-tailed** when
   the tail index is below tails.HEAVY_TAIL_INDEX (the variance of a sample is infinite or not yet estimable,
   so σ and z cannot be trusted, whatever they say), **biased** when the whole-image test rejects (the relative
   bias (M − E)/E with its standard error, z and p are given) or only per-pixel tests do ("biased locally"),
   otherwise **no bias detected**, with the smallest relative bias the test detects with probability 0.9;
5. the variance calibration of each renderer that gives its own per-pixel variances: the rows' residual-spread
   terms (fredholm.calibration.residuals: R = Σ(r − r̄)²/Σv, 1 when the variances are right) pooled into one
   test (calibration.pooled). A renderer that fails it keeps its verdicts as measured, each flagged
   ``variance miscalibrated (ratio R)``: they were judged with variances the data contradict;
6. the efficiency ratio against the reference tracer (the first `reference…` renderer of the run), both at
   their largest counts: eff_renderer / eff_reference, and the ratio of samples per second.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np

import analytic_cases
from reference_renderer.errors import InputError

from . import adapters, calibration, metrics, tails
from .gate import Check, judge, tests_per_case
from .stats import sidak_level


@dataclass(frozen=True)
class Row:
    label: str
    case: str
    params: dict
    counts: tuple[int, ...]
    precision: str = "f32"


def _r(label, case, counts, **params):
    return Row(label, case, params, tuple(counts))


SERIES = (16, 64, 256)
# the standard cases: camera images that every adapter (Mitsuba included) can render
STANDARD = [
    _r("interior_sphere_rho0.5", "interior_sphere", SERIES, rho=0.5, width=32, height=32),
    _r("interior_sphere_rho0.9", "interior_sphere", SERIES, rho=0.9, width=32, height=32),
    _r("convex_furnace", "convex_furnace", SERIES, width=32),
    _r("generalized_furnace", "generalized_furnace", SERIES, width=32),
]
STIFF = _r("interior_sphere_rho0.99", "interior_sphere", (4, 16, 64), rho=0.99, width=32, height=32)
PROBE_SERIES = (1024, 4096, 16384)


def plan(cases: list[str] | None = None, counts: tuple[int, ...] | None = None, stiff: bool = False) -> list[Row]:
    """The rows for CASES (default: the standard cases); a case without a standard row runs at its defaults."""
    rows = list(STANDARD) + ([STIFF] if stiff else [])
    if cases:
        unknown = [c for c in cases if c not in analytic_cases.CASES]
        if unknown:
            raise InputError("CASES", f"unknown case {unknown[0]!r}", "use one of " + ", ".join(analytic_cases.CASES))
        sel = [r for r in rows if r.case in cases]
        for c in cases:
            if not any(r.case == c for r in sel):
                sel.append(Row(c, c, {}, PROBE_SERIES))
        rows = sel
    if counts:
        rows = [Row(r.label, r.case, r.params, tuple(counts), r.precision) for r in rows]
    return rows


def parse_counts(text: str | None) -> tuple[int, ...] | None:
    if not text:
        return None
    try:
        c = tuple(int(x) for x in text.split(","))
    except ValueError:
        raise InputError("--counts", f"{text!r} is not a comma-separated list of integers", "write --counts 16,64,256")
    if not c or min(c) < 2 or list(c) != sorted(set(c)):
        raise InputError("--counts", f"{text!r} is not increasing, or has a count below 2", "write --counts 16,64,256")
    return c


def parse_renderers(text: str) -> list[adapters.Adapter]:
    specs = [s.strip() for s in text.split(",") if s.strip()]
    if not specs:
        raise InputError("--renderer", "empty", "write --renderer reference,mitsuba:llvm_ad_rgb,exr:DIR")
    return [adapters.get(s) for s in specs]


def _seed(seed: int, i: int, j: int) -> int:
    return (seed * 7919 + 104729 * i + 15485863 * j) % 2 ** 32


@dataclass
class Run:
    """One renderer on one row: its series, the test on the largest count and the verdict."""

    renderer: str
    row: Row
    status: str = "ok"          # ok | skipped
    reason: str = ""
    points: list = field(default_factory=list)   # per count: spp, seed, seconds, build_seconds, metrics
    gate: dict | None = None
    verdict: str = ""
    verdict_text: str = ""
    slope_spp: float = float("nan")
    slope_time: float = float("nan")
    has_variance: bool = True
    flags: list = field(default_factory=list)    # run-level findings beside the verdict (variance miscalibrated)
    info: dict = field(default_factory=dict)
    last: object = None         # the largest render's Rendered (images for the report; not serialised)

    def as_dict(self) -> dict:
        return {"renderer": self.renderer, "row": self.row.label, "case": self.row.case,
                "parameters": self.row.params, "status": self.status, "reason": self.reason, "points": self.points,
                "gate": self.gate, "verdict": self.verdict, "verdict_text": self.verdict_text,
                "convergence_slope_spp": self.slope_spp, "convergence_slope_time": self.slope_time,
                "has_variance": self.has_variance, "flags": self.flags, "info": self.info}


def verdict_of(g: dict, has_variance: bool) -> tuple[str, str]:
    """(verdict, one sentence) from a gate row (fredholm.gate.Result.as_dict): the verdict is the gate's own
    (non-finite, heavy-tailed, biased, no bias detected), the sentence gives the figures behind it."""
    E, M, se = g["expected_mean"], g["measured_mean"], g["stderr"]
    rel = (M - E) / E if E else M - E
    rse = se / abs(E) if E else se
    mdb = g["min_detectable_bias"]
    how = "" if has_variance else " (no variance given: standard error from the between-pixel spread)"
    v = g["verdict"]
    if v == "non-finite":
        if g["nan_count"] or g["inf_count"]:
            return v, f"non-finite: {g['nan_count']} NaN and {g['inf_count']} Inf samples"
        return v, "non-finite: the image mean is not finite"
    if v == "heavy-tailed":
        t = g["tail"]
        return v, (f"heavy-tailed: tail index {t['alpha']:.2f} ± {t['alpha_se']:.2f} from the largest "
                   f"{t['tail_samples']} samples, below {tails.HEAVY_TAIL_INDEX:g} (a sample's variance is infinite "
                   f"or not yet estimable, so σ and z = {g['z']:+.2f} cannot be trusted); whole image "
                   f"{100 * rel:+.3f} %")
    if v == "biased":
        if g["p_value"] < g["level"]:
            return v, (f"biased: {100 * rel:+.3f} % ± {100 * rse:.3f} % (z = {g['z']:+.2f}, p = {g['p_value']:.2g} "
                       f"< level {g['level']:.2g}){how}")
        if g["pixel_failures"]:
            return v, (f"biased locally: {g['pixel_failures']} of {g['pixel_tests']} pixel tests reject (worst "
                       f"|z| = {g['worst_pixel_z']:.2f}); whole image {100 * rel:+.3f} %{how}")
        return v, (f"biased: ΔE2000 {g.get('delta_e', float('nan')):.4f} above its bound "
                   f"{g.get('delta_e_bound', float('nan')):.4f}; whole image {100 * rel:+.3f} %{how}")
    return v, (f"no bias detected: {100 * rel:+.3f} % ± {100 * rse:.3f} % (z = {g['z']:+.2f}, "
               f"p = {g['p_value']:.2g}); a bias of {100 * mdb:.3f} % would be detected with "
               f"probability 0.9{how}")


def miscalibration_flag(c: dict) -> str:
    """The flag a renderer's rows carry when its pooled variance calibration rejects."""
    return f"variance miscalibrated (ratio {c['ratio']:.3g})"


def calibration_text(c: dict, spp: list[int] | tuple[int, ...] = ()) -> str:
    """One line on a renderer's pooled variance calibration (calibration.pooled): the ratio R of the residuals'
    spread to the renderer's variances, which is 1 when they are right, 1/k for variances k times too large and
    n/(n − 1) for M2/n written for M2/(n − 1); the test, and what a rejection means."""
    if not c.get("checks"):
        return "variance calibration: not checked (no row gave per-pixel variances)"
    R = c["ratio"]
    unit = "tiles" if c.get("method") == "halves" else "pixels"
    head = (f"variance calibration: ratio {R:.4g} over {c['dof']} {unit} of {c['checks']} "
            f"row{'s' if c['checks'] != 1 else ''} (1 when calibrated), z = {c['z']:+.2f}, p = {c['p_value']:.3g} "
            f"at level {c['level']:.3g}")
    if c["passed"]:
        return head + ": pass, no miscalibration detected"
    if not math.isfinite(R):
        what = "a zero or non-finite variance where the residuals spread: the variances cannot be right"
    elif R < 1:
        what = (f"the variances are about {1 / R:.3g}× too large: every test's σ is {math.sqrt(1 / R):.3g}× too "
                f"wide and its power lower than stated")
    else:
        what = f"the variances are about {R:.3g}× too small: every z is {math.sqrt(R):.3g}× too large"
        ns = sorted({int(n) for n in spp if n and n > 1})
        # the hint where R lies far nearer n/(n − 1) than 1 (on a log scale)
        if len(ns) == 1 and abs(math.log(R) - math.log(ns[0] / (ns[0] - 1))) < math.log(R) / 2:
            n = ns[0]
            what += f" (M2/n written for M2/(n − 1) gives n/(n − 1) = {n / (n - 1):.4g} at n = {n})"
    w = c.get("worst") or {}
    worst = f"; furthest row {w['check']} (ratio {w['ratio']:.4g})" if w.get("check") else ""
    return f"{head}: FAIL, {miscalibration_flag(c)}: {what}{worst}"


def run_one(ad: adapters.Adapter, row: Row, seed: int, level: float, row_index: int, progress=None,
            image_metrics: bool = True, others=()) -> Run:
    run = Run(ad.name, row)
    ok, why = ad.available()
    if not ok:
        run.status, run.reason = "skipped", why
        return run
    case = analytic_cases.get(row.case)
    e = case.expected(**row.params)
    fixed = adapters.is_fixed_output(ad)
    counts = (None,) if fixed else row.counts
    for j, n in enumerate(counts):
        s = _seed(seed, row_index, j)
        req = adapters.Request(row.case, dict(row.params), row.label, n, None, s, row.precision)
        try:
            if j == 0:
                adapters.prepare(ad, req)
            adapters.settle([ad, *others])  # no timed render while another renderer's threads still spin
            r = adapters.render(ad, req)
        except Exception as exc:
            if adapters.not_translatable(exc):
                run.status, run.reason = "skipped", str(exc)
                return run
            raise
        spp = int(np.max(r.moments.n + r.moments.nan + r.moments.inf)) if n is None else n
        sec = r.render_seconds if math.isfinite(r.render_seconds) else None
        if image_metrics:
            m = metrics.all_metrics(r.moments.mean, e, sec)
        else:  # the verdict only (tests of the statistics): RMSE and efficiency
            m = {"rmse": metrics.rmse(r.moments.mean, e),
                 "efficiency": metrics.efficiency(r.moments.mean, e, sec) if sec else None}
        run.points.append({"spp": spp, "seed": s, "render_seconds": sec, "build_seconds": r.build_seconds,
                           "samples_per_second": (e.shape[0] * e.shape[1] * spp / sec) if sec else None,
                           "nan_count": r.moments.nan_count, "inf_count": r.moments.inf_count, "metrics": m})
        run.last, run.info = r, {k: v for k, v in r.info.items() if k != "integrator"}
        if progress:
            progress(run, j)
    r = run.last
    run.has_variance = r.has_variance
    spp = run.points[-1]["spp"]
    chk = Check(row.label, row.case, row.params, row.precision if row.precision in ("f32", "f64") else "f32", spp)
    prec = r.info.get("precision")
    if prec in ("f32", "f64"):
        chk = Check(row.label, row.case, row.params, prec, spp)
    # the tail histogram where the renderer counts one (the reference tracer); the variance-calibration term
    # (residual spread) where it gives its own per-pixel variances
    res = judge(chk, r.moments, level, run.points[-1]["render_seconds"] or 0.0, r.info.get("build_options", ()),
                per_pixel=None if r.has_variance else False, tail=getattr(r, "tail", None))
    run.gate = res.as_dict()
    run.verdict, run.verdict_text = verdict_of(run.gate, r.has_variance)
    sp = [p["spp"] for p in run.points]
    err = [p["metrics"]["rmse"] for p in run.points]
    ts = [p["render_seconds"] or float("nan") for p in run.points]
    run.slope_spp = metrics.convergence_slope(sp, err)
    run.slope_time = metrics.convergence_slope(ts, err)
    return run


def run(renderers: list[adapters.Adapter], rows: list[Row], seed: int = 1, alpha: float = 1e-3,
        progress=None, image_metrics: bool = True) -> dict:
    """Every renderer on every row; the family-wise budget α is split over the gate's tests of each (row,
    renderer), 2 per judged channel (gate.tests_per_case), and each renderer's variance calibration."""
    t0 = time.perf_counter()
    m = (sum(tests_per_case(r.case, r.params) for r in rows) + 1) * len(renderers)
    level = sidak_level(alpha, m)
    runs = []
    for i, row in enumerate(rows):
        for ad in renderers:
            runs.append(run_one(ad, row, seed, level, i, progress, image_metrics, renderers))
    ref = next((a.name for a in renderers if a.name.startswith("reference")), None)
    for r in runs:
        if r.status != "ok" or ref is None:
            continue
        base = next((x for x in runs if x.renderer == ref and x.row is r.row and x.status == "ok"), None)
        if base is None:
            continue
        e_r = r.points[-1]["metrics"].get("efficiency")
        e_b = base.points[-1]["metrics"].get("efficiency")
        s_r, s_b = r.points[-1]["samples_per_second"], base.points[-1]["samples_per_second"]
        r.info["efficiency_ratio_vs_reference"] = (e_r / e_b) if e_r and e_b and math.isfinite(e_r * e_b) else None
        r.info["throughput_ratio_vs_reference"] = (s_r / s_b) if s_r and s_b else None
    # each renderer's variance calibration: its rows' terms pooled into one test (rows without per-pixel
    # variances give none, nor do non-finite rows, already failed, whose NaN residuals say nothing about the
    # variances); a rejection flags every row of that renderer
    cal = {}
    for ad in renderers:
        mine = [r for r in runs if r.renderer == ad.name and r.status == "ok"]
        used = [r for r in mine if r.gate.get("calibration") and r.verdict != "non-finite"]
        c = calibration.pooled([r.gate["calibration"] for r in used], level)
        c["text"] = calibration_text(c, [r.points[-1]["spp"] for r in used])
        cal[ad.name] = c
        if not c["passed"]:
            for r in mine:
                r.flags.append(miscalibration_flag(c))
                r.verdict_text += f"; {miscalibration_flag(c)}: judged with variances the calibration rejects"
    biased = sorted({r.renderer for r in runs if r.verdict in ("biased", "non-finite")})
    heavy = sorted({r.renderer for r in runs if r.verdict == "heavy-tailed"})
    miscal = sorted(k for k, c in cal.items() if not c["passed"])
    return {"alpha": alpha, "tests": m, "level_per_test": level, "seed": seed, "reference": ref,
            "renderers": [a.name for a in renderers], "rows": [r.label for r in rows],
            "runs": runs, "biased_renderers": biased, "heavy_tailed_renderers": heavy,
            "miscalibrated_renderers": miscal, "variance_calibration": cal, "seconds": time.perf_counter() - t0}


def _progress_line(run: Run, j: int) -> None:
    import sys

    p = run.points[-1]
    t = p["render_seconds"]
    print(f"  {run.row.label:28s} {run.renderer:28s} {p['spp']:>7d} spp  RMSE {p['metrics']['rmse']:.4g}"
          + (f"  {t:.3g} s" if t else ""), file=sys.stderr)


def main(args, mode: str) -> int:
    """`fredholm report` (mode "report") and `fredholm compare` (mode "compare")."""
    import shlex
    import sys

    from . import report
    from .gate import check_run_args

    out = check_run_args(args)
    renderers = parse_renderers(args.renderer)
    rows = plan(args.cases or None, parse_counts(args.counts), stiff=getattr(args, "stiff", False))
    for ad in renderers:
        ok, why = ad.available()
        if not ok:
            print(f"fredholm: skipping {ad.name}: {why}", file=sys.stderr)
    rep = run(renderers, rows, args.seed, args.alpha, progress=None if args.quiet else _progress_line)
    title = "fredholm report" if mode == "report" else "fredholm compare"
    cmd = "fredholm " + " ".join(shlex.quote(a) for a in (args.argv or []))
    paths = report.write(rep, out, title, cmd)
    for r in rep["runs"]:
        print(f"{r.row.label:28s} {r.renderer:28s} " + (r.verdict_text if r.status == "ok" else f"skipped: {r.reason}"))
    for name, c in rep["variance_calibration"].items():
        print(f"{name}: {c['text']}")
    print(f"report: {paths['html']}, {paths['md']}, {paths['json']}")
    return 1 if rep["biased_renderers"] or rep["heavy_tailed_renderers"] or rep["miscalibrated_renderers"] else 0
