r"""`fredholm repro ROW --renderer SPEC --out DIR`: a finding that anyone can rerun without fredholm.

A finding is a (row, renderer) of a comparison whose verdict is not "no bias detected": biased, heavy-tailed or
non-finite (`FINDINGS`, `is_finding`). DIR holds what a renderer's maintainer needs to accept a bug report:

- the row's scene in the renderer's own form (`GENERATORS`, one per renderer kind): a Mitsuba 3 Python module
  with the dict scene (``scene.py``), the Blender job with its script for ``blender -b --python``
  (``blender/``), LuxCore's ``.scn``/``.cfg`` with a pyluxcore script (``luxcore/``), or the ``cmd:`` command
  with its scene files (``cmd/``);
- ``check.py``: renders with the renderer's own API or command line at the row's samples and seeds, computes
  the mean over the judged pixels (probes) and its standard error the way the row did (the renderer's own
  per-pixel variances, or R replicas' spread), and prints the bias ± s.e. and z against the expected value,
  which it holds as numbers (``expected.npy`` beside it where the image is larger than MAX_INLINE values); it
  imports numpy, the renderer and the standard library only (OpenEXR where the renderer writes EXR), never
  fredholm: its statistics are fredholm/repro_check/common.py, written out into it;
- ``README.md``: the verdict, the expected value and its derivation (the case's closed form, in the words of
  its docstring, and the numbers), the settings, the measured value with its standard error and z, and how to
  rerun.

The measurement is a run's record in report.json (`Run.as_dict`): either one just rendered through the one
runner (`render_row`, compare's `run_one`), or, with ``--from-report``, the committed one, without rendering.
``fredholm repro --from-report REPORT.json --all --out DIR`` writes DIR/<renderer>/<row>/ for every finding of
the report (`finding_path`), which the report's HTML matrix links each finding's cell to.
"""

from __future__ import annotations

import json
import math
import pprint
import shutil
from pathlib import Path

import numpy as np

from reference_renderer.errors import InputError

from .runs import FINDINGS, finding_path, slug  # noqa: F401  (finding_path: this module's interface too)

DERIVATION_LINES = 24
MAX_INLINE = 96            # expected values written into check.py (else expected.npy)
CHECK_DIR = Path(__file__).with_name("repro_check")
STALE = {("form_factors", "mitsuba"): (
    "the committed report's Mitsuba rows of form_factors are stale: its irradiance probe was judged with a "
    "variance π² too small (the irradiancemeter weights each ray by W = π, which the moment AOVs leave out; the "
    "adapter has multiplied the variance by W² since), so the report's z overstates the evidence. check.py "
    "uses the variance with W²: rerun it before citing this row (reports/findings/RERUNS.md has a rerun).")}


def is_finding(run: dict) -> bool:
    """Is a report.json run record a finding: an ok run whose verdict is biased, heavy-tailed or non-finite?"""
    return run.get("status") == "ok" and run.get("verdict") in FINDINGS


# -- the configuration check.py holds -------------------------------------------------------------------------------

def _derivation(case: str) -> list[str]:
    """The closed form in the case's own words: its docstring's title and the paragraph that starts "Closed
    form" (else the second), with the indented equations that follow it, at most DERIVATION_LINES lines."""
    import analytic_cases

    doc = analytic_cases.get(case).doc or ""
    paras = [p.rstrip() for p in doc.strip().split("\n\n")]
    start = next((i for i, p in enumerate(paras) if p.lstrip().startswith("Closed form")), 1 if len(paras) > 1 else 0)
    out = [paras[0], paras[start]]
    for p in paras[start + 1:]:
        if not p.startswith(" "):
            break
        out.append(p)
    lines = "\n\n".join(out).splitlines()
    return lines[:DERIVATION_LINES] + (["…"] if len(lines) > DERIVATION_LINES else [])


