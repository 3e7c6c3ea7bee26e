"""Rerun of a finding: pbrt on row generalized_furnace_scale0.0001 (case generalized_furnace): biased.

    python check.py [--here DIR] [--python PY]   ({here} and {python} of the command)

Needs numpy, OpenEXR (`pip install OpenEXR`) and pbrt-v4's `pbrt` on PATH (docs/pbrt.md builds it). It does not import fredholm. README.md beside it says what is expected and why.
"""

# ---- the statistics (the same as fredholm's gate, written out here with numpy alone) ----
#
# A render gives per pixel and channel its mean m_i, the variance of that mean v_i and its sample count n_i
# (pixels of a probe row are probes). The whole-image test takes the mean over the pixels, M = Σ m_i / P,
# against the expected mean E = Σ e_i / P, with standard error se = √(Σ v_i) / P (independent pixels), or,
# where the renderer gives no variance, the between-pixel spread of the residuals m_i − e_i, over √P.
# A rounding floor ROUNDING·|E| is added in quadrature: σ = √(se² + (ROUNDING·E)²), z = (M − E)/σ.
# The local test pools consecutive pixels into tiles of at least MIN_TILE_SAMPLES samples and gives each
# tile's z the same way; the report's verdict rejects a tile at a Holm–Šidák level (its worst |z| is printed).
# Replicas (a renderer without per-pixel variance): R renders with distinct seeds; per pixel the pooled mean
# m̄ = Σ n_r m_r / N and Var(m̄) = Σ n_r (m_r − m̄)² / ((R − 1) N), with R − 1 degrees of freedom.

import json
import math
import sys
from pathlib import Path

import numpy as np

CONFIG = {'label': 'generalized_furnace_scale0.0001',
 'case': 'generalized_furnace',
 'parameters': {'width': 32, 'scale': 0.0001},
 'renderer': 'pbrt',
 'spp': 1920,
 'channels': [1],
 'channel_names': ['G'],
 'expected': 'expected.npy',
 'expected_mean': [1.0],
 'per_pixel': True,
 'rounding': 1e-05,
 'min_tile_samples': 65536,
 'report': {'rel_bias': -0.0035628471923701,
            'stderr': 0.00032817018056554155,
            'z': -10.856706073142238,
            'p_value': 2.5135433533513188e-27,
            'level': 6.669979979474847e-06,
            'measured_mean': 0.9964371528076299,
            'expected_mean': 1.0,
            'pixel_tests': 29,
            'pixel_failures': 2,
            'worst_pixel_z': 9.288764915784677,
            'min_detectable_bias': 0.0018986312948216918,
            'verdict_text': 'biased: -0.356 % ± 0.033 % (z = -10.86, p = 2.5e-27 < level 6.7e-06)'},
 'command': ['pbrt', '--spp', '{spp}', '--seed', '{seed}', '--nthreads', '{threads}', '--quiet', '{scene}'],
 'env': {},
 'threads': 2,
 'here': '.',
 'scene': 'scene.pbrt',
 'scene_dirs': ['seed_000', 'seed_001', 'seed_002', 'seed_003', 'seed_004', 'seed_005', 'seed_006',
                'seed_007', 'seed_008', 'seed_009', 'seed_010', 'seed_011', 'seed_012', 'seed_013',
                'seed_014', 'seed_015'],
 'seeds': [1455016804, 1964489453, 326478454, 835951103, 1345423752, 1854896401, 216885402, 726358051,
           1235830700, 1745303349, 107292350, 616764999, 1126237648, 1635710297, 2145182946, 507171947],
 'spp_per_render': 120,
 'image': {'file': 'image.exr', 'mean': ['R', 'G', 'B'], 'variance': [], 'count': []},
 'replicas': 16,
 'spp_per_replica': 120}

HERE = Path(__file__).resolve().parent


