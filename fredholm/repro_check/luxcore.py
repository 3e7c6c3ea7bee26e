# ---- the render: LuxCoreRender (pip install pyluxcore), by luxcore/render_luxcore.py ----
import argparse
import subprocess


def render():
    """One LuxCore render per replica seed (luxcore/render_luxcore.py in a child process: scene.scn, the cameras
    camera_NNN.scn, render.cfg and the meshes' .npz); the RGB film and its SAMPLECOUNT read back, rows flipped
    (LuxCore's film starts at the bottom), probes as their camera's pixel mean, a spectral case's image carried
    into XYZ, the replicas pooled with their per-pixel counts."""
    ap = argparse.ArgumentParser(description="render this finding with LuxCore and judge it")
    ap.add_argument("--python", default=sys.executable, help="a python with pyluxcore (default: this one)")
    a = ap.parse_args()
    d = HERE / "luxcore"
    means, counts = [], []
    for seeds in CONFIG["replica_seeds"]:
        p = subprocess.run([a.python, str(d / "render_luxcore.py"), str(d)] + [str(s) for s in seeds],
                           capture_output=True, text=True)
        if p.returncode != 0 or not (d / "out.npz").is_file():
            sys.exit(f"LuxCore failed (exit {p.returncode}): {(p.stderr or p.stdout).strip()[-2000:]}")
        r = np.load(d / "out.npz")
        rgb, n = np.asarray(r["rgb"], np.float64)[:, ::-1], np.asarray(r["n"], np.float64)[:, ::-1]
        (d / "out.npz").unlink()
        (d / "luxcore.log").unlink(missing_ok=True)   # kept only where a render fails
        if CONFIG.get("probes"):
            rgb, n = rgb.mean(axis=(1, 2))[None], n.sum(axis=(1, 2))[None]
        else:
            rgb, n = rgb[0], n[0]
        if CONFIG.get("rgb_to_xyz"):
            rgb = rgb @ np.asarray(CONFIG["rgb_to_xyz"], np.float64).T
        means.append(rgb)
        counts.append(np.repeat(n[..., None], 3, -1))
    return pooled(means, counts)


if __name__ == "__main__":
    sys.exit(main(render))