def config_of(run: dict, expected: np.ndarray) -> dict:
    """What check.py needs besides the render: the row, the judged channels, the expected image, the tile rule,
    the rounding floor and the report's figures."""
    import analytic_cases

    from .gate.judging import MIN_TILE_SAMPLES, judged_channels
    from .stats import ROUNDING

    case = analytic_cases.get(run["case"])
    g = run["gate"] or {}
    chans = list(judged_channels(run["case"], run["parameters"]))
    names = ("X", "Y", "Z") if case.spectral else ("R", "G", "B")
    e = np.asarray(expected, np.float64)
    return {"label": run["row"], "case": run["case"], "parameters": run["parameters"], "renderer": run["renderer"],
            "spp": int(g.get("spp") or run["spp"]), "channels": chans, "channel_names": [names[c] for c in chans],
            "expected": e.tolist() if e.size <= MAX_INLINE else "expected.npy",
            "expected_mean": [float(e[..., c].mean()) for c in chans],
            "per_pixel": bool(case.per_pixel and run.get("has_variance", True)),
            "rounding": ROUNDING[g.get("precision") or "f32"], "min_tile_samples": MIN_TILE_SAMPLES,
            "report": {k: g.get(k) if k in g else run.get(k) for k in (
                "rel_bias", "stderr", "z", "p_value", "level", "measured_mean", "expected_mean", "pixel_tests",
                "pixel_failures", "worst_pixel_z", "min_detectable_bias")} | {
                "rel_bias": run["rel_bias"], "stderr": run["stderr"], "verdict_text": run.get("verdict_text", "")}}


def _check_script(config: dict, kind: str, header: str) -> str:
    """check.py: the header, the configuration as numbers, the statistics and the renderer's render."""
    body = (CHECK_DIR / "common.py").read_text() + "\n\n" + (CHECK_DIR / f"{kind}.py").read_text()
    cfg = pprint.pformat(_plain(config), width=110, sort_dicts=False, compact=True)
    return (f'"""{header}"""\n\n' + body.replace("import numpy as np\n", "import numpy as np\n\nCONFIG = "
                                                  + cfg + "\n", 1))


# -- the renderers' forms ----------------------------------------------------------------------------------------

def _seed(run: dict) -> int:
    return int(run["points"][-1]["seed"])


def _replicas(run: dict) -> tuple[int, int, list[int]]:
    """(R, samples per replica, the replicas' seeds) of a replicated run (info.replicas, else recomputed)."""
    rep = (run.get("info") or {}).get("replicas")
    if not rep:
        raise InputError("ROW", f"{run['renderer']} on {run['row']}: the record has no replicas (info.replicas)",
                         "give the record of a run with replicas (Cycles and LuxCore render 16 by default)")
    return int(rep["R"]), int(rep["spp_per_replica"]), [int(s) for s in rep["seeds"]]


