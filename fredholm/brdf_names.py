"""Names of the BRDF suite's results: the gate's JUnit test cases and the pytest plugin's test ids
(``fredholm::brdfs::<model id>::<property id>``). Plain functions of the report's rows, without OpenCL."""

from __future__ import annotations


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
