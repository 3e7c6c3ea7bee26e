#!/usr/bin/env python3
r"""standin — a small command-line path tracer of fredholm JSON scenes, the stand-in for an outside renderer.

fredholm's `cmd:` adapter runs renderers by their command line (fredholm/adapters/cmd.py, docs/cmd.md); its
tests run this one, so that `make test` needs no outside renderer. It needs numpy and OpenEXR only and does not
import fredholm, so that it also runs on its own:

    python standin.py SCENE.json --out IMAGE.exr --spp N --seed S [--no-variance] [--fail MODE]

What it renders: a perspective or orthographic camera (a pixel is the mean over its square footprint, the
sample position uniform in it: docs/scenes.md), spheres (outward or inward, one- or two-sided uniform emission),
Lambertian materials with an RGB albedo, a constant environment, and the integrator's `max_depth` (scattering
events; −1 unbounded). Anything else in the scene (another shape, BSDF or light, probes, a spectral film,
motion) ends the program with exit code 2 and one line on stderr naming it.

The estimator: paths of BSDF samples (cosine-weighted directions, weight = the albedo), the emission found at
every vertex. Next-event estimation is not done (the scene's `nee` only changes the variance). Roulette is its
own, unbiased: from the RR_START-th scattering event a path survives with q = min(1, max β) and β is divided
by q; the scene's `rr` and `rr_start` are not read (pbrt-v4 has its own roulette too).

Output: an EXR with channels R G B (float32 pixel means), var.R var.G var.B (the unbiased per-sample variance
s² of each pixel, float32; left out with --no-variance) and the header attributes `spp` and `render_seconds`.

Switches for the tests (each is a way an outside renderer goes wrong):

- environment variable ``STANDIN_SCALE`` (default 1): every sample is multiplied by it — a planted bias;
- ``--fail crash`` raises an exception (exit code 1, a traceback on stderr), ``--fail abort`` dies of SIGABRT,
  ``--fail hang`` starts a child process and both sleep for an hour (the child's pid is written to the file
  ``STANDIN_PIDFILE`` names, if set), ``--fail no-image`` exits 0 without writing the image, ``--fail
  wrong-size`` writes an image of half the scene's width.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import time

import numpy as np

RR_START = 8            # scattering events before roulette starts
BATCH = 1 << 18         # rays traced at once
EPS = 1e-9              # a ray's smallest distance, relative to the scene's size


class Unsupported(Exception):
    pass


def _need(ok: bool, what: str) -> None:
    if not ok:
        raise Unsupported(what)


def _unit(v):
    v = np.asarray(v, np.float64)
    return v / np.linalg.norm(v, axis=-1, keepdims=True)


def _rgb(v, what: str) -> np.ndarray:
    _need(isinstance(v, list) and len(v) == 3 and all(isinstance(x, (int, float)) for x in v),
          f"{what}: only RGB triples (no spectra)")
    return np.asarray(v, np.float64)


def load(path: str) -> dict:
    """The scene's camera, spheres, albedos, emission and environment, refusing what is not rendered here."""
    d = json.load(open(path))
    film = d.get("film", {})
    _need(film.get("mode", "rgb") == "rgb" and not film.get("bins"), f"film {film}: only an RGB film")
    s = d["sensor"]
    _need(s.get("type") in ("perspective", "orthographic"), f"sensor type {s.get('type')!r}: cameras only")
    _need(not s.get("shutter") or s["shutter"][1] <= s["shutter"][0], "sensor.shutter: no motion blur")
    mats = {}
    for name, m in d.get("materials", {}).items():
        _need(m.get("type") == "lambert" and set(m) <= {"type", "albedo"}, f"materials.{name}: lambert only")
        mats[name] = _rgb(m["albedo"], f"materials.{name}.albedo")
    spheres = []
    for i, sh in enumerate(d.get("shapes", [])):
        _need(sh.get("type") == "sphere", f"shapes[{i}]: {sh.get('type')!r}: spheres only")
        _need(set(sh) <= {"type", "center", "radius", "orientation", "material", "emission"},
              f"shapes[{i}]: {sorted(set(sh) - {'type', 'center', 'radius', 'orientation', 'material', 'emission'})}")
        em = sh.get("emission")
        if em is not None:
            _need(set(em) <= {"radiance", "two_sided"}, f"shapes[{i}].emission: uniform emission only")
        spheres.append({"center": np.asarray(sh.get("center", [0, 0, 0]), np.float64),
                        "radius": float(sh["radius"]), "inward": sh.get("orientation", "outward") == "inward",
                        "albedo": mats[sh["material"]],
                        "emission": None if em is None else _rgb(em["radiance"], f"shapes[{i}].emission.radiance"),
                        "two_sided": bool(em and em.get("two_sided", False))})
    env = np.zeros(3)
    for i, light in enumerate(d.get("lights", [])):
        _need(light.get("type") == "environment", f"lights[{i}]: {light.get('type')!r}: a constant environment only")
        env = env + _rgb(light["radiance"], f"lights[{i}].radiance")
    size = max([1.0] + [float(np.abs(sp["center"]).max() + sp["radius"]) for sp in spheres])
    return {"sensor": s, "spheres": spheres, "env": env, "max_depth": int(d.get("integrator", {}).get("max_depth", -1)),
            "size": size}


