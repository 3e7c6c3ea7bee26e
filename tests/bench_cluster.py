"""A long render on a Dask LocalCluster against one process (a benchmark, not a test: pytest does not collect it).

    python tests/bench_cluster.py [--workers 2] [--spp 16384] [--json FILE]

Renders the interior sphere (ρ = 0.9, 64×64) in this process, then on LocalCluster(workers) (its start-up timed
apart), then in this process again, and prints the wall times, the ratio one-process / cluster and the machine's
load (`uptime`) before and after: on a shared machine the load says how much of the ratio is the cluster's. The
cluster's image is checked to be bitwise the local one.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import time

import numpy as np

from analytic_cases import interior_sphere
from fredholm.cluster import Session
from reference_renderer.render import render


def load() -> str:
    return subprocess.run(["uptime"], capture_output=True, text=True).stdout.strip()


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--spp", type=int, default=16384)
    ap.add_argument("--json")
    a = ap.parse_args()
    scene = interior_sphere.scene(rho=0.9, width=64, height=64)
    render(scene, 64, seed=1)   # build and warm the kernel here
    out = {"cpus": os.cpu_count(), "spp": a.spp, "pixels": 64 * 64, "workers": a.workers, "load_before": load()}
    t = time.perf_counter()
    r1 = render(scene, a.spp, seed=1)
    out["one_process_s"] = time.perf_counter() - t
    t = time.perf_counter()
    with Session(f"local:{a.workers}") as s:
        out["cluster_start_s"] = time.perf_counter() - t
        s.render(scene, 64, seed=1)   # the workers build and warm theirs
        out["load_mid"] = load()
        t = time.perf_counter()
        r2 = s.render(scene, a.spp, seed=1)
        out["cluster_s"] = time.perf_counter() - t
        out["tasks"] = r2.stats["cluster"]["tasks"]
    t = time.perf_counter()
    render(scene, a.spp, seed=1)
    out["one_process_again_s"] = time.perf_counter() - t
    out["load_after"] = load()
    out["bitwise_equal"] = all(np.array_equal(getattr(r1.moments, f), getattr(r2.moments, f))
                               for f in ("n", "mean", "m2", "nan", "inf")) and np.array_equal(r1.tail, r2.tail)
    one = (out["one_process_s"] + out["one_process_again_s"]) / 2
    out["ratio_one_process_over_cluster"] = one / out["cluster_s"]
    print(json.dumps(out, indent=1))
    if a.json:
        with open(a.json, "w") as f:
            json.dump(out, f, indent=1)


if __name__ == "__main__":
    main()
