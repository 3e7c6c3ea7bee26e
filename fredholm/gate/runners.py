"""The gate's runners: the plan rendered by the reference tracer and judged (`run`, one `run_check` per check,
here or on a Dask cluster, through the runner that compare and the pytest plugin use too: fredholm/runner.py),
the convergence check (`convergence`, shared with the pytest plugin through `convergence_slope`), and the
RGB-versus-spectral report rows (`rgb_vs_spectral`).

Each check is rendered as the two independent halves of its sample range, merged for the judge's tests; the
halves give the run's variance calibration (fredholm/calibration.py), one more test: the per-pixel variances
every z divides by must be the variances of the pixel means. One family-wise false-alarm budget α is split by
Šidák over all the tests of a run (two per judged channel of each check, the variance calibration and the
convergence check). Every render of a run takes its seed from `checks.check_seed` (the run's seed, the row's
label, the render's number in the row's series).

The tracer (reference_renderer.render, and with it pyopencl) is imported where a runner renders, so that
judging and reporting (compare, the plugin, the notebooks) do not load an OpenCL platform they do not use.
"""

from __future__ import annotations

import math
import time

import numpy as np

import analytic_cases
from brdfs import oracles
from reference_renderer import mutants

from .. import calibration, runner
from ..runner import Queued
from ..stats import sidak_level
from . import checks, efficiency
from .checks import Check, plan
from .judging import Result, tests_per_check

# The convergence check: the interior sphere (ρ = 0.7, NEE) at a geometric series of sample counts, one
# independent seed per count; the RMSE of an unbiased Monte Carlo estimator falls as N^{−1/2}, so log RMSE
# against log N has slope −½, and a bias shows as a plateau (slope above −0.4).
CONVERGENCE = "convergence_slope"   # its label: its test id, its JUnit name, its seeds
CONVERGENCE_CASE = "interior_sphere"
CONVERGENCE_PARAMS = {"rho": 0.7, "nee": True, "width": 32, "height": 32}
CONVERGENCE_COUNTS = (16, 64, 256, 1024)
CONVERGENCE_SLOPES = (-0.6, -0.4)   # the pass interval


# the gate's checks through fredholm.runner: two independent halves each, merged for the judge
HALVES = runner.Options(halves=True)


def reference(device=None, mutant=None, cluster=None):
    """The reference tracer as the gate renders it: the case's own integrator, on `device` (a fredholm.cluster
    Session: on the cluster), with the mutant planted."""
    from ..adapters import ReferenceAdapter

    ad = ReferenceAdapter(device=device, mutant=mutant)
    ad.cluster = cluster
    return ad


def queue_check(c: Check, seed: int, device=None, mutant=None, cluster=None) -> Queued:
    """The check's halves at its seed in a run of seed ``seed``; with ``cluster`` (a fredholm.cluster.Session)
    submitted there at once, so that a run can queue every check before it judges the first."""
    return runner.queue(reference(device, mutant, cluster), c, seed, HALVES)


def run_check(job: Queued, level: float) -> tuple[Result, dict]:
    """One check (fredholm.runner.run): its halves (`queue_check`) merged exactly and judged at ``level``.
    Returns the result and the device's description. A Ctrl-C inside a render stops the run (no verdict on part
    of a check); whatever else the render raises propagates."""
    out = runner.run(job.adapter, job.check, job.seed, level, HALVES, first=job)
    out.raise_error()
    return out.result, out.device


def run(seed: int = 1, alpha: float = 1e-3, device=None, mutant: str | None = None, mode: str = "quick",
        cases: list[str] | None = None, with_convergence: bool = True, progress=None,
        stop_on_fail: bool = False, cluster=None) -> dict:
    """Run the plan. ``stop_on_fail`` ends the run at the first failed check (the verdict is already FAIL);
    the mutant tests use it, since they ask only whether the gate fails. ``cluster`` (a fredholm.cluster.Session)
    renders the checks there, all queued at once and judged in plan order: the same bits, verdicts and figures
    (the convergence check and the RGB-vs-spectral rows, small, render here)."""
    # a mutant of a twin (reference_renderer/mutants.py ``twin``) is planted for the whole run: expected values
    # and the oracle check read the changed twin, as they would read a twin written with the error
    with mutants.twin_planted(mutant):
        return _run(seed, alpha, device, mutant, mode, cases, with_convergence, progress, stop_on_fail, cluster)


