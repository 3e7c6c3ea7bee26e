"""Budgets chosen for a target bias (`fredholm compare --detect`, compare.choose_budget).

The row: the convex furnace at 32×32 (NEE, the closed form L_env[1 − (1 − ρ)c]), the cheapest low-variance camera
row. Measured: its smallest detectable relative bias (power 0.9, per-test level of one row and renderer, 3 tests)
is 1.5 % at 16 spp, so the target 0.1 % needs n = 1.1 · 16 · (1.5/0.1)² ≈ 3 960 spp (the series 16, 247, 990,
3 960). A bias of 0.2 % is then twice the detectable one: its expected z is 2 (z_{1−α/2} + z_{0.9}) ≈ 10.6
against the critical 3.8, so a miss needs a 6.8σ shortfall (probability below 1e-11 a run): 20 of 20 seeds must
name it biased. The reference tracer at the same budget is named biased with probability at most α = 1e-3 a run
(Šidák), so 0 of 20 seeds fails with probability 0.98. Seeds 0..19, fixed before the first run.
"""

import json
import math
import os
import subprocess
import sys
from dataclasses import replace

import pytest

from fredholm import adapters, compare, report

TARGET = 1e-3
SEEDS = range(20)
ROWS = compare.plan(["convex_furnace"])


class Bright(adapters.Adapter):
    """The reference tracer with every sample `scale` times too bright (mean × k, M2 × k²)."""

    def __init__(self, scale):
        self.scale, self.inner = scale, adapters.ReferenceAdapter()
        self.name = f"bright×{scale}"

    def render_request(self, req):
        r = self.inner.render_request(req)
        m = r.moments
        r.moments = replace(m, mean=m.mean * self.scale, m2=m.m2 * self.scale ** 2)
        return r


def _one(ad, seed):
    rep = compare.run([ad], ROWS, seed=seed, image_metrics=False, detect=TARGET)
    return rep, rep["runs"][0]


