r"""Efficiency regressions: a check whose estimator got noisier than it was, with no mean moved.

An unbiased change can still cost samples: hero-wavelength offsets j/3 instead of j/4 (the last companion lands on
the hero, the stratification is lost) keep every mean and grow the spectral checks' σ by a factor 1.4–1.9. No bias
test sees that; it shows only as a larger detectable bias. This module compares each check's per-sample standard
deviation σ (of the channel the calibration judges, G or Y: the check's image-mean σ, noise only, times
√(finite samples); `judging.judge` records it) with a committed baseline, and reads **efficiency regressed ×r**
where r = σ / σ_base exceeds the stated factor FACTOR. That is a verdict of its own, not a bias verdict.

**The baseline** (``efficiency_baseline.json`` beside this module) holds, per check label, the geometric mean
σ_base of σ over k seeds of the quick plan and the standard deviation s of log σ over those seeds, keyed by the
check's case, parameters, precision and sample count (a row changed in any of them has no baseline until it is
regenerated). It is written by

    python -m fredholm.gate.baseline [--seeds K] [--device D]

which renders the plan's checks at the K run seeds from BASELINE_FIRST_SEED = 10⁶ on (K = 8 by default; no
test and no default run uses them). A tracer change that legitimately changes a check's σ (a new sampling
strategy, a changed row) is followed by that command and the new file is committed with the change; a regression that is not meant is a failure to fix, not a baseline to regenerate.

**The test and its false alarm.** On correct code log r = log σ − log σ_base is, over seeds, about normal with
standard deviation s·√(1 + 1/k) (a new draw against a mean of k). s is estimated from k seeds, so the check uses
its upper 95 % bound s⁺ = s·√((k − 1)/χ²_{0.05, k−1}). The false-alarm probability of a check is then at most
p = Φ̄(log FACTOR / (s⁺ √(1 + 1/k))); a check is judged only when p is within its share of the family's level,
Šidák over the checks that have a baseline (`level_each`), so that the family's false alarm is at most the level
the run gives it (one test of the run's Šidák split, like the variance calibration). A check whose σ spreads
more between seeds, and one whose samples' tail index is below MIN_TAIL = 5 (near an infinite fourth moment the
sample σ itself jumps between seeds: the mirror spheres), are reported and not judged. A check with σ_base = 0
(deterministic) is not judged either. A regression to r ≥ FACTOR·exp(Z_0.9 s⁺ √(1 + 1/k)) — hardly above
FACTOR — is read with probability at least 0.9.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

from scipy import stats

from ..stats import sidak_level

FACTOR = 1.25        # σ above FACTOR × σ_base: efficiency regressed
MIN_TAIL = 5.0       # a check's tail index below this: σ's own spread is not stable enough to be judged
BASELINE = Path(__file__).with_name("efficiency_baseline.json")
BASELINE_SEEDS = 8
BASELINE_FIRST_SEED = 1_000_000   # run seeds no gate test or default run uses
COMMAND = "python -m fredholm.gate.baseline"


def key(t: dict) -> str:
    """What a baseline entry is valid for: the row's case, parameters, precision and sample count."""
    return json.dumps({"case": t["case"], "parameters": t["parameters"], "precision": t["precision"],
                       "spp": t["spp"]}, sort_keys=True)


def load(path: Path = BASELINE) -> dict:
    """The committed baseline ({} when there is none: no check is judged)."""
    try:
        return json.loads(Path(path).read_text())
    except FileNotFoundError:
        return {}


def spread_bound(s: float, k: int) -> float:
    """The upper 95 % confidence bound of a standard deviation s estimated from k values (normal)."""
    return s * math.sqrt((k - 1) / stats.chi2.ppf(0.05, k - 1)) if k > 1 else math.inf