def pooled(means, counts):
    """(pooled mean, variance of the mean, samples) per pixel and channel of R replicas' pixel means."""
    m = np.stack([np.asarray(x, np.float64) for x in means])
    n = np.stack([np.broadcast_to(np.asarray(c, np.float64), m.shape[1:]) for c in counts])
    N = n.sum(0)
    mbar = (n * m).sum(0) / N
    s2 = (n * (m - mbar) ** 2).sum(0) / (len(means) - 1)
    return mbar, s2 / N, N


def expected_image():
    e = CONFIG["expected"]
    if isinstance(e, str):
        e = np.load(HERE / e)
    return np.asarray(e, np.float64)


def judge(mean, var, n):
    """Per judged channel: E, M, se, σ, z, and the tiles' worst |z| (None: no per-pixel variance)."""
    e = expected_image()
    if mean.shape != e.shape:
        sys.exit(f"the render is {mean.shape}, the expected image {e.shape}: not this scene's image")
    out = []
    for c, name in zip(CONFIG["channels"], CONFIG["channel_names"]):
        m, ec = mean[..., c], e[..., c]
        P = m.size
        E, M = float(ec.mean()), float(m.mean())
        if var is not None and CONFIG["per_pixel"]:
            se = float(np.sqrt(var[..., c].sum()) / P)
        else:
            se = float((m - ec).std(ddof=1) / math.sqrt(P))
        rnd = CONFIG["rounding"] * abs(E)
        sigma = math.hypot(se, rnd)
        z = (M - E) / sigma if sigma > 0 else (0.0 if M == E else math.inf)
        worst, tiles = None, 0
        if var is not None and CONFIG["per_pixel"] and P > 1:
            spp = int(np.max(n[..., c]))
            g = max(1, math.ceil(CONFIG["min_tile_samples"] / max(spp, 1)))
            k = P // g
            if k >= 2:
                flat = lambda a: np.asarray(a).ravel()[: k * g].reshape(k, g)  # noqa: E731
                dm = flat(m).sum(1) - flat(ec).sum(1)
                sd = np.hypot(np.sqrt(flat(var[..., c]).sum(1)), CONFIG["rounding"] * np.abs(flat(ec)).sum(1))
                zt = np.where(sd > 0, dm / np.where(sd > 0, sd, 1.0), np.where(dm == 0, 0.0, np.inf))
                worst, tiles = float(np.max(np.abs(zt))), k
        out.append({"channel": name, "E": E, "M": M, "se": se, "sigma": sigma, "z": z, "tiles": tiles,
                    "worst_tile_z": worst})
    return out


def main(render):
    spp = CONFIG["spp"]
    print(f"row {CONFIG['label']} (case {CONFIG['case']}) on {CONFIG['renderer']}: {spp} samples per pixel"
          + (f" as {CONFIG['replicas']} replicas of {CONFIG['spp_per_replica']}" if CONFIG.get("replicas") else ""))
    mean, var, n = render()
    if not np.all(np.isfinite(mean)):
        print(f"non-finite: {int((~np.isfinite(mean)).sum())} pixel values are NaN or Inf")
    res = judge(mean, var, n)
    for r in res:
        rel = (r["M"] - r["E"]) / r["E"] if r["E"] else r["M"] - r["E"]
        print(f"  {r['channel']}: measured {r['M']:.8g}, expected {r['E']:.8g}: bias {100 * rel:+.4f} % "
              f"± {100 * r['sigma'] / abs(r['E']):.4f} % (z = {r['z']:+.2f})"
              + (f"; {r['tiles']} tiles, worst |z| = {r['worst_tile_z']:.2f}" if r["worst_tile_z"] is not None else ""))
    w = max(res, key=lambda r: abs(r["z"]))
    rel = (w["M"] - w["E"]) / w["E"] if w["E"] else w["M"] - w["E"]
    rse = w["sigma"] / abs(w["E"]) if w["E"] else w["sigma"]
    rep = CONFIG["report"]
    worst = max((r["worst_tile_z"] for r in res if r["worst_tile_z"] is not None), default=None)
    print(f"bias {100 * rel:+.4f} % ± {100 * rse:.4f} % (z = {w['z']:+.2f})"
          + (f", worst tile |z| = {worst:.2f}" if worst is not None else ""))
    print(f"the report: bias {100 * rep['rel_bias']:+.4f} % ± {100 * rep['stderr']:.4f} % (z = {rep['z']:+.2f})"
          + (f", {rep['pixel_failures']} of {rep['pixel_tests']} tiles reject, worst |z| = {rep['worst_pixel_z']:.2f}"
             if rep.get("pixel_tests") else ""))
    print(json.dumps({"repro": {"z": w["z"], "rel_bias": rel, "stderr": rse, "worst_tile_z": worst,
                                "channels": res}}))
    return 0