def test_planted_bias_named_biased_at_its_budget():
    """0.2 % too bright, --detect 0.1 %: biased in 20 of 20 seeds, each with the budget reaching the target."""
    ad = Bright(1.002)
    for seed in SEEDS:
        rep, r = _one(ad, seed)
        b = r.budget
        assert r.verdict == "biased", (seed, r.verdict_text)
        assert r.summary()["rel_bias"] == pytest.approx(2e-3, abs=4 * r.summary()["stderr"])
        # the pilot is the series' first count, the budget its last, geometric steps of 4 between
        assert b["counts"][0] == b["pilot_spp"] == 16 and b["counts"][-1] == b["spp"] == r.gate["spp"]
        assert [b["counts"][-1] // x for x in b["counts"][1:]] == [16, 4, 1]
        assert not b["capped"] and b["reached"] <= TARGET, (seed, b)
        assert rep["biased_renderers"] == [ad.name]


def test_reference_not_biased_at_the_same_budget():
    """The reference tracer, --detect 0.1 %: named biased in 0 of 20 seeds, and it had the power it states."""
    ad = adapters.ReferenceAdapter()
    spp = []
    for seed in SEEDS:
        rep, r = _one(ad, seed)
        assert r.verdict == "no bias detected", (seed, r.verdict_text)
        assert rep["biased_renderers"] == [] and rep["miscalibrated_renderers"] == []
        assert r.budget["reached"] <= TARGET and r.budget["power_at_target"] >= 0.9, (seed, r.budget)
        assert f"a bias of {100 * r.gate['min_detectable_bias']:.3f} % would be detected" in r.verdict_text
        spp.append(r.budget["spp"])
    assert 3000 < min(spp) and max(spp) < 5000, spp


def test_choose_budget_by_hand():
    """n = MARGIN · n0 · (mdb0² − f²)/(t² − f²); the cap at the pilot's speed; below the floor: unreachable."""
    b = compare.choose_budget(16, 0.02, 0.01, 0.001, 0.0, None)
    n = 7040
    assert b["spp"] == n and b["counts"] == [16, n // 16, n // 4, n]
    assert b["projected"] == pytest.approx(0.02 * math.sqrt(16 / n))
    f = 5e-5
    b = compare.choose_budget(16, 0.02, 0.01, 0.001, f, None)
    assert b["spp"] == math.ceil(1.1 * 16 * (0.02 ** 2 - f * f) / (0.001 ** 2 - f * f))
    # 1600 spp/s and 2 s: (2 − 0.01) s · 1600 / 1.3125 = 2426 spp, below the 7040 the target needs
    b = compare.choose_budget(16, 0.02, 0.01, 0.001, 0.0, 2.0)
    assert b["capped"] and b["spp"] == int(1.99 * 1600 / 1.3125)
    assert b["projected"] == pytest.approx(0.02 * math.sqrt(16 / b["spp"]))
    b = compare.choose_budget(16, 0.02, 0.01, 4e-5, f, None)
    assert "rounding floor" in b["reason"] and b["spp"] == compare.MAX_SPP
    b = compare.choose_budget(64, 0.0004, 0.01, 0.001, 0.0, None)   # already there: the pilot is the budget
    assert b["spp"] == 64 and b["counts"] == [64]
    b = compare.choose_budget(16, float("nan"), 0.01, 0.001, 0.0, None)
    assert b["counts"] == [16] and "no finite" in b["reason"]


def test_power_at():
    """At the detectable bias the power is 0.9 by definition; at no bias it is the level."""
    lv = 1e-4
    assert compare.power_at(0.002, 0.002, lv) == pytest.approx(0.9, abs=1e-9)
    assert compare.power_at(0.0, 0.002, lv) == pytest.approx(lv, rel=1e-9)
    assert compare.power_at(0.004, 0.002, lv) > 0.999


def test_cap_is_told(tmp_path):
    """--max-seconds far below the target's need: the row is capped, the report says at what count and what
    detectable bias it reached, the count the pilot's speed fits into the cap."""
    ad = adapters.ReferenceAdapter()
    rows = compare.plan(sets=["interior_sphere.rho=0.9"])
    rep = compare.run([ad], rows, seed=1, detect=1e-4, max_seconds=0.3)
    r = rep["runs"][0]
    b = r.budget
    assert b["capped"] and rep["capped"] == [(rows[0].label, ad.name)]
    assert b["reached"] > 1e-4 and f"capped at 0.3 s: {b['rendered_spp']} spp reached" in r.verdict_text
    assert b["rendered_spp"] == r.gate["spp"] >= b["spp"]   # the count rendered (a replica renderer rounds up)
    # the count is what the pilot's own speed fits into the time left (compare.choose_budget), no more
    assert b["spp"] <= max(b["pilot_spp"], (0.3 - b["pilot_seconds"]) * b["pilot_spp"] / b["pilot_seconds"])
    md = report.write(rep, tmp_path, "fredholm compare")["md"].read_text()
    assert f"{rows[0].label} / {ad.name}: the cap kept it at {b['rendered_spp']} spp" in md
    assert "(capped)" in md


def test_cli_detect_end_to_end(tmp_path):
    """`fredholm compare --detect 1% --max-seconds 5`: report.json's record per row and renderer, the budget,
    and the headline table's power column."""
    out = tmp_path / "cmp"
    p = subprocess.run([sys.executable, "-m", "fredholm", "compare", "convex_furnace", "--renderer", "reference",
                        "--detect", "1%", "--max-seconds", "5", "--out", str(out), "--quiet"],
                       capture_output=True, text=True, env={**os.environ, "OPENBLAS_NUM_THREADS": "1"})
    assert p.returncode == 0, p.stderr
    js = json.loads((out / "report.json").read_text())
    r = js["runs"][0]
    assert js["detect"] == 0.01 and js["max_seconds"] == 5
    assert r["verdict"] == "no bias detected" and r["min_detectable_bias"] <= 0.01 and r["model"]
    assert r["spp"] == r["budget"]["spp"] and r["budget"]["pilot_spp"] == 16
    md = (out / "report.md").read_text()
    assert "| power at 1 % |" in md and "Budgets: each row's samples chosen from a pilot" in md


def test_a_row_of_one_count_says_it_has_no_slope(tmp_path):
    """A row rendered at a single count has no convergence slope to fit: its cells say so, not a bare NaN."""
    rows = compare.plan(["convex_furnace"], counts=(16,))
    rep = compare.run([adapters.ReferenceAdapter()], rows, seed=1, image_metrics=False)
    md = report.write(rep, tmp_path, "fredholm compare")["md"].read_text()
    lines = md.splitlines()
    head = next(i for i, ln in enumerate(lines) if "slope (N)" in ln)
    line = next(ln for ln in lines[head:] if ln.startswith("| convex_furnace | reference"))
    assert line.count("– (one count)") == 2 and "nan" not in line
