"""The quick validation gate run by `fredholm check` (and `make check`).

Until the full catalogue of analytic cases lands, the gate renders the interior sphere (analytic_cases/
interior_sphere.py) in the settings that exercise every path of the integrator — unbounded depth with Russian
roulette, truncated depth, NEE with MIS, fp32 and fp64, and a triangle-mesh enclosure, whose closed form is the
same — and tests each whole-image mean against the closed form L_e(1 − ρ^{k+1})/(1 − ρ). One family-wise
false-alarm budget α (1e-3 by default) is split over all tests of the run (Šidák). Any NaN or Inf fails. The
report (JSON and Markdown) states each z, p, level and the smallest relative bias the test could detect.
"""

from __future__ import annotations

import json
import time
from pathlib import Path

import numpy as np

from analytic_cases import interior_sphere
from reference_renderer.errors import InputError

from .stats import ROUNDING, ZTest, sidak_level

CONFIGS = [
    # (label, case parameters, precision, spp)
    ("rho0.5_rr", dict(rho=0.5), "f32", 64),
    ("rho0.7_depth3", dict(rho=0.7, max_depth=3, rr="off"), "f32", 64),
    ("rho0.9_nee", dict(rho=0.9, nee=True), "f32", 64),
    ("rho0.7_nee_depth2", dict(rho=0.7, nee=True, max_depth=2), "f64", 64),
    ("rho0.5_f64", dict(rho=0.5), "f64", 64),
    ("mesh_rho0.5_nee", dict(rho=0.5, nee=True), "mesh", 32),
]


def mesh_enclosure(rho: float, nee: bool, width=32, height=32):
    """An inward-facing icosphere (1280 triangles): any closed, uniformly emitting Lambertian enclosure has
    L = L_e/(1 − ρ) at every point (the argument of interior_sphere holds for any shape)."""
    import trimesh

    from reference_renderer.scene import Camera, Emission, Integrator, Material, Mesh, Scene

    ico = trimesh.creation.icosphere(subdivisions=3)
    return Scene(name="mesh_enclosure",
                 sensor=Camera(position=(0.1, -0.05, 0.2), look_at=(0.5, 0.3, -1), width=width, height=height),
                 materials={"wall": Material("lambert", albedo=rho)},
                 shapes=[Mesh(vertices=np.asarray(ico.vertices), faces=np.asarray(ico.faces), flip_normals=True,
                              material="wall", emission=Emission(radiance=1.0))],
                 integrator=Integrator(nee=nee)).validate()


def run(seed: int = 1, alpha: float = 1e-3, device=None, mutant: str | None = None) -> dict:
    from reference_renderer.render import render

    level = sidak_level(alpha, len(CONFIGS))
    tests, rows = [], []
    t0 = time.perf_counter()
    for i, (label, p, prec, spp) in enumerate(CONFIGS):
        if prec == "mesh":
            scene, prec = mesh_enclosure(p["rho"], p["nee"]), "f32"
        else:
            scene = interior_sphere.scene(width=32, height=32, **p)
        r = render(scene, spp, seed=seed + 7919 * i, precision=prec, device=device, mutant=mutant)
        m, se = r.moments.image_mean()
        exp = interior_sphere.expected_value(p["rho"], 1.0, p.get("max_depth", -1))
        # the scene is grey: the three channels carry the same samples, so one channel is one test
        t = ZTest(label, float(m[1]), exp, float(se[1]), level, r.moments.nan_count, r.moments.inf_count,
                  ROUNDING[prec])
        tests.append(t)
        rows.append({**t.as_dict(), "precision": prec, "spp": spp, "build_options": r.build.options,
                     "build_seconds": r.build.seconds, "render_seconds": r.render_seconds,
                     "samples_per_second": r.samples_per_second})
    return {"alpha": alpha, "tests": rows, "passed": all(t.passed for t in tests), "device": r.device,
            "seconds": time.perf_counter() - t0}


def markdown(rep: dict) -> str:
    lines = ["# fredholm check", "",
             f"Family-wise false-alarm budget α = {rep['alpha']:g}, split over {len(rep['tests'])} tests (Šidák). "
             f"Device: {rep['device']['platform']} / {rep['device']['device']}.", "",
             "| test | precision | spp | estimate | expected | z | p | detectable bias (90 %) | NaN | Inf | verdict |",
             "|---|---|---|---|---|---|---|---|---|---|---|"]
    for t in rep["tests"]:
        lines.append(f"| {t['name']} | {t['precision']} | {t['spp']} | {t['estimate']:.6g} | {t['expected']:.6g} | "
                     f"{t['z']:+.2f} | {t['p']:.3g} | {100 * t['detectable_relative_bias']:.2f} % | "
                     f"{t['nan_count']} | {t['inf_count']} | {'pass' if t['passed'] else '**FAIL**'} |")
    lines += ["", f"Verdict: **{'PASS' if rep['passed'] else 'FAIL'}** in {rep['seconds']:.1f} s.", ""]
    return "\n".join(lines)


def main(args) -> int:
    if not 0 < args.alpha < 1:
        raise InputError("--alpha", f"{args.alpha} is outside (0, 1)", "give a false-alarm budget such as 1e-3")
    out = Path(args.out)
    if out.exists() and not out.is_dir():
        raise InputError("--out", f"{out} is a file", "give a directory")
    rep = run(args.seed, args.alpha, args.device)
    out.mkdir(parents=True, exist_ok=True)
    (out / "check.json").write_text(json.dumps(rep, indent=2))
    md = markdown(rep)
    (out / "check.md").write_text(md)
    print(md)
    print(f"report: {out / 'check.md'}, {out / 'check.json'}")
    return 0 if rep["passed"] else 1