# ---- the render: a command-line renderer (fredholm's cmd:), its command run on the scene files of cmd/ ----
import argparse
import os
import shutil
import subprocess
import tempfile


def _channels(path, names):
    import OpenEXR

    with OpenEXR.File(str(path), separate_channels=True) as f:
        ch, h = f.channels(), f.header()
        missing = [c for c in names if c not in ch]
        if missing:
            sys.exit(f"{path.name} has no channel {missing[0]} (it has {', '.join(sorted(ch))})")
        spp = h.get("spp", h.get("samplesPerPixel"))
        return {c: np.asarray(ch[c].pixels, np.float64) for c in names}, spp


def render():
    """The command once per seed, each in a scratch directory holding the scene files (its working directory),
    its placeholders filled as the row's run filled them; the EXR's mean (and variance, count) channels read
    back; one render with its own variances, or the replicas pooled."""
    ap = argparse.ArgumentParser(description="render this finding with the command-line renderer and judge it")
    ap.add_argument("--here", default=CONFIG["here"], help="the folder {here} names (where the renderer's "
                    "description put its program; default: the one the row's run used)")
    ap.add_argument("--python", default=sys.executable, help="the interpreter {python} names (default: this one)")
    a = ap.parse_args()
    img = CONFIG["image"]
    means, vars_, counts = [], [], []
    for i, seed in enumerate(CONFIG["seeds"]):
        src = HERE / "cmd" / CONFIG["scene_dirs"][i]
        with tempfile.TemporaryDirectory(prefix="repro-cmd-") as tmp:
            work = Path(tmp) / "work"
            shutil.copytree(src, work)
            out = work / img["file"]
            values = {"spp": CONFIG["spp_per_render"], "seed": seed, "threads": CONFIG["threads"], "here": a.here,
                      "scene": str(work / CONFIG["scene"]), "out": str(out), "workdir": str(work),
                      "python": a.python}
            argv = [x.format(**values) for x in CONFIG["command"]]
            p = subprocess.run(argv, cwd=work, env={**os.environ, **CONFIG["env"]}, capture_output=True, text=True,
                               stdin=subprocess.DEVNULL)
            if p.returncode != 0 or not out.is_file():
                sys.exit(f"{' '.join(argv)}: exit {p.returncode}: {(p.stderr or p.stdout).strip()[-2000:]}")
            names = list(img["mean"]) + list(img.get("variance") or []) + list(img.get("count") or [])
            ch, spp_header = _channels(out, names)
        stack = lambda cs: np.stack([ch[c] for c in (list(cs) * 3)[:3]], -1)  # noqa: E731 (one channel → three)
        mean = stack(img["mean"])
        n = stack(img["count"]) if img.get("count") else np.full(mean.shape, float(spp_header or
                                                                                    CONFIG["spp_per_render"]))
        var = stack(img["variance"]) if img.get("variance") else None
        if CONFIG.get("rgb_to_xyz"):   # the image in the renderer's sRGB, judged in CIE XYZ (no variance)
            mean, var = mean @ np.asarray(CONFIG["rgb_to_xyz"], np.float64).T, None
        means.append(mean)
        vars_.append(var)
        counts.append(n)
    if CONFIG.get("replicas"):
        return pooled(means, counts)
    var = None if vars_[0] is None else vars_[0] / counts[0]   # the per-sample variance → that of the mean
    return means[0], var, counts[0]


if __name__ == "__main__":
    sys.exit(main(render))