def _mitsuba(run: dict, arg: str | None, out: Path) -> dict:
    import analytic_cases

    from .adapters.mitsuba_scene import desc_format, sensor_scenes, translate
    from .gate.checks import check_seed

    variant = arg or "llvm_ad_rgb"
    spp = int(run["gate"]["spp"])
    scene = analytic_cases.get(run["case"]).scene(**run["parameters"])
    desc = translate(scene, spp, mesh_dir=out / "meshes", variant=variant)
    parts = sensor_scenes(desc)
    seeds = [check_seed(_seed(run), "mitsuba_sensor", j) for j in range(sum(len(ids) for _, ids in parts))]
    text = f'''"""The scene of row {run["row"]} (case {run["case"]}) for Mitsuba 3, variant {variant}: Mitsuba's scene
dictionaries, one per scene its sensors render in (a camera, or the radiance probes in one scene and each
irradiance probe in a scene of its own: an irradiancemeter is a null-BSDF disk of 1e-6 of the scene's size), with
the ids of their sensors in pixel order. `to_mitsuba` turns the {{"matrix": ...}} transforms into Mitsuba's and
names the meshes' PLY files relative to this folder. `python scene.py` renders each sensor at 64 samples.
The integrator is `moment` around `path`: its AOVs give each pixel's per-sample variance (check.py).
"""

import math
from pathlib import Path

HERE = Path(__file__).resolve().parent
VARIANT = {variant!r}
FORMAT = {desc_format(desc)!r}   # the film's pixel format: xyz (judged on X, Y, Z) or rgb
SCENES = {pprint.pformat(_plain([[p, ids] for p, ids in parts]), width=110, sort_dicts=False)}


def to_mitsuba(mi, desc):
    """The dictionary of mi.load_dict (a variant set)."""
    def conv(key, v):
        if isinstance(v, dict):
            if "matrix" in v and len(v) == 1:
                return mi.ScalarTransform4f(v["matrix"])
            if "matrix3" in v and len(v) == 1:
                return mi.ScalarTransform3f(v["matrix3"])
            if v.get("type") == "srgb_of":   # a spectrum in an RGB variant: Mitsuba's own reduction, as its XML parser
                refl = v["role"] == "reflectance"
                rgb = mi.spectrum_list_to_srgb([float(x) for x in v["wavelengths"]], [float(x) for x in v["values"]],
                                               refl, refl)
                return {{"type": "rgb", "value": [float(x) for x in rgb]}}
            return {{k: conv(k, x) for k, x in v.items()}}
        if key == "filename":
            return str(HERE / v)
        return v

    return {{k: conv(k, v) for k, v in desc.items()}}


if __name__ == "__main__":
    import mitsuba as mi
    import numpy as np

    mi.set_variant(VARIANT)
    for part, ids in SCENES:
        s = mi.load_dict(to_mitsuba(mi, part))
        index = {{x.id(): i for i, x in enumerate(s.sensors())}}
        for sid in ids:
            img = np.asarray(mi.render(s, spp=64, sensor=index[sid]))
            print(sid, img.reshape(-1, img.shape[-1])[:, :3].mean(0))
'''
    return {"files": {"scene.py": text}, "kind": "mitsuba",
            "config": {"spp_per_render": spp, "seeds": seeds},
            "settings": {"variant": variant, "integrator": desc["integrator"], "sampler": "independent",
                         "samples per pixel": spp, "seeds (one per sensor)": seeds,
                         "version judged": (run.get("info") or {}).get("mitsuba_version")},
            "needs": "numpy and Mitsuba 3 (`pip install mitsuba`; the report used "
                     f"{(run.get('info') or {}).get('mitsuba_version') or 'its version in report.json'})",
            "run": "python check.py"}


def _cycles(run: dict, arg: str | None, out: Path) -> dict:
    from .adapters import cycles as cy
    from .adapters.model import judged_in_xyz
    from .adapters.colour_reduction import srgb_to_xyz

    ad = cy.CyclesAdapter(arg)
    R, k, seeds = _replicas(run)
    ex = ad.export(run["case"], run["parameters"])
    job = cy.translate_export(ex, ad.options)
    job["render"]["threads_mode"] = "AUTO"   # the thread count does not change Cycles' estimate
    job["render"].pop("threads", None)
    folder = out / "blender"
    folder.mkdir(parents=True, exist_ok=True)
    path = cy.write_job(job, ex, folder, k, seeds)
    j = json.loads(path.read_text())
    j.pop("outputs", None)   # check.py names them at run time
    path.write_text(json.dumps(j, indent=1) + "\n")
    shutil.copyfile(cy.JOB_SCRIPT, folder / "cycles_job.py")
    probes = bool(job.get("probe_cameras"))
    cfg = {"replicas": R, "spp_per_replica": k, "seeds": seeds,
           "samples_per_value": k * cy.PROBE_PIXELS ** 2 if probes else k}
    if judged_in_xyz(run["case"], run["parameters"]):
        cfg["rgb_to_xyz"] = srgb_to_xyz().tolist()
    info = run.get("info") or {}
    return {"files": {}, "kind": "cycles", "config": cfg,
            "settings": {"samples per replica": k, "replicas": R, "replica seeds": seeds,
                         **{kk: v for kk, v in (info.get("settings") or {}).items()
                            if kk not in ("cycles.seed", "render.threads", "render.threads_mode")},
                         "render.threads_mode": "AUTO (the report's run: FIXED; the thread count does not change "
                                                "Cycles' estimate)",
                         "Blender version judged": info.get("blender_version")},
            "needs": "numpy, OpenEXR (`pip install OpenEXR`) and Blender "
                     f"{info.get('blender_version') or ''} (`blender` on the PATH, or `--blender PATH`; or "
                     "`--bpy-python PY`, a python with `pip install bpy`)",
            "run": "python check.py [--blender PATH | --bpy-python PY]"}


