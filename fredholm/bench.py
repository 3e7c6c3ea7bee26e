"""`fredholm bench`: throughput of the reference tracer, as medians of several runs measured side by side.

Rows: the interior sphere (64×64, NEE off, Russian roulette) at ρ = 0.5, 0.9, 0.99 in fp32 and fp64; a
20,480-triangle inward icosphere enclosure (the BVH path); and the yardstick, a single-purpose kernel for the
ρ = 0.5 sphere (reference_renderer/kernels/bench/plain_sphere.cl), run alternately with the general tracer so
that both see the same machine load, and beside them the same single-purpose tracer run in lockstep by each
work-group so that PoCL vectorises it across paths (kernels/bench/lockstep_sphere.cl): what SIMD across paths is
worth on this CPU. Figures: Msamples/s and path vertices/s (render time only; the build time is reported apart).

`--against SPEC` runs the reference tracer and another renderer side by side on the standard cases with NEE on,
and beside them, where one exists, a bound: the same estimator (NEE with the power heuristic, throughput
roulette) in a single-purpose kernel vectorised across paths (kernels/bench/lockstep_interior.cl,
lockstep_furnace.cl), i.e. the most this CPU gives for that estimator with nothing general left in the kernel.
"""

from __future__ import annotations

import json
import statistics
import time

import numpy as np

from analytic_cases import interior_sphere
from reference_renderer import program
from reference_renderer.errors import InputError
from reference_renderer.features import LOCKSTEP_GROUP
from reference_renderer.files import write_atomic

from . import progress

PLAIN = program.KERNELS / "bench" / "plain_sphere.cl"
HEADER = program.KERNELS / "real.cl"


def bench_kernel(dev, name: str):
    """A single-purpose kernel of kernels/bench/, compiled with the tracer's fp32 helpers (real.cl, warp.cl) and
    the bench kernels' common.cl (one build and cache with the tracer's, program.py)."""
    import pyopencl as cl

    parts = (HEADER, HEADER.parent / "warp.cl", PLAIN.parent / "common.cl", PLAIN.parent / f"{name}.cl")
    src = program.assemble([program.piece(p) for p in parts])
    prg, _ = program.build(dev, src, ["-cl-single-precision-constant"])
    return cl.Kernel(prg, name)


def plain_kernel(dev):
    """The yardstick kernel (plain_sphere.cl)."""
    return bench_kernel(dev, "plain_sphere")


def lockstep_kernel(dev, name: str = "lockstep_sphere"):
    """A single-purpose kernel of kernels/bench/ traced in lockstep by a work-group, vectorised: by default the
    yardstick's scene (lockstep_sphere.cl); lockstep_interior and lockstep_furnace are the NEE bounds below."""
    return bench_kernel(dev, name)




