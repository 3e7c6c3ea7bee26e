"""`fredholm coverage`: the case × renderer matrix — does each case translate to each renderer, and if not, why.

The answer is derived by attempting the translation (an adapter's ``translate(case, params)``, which raises with
the reason), never from a hand-kept list: a case that a change to the adapter starts (or stops) translating
changes the matrix. Rows are each case at its defaults, and one row per value of the choice parameters that
change the scene's model (``bsdf``, ``geometry``), since those translate separately, each with the other
parameters the case says that choice needs (its ``CHOICE_COMPANIONS``). Renderers without a
``translate`` (the reference tracer, exr:DIR) run every case and are listed as such.
"""

from __future__ import annotations

import json
import tempfile

ROW_CHOICES = ("bsdf", "geometry")


def rows() -> list[tuple[str, dict]]:
    import analytic_cases
    from reference_renderer.errors import InputError

    out = []
    for name, mod in analytic_cases.CASES.items():
        out.append((name, {}))
        for key in ROW_CHOICES:
            par = mod.PARAMETERS.get(key)
            if par is None or not par.choices:
                continue
            for v in par.choices:
                p = {key: v, **mod.choice_companions.get((key, v), {})}
                if v == par.default or (name, p) in out:
                    continue
                try:
                    mod.scene(**p)
                except InputError:   # not a case the tracer runs either: no row
                    continue
                out.append((name, p))
    return out


def cell(adapter, case: str, params: dict) -> dict:
    """{"translated": bool, "reason": str | None, "model_definition": str | None} for one case and renderer."""
    import analytic_cases
    from reference_renderer.errors import InputError

    try:
        analytic_cases.get(case).scene(**params)
    except InputError as exc:   # a choice the case itself refuses with its other defaults (e.g. disk + conductor)
        return {"translated": False, "reason": f"the case refuses these parameters: {exc}", "model_definition": None}
    try:
        adapter.translate(case, params)   # None for a renderer that renders the case's scene itself
    except Exception as exc:   # NotTranslatable, or any failure of the translation: the reason is its message
        return {"translated": False, "reason": str(exc) or type(exc).__name__, "model_definition": None}
    return {"translated": True, "reason": None, "model_definition": adapter.model_definition(case, params)}


def matrix(specs: list[str]) -> dict:
    from . import adapters

    ads = [adapters.get(s) for s in specs]
    out = {"renderers": [a.name for a in ads], "rows": []}
    with tempfile.TemporaryDirectory(prefix="fredholm-coverage-"):
        for case, params in rows():
            out["rows"].append({"case": case, "parameters": params,
                                "cells": {a.name: cell(a, case, params) for a in ads}})
    for a in ads:
        cases = {r["case"] for r in out["rows"] if r["cells"][a.name]["translated"] and not r["parameters"]}
        out.setdefault("translated_cases", {})[a.name] = sorted(cases)
    return out


def main(args) -> int:
    from .compare import describe_renderers

    describe_renderers(getattr(args, "renderers", None), None)
    specs = [s for s in (args.renderer or "mitsuba:scalar_rgb,mitsuba:llvm_ad_rgb,mitsuba:scalar_spectral").split(",")
             if s]
    m = matrix(specs)
    if args.json:
        print(json.dumps(m, indent=2))
        return 0
    import analytic_cases

    n = len(analytic_cases.CASES)
    for r in m["rows"]:
        label = r["case"] + "".join(f" {k}={v}" for k, v in r["parameters"].items())
        print(label)
        for name, c in r["cells"].items():
            print(f"    {name}: " + ("translated" + (f" ({c['model_definition']})" if c["model_definition"] else "")
                                     if c["translated"] else f"not translatable: {c['reason']}"))
    for name, cases in m["translated_cases"].items():
        print(f"{name}: {len(cases)} of {n} cases translate at their defaults")
    return 0