def judge(cases: list[dict], level: float, baseline: dict | None = None) -> dict:
    """The efficiency family of a run over its checks (`Result.as_dict()`s), at the family's ``level``."""
    base = load() if baseline is None else baseline
    entries = base.get("checks", {})
    cand = [(t, entries[t["name"]]) for t in cases
            if t.get("efficiency") and t["name"] in entries and entries[t["name"]]["key"] == key(t)]
    each = sidak_level(level, len(cand)) if cand else level
    rows = []
    for t, b in cand:
        sigma, sb, k = t["efficiency"]["sigma"], b["sigma"], b["seeds"]
        se = spread_bound(b["log_sd"], k) * math.sqrt(1 + 1 / k)
        if not sb > 0:
            rows.append({"check": t["name"], "sigma": sigma, "baseline": sb, "ratio": None, "false_alarm": None,
                         "judged": False, "regressed": False, "why": "deterministic (σ_base = 0)"})
            continue
        p = float(stats.norm.sf(math.log(FACTOR) / se)) if se > 0 else 0.0
        r = sigma / sb if math.isfinite(sigma) else math.inf
        a = (t.get("tail") or {}).get("alpha")
        light = a is None or a >= MIN_TAIL
        judged = p <= each and light
        why = "" if judged else (f"tail index {a:.2f} < {MIN_TAIL:g}" if not light else
                                 f"σ spreads {b['log_sd']:.3g} in log over {k} seeds")
        rows.append({"check": t["name"], "sigma": sigma, "baseline": sb, "ratio": r, "false_alarm": p,
                     "judged": judged, "regressed": bool(judged and not r <= FACTOR), "why": why})
    reg = [x for x in rows if x["regressed"]]
    for x in reg:
        x["verdict"] = verdict(x["ratio"])
    judged = [x for x in rows if x["judged"]]
    return {"name": "efficiency", "factor": FACTOR, "level": level, "level_each": each, "checks": rows,
            "judged": len(judged), "baselined": len(cand), "not_baselined": len(cases) - len(cand),
            "false_alarm_bound": float(sum(x["false_alarm"] for x in judged)),
            "regressed": [x["check"] for x in sorted(reg, key=lambda x: -x["ratio"])], "passed": not reg}


def verdict(r: float) -> str:
    return f"efficiency regressed ×{r:.2g}"


def short(e: dict) -> str:
    """One line: how many checks judged, the worst ratio, the verdict."""
    js = [x for x in e["checks"] if x["judged"]]
    worst = max(js, key=lambda x: x["ratio"], default=None)
    head = (f"efficiency: {e['judged']} of {e['baselined']} baselined checks judged (regressed above σ/σ_base "
            f"{e['factor']:g})" + (f", largest {worst['ratio']:.3f} ({worst['check']})" if worst else ""))
    if e["passed"]:
        return head + ": pass"
    bad = [x for x in e["checks"] if x["regressed"]]
    bad.sort(key=lambda x: -x["ratio"])
    return head + ": FAIL, " + ", ".join(f"{x['check']} {x['verdict']}" for x in bad[:6]) + (
        " …" if len(bad) > 6 else "")


def baseline(reps: list[dict]) -> dict:
    """The baseline file's content from gate runs of distinct seeds (`runners.run` reports): per check, the
    geometric mean σ_base of its σ and the standard deviation s of log σ."""
    sig: dict[str, list[float]] = {}
    keys: dict[str, str] = {}
    for rep in reps:
        for t in rep["cases"]:
            if t.get("efficiency"):
                sig.setdefault(t["name"], []).append(t["efficiency"]["sigma"])
                keys[t["name"]] = key(t)
    checks = {}
    for name, v in sig.items():
        if len(v) < 2 or not all(math.isfinite(x) for x in v):
            continue
        if min(v) <= 0:
            checks[name] = {"key": keys[name], "sigma": 0.0, "log_sd": 0.0, "seeds": len(v)}
            continue
        logs = [math.log(x) for x in v]
        m = sum(logs) / len(logs)
        sd = math.sqrt(sum((x - m) ** 2 for x in logs) / (len(logs) - 1))
        checks[name] = {"key": keys[name], "sigma": math.exp(m), "log_sd": sd, "seeds": len(v)}
    return {"about": f"per-sample σ per gate check (fredholm/gate/efficiency.py); written by {COMMAND}",
            "seeds": [r["seed"] for r in reps], "checks": checks}
