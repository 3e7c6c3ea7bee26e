"""`fredholm brdfs [NAMES] [--quick] [--json FILE] [--plots DIR]`: the BRDF property suite (brdfs/suite.py) as a
command. ``--plots DIR``: each failed χ² test writes a PNG of observed/expected counts and residuals there; the
paths are in the JSON (``plots``, and ``detail.plot`` of the result).

Prints one row per model × property (verdict, statistic, p-value, worst case); exit 0 when all pass, 1 otherwise.
The JSON has ``passed`` and a ``results`` list with brdf, params, property, passed, statistic, p_value, worst.
"""

from __future__ import annotations

import json
import time
from pathlib import Path

import brdfs
from reference_renderer.errors import InputError


def run(names=None, quick=True, seed=0, alpha=1e-3, transforms=None, plots=None) -> dict:
    from brdfs import suite

    from reference_renderer.device import select_device

    t0 = time.perf_counter()
    res = suite.run(names or None, quick=quick, seed=seed, alpha=alpha, transforms=transforms, plots=plots)
    rows = [r.as_dict() for r in res]
    return {"passed": all(r["passed"] for r in rows), "alpha": alpha, "quick": quick, "seed": seed,
            "device": select_device().describe(), "results": rows, "seconds": time.perf_counter() - t0,
            "plots": [r["detail"]["plot"] for r in rows if "plot" in r.get("detail", {})]}


def _num(v) -> str:
    return f"{v:g}" if isinstance(v, (int, float)) else str(v)


def model_id(row: dict) -> str:
    """`brdf[k=v,...]`: the model and its parameters (an albedo of equal channels as one number)."""
    parts = []
    for k, v in (row["params"] or {}).items():
        if isinstance(v, (list, tuple)):
            v = v[0] if len(set(v)) == 1 else "/".join(_num(x) for x in v)
        parts.append(f"{k}={_num(v)}")
    return f"{row['brdf']}[{','.join(parts)}]" if parts else row["brdf"]


def property_id(row: dict) -> str:
    """`property[qualifier]`: the property and what distinguishes its repeats within one model (the μ of an
    albedo check, cos θ_o of a χ² run, the precision of a twin comparison)."""
    d = row.get("detail") or {}
    if "mu" in d:
        q = f"mu={_num(float(d['mu']))}"
    elif row["property"] == "chi2_sampling" and "wo" in d:
        q = f"mu_o={float(d['wo'][2]):.3g}"
    elif "precision" in d:
        q = d["precision"]
    else:
        return row["property"]
    return f"{row['property']}[{q}]"


def result_ids(rows: list[dict]) -> list[tuple[str, str]]:
    """A unique (model id, property id) per result row, stable across runs of the same plan: rows that the
    suite repeats identically (the microfacet identities of a shared α) get `#2`, `#3` …"""
    seen: dict[tuple[str, str], int] = {}
    out = []
    for r in rows:
        key = (model_id(r), property_id(r))
        seen[key] = seen.get(key, 0) + 1
        out.append(key if seen[key] == 1 else (key[0], f"{key[1]}#{seen[key]}"))
    return out


def table(rep: dict) -> str:
    lines = ["| brdf | params | property | verdict | statistic | p | worst |", "|---|---|---|---|---|---|---|"]
    for r in rep["results"]:
        p = "" if r["p_value"] is None else f"{r['p_value']:.3g}"
        worst = r["worst"] + (f" (plot: {r['detail']['plot']})" if "plot" in r.get("detail", {}) else "")
        params = ", ".join(f"{k}={v:g}" if isinstance(v, (int, float)) else f"{k}={v}"
                           for k, v in (r["params"] or {}).items())
        lines.append(f"| {r['brdf']} | {params} | {r['property']} | {'pass' if r['passed'] else '**FAIL**'} | "
                     f"{r['statistic']:.4g} | {p} | {worst} |")
    n_fail = sum(not r["passed"] for r in rep["results"])
    lines.append("")
    lines.append(f"BRDF suite: {len(rep['results'])} results, {n_fail} failed, family-wise α = {rep['alpha']:g} "
                 f"(one Holm–Šidák step-down), {rep['seconds']:.1f} s: **{'PASS' if rep['passed'] else 'FAIL'}**")
    return "\n".join(lines)


def main(args) -> int:
    unknown = [n for n in args.names if n not in brdfs.MODELS]
    if unknown:
        raise InputError("NAMES", f"unknown BRDF {unknown[0]!r}", "use one of " + ", ".join(brdfs.MODELS))
    if args.json and not Path(args.json).resolve().parent.is_dir():
        raise InputError("--json", f"directory of {args.json!r} does not exist", "create it or choose another path")
    plots = getattr(args, "plots", None)
    if plots is not None and Path(plots).exists() and not Path(plots).is_dir():
        raise InputError("--plots", f"{plots!r} exists and is not a directory", "give a directory path")
    rep = run(args.names, quick=args.quick, seed=args.seed, plots=plots)
    print(table(rep))
    for f in rep["plots"]:
        print(f"χ² failure plot: {f}")
    if args.json:  # a temporary name, then renamed: no partial file
        from reference_renderer.files import write_atomic

        write_atomic(args.json, json.dumps(rep, indent=2, default=float))
    return 0 if rep["passed"] else 1
