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
