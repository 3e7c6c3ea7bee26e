"""`fredholm export CASE... --out DIR`: each case's scene for other renderers.

Per case (at its default parameters, or with --set), into DIR:

- ``<label>.json`` — the scene in fredholm's JSON (reference_renderer.scene), meshes referenced as files;
- ``meshes/<label>_mesh_NNN.obj`` — every mesh of the JSON (its own vertices, with 17 significant digits so that
  float64 positions read back exactly; written by trimesh), and ``meshes/<label>_mitsuba_NNN.ply`` for the XML
  (vertices already transformed);
- ``<label>.xml`` — a Mitsuba 3 scene (fredholm/adapters/mitsuba.py; the `moment` integrator gives the
  variance), when the scene translates; otherwise the reason is in the manifest;
- ``manifest.json`` — per label: case, parameters, resolution, the files, and the expected EXR name
  ``<label>.exr`` that `fredholm compare --renderer exr:DIR` reads back (channels: see fredholm/adapters/exr_dir.py).

The JSON round trip holds: loading ``<label>.json`` and exporting the scene again gives the same JSON.
"""

from __future__ import annotations

import json
from pathlib import Path

from reference_renderer.errors import InputError
from reference_renderer.scene import Mesh, Scene


def scene_json(scene: Scene, out: Path, label: str) -> dict:
    """The scene's JSON with its meshes written to out/meshes/<label>_mesh_NNN.obj (relative paths)."""
    import numpy as np
    import trimesh
    import trimesh.exchange.obj

    from .report import _write

    d = scene.to_dict()
    for i, sh in enumerate(scene.shapes):
        if isinstance(sh, Mesh):
            # OBJ with 17 significant digits: float64 positions read back exactly (trimesh's PLY is float32)
            name = f"meshes/{label}_mesh_{i:03d}.obj"
            (out / "meshes").mkdir(parents=True, exist_ok=True)
            v = np.asarray(sh.vertices, np.float64)
            tm = trimesh.Trimesh(vertices=v, faces=np.asarray(sh.faces), process=False)
            text = trimesh.exchange.obj.export_obj(tm, include_normals=False, include_color=False,
                                                   include_texture=False, digits=17, header=None)
            _write(out / name, text)
            s = d["shapes"][i]
            s.pop("vertices", None)
            s.pop("faces", None)
            s["file"] = name
    return d


def export(cases: list[tuple[str, str, dict]], out: Path) -> dict:
    """cases: (label, case name, parameters). Returns the manifest."""
    import analytic_cases

    from .adapters import mitsuba as mt
    from .report import _write

    out.mkdir(parents=True, exist_ok=True)
    manifest = {}
    for label, case, params in cases:
        scene = analytic_cases.get(case).scene(**params)
        d = scene_json(scene, out, label)
        _write(out / f"{label}.json", json.dumps(d, indent=1) + "\n")
        entry = {"case": case, "parameters": analytic_cases.get(case).params(**params), "width": scene.width,
                 "height": scene.height, "json": f"{label}.json", "expected_exr": f"{label}.exr"}
        try:
            desc = mt.translate(scene, mesh_dir=out / "meshes", mesh_prefix=f"{label}_mitsuba")
            _write(out / f"{label}.xml", mt.to_xml(desc))
            entry["mitsuba_xml"] = f"{label}.xml"
        except mt.NotTranslatable as exc:
            entry["mitsuba_xml"] = None
            entry["mitsuba_reason"] = str(exc)
        manifest[label] = entry
    _write(out / "manifest.json", json.dumps(manifest, indent=1, default=list) + "\n")
    return manifest


def main(args) -> int:
    from . import compare
    from .cli import _parse_sets

    out = Path(args.out)
    if out.exists() and not out.is_dir():
        raise InputError("--out", f"{out} is a file", "give a directory")
    import analytic_cases

    sets = dict(_parse_sets(args.set))
    bad = [c for c in args.cases if c not in analytic_cases.CASES]
    if bad:
        raise InputError("CASE", f"unknown case {bad[0]!r}", "use one of " + ", ".join(analytic_cases.CASES))
    rows = []
    for c in args.cases or sorted({r.case for r in compare.STANDARD}, key=[r.case for r in compare.STANDARD].index):
        std = [r for r in compare.STANDARD if r.case == c]
        if std and not sets:  # the rows `fredholm compare` runs, under their labels
            rows += [(r.label, r.case, r.params) for r in std]
        else:
            params = {**compare.BASE.get(c, {}), **sets}
            analytic_cases.get(c).params(**params)  # validates names, types and ranges
            rows.append((compare.label_of(c, params), c, params))   # the label compare's row gets
    man = export(rows, out)
    for label, e in man.items():
        print(f"{out / e['json']}" + (f", {out / e['mitsuba_xml']}" if e["mitsuba_xml"] else
                                       f" (no Mitsuba XML: {e['mitsuba_reason']})"))
    print(f"render each scene to {out}/<label>.exr, then: fredholm compare --renderer reference,exr:{out}")
    return 0