def run_plain(dev, kern, spp: int, seed: int, W=64, H=64, rho=0.5, group: int | None = None) -> tuple[float, float]:
    """Samples per second and the image mean of a yardstick; ``group``: the work-group size it must run with
    (LOCKSTEP_GROUP for the lockstep kernel; the global size is padded to a multiple of it)."""
    import pyopencl as cl

    bufs = [cl.Buffer(dev.context, cl.mem_flags.WRITE_ONLY, W * H * 4) for _ in range(3)]
    shape = ((-(-W * H // group) * group,), (group,)) if group else ((W * H,), None)
    t0 = time.perf_counter()
    kern(dev.queue, *shape, np.int32(W), np.int32(H), np.uint32(spp), np.uint32(seed), np.float32(rho),
         np.float32(1.0), *bufs)
    dev.queue.finish()
    dt = time.perf_counter() - t0
    s = np.empty(W * H, np.float32)
    cl.enqueue_copy(dev.queue, s, bufs[0])
    return W * H * spp / dt, float(s.mean() / spp)


def bound_args(case: str, params: dict) -> tuple[str, tuple, int] | None:
    """The single-purpose lockstep kernel that runs ``case`` with the general tracer's estimator (NEE with the
    power heuristic, throughput roulette from the first bounce, no depth limit): its name, its arguments after
    spp and seed (the image size, then the scene's numbers) and its number of pixels; None where no such kernel
    covers the case or its parameters."""
    import analytic_cases

    p = analytic_cases.get(case).params(**params)
    if not p.get("nee") or p.get("max_depth") != -1 or not all(np.ndim(v) == 0 for v in p.values()):
        return None
    f = np.float32
    if case == "interior_sphere" and p["rr"] == "throughput" and p["rr_start"] == 1 and p["radius"] == 1.0:
        return ("lockstep_interior", (np.int32(p["width"]), np.int32(p["height"]), f(p["rho"]), f(p["Le"])),
                p["width"] * p["height"])
    if case == "convex_furnace":
        return ("lockstep_furnace", (np.int32(p["width"]), f(p["rho"]), f(p["L_env"]), f(p["radius"]), f(p["view"])),
                p["width"] ** 2)
    return None


def run_bound(dev, kern, case: str, params: dict, spp: int, seed: int):
    """Samples per second, per-pixel mean and per-sample variance of a bound kernel (bound_args) on ``case``."""
    import pyopencl as cl

    _, args, npix = bound_args(case, params)
    bufs = [cl.Buffer(dev.context, cl.mem_flags.WRITE_ONLY, npix * 4) for _ in range(2)]
    G = LOCKSTEP_GROUP
    t0 = time.perf_counter()
    kern(dev.queue, (-(-npix // G) * G,), (G,), np.uint32(spp), np.uint32(seed), *args, *bufs)
    dev.queue.finish()
    dt = time.perf_counter() - t0
    s, s2 = np.empty(npix, np.float32), np.empty(npix, np.float32)
    cl.enqueue_copy(dev.queue, s, bufs[0])
    cl.enqueue_copy(dev.queue, s2, bufs[1])
    mean = s.astype(np.float64) / spp
    return npix * spp / dt, mean, s2.astype(np.float64) / spp - mean**2


def mesh_scene(subdivisions: int = 5, rho: float = 0.5):
    import trimesh

    from reference_renderer.scene import Camera, Emission, Integrator, Material, Mesh, Scene

    ico = trimesh.creation.icosphere(subdivisions=subdivisions)
    return Scene(name=f"icosphere{len(ico.faces)}", sensor=Camera(width=64, height=64),
                 materials={"wall": Material("lambert", albedo=rho)},
                 shapes=[Mesh(vertices=np.asarray(ico.vertices), faces=np.asarray(ico.faces), flip_normals=True,
                              material="wall", emission=Emission(radiance=1.0))],
                 integrator=Integrator()).validate()


def main(args) -> int:
    from reference_renderer.device import select_device
    from reference_renderer.render import render

    if args.runs < 1:
        raise InputError("--runs", f"{args.runs} is below 1", "give --runs N with N >= 1")
    if args.spp < 1:
        raise InputError("--spp", f"{args.spp} is not positive", "give --spp N with N >= 1")
    if getattr(args, "against", None):
        out = against(args.against, args.runs, args.device)
        print_against(out)
        if args.json:
            write_atomic(args.json, json.dumps(out, indent=2))
        return 0
    dev = select_device(args.device)
    rows = []

    def med(xs):
        return statistics.median(xs)

    # 1. side by side: the yardstick and the general tracer on the rho = 0.5 sphere, alternating
    kern, lock = plain_kernel(dev), lockstep_kernel(dev)
    sphere = interior_sphere.scene(rho=0.5)
    scenes = [(f"interior_sphere rho={rho}", interior_sphere.scene(rho=rho)) for rho in (0.5, 0.9, 0.99)]
    scenes.append(("icosphere mesh (20480 triangles) rho=0.5", mesh_scene()))
    # one step per side-by-side run, then per scene and precision a build and the runs
    pb = progress.bar(args.runs + 2 * len(scenes) * (1 + args.runs), "fredholm bench", "render")
    run_plain(dev, kern, 16, 0)
    run_plain(dev, lock, 16, 0, group=LOCKSTEP_GROUP)
    render(sphere, 16, seed=0, device=dev)
    # Wall time and process CPU time (PoCL's worker threads included): on a shared machine the CPU seconds a
    # render costs move much less with the other load than its wall time, so both ratios are reported.
    plain_sps, gen_sps, gen_vps, plain_cpu, gen_cpu, lock_sps, lock_cpu = [], [], [], [], [], [], []
    n = sphere.width * sphere.height * args.spp
    for i in range(args.runs):
        c0 = time.process_time()
        plain_sps.append(run_plain(dev, kern, args.spp, i + 1)[0])
        c1 = time.process_time()
        r = render(sphere, args.spp, seed=i + 1, device=dev)
        c2 = time.process_time()
        plain_cpu.append(n / (c1 - c0))
        gen_cpu.append(n / (c2 - c1))
        gen_sps.append(r.samples_per_second)
        gen_vps.append(r.vertices / r.render_seconds)
        c3 = time.process_time()
        lock_sps.append(run_plain(dev, lock, args.spp, i + 1, group=LOCKSTEP_GROUP)[0])
        lock_cpu.append(n / (time.process_time() - c3))
        pb.update(1)
    ratio = med(gen_sps) / med(plain_sps)
    ratio_cpu = med(gen_cpu) / med(plain_cpu)
    rows.append({"scene": "plain_sphere (yardstick)", "precision": "f32", "msamples_per_s": med(plain_sps) / 1e6,
                 "mvertices_per_s": None, "build_seconds": None})
    rows.append({"scene": "lockstep_sphere (vectorised yardstick)", "precision": "f32",
                 "msamples_per_s": med(lock_sps) / 1e6, "mvertices_per_s": None, "build_seconds": None,
                 "msamples_per_cpu_s": med(lock_cpu) / 1e6})
    rows.append({"scene": "interior_sphere rho=0.5 (beside yardstick)", "precision": "f32",
                 "msamples_per_s": med(gen_sps) / 1e6, "mvertices_per_s": med(gen_vps) / 1e6,
                 "build_seconds": r.build.seconds, "ratio_to_yardstick": ratio,
                 "ratio_to_yardstick_cpu_time": ratio_cpu,
                 "ratio_to_lockstep_yardstick_cpu_time": med(gen_cpu) / med(lock_cpu),
                 "msamples_per_cpu_s": med(gen_cpu) / 1e6, "yardstick_msamples_per_cpu_s": med(plain_cpu) / 1e6})
    # 2. the sphere at three albedos, fp32 and fp64, each fp32 row beside its lockstep bound (the yardstick's
    # scene in lockstep at that albedo: the same estimator, NEE off, throughput roulette); 3. the 20k-triangle mesh
    for (name, sc), rho in zip(scenes, (0.5, 0.9, 0.99, None)):
        for prec in ("f32", "f64"):
            pb.set_description_str(f"fredholm bench {name} {prec}")
            first = render(sc, 4, seed=0, precision=prec, device=dev)  # build (or fetch) once
            pb.update(1)
            sps, vps, cpu, bound_sps, bound_cpu = [], [], [], [], []
            for i in range(args.runs):
                c0 = time.process_time()
                r = render(sc, args.spp, seed=i + 1, precision=prec, device=dev)
                cpu.append(sc.width * sc.height * args.spp / (time.process_time() - c0))
                pb.update(1)
                sps.append(r.samples_per_second)
                vps.append(r.vertices / r.render_seconds)
                if rho is not None and prec == "f32":
                    c0 = time.process_time()
                    bound_sps.append(run_plain(dev, lock, args.spp, i + 1, rho=rho, group=LOCKSTEP_GROUP)[0])
                    bound_cpu.append(n / (time.process_time() - c0))
            row = {"scene": name, "precision": prec, "msamples_per_s": med(sps) / 1e6,
                   "mvertices_per_s": med(vps) / 1e6, "build_seconds": first.build.seconds,
                   "vertices_per_sample": r.vertices / (sc.width * sc.height * args.spp),
                   "msamples_per_cpu_s": med(cpu) / 1e6}
            if bound_sps:
                row.update(bound_msamples_per_s=med(bound_sps) / 1e6, bound_msamples_per_cpu_s=med(bound_cpu) / 1e6,
                           ratio_to_bound=med(sps) / med(bound_sps), ratio_to_bound_cpu_time=med(cpu) / med(bound_cpu))
            rows.append(row)
    pb.close()
    out = {"device": dev.describe(), "runs": args.runs, "spp": args.spp, "resolution": [64, 64], "rows": rows}
    print(f"fredholm bench: median of {args.runs} runs, {args.spp} spp at 64x64, on {out['device']['device']}")
    print(f"{'scene':45s} {'prec':4s} {'Msamples/s':>11s} {'Mvertices/s':>12s} {'build s':>8s}")
    for row in rows:
        mv = f"{row['mvertices_per_s']:12.2f}" if row["mvertices_per_s"] is not None else f"{'':12s}"
        bs = f"{row['build_seconds']:8.2f}" if row["build_seconds"] is not None else f"{'':8s}"
        print(f"{row['scene']:45s} {row['precision']:4s} {row['msamples_per_s']:11.2f} {mv} {bs}")
    print(f"general tracer / yardstick (rho=0.5, fp32, side by side): {ratio:.2f} in wall time, "
          f"{ratio_cpu:.2f} in CPU time ({med(gen_cpu) / 1e6:.2f} / {med(plain_cpu) / 1e6:.2f} Msamples per CPU-s)")
    print(f"general tracer / vectorised lockstep yardstick: {med(gen_cpu) / med(lock_cpu):.2f} in CPU time "
          f"({med(lock_cpu) / 1e6:.2f} Msamples per CPU-s)")
    for row in rows:
        if "ratio_to_bound" in row:
            print(f"general tracer / lockstep bound, {row['scene']} fp32: {row['ratio_to_bound']:.2f} in wall time, "
                  f"{row['ratio_to_bound_cpu_time']:.2f} in CPU time (bound {row['bound_msamples_per_s']:.2f} Msamples/s)")
    if args.json:
        write_atomic(args.json, json.dumps(out, indent=2))
    return 0


# ---------------------------------------------------------------------------------------------------------------
# `fredholm bench --against SPEC`: the reference tracer and another renderer side by side

# (label, case, parameters, spp): the standard cases, then the stiff interior sphere. NEE is on in every row:
# Mitsuba's path tracer always samples the emitters (with the power heuristic, as ours), so with it on both run
# the same estimator and the efficiency ratio measures the implementations, not a choice of sampling technique.
AGAINST_CASES = [
    ("interior_sphere rho=0.5", "interior_sphere", {"rho": 0.5, "nee": True, "width": 64, "height": 64}, 256),
    ("interior_sphere rho=0.9", "interior_sphere", {"rho": 0.9, "nee": True, "width": 64, "height": 64}, 256),
    ("convex_furnace", "convex_furnace", {"width": 64}, 256),
    ("interior_sphere rho=0.99 (stiff)", "interior_sphere", {"rho": 0.99, "nee": True, "width": 64, "height": 64},
     64),
    ("mesh_furnace", "mesh_furnace", {}, 64),   # triangle meshes: the BVH against Mitsuba's (Embree-free LLVM) tracing
]


def against(spec: str, runs: int, device=None) -> dict:
    """Per case: median samples/s and median efficiency 1/(MSE·t) (MSE against the closed form, t the render
    seconds) of the reference tracer (fp32) and of `spec`, alternating run by run so that both see the same
    machine load, none started before Mitsuba's thread pool has settled (adapters.mitsuba.settle); two untimed
    warm-up renders each first (kernel builds, JIT compilation)."""
    import analytic_cases
    from fredholm import adapters, metrics
    from fredholm.adapters.mitsuba import settle

    other = adapters.get(spec)
    ok, why = other.available()
    if not ok:
        raise InputError("--against", f"{spec} cannot run here: {why}", "install it, or bench another renderer")
    from reference_renderer.device import select_device

    ref = adapters.ReferenceAdapter("f32", device=device)
    dev = select_device(device)
    rows = []
    kernels = {}
    pb = progress.bar(len(AGAINST_CASES) * (1 + runs), f"fredholm bench --against {other.name}", "run")
    for label, case, params, spp in AGAINST_CASES:
        pb.set_description_str(f"fredholm bench --against {other.name} {label}")
        e = analytic_cases.get(case).expected(**params)
        npix = e.shape[0] * e.shape[1]
        bound = bound_args(case, params)
        if bound and bound[0] not in kernels:
            kernels[bound[0]] = lockstep_kernel(dev, bound[0])
        for ad in (ref, other):
            for w in range(2):
                ad.render_request(adapters.Request(case, dict(params), spp=spp, seed=1000 + w))
        if bound:  # PoCL builds the work-group function at the first launch
            run_bound(dev, kernels[bound[0]], case, params, 2, 999)
        pb.update(1)
        fig = {k: {"sps": [], "eff": [], "vps": []} for k in (ref.name, other.name, "bound")}
        for i in range(runs):
            for ad in (ref, other):
                settle()  # not right after a Mitsuba render, whose thread pool still spins
                r = ad.render_request(adapters.Request(case, dict(params), spp=spp, seed=i + 1))
                fig[ad.name]["sps"].append(npix * spp / r.render_seconds)
                fig[ad.name]["eff"].append(metrics.efficiency(r.moments.mean, e, r.render_seconds))
                if "vertices_per_sample" in r.info:
                    fig[ad.name]["vps"].append(r.info["vertices_per_sample"])
            if bound:
                settle()
                sps, mean, _ = run_bound(dev, kernels[bound[0]], case, params, spp, i + 1)
                fig["bound"]["sps"].append(sps)
                fig["bound"]["eff"].append(metrics.efficiency(mean.reshape(e.shape[:2]), e[..., 0], npix * spp / sps))
            pb.update(1)
        med = {k: {q: (statistics.median(v) if v else None) for q, v in d.items()} for k, d in fig.items()}
        a, b, c = med[ref.name], med[other.name], med["bound"]
        rows.append({"case": label, "spp": spp, "resolution": [e.shape[1], e.shape[0]],
                     "reference_msamples_per_s": a["sps"] / 1e6, "other_msamples_per_s": b["sps"] / 1e6,
                     "throughput_ratio": a["sps"] / b["sps"], "reference_efficiency": a["eff"],
                     "other_efficiency": b["eff"], "efficiency_ratio": a["eff"] / b["eff"],
                     "reference_vertices_per_sample": a["vps"],
                     "bound_kernel": bound[0] if bound else None,
                     "bound_msamples_per_s": c["sps"] / 1e6 if bound else None,
                     "bound_throughput_ratio": c["sps"] / b["sps"] if bound else None,
                     "bound_efficiency_ratio": c["eff"] / b["eff"] if bound else None,
                     "reference_to_bound": a["sps"] / c["sps"] if bound else None})
    pb.close()
    return {"against": other.name, "runs": runs, "rows": rows, "device": ref.device}


def print_against(out: dict) -> None:
    print(f"fredholm bench --against {out['against']}: medians of {out['runs']} alternating runs "
          f"(reference = fredholm fp32)")
    print(f"{'case':34s} {'spp':>5s} {'ref Ms/s':>9s} {'other Ms/s':>10s} {'ratio':>6s} "
          f"{'ref eff':>10s} {'other eff':>10s} {'ratio':>6s}")
    for r in out["rows"]:
        print(f"{r['case']:34s} {r['spp']:5d} {r['reference_msamples_per_s']:9.2f} {r['other_msamples_per_s']:10.2f} "
              f"{r['throughput_ratio']:6.2f} {r['reference_efficiency']:10.4g} {r['other_efficiency']:10.4g} "
              f"{r['efficiency_ratio']:6.2f}")
    print("bound: the same estimator in a single-purpose kernel vectorised across paths (kernels/bench/lockstep_*)")
    print(f"{'case':34s} {'kernel':18s} {'Ms/s':>7s} {'/other':>7s} {'eff/other':>9s} {'ref/bound':>9s}")
    for r in out["rows"]:
        if r["bound_kernel"]:
            print(f"{r['case']:34s} {r['bound_kernel']:18s} {r['bound_msamples_per_s']:7.2f} "
                  f"{r['bound_throughput_ratio']:7.2f} {r['bound_efficiency_ratio']:9.2f} {r['reference_to_bound']:9.2f}")