def _luxcore(run: dict, arg: str | None, out: Path) -> dict:
    from .adapters import luxcore as lx
    from .adapters.model import judged_in_xyz
    from .adapters.colour_reduction import srgb_to_xyz

    ad = lx.LuxCoreAdapter(arg)
    R, k, seeds = _replicas(run)
    ex = ad.export(run["case"], run["parameters"])
    jobs = [lx.translate(ex, ad.settings, k, s) for s in seeds]
    job = jobs[0]
    folder = out / "luxcore"
    folder.mkdir(parents=True, exist_ok=True)
    for name, (v, f) in job["meshes"].items():
        np.savez(folder / f"{name}.npz", vertices=v, faces=f)
    files = {"luxcore/scene.scn": job["scene"], "luxcore/render.cfg": job["config"]}
    files.update({f"luxcore/camera_{i:03d}.scn": c for i, c in enumerate(job["cameras"])})
    shutil.copyfile(CHECK_DIR / "render_luxcore.py", folder / "render_luxcore.py")
    cfg = {"replicas": R, "spp_per_replica": k, "replica_seeds": [jb["seeds"] for jb in jobs],
           "probes": bool(job["probes"])}
    if judged_in_xyz(run["case"], run["parameters"]):
        cfg["rgb_to_xyz"] = srgb_to_xyz().tolist()
    info = run.get("info") or {}
    return {"files": files, "kind": "luxcore", "config": cfg,
            "settings": {"samples per replica (batch.haltspp)": k, "replicas": R,
                         "replica seeds (one per camera)": cfg["replica_seeds"],
                         **{kk: v for kk, v in (info.get("settings") or job["settings"]).items()
                            if kk != "renderengine.seed"},
                         "LuxCore version judged": info.get("luxcore_version")},
            "needs": f"numpy and pyluxcore (`pip install pyluxcore`; the report used "
                     f"{info.get('luxcore_version') or 'its version in report.json'})",
            "run": "python check.py [--python PY]   (PY: a python with pyluxcore; default this one)"}


def _cmd(run: dict, arg: str | None, out: Path) -> dict:
    """A `cmd:` renderer (fredholm/adapters/cmd.py): its command with the placeholders it had, the scene files
    its format wrote for each seed of the run (one folder where the seeds' files are the same), its image
    channels."""
    import analytic_cases

    from . import adapters
    from .adapters.cmd_formats import SEED_LIMIT
    from .replicas import replica_seed

    ad = adapters.get(run["renderer"])
    d = ad.desc
    seed = _seed(run)
    if ad.replicas:
        R, k, seeds = _replicas(run)
    else:
        R, k, seeds = None, int(run["gate"]["spp"]), [seed]
    seeds = [int(s) % SEED_LIMIT for s in seeds]
    scene = analytic_cases.get(run["case"]).scene(**run["parameters"])
    made = [_format_files(ad, scene, k, s) for s in seeds]
    dirs, files = [], {}
    for main_name, fs in made:
        key = next((name for name, other in files.items() if other == fs), None)
        if key is None:
            key = "scene" if not files and all(m[1] == fs for m in made) else f"seed_{len(files):03d}"
            files[key] = fs
        dirs.append(key)
    out_files = {f"cmd/{key}/{name}": data for key, fs in files.items() for name, data in fs}
    cfg = {"command": list(d.command), "env": dict(d.env), "threads": d.threads, "here": str(d.here),
           "scene": made[0][0], "scene_dirs": dirs, "seeds": seeds, "spp_per_render": k,
           "image": {"file": d.image.file, "mean": list(d.image.mean), "variance": list(d.image.variance or []),
                     "count": list(d.image.count or [])}}
    if R:
        cfg.update(replicas=R, spp_per_replica=k)
    if d.format == "pbrt" and scene.spectral:
        from .adapters.pbrt import srgb_xyz_from_rgb

        cfg["rgb_to_xyz"] = srgb_xyz_from_rgb().tolist()
    return {"files": out_files, "kind": "cmd", "config": cfg,
            "settings": {"command": " ".join(d.command), "format": d.format, "environment added": dict(d.env),
                         "samples per render": k, "seeds": seeds, **({"replicas": R} if R else {}),
                         "image": cfg["image"]},
            "needs": "numpy, OpenEXR (`pip install OpenEXR`) and the renderer the command runs",
            "run": "python check.py [--here DIR] [--python PY]   ({here} and {python} of the command)"}


