# ---- the render: Blender's Cycles, by `blender -b --python cycles_job.py -- job.json` ----
import argparse
import os
import shutil
import subprocess
import tempfile


def _read_rgb(path):
    import OpenEXR

    with OpenEXR.File(str(path), separate_channels=True) as f:
        ch = f.channels()
        return np.stack([np.asarray(ch[c].pixels, np.float64) for c in "RGB"], axis=-1)


def render():
    """The job (blender/job.json: the scene, every Cycles setting, one render per replica seed) run by
    blender/cycles_job.py in Blender; each replica's EXR read back, probes as their camera's pixel mean, a
    spectral case's image carried into XYZ, the replicas pooled."""
    ap = argparse.ArgumentParser(description="render this finding with Cycles and judge it")
    ap.add_argument("--blender", default=os.environ.get("BLENDER", "blender"),
                    help="the blender binary (default: $BLENDER or blender on the PATH)")
    ap.add_argument("--bpy-python", default=os.environ.get("BPY_PYTHON"),
                    help="instead of blender: a python with the bpy module (pip install bpy)")
    a = ap.parse_args()
    job_dir = HERE / "blender"
    job = json.loads((job_dir / "job.json").read_text())
    out = Path(tempfile.mkdtemp(prefix="repro-cycles-"))
    try:
        if job.get("probe_cameras"):
            job["outputs"] = [[str(out / f"render_{i:03d}_{j:03d}.exr") for j in range(len(job["probe_cameras"]))]
                              for i in range(len(job["seeds"]))]
        else:
            job["outputs"] = [str(out / f"render_{i:03d}.exr") for i in range(len(job["seeds"]))]
        run = job_dir / "job_run.json"
        run.write_text(json.dumps(job))
        script = str(job_dir / "cycles_job.py")
        cmd = [a.bpy_python, script, str(run)] if a.bpy_python else [a.blender, "-b", "--factory-startup",
                                                                     "--python", script, "--", str(run)]
        p = subprocess.run(cmd, capture_output=True, text=True)
        if p.returncode != 0:
            sys.exit(f"Cycles failed (exit {p.returncode}): {(p.stderr or p.stdout).strip()[-2000:]}")
        rgbs = []
        for outputs in job["outputs"]:
            if isinstance(outputs, list):   # probes: each its camera's pixel mean
                rgbs.append(np.stack([_read_rgb(o).mean(axis=(0, 1)) for o in outputs])[None])
            else:
                rgbs.append(_read_rgb(outputs))
    finally:
        shutil.rmtree(out, ignore_errors=True)
    if CONFIG.get("rgb_to_xyz"):
        M = np.asarray(CONFIG["rgb_to_xyz"], np.float64)
        rgbs = [x @ M.T for x in rgbs]
    per = CONFIG["samples_per_value"]
    return pooled(rgbs, [per] * len(rgbs))


if __name__ == "__main__":
    sys.exit(main(render))
