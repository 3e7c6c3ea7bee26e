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