def _run(seed, alpha, device, mutant, mode, cases, with_convergence, progress, stop_on_fail, cluster) -> dict:
    todo = plan(mode, cases)
    conv = with_convergence and (not cases or CONVERGENCE_CASE in cases)
    # the Šidák split: the checks' tests, the variance calibration, its sample-count classes (one family), the
    # efficiency family and the convergence check
    level = sidak_level(alpha, sum(tests_per_check(c) for c in todo) + 3 + (1 if conv else 0))
    results, dev_info = [], {}
    t0 = time.perf_counter()
    # the twins against the oracles outside them (brdfs/oracles): deterministic, no share of α; run where the
    # bsdf_furnace rows, whose expected values are the twins', run
    orc = oracles.judge() if any(c.case == "bsdf_furnace" for c in todo) else None
    if orc is not None and stop_on_fail and not orc["passed"]:
        todo = []
    ad = reference(device, mutant, cluster)
    jobs = [runner.queue(ad, c, seed, HALVES) for c in todo]
    try:
        for job in jobs:
            res, dev_info = run_check(job, level)
            results.append(res)
            if progress:
                progress(res)
            if stop_on_fail and not res.passed:
                break
    finally:   # stopped early, failed or interrupted: nothing left running on the cluster
        for job in jobs[len(results):]:
            job.cancel()
    cal = calibration.pooled([x.calibration for x in results], level)
    byn = calibration.by_class([x.calibration for x in results], level)
    cases_out = [x.as_dict() for x in results]
    eff = efficiency.judge(cases_out, level)
    out = {"alpha": alpha, "mode": mode, "level_per_test": level, "seed": seed, "cases": cases_out,
           "variance_calibration": cal, "variance_calibration_by_count": byn, "efficiency": eff,
           "device": dev_info, "mutant": mutant}
    passed = all(x.passed for x in results) and cal["passed"] and byn["passed"] and eff["passed"]
    if orc is not None:
        out["bsdf_oracles"] = orc
        passed = passed and orc["passed"]
    if conv and not (stop_on_fail and not passed):
        cv = convergence(seed, device, mutant)
        out["convergence"] = cv
        passed = passed and cv["passed"]
    if any(c.case == "spectral_sphere" for c in todo):
        out["rgb_vs_spectral"] = rgb_vs_spectral(seed, device, mutant)
    out["passed"] = passed
    out["seconds"] = time.perf_counter() - t0
    return out


def convergence_slope(render_mean, seed: int, counts=CONVERGENCE_COUNTS) -> dict:
    """The convergence check on any renderer: ``render_mean(n, seed)`` renders the convergence scene
    (CONVERGENCE_CASE at CONVERGENCE_PARAMS) with n samples per pixel and returns its mean image (H, W, C); the
    i-th count renders at check_seed(seed, CONVERGENCE, i). Returns the RMSE of channel G against the closed
    form at each count, the fitted slope of log RMSE against log N and the verdict (slope finite and in
    CONVERGENCE_SLOPES)."""
    e = analytic_cases.get(CONVERGENCE_CASE).expected(**CONVERGENCE_PARAMS)[..., 1]
    rmse = []
    t0 = time.perf_counter()
    for i, n in enumerate(counts):
        mean = render_mean(n, checks.check_seed(seed, CONVERGENCE, i))
        rmse.append(float(np.sqrt(np.mean((mean[..., 1] - e) ** 2))))
    slope = float(np.polyfit(np.log(counts), np.log(rmse), 1)[0])
    lo, hi = CONVERGENCE_SLOPES
    return {"name": CONVERGENCE, "counts": list(counts), "rmse": rmse, "slope": slope,
            "passed": bool(math.isfinite(slope) and lo <= slope <= hi), "seconds": time.perf_counter() - t0}


def convergence(seed: int, device=None, mutant=None, counts=CONVERGENCE_COUNTS) -> dict:
    """The convergence check on the reference tracer (`convergence_slope`)."""
    from reference_renderer.render import render

    sc = analytic_cases.get(CONVERGENCE_CASE).scene(**CONVERGENCE_PARAMS)
    return convergence_slope(lambda n, s: render(sc, n, seed=s, device=device, mutant=mutant).moments.mean,
                             seed, counts)


def rgb_vs_spectral(seed: int, device=None, mutant=None, spp: int = 256) -> list[dict]:
    """Report rows (not pass/fail): the step-albedo sphere (ρ = 0.9 below 550 nm, 0.1 above; emission E and D65)
    rendered with an RGB film (spectra reduced to linear sRGB, the RGB result turned back to XYZ) and with the
    spectral film, beside the per-λ closed form: relative Y differences and the xy chromaticities. The four
    renders are the series of the label "rgb_vs_spectral" (2 × emission + film)."""
    from analytic_cases import spectral_sphere as ss
    from reference_renderer.render import render
    from reference_renderer.spectra import xyz_to_srgb_matrix

    rows = []
    for k, em in enumerate(("E", "D65")):
        exact = ss.expected_xyz(emission=em)
        got = {}
        for j, film in enumerate(("rgb", "spectral")):
            r = render(ss.scene(emission=em, film=film, width=8, height=8), spp,
                       seed=checks.check_seed(seed, "rgb_vs_spectral", 2 * k + j), device=device, mutant=mutant)
            mean = r.moments.image_mean()[0][:3]
            got[film] = np.linalg.solve(xyz_to_srgb_matrix(), mean) if film == "rgb" else mean
        xy = lambda v: (v[:2] / v.sum()).tolist()  # noqa: E731
        rows.append({"scene": f"spectral_sphere step, emission {em}", "Y_exact": float(exact[1]),
                     "Y_spectral": float(got["spectral"][1]), "Y_rgb": float(got["rgb"][1]),
                     "rel_Y_rgb": float(got["rgb"][1] / exact[1] - 1),
                     "rel_Y_spectral": float(got["spectral"][1] / exact[1] - 1),
                     "xy_exact": xy(exact), "xy_spectral": xy(got["spectral"]), "xy_rgb": xy(got["rgb"])})
    return rows
