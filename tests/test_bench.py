"""`fredholm bench`: the yardsticks estimate the closed form, and the command writes every row."""

import json
import subprocess
import sys

import numpy as np

from fredholm import bench


def test_yardsticks_estimate_the_closed_form(dev):
    """Both single-purpose kernels trace the interior sphere of albedo 0.5 and unit emission: L = 1/(1 − ρ) = 2.
    Their image means over 4096 pixels × 64 samples are within 5 standard errors of it (the per-sample standard
    deviation of this estimator is about 1.4, so the standard error is ≈ 0.0027)."""
    for kern, group in ((bench.plain_kernel(dev), None), (bench.lockstep_kernel(dev), bench.LOCKSTEP_GROUP)):
        _, mean = bench.run_plain(dev, kern, 64, 3, group=group)
        se = 1.5 / np.sqrt(64 * 64 * 64)
        assert abs(mean - 2.0) < 5 * se, (kern.function_name, mean)


def test_bench_writes_every_row(tmp_path):
    out = tmp_path / "bench.json"
    r = subprocess.run([sys.executable, "-m", "fredholm", "bench", "--runs", "1", "--spp", "2", "--json", str(out)],
                       capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stderr
    rows = {row["scene"]: row for row in json.loads(out.read_text())["rows"]}
    assert {"plain_sphere (yardstick)", "lockstep_sphere (vectorised yardstick)",
            "interior_sphere rho=0.5 (beside yardstick)"} <= set(rows)
    side = rows["interior_sphere rho=0.5 (beside yardstick)"]
    assert side["ratio_to_yardstick"] > 0 and side["ratio_to_lockstep_yardstick_cpu_time"] > 0
    assert "vectorised lockstep yardstick" in r.stdout


# The NEE bounds of `bench --against`: single-purpose kernels that must run the tracer's own estimator.
BOUND_CASES = [("interior_sphere", {"rho": 0.5, "nee": True, "width": 32, "height": 32}),
               ("convex_furnace", {"nee": True, "width": 32})]


def _bound(dev, case, params, spp, seed):
    name = bench.bound_args(case, params)[0]
    return bench.run_bound(dev, bench.lockstep_kernel(dev, name), case, params, spp, seed)


def test_bound_kernels_estimate_the_closed_form(dev):
    """Each bound kernel's image sum against the closed form, as a z-score from its own per-pixel variances:
    |z| < 5 (one test per case); the kernel for a wrong albedo (ρ + 0.01, a planted bug) is flagged."""
    import analytic_cases

    for case, params in BOUND_CASES:
        e = analytic_cases.get(case).expected(**params)[..., 0].ravel()
        for drho, must_fail in ((0.0, False), (0.01, True)):
            p = dict(params, rho=analytic_cases.get(case).params(**params)["rho"] + drho)
            _, mean, var = _bound(dev, case, p, 128, 11)
            z = (mean - e).sum() / np.sqrt(var.sum() / 128)
            assert (abs(z) > 5) == must_fail, (case, drho, z)


def test_bound_kernels_run_the_tracers_estimator(dev):
    """Same estimator, same per-sample variance: per pixel, the tracer's sample variance minus the bound kernel's
    has mean zero; its mean over the pixels is tested against the spread of those differences (|z| < 5). The
    tracer with NEE off (same expectation, another estimator: a planted mismatch) must be flagged."""
    from reference_renderer.render import render

    import analytic_cases

    spp = 128
    for case, params in BOUND_CASES:
        _, _, vb = _bound(dev, case, params, spp, 21)
        vb *= spp / (spp - 1)  # unbiased, as the tracer's M2/(n − 1)
        for nee, must_fail in ((True, False), (False, True)):
            sc = analytic_cases.get(case).scene(**dict(params, nee=nee))
            m = render(sc, spp, seed=22, device=dev).moments
            vr = (m.m2[..., 0] / (m.n[..., 0] - 1)).ravel()
            d = vr - vb
            z = d.mean() / (d.std(ddof=1) / np.sqrt(d.size))
            assert (abs(z) > 5) == must_fail, (case, nee, z)


def test_bound_args_cover_only_the_tracers_estimator():
    assert bench.bound_args("interior_sphere", {"rho": 0.9, "nee": True})[0] == "lockstep_interior"
    assert bench.bound_args("convex_furnace", {})[0] == "lockstep_furnace"
    for case, params in (("interior_sphere", {"nee": False}), ("interior_sphere", {"nee": True, "max_depth": 3}),
                         ("interior_sphere", {"nee": True, "rr_start": 2}),
                         ("interior_sphere", {"nee": True, "rho": [0.5, 0.6, 0.7]}),
                         ("convex_furnace", {"nee": False}), ("closed_box", {})):
        assert bench.bound_args(case, params) is None, (case, params)