def _pbrt(run: dict, arg: str | None, out: Path) -> dict:
    """pbrt-v4 (fredholm/adapters/pbrt_cmd.py, a cmd: renderer): the cmd: form, its pbrt-v4 scene files per
    replica seed, with the binary named `pbrt`, which check.py finds on PATH (no path of the machine that made
    the folder). A probe row renders one pbrt file per probe camera and has no such form."""
    from . import adapters

    if adapters.get("pbrt")._probes(run["case"], run["parameters"]):
        raise InputError("--renderer", f"pbrt on {run['row']}: a probe row (one pbrt-v4 run per probe camera) has "
                         "no repro form", "give a camera row (the rows of docs/pbrt.md that are not probes)")
    form = _cmd(run, arg, out)
    form["config"]["command"][0] = "pbrt"
    form["settings"]["command"] = " ".join(form["config"]["command"])
    form["needs"] = "numpy, OpenEXR (`pip install OpenEXR`) and pbrt-v4's `pbrt` on PATH (docs/pbrt.md builds it)"
    return form


def _format_files(ad, scene, spp: int, seed: int) -> tuple[str, tuple]:
    """(the scene file's name, its files (name, bytes)) as a cmd: renderer's format writes them for one run."""
    import tempfile

    with tempfile.TemporaryDirectory(prefix="fredholm-repro-") as tmp:
        d = Path(tmp)
        main = ad.format.write(scene, d, ad.desc.image.file, spp, seed, ad.desc.variant)
        return main, tuple((str(f.relative_to(d)), f.read_bytes()) for f in sorted(d.rglob("*")) if f.is_file())


# renderer kind -> its form: (the run record, the spec's argument, DIR) -> files, check.py's render, settings
GENERATORS = {"mitsuba": _mitsuba, "cycles": _cycles, "luxcore": _luxcore, "cmd": _cmd, "pbrt": _pbrt}


# -- the folder ----------------------------------------------------------------------------------------------------

def _fmt(x, digits: int = 6) -> str:
    return "–" if x is None else (f"{x:.{digits}g}" if isinstance(x, float) else str(x))


def readme(run: dict, config: dict, form: dict, model: str, source: str) -> str:
    """README.md of a finding's folder."""
    g = run["gate"] or {}
    rep = config["report"]
    E = config["expected_mean"]
    chans = config["channel_names"]
    e = np.asarray(config["expected"] if not isinstance(config["expected"], str) else [], np.float64)
    lines = [f"# {run['renderer']} on {run['row']}: {run['verdict']}", "",
             f"{run.get('verdict_text') or run['verdict']}.", "",
             f"Case `{run['case']}`, parameters: " + (", ".join(f"{k} = {v}" for k, v in run["parameters"].items())
                                                        or "the case's defaults")
             + f". Source of the measurement: {source}.", ""]
    stale = next((t for (c, kind), t in STALE.items() if c == run["case"] and run["renderer"].startswith(kind)), None)
    if stale:
        lines += [f"**Note**: {stale}", ""]
    lines += ["## Expected value", "", f"Model judged: {model}.", "",
              "The case's closed form (from its docstring, `analytic_cases/" + run["case"] + ".py`):", ""]
    lines += ["    " + x if x.strip() else "" for x in _derivation(run["case"])]
    lines += ["", "The numbers (float64; the mean over the judged pixels of the expected image under the model "
              "judged):", ""]
    lines += [f"- {c}: E = {v:.12g}" for c, v in zip(chans, E)]
    if e.size and e.shape[0] * e.shape[1] <= 32:
        for c, name in zip(config["channels"], chans):
            lines.append(f"- per {'probe' if e.shape[0] == 1 else 'pixel'} ({name}): "
                         + ", ".join(f"{x:.10g}" for x in e[..., c].ravel()))
    elif isinstance(config["expected"], str):
        lines.append("- the expected image, pixel by pixel: expected.npy (numpy, float64, height × width × 3)")
    lines += ["", "## Settings", ""] + [f"- {k}: `{json.dumps(v) if not isinstance(v, str) else v}`"
                                        for k, v in form["settings"].items()]
    lines += ["", "## Measured", "",
              f"- {config['spp']} samples per pixel; measured mean {_fmt(g.get('measured_mean'), 10)} against "
              f"expected {_fmt(g.get('expected_mean'), 10)} (the worst channel)",
              f"- bias {100 * rep['rel_bias']:+.4f} % ± {100 * rep['stderr']:.4f} % (one standard error), "
              f"z = {rep['z']:+.2f}, p = {_fmt(rep['p_value'], 3)}, at the report's per-test level "
              f"{_fmt(rep['level'], 3)}",
              f"- per-pixel tests: {rep.get('pixel_failures') or 0} of {rep.get('pixel_tests') or 0} tiles reject, "
              f"worst |z| = {_fmt(rep.get('worst_pixel_z'), 4)}"
              + ("" if config["per_pixel"] else " (none: no per-pixel variance; the whole-image standard error is "
                 "the between-pixel spread of the residuals)"),
              "", "## Rerun", "", f"Needs {form['needs']}; not fredholm.", "", "    " + form["run"], "",
              "check.py renders the scene above at the same samples and seeds, computes the mean over the judged "
              "pixels (probes) and its standard error as the report did, and prints the bias ± s.e. and z per "
              "channel and for the worst one, beside the report's. With the same renderer version a rerun gives "
              "a z within sampling error of the report's (its spread is about 1 when the renderer's random "
              "numbers differ from the report's run).", ""]
    return "\n".join(lines)