def camera_rays(s: dict, px: np.ndarray, py: np.ndarray, u: np.ndarray):
    """Rays through pixels (px, py) at positions u ∈ [0, 1)² in them: image +x is forward × up, rows from the top."""
    w, h = int(s["width"]), int(s["height"])
    pos = np.asarray(s["position"], np.float64)
    fwd = _unit(np.asarray(s["look_at"], np.float64) - pos)
    right = _unit(np.cross(fwd, s.get("up", [0, 1, 0])))
    up = np.cross(right, fwd)
    if s["type"] == "perspective":
        hy = np.tan(np.radians(float(s.get("fov", 90.0))) / 2)
        hx = hy * w / h
    else:
        hx = float(s.get("view_width", 2.0)) / 2
        hy = hx * h / w
    x = (2 * (px + u[:, 0]) / w - 1) * hx
    y = (1 - 2 * (py + u[:, 1]) / h) * hy
    if s["type"] == "perspective":
        return np.broadcast_to(pos, (len(x), 3)).copy(), _unit(fwd + x[:, None] * right + y[:, None] * up)
    return pos + x[:, None] * right + y[:, None] * up, np.broadcast_to(fwd, (len(x), 3)).copy()


def intersect(spheres, o, d, skip, tmin):
    """Nearest sphere hit (t, index; t = inf, −1 for none). A ray leaving sphere `skip` drops its root at t = 0:
    its other root is −2 (o − c)·d."""
    best = np.full(len(o), np.inf)
    idx = np.full(len(o), -1)
    for k, sp in enumerate(spheres):
        f = o - sp["center"]
        b = np.einsum("ij,ij->i", f, d)
        c = np.einsum("ij,ij->i", f, f) - sp["radius"] ** 2
        disc = b * b - c
        ok = disc >= 0
        r = np.sqrt(np.where(ok, disc, 0.0))
        t0, t1 = -b - r, -b + r
        t = np.where(t0 > tmin, t0, np.where(t1 > tmin, t1, np.inf))
        own = skip == k
        t = np.where(own, np.where(-2 * b > tmin, -2 * b, np.inf), t)
        t = np.where(ok | own, t, np.inf)
        closer = t < best
        best, idx = np.where(closer, t, best), np.where(closer, k, idx)
    return best, idx


def cosine_sample(n, rng):
    """Cosine-weighted directions about the unit normals n (Malley: a uniform disk point lifted)."""
    u1, u2 = rng.random(len(n)), rng.random(len(n))
    r, phi = np.sqrt(u1), 2 * np.pi * u2
    a = np.where(np.abs(n[:, 0:1]) > 0.9, [[0.0, 1.0, 0.0]], [[1.0, 0.0, 0.0]])
    t1 = _unit(np.cross(a, n))
    t2 = np.cross(n, t1)
    return _unit(t1 * (r * np.cos(phi))[:, None] + t2 * (r * np.sin(phi))[:, None] +
                 n * np.sqrt(np.maximum(0.0, 1 - u1))[:, None])


def radiance(sc: dict, o, d, rng) -> np.ndarray:
    """One sample of the radiance along each ray (the module's estimator)."""
    n_rays = len(o)
    L = np.zeros((n_rays, 3))
    beta = np.ones((n_rays, 3))
    alive = np.arange(n_rays)
    skip = np.full(n_rays, -1)
    tmin = EPS * sc["size"]
    events = 0
    spheres = sc["spheres"]
    while len(alive):
        t, k = intersect(spheres, o, d, skip, tmin)
        miss = k < 0
        L[alive[miss]] += beta[miss] * sc["env"]
        hit = ~miss
        alive, o, d, t, k, beta = alive[hit], o[hit], d[hit], t[hit], k[hit], beta[hit]
        p = o + t[:, None] * d
        n = np.zeros_like(p)
        for j, sp in enumerate(spheres):
            m = k == j
            if not m.any():
                continue
            n[m] = (p[m] - sp["center"]) / sp["radius"]
            front = np.einsum("ij,ij->i", n[m], -d[m]) > 0
            if sp["inward"]:
                front = ~front
            if sp["emission"] is not None:
                lit = front | sp["two_sided"]
                idx = np.flatnonzero(m)[lit]
                L[alive[idx]] += beta[idx] * sp["emission"]
        if events == sc["max_depth"]:
            break
        events += 1
        facing = np.where((np.einsum("ij,ij->i", n, d) < 0)[:, None], n, -n)
        alb = np.stack([spheres[j]["albedo"] for j in range(len(spheres))])[k]
        beta = beta * alb
        o, d, skip = p, cosine_sample(facing, rng), k
        if events >= RR_START and sc["max_depth"] < 0:
            q = np.minimum(1.0, beta.max(1))
            live = rng.random(len(q)) < q
            beta = beta[live] / q[live, None]
            alive, o, d, skip = alive[live], o[live], d[live], skip[live]
        keep = beta.max(1) > 0
        alive, o, d, skip, beta = alive[keep], o[keep], d[keep], skip[keep], beta[keep]
    return L


def render(sc: dict, spp: int, seed: int, width: int | None = None):
    """Per-pixel means and unbiased per-sample variances (float64), (h, w, 3) each."""
    s = sc["sensor"]
    w, h = width or int(s["width"]), int(s["height"])
    s = dict(s, width=w)
    rng = np.random.default_rng(seed)
    npix = w * h
    s1, s2 = np.zeros((npix, 3)), np.zeros((npix, 3))
    per = max(1, BATCH // npix)
    scale = float(os.environ.get("STANDIN_SCALE", "1"))
    done = 0
    while done < spp:
        k = min(per, spp - done)
        pix = np.repeat(np.arange(npix), k)
        o, d = camera_rays(s, pix % w, pix // w, rng.random((len(pix), 2)))
        x = scale * radiance(sc, o, d, rng)
        np.add.at(s1, pix, x)
        np.add.at(s2, pix, x * x)
        done += k
    mean = s1 / spp
    var = np.maximum(s2 - s1 * mean, 0.0) / max(spp - 1, 1)
    return mean.reshape(h, w, 3), var.reshape(h, w, 3)


def write_exr(path: str, mean, var, spp: int, seconds: float) -> None:
    import OpenEXR

    ch = {c: np.ascontiguousarray(mean[..., i], np.float32) for i, c in enumerate("RGB")}
    if var is not None:
        ch.update({f"var.{c}": np.ascontiguousarray(var[..., i], np.float32) for i, c in enumerate("RGB")})
    header = {"compression": OpenEXR.ZIP_COMPRESSION, "type": OpenEXR.scanlineimage, "spp": str(int(spp)),
              "render_seconds": repr(float(seconds))}
    tmp = path + ".part"
    OpenEXR.File(header, ch).write(tmp)
    os.replace(tmp, path)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="standin", description=__doc__.splitlines()[1])
    ap.add_argument("scene")
    ap.add_argument("--out", required=True)
    ap.add_argument("--spp", type=int, required=True)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--threads", type=int, default=1, help="accepted and ignored (numpy decides)")
    ap.add_argument("--no-variance", action="store_true", help="write the means only")
    ap.add_argument("--fail", choices=("crash", "abort", "hang", "no-image", "wrong-size"))
    a = ap.parse_args(argv)
    if a.spp < 1:
        print(f"standin: --spp {a.spp} is not a sample count", file=sys.stderr)
        return 2
    if a.fail == "crash":
        print("standin: loading the scene", file=sys.stderr)
        raise RuntimeError("standin: planted crash")
    if a.fail == "abort":
        print("standin: about to abort", file=sys.stderr, flush=True)
        os.abort()
    if a.fail == "hang":
        child = subprocess.Popen([sys.executable, "-c", "import time; time.sleep(3600)"])
        if os.environ.get("STANDIN_PIDFILE"):
            with open(os.environ["STANDIN_PIDFILE"], "w") as f:
                f.write(f"{os.getpid()} {child.pid}\n")
        print("standin: hanging", file=sys.stderr, flush=True)
        time.sleep(3600)
    try:
        sc = load(a.scene)
    except Unsupported as exc:
        print(f"standin: unsupported scene: {exc}", file=sys.stderr)
        return 2
    t0 = time.perf_counter()
    mean, var = render(sc, a.spp, a.seed, int(sc["sensor"]["width"]) // 2 if a.fail == "wrong-size" else None)
    seconds = time.perf_counter() - t0
    if a.fail == "no-image":
        print("standin: rendered, writing nothing", file=sys.stderr)
        return 0
    write_exr(a.out, mean, None if a.no_variance else var, a.spp, seconds)
    return 0


if __name__ == "__main__":
    sys.exit(main())