def write(run: dict, out: Path, source: str = "report.json") -> Path:
    """The finding's folder for a run record (report.json form): the scene, check.py, README.md."""
    from . import adapters
    from .adapters.model import judged

    spec = run["renderer"]
    kind, _, arg = spec.partition(":")
    if kind not in GENERATORS:
        raise InputError("--renderer", f"no repro form for {spec!r}",
                         "use one of " + ", ".join(f"{k}[:ARG]" for k in GENERATORS))
    if run.get("status") != "ok" or not run.get("gate"):
        raise InputError("ROW", f"{spec} on {run['row']} was not judged ({run.get('status')}: "
                         f"{run.get('reason') or run.get('verdict')})", "give a row the renderer rendered")
    out = Path(out)
    if out.exists():
        shutil.rmtree(out)
    out.mkdir(parents=True)
    ad = adapters.get(spec)
    model, e, _ = judged(ad, run["case"], run["parameters"], run.get("info"))
    config = config_of(run, e)
    form = GENERATORS[kind](run, arg or None, out)
    config.update(form["config"])
    for name, data in form["files"].items():
        (out / name).parent.mkdir(parents=True, exist_ok=True)
        (out / name).write_bytes(data if isinstance(data, bytes) else data.encode())
    if isinstance(config["expected"], str):
        np.save(out / config["expected"], np.asarray(e, np.float64))
    header = (f"Rerun of a finding: {spec} on row {run['row']} (case {run['case']}): {run['verdict']}.\n\n"
              f"    {form['run']}\n\nNeeds {form['needs']}. It does not import fredholm. README.md beside it says "
              "what is expected and why.\n")
    (out / "check.py").write_text(_check_script(config, form["kind"], header))
    (out / "README.md").write_text(readme(run, config, form, model, source))
    return out


def index(report: Path, out: Path) -> str:
    """README.md of a folder of findings: one line per finding, its verdict and its folder."""
    runs = findings(report)
    lines = [f"# Findings of {Path(report).as_posix()}", "",
             "One folder per finding (a row whose verdict is biased, heavy-tailed or non-finite) of the report, "
             "written by `fredholm repro --from-report " + Path(report).as_posix() + f" --all --out {out.as_posix()}`. "
             "Each holds the row's scene in the renderer's own form, README.md (the expected value and its "
             "derivation, the settings, the measured value) and check.py, which reruns it with numpy and the "
             "renderer alone and prints the bias ± s.e. and z.", "",
             "| renderer | row | verdict | folder |", "|---|---|---|---|"]
    for r in runs:
        d = f"{slug(r['renderer'])}/{r['row']}/"
        lines.append(f"| {r['renderer']} | {r['row']} | {(r.get('verdict_text') or r['verdict']).replace('|', '/')} "
                     f"| [{d}]({d}) |")
    return "\n".join(lines) + "\n"


def from_report(path: Path, row: str, renderer: str) -> dict:
    """The run record of (row, renderer) in a report.json."""
    try:
        rep = json.loads(Path(path).read_text())
    except (OSError, ValueError) as exc:
        raise InputError("--from-report", f"{path} is not a readable report.json ({exc})",
                         "give the report.json fredholm compare --out wrote")
    runs = [r for r in rep.get("runs", []) if r.get("row") == row and r.get("renderer") == renderer]
    if not runs:
        raise InputError("ROW", f"no run of {renderer} on row {row!r} in {path}",
                         "give a row label and renderer spec of the report (its matrix)")
    return runs[0]


def findings(path: Path) -> list[dict]:
    """The findings of a report.json (`is_finding`), in its order."""
    rep = json.loads(Path(path).read_text())
    return [r for r in rep.get("runs", []) if is_finding(r)]


def render_row(row: str, renderer: str, seed: int = 1, alpha: float = 1e-3, plan: str | None = None,
               detect: float | None = None, max_seconds: float | None = None,
               counts: tuple[int, ...] | None = None) -> dict:
    """Render and judge one row on one renderer through the one runner (compare.run_one) at compare's level for
    the row alone, at the row's counts (or `counts`); the run's record (report.json form)."""
    from dataclasses import replace

    from . import compare
    from .gate.judging import tests_per_case
    from .stats import sidak_level

    rows = compare.load_plan(plan) if plan else []
    rows += [r for r in compare.STANDARD if r.label not in {x.label for x in rows}]
    match = [r for r in rows if r.label == row]
    if not match:
        raise InputError("ROW", f"unknown row {row!r}", "give a label of compare's rows (fredholm compare --help) "
                         "or of --plan")
    r = match[0] if counts is None else replace(match[0], counts=tuple(counts))
    ad = compare.parse_renderers(renderer)[0]
    level = sidak_level(alpha, tests_per_case(r.case, r.params) + 1)
    run = compare.run_one(ad, r, seed, level, detect=detect, max_seconds=max_seconds, image_metrics=False)
    if run.status != "ok":
        raise InputError("--renderer", f"{renderer} on {row}: {run.status}: {run.reason}",
                         "give a renderer available here that translates the row")
    return json.loads(json.dumps(run.as_dict(), default=_jsonable))


def _plain(x):
    """x with numpy numbers as Python's (a literal that needs no numpy)."""
    return json.loads(json.dumps(x, default=_jsonable))


def _jsonable(x):
    if isinstance(x, (np.floating, np.integer)):
        return x.item()
    if isinstance(x, np.ndarray):
        return x.tolist()
    return str(x)


def main(args) -> int:
    from .compare import describe_renderers

    describe_renderers(getattr(args, "renderers", None), getattr(args, "plan", None))
    out = Path(args.out)
    if args.all:
        if not args.from_report:
            raise InputError("--all", "needs --from-report", "write --from-report REPORT.json --all --out DIR")
        done = []
        for run in findings(Path(args.from_report)):
            if args.renderer and run["renderer"] not in args.renderer.split(","):
                continue
            d = write(run, out / slug(run["renderer"]) / run["row"], source=_source(args.from_report))
            done.append(d)
            print(d)
        (out / "README.md").write_text(index(Path(args.from_report), out))
        print(f"{len(done)} findings written under {out}")
        return 0
    if not args.row or not args.renderer:
        raise InputError("ROW", "give a row and --renderer SPEC", "write fredholm repro ROW --renderer SPEC --out DIR")
    if args.from_report:
        run = from_report(Path(args.from_report), args.row, args.renderer)
        source = _source(args.from_report)
    else:
        run = render_row(args.row, args.renderer, args.seed, plan=args.plan)
        source = f"a render by `fredholm repro {args.row} --renderer {args.renderer}` (seed {args.seed})"
    d = write(run, out, source=source)
    print(f"{d}: {run['verdict_text'] or run['verdict']}")
    print(f"rerun: cd {d} && python check.py")
    return 0


def _source(path) -> str:
    return f"the run recorded in `{Path(path).as_posix()}`"
