"""`fredholm diagnose`: on planted adapters the controls name the cause (fredholm/diagnose.py).

Each planted adapter wraps the reference tracer with one known defect: a mutant biased only where light is
sampled (NEE without |cos θ_i|), a roulette whose survival is capped at 0.95 (unbiased, infinite variance where
the albedo exceeds it), an image moved one pixel row down. The tests run the CLI and assert which control names
the cause, by its sentence; on correct code the same controls read no bias. The renderer controls an adapter
declares are tested without the outside renderers.
"""

from __future__ import annotations

import json
from dataclasses import replace

import numpy as np
import pytest

from fredholm import adapters, cli, diagnose
from fredholm.adapters import NotTranslatable, ReferenceAdapter


class RowLow(ReferenceAdapter):
    """The reference tracer's image moved one pixel row down (row y shows row y − 1; the top row repeats)."""

    def render_request(self, req):
        r = super().render_request(req)
        m = r.moments

        def down(a):
            return np.concatenate([a[:1], a[:-1]], 0)

        r.moments = replace(m, n=down(m.n), mean=down(m.mean), m2=down(m.m2), nan=down(m.nan), inf=down(m.inf))
        return r


class NoHistogram(ReferenceAdapter):
    """The reference tracer without its sample-magnitude histogram: a renderer that counts none (Mitsuba)."""

    def render_request(self, req):
        r = super().render_request(req)
        r.tail = None
        return r


class FixedOffset(ReferenceAdapter):
    """The reference tracer losing light as a fixed length would (1e-3 of the image per unit of 1/radius): a
    ray offset that does not scale with the scene."""

    def render_request(self, req):
        r = super().render_request(req)
        import analytic_cases

        f = 1 - 1e-3 / analytic_cases.get(req.case).params(**req.params)["radius"]
        m = r.moments
        r.moments = replace(m, mean=m.mean * f, m2=m.m2 * f * f)
        return r


PLANTED = {
    "offset": lambda: FixedOffset(),
    "nee": lambda: ReferenceAdapter(mutant="nee_missing_cosine"),
    "roulette": lambda: ReferenceAdapter(mutant="roulette_capped"),
    "roulette_nohist": lambda: NoHistogram(mutant="roulette_capped"),
    "rowlow": lambda: RowLow(),
    "correct": lambda: ReferenceAdapter(),
}


@pytest.fixture(autouse=True)
def planted(monkeypatch):
    monkeypatch.setitem(adapters.REGISTRY, "planted", lambda arg: PLANTED[arg]())


def run(tmp_path, *argv) -> tuple[int, dict]:
    out = tmp_path / "d"
    rc = cli.main(["diagnose", *argv, "--out", str(out), "--quiet"])
    rep = json.loads((out / "diagnose.json").read_text())
    assert (out / "diagnose.md").read_text().startswith("# fredholm diagnose")
    return rc, {ln["control"]: ln for ln in rep["lines"]}


def test_nee_only_bias_is_in_direct_lighting_and_light_sampling(tmp_path):
    rc, lines = run(tmp_path, "convex_furnace", "--renderer", "planted:nee", "--set", "width=16", "--spp", "64",
                    "--controls", "depth1,nee_off")
    assert rc == 1
    assert lines["row"]["verdict"] == "biased"
    assert lines["depth1"]["sentence"] == "the bias is in direct lighting"
    assert lines["nee_off"]["verdict"] == "no bias detected"
    assert lines["nee_off"]["sentence"].startswith("it disappears without light sampling")


def test_capped_roulette_is_heavy_tailed_or_a_roulette_defect(tmp_path):
    rc, lines = run(tmp_path, "interior_sphere", "--renderer", "planted:roulette", "--set", "rho=0.98",
                    "--set", "width=16", "--set", "height=16", "--spp", "256", "--controls", "depthK,rr_off")
    assert rc == 1
    assert lines["row"]["verdict"] == "heavy-tailed"
    rr = lines["rr_off"]
    assert rr["verdict"] == "no bias detected" and rr["parameters"]["max_depth"] == diagnose.DEPTH
    assert rr["sentence"].startswith("it disappears without roulette: heavy-tailed or a roulette defect; "
                                     "heavy-tailed: tail index")
    assert rr["tail_index"]["alpha"] < 2


def test_image_one_row_low_is_named_by_placement(tmp_path):
    rc, lines = run(tmp_path, "convex_furnace", "--renderer", "planted:rowlow", "--spp", "4096",
                    "--controls", "placement")
    assert rc == 1 and lines["row"]["verdict"] == "biased"
    p = lines["placement"]
    assert p["shift"] == [1, 0] and p["unshifted_verdict"] == "biased" and p["verdict"] == "no bias detected"
    assert p["sentence"].startswith("the image is one pixel row low")


def test_a_length_that_does_not_scale_is_named_by_the_scale_control(tmp_path):
    rc, lines = run(tmp_path, "interior_sphere", "--renderer", "planted:offset", "--set", "width=8", "--set",
                    "height=8", "--set", "max_depth=4", "--set", "rr=off", "--spp", "16", "--controls", "scale")
    assert rc == 1 and lines["row"]["verdict"] == "biased"
    assert lines["scale"]["parameters"]["radius"] == pytest.approx(0.01)
    assert lines["scale"]["sentence"].startswith("it changes with the scene's scale")


def test_controls_an_adapter_cannot_express_say_why(tmp_path, capsys):
    rc, lines = run(tmp_path, "convex_furnace", "--renderer", "planted:correct", "--set", "width=8", "--spp", "16",
                    "--controls", "mis_off,sampler,subpixel")
    assert rc == 0
    assert lines["row"]["sentence"] == "the row reads no bias detected: nothing to localise"
    for name in ("mis_off", "sampler", "subpixel"):
        assert lines[name]["verdict"] == "not available" and lines[name]["reason"]
    table = capsys.readouterr().out
    assert "not available (the tracer has one sampler" in table


@pytest.mark.parametrize("argv, field", [
    (["convex_furnace", "--renderer", "reference", "--controls", "depth9"], "--controls"),
    (["convex_furnace", "--renderer", "reference,reference:f64"], "--renderer"),
    (["no_such_row", "--renderer", "reference"], "ROW"),
    (["convex_furnace", "--renderer", "reference", "--set", "widht=8"], "--set"),
    (["convex_furnace", "--renderer", "reference", "--depth", "0"], "--depth"),
])
def test_bad_input_is_one_line_and_exit_2(tmp_path, capsys, argv, field):
    out = tmp_path / "d"
    assert cli.main(["diagnose", *argv, "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and field in err[0]
    assert not out.exists()


def test_renderer_controls_are_declared_without_the_renderers():
    from fredholm.adapters.cycles import CyclesAdapter
    from fredholm.adapters.luxcore import LuxCoreAdapter
    from fredholm.adapters.mitsuba import MitsubaAdapter

    cy = CyclesAdapter(None)
    assert cy.control("nee_off").name == "cycles:light_sampling=forward"
    assert cy.control("mis_off").name == "cycles:light_sampling=nee"
    assert cy.control("sampler").name == "cycles:pattern=blue_noise"
    assert CyclesAdapter("pattern=blue_noise").control("sampler").name.endswith("pattern=tabulated_sobol")
    assert cy.control("rr_off").options["min_light_bounces"] == 1024
    lx = LuxCoreAdapter(None)
    assert lx.control("rr_off").settings["rrdepth"] == 1000000
    assert lx.control("sampler").settings["sampler"] == "SOBOL"
    assert lx.control("nee_off").settings["lightsampling"] is False
    mi = MitsubaAdapter("scalar_rgb")
    assert mi.control("rr_off").integrator == {"rr": "off"}
    import analytic_cases

    sc = mi.control("rr_off")._scene("mirror_sphere", {"max_depth": 16})
    assert sc.integrator.rr == "off" and sc.integrator.max_depth == 16
    for ad, name in ((mi, "nee_off"), (mi, "f64"), (lx, "mis_off"), (cy, "f64")):
        with pytest.raises(NotTranslatable):
            ad.control(name)
    ref = ReferenceAdapter(mutant="roulette_capped")
    assert ref.control("rr_off").mutant == "roulette_capped" and "rroff" in ref.control("rr_off").settings
    assert isinstance(RowLow().control("f64"), RowLow) and RowLow().control("f64").precision == "f64"
    assert analytic_cases.get("mirror_sphere").expected(max_depth=16).shape[1] == 16


def test_decision_table_of_spp_and_resolution():
    row = diagnose.Line("row", "", "biased", rel_bias=-0.0012, stderr=0.0001)
    moved = diagnose.Line("spp", "", "biased", rel_bias=-0.0048, stderr=0.0002)
    same = diagnose.Line("resolution", "", "biased", rel_bias=-0.0013, stderr=0.0001)
    s = diagnose.sentence(moved, row, {}, 1e-4)
    assert s.startswith("it changes with the sample count") and "1/N" in s
    assert diagnose.sentence(same, row, {}, 1e-4).startswith("the same with the resolution")


@pytest.mark.slow
def test_replica_means_give_the_tail_index_where_no_histogram_is_counted():
    """A renderer without a sample histogram: the tail index of 64 replica means tells the capped roulette
    (index ln(1/0.95)/ln(0.98/0.95) = 1.65 at ρ = 0.98) from correct code (a light tail)."""
    p = {"width": 16, "height": 16, "rho": 0.98}
    t = diagnose.replica_tail(NoHistogram(mutant="roulette_capped"), "interior_sphere", p, 4096, 1, "is")
    assert t["alpha"] < 2.5
    for seed in (1, 2, 3):
        t = diagnose.replica_tail(NoHistogram(), "interior_sphere", p, 4096, seed, "is")
        assert t["alpha"] is None or t["alpha"] > 2.5


@pytest.mark.slow
@pytest.mark.parametrize("seed", [1, 2, 3, 4])
def test_correct_code_reads_no_bias_under_every_control(tmp_path, seed):
    rc, lines = run(tmp_path, "convex_furnace", "--renderer", "planted:correct", "--set", "width=16", "--spp",
                    "256", "--seed", str(seed))
    assert rc == 0
    judged = [ln for ln in lines.values() if ln["verdict"] != "not available"]
    assert len(judged) >= 9
    assert all(ln["verdict"] == "no bias detected" for ln in judged), [(ln["control"], ln["verdict"]) for ln in judged]
    assert not lines["placement"]["sentence"].startswith("the image is")


def test_luxcore_lightsampling_off_disables_every_emitters_light_sampling():
    from fredholm.adapters.luxcore import LuxCoreAdapter

    job = LuxCoreAdapter("lightsampling=off").translate("generalized_furnace", {"width": 8})
    text = json.dumps(job, default=str)
    assert text.count('directlightsampling.type = \\"DISABLED\\"') >= 1
    assert "directlightsampling" not in json.dumps(LuxCoreAdapter(None).translate("generalized_furnace", {"width": 8}),
                                                   default=str)
    with pytest.raises(NotTranslatable, match="environment"):
        LuxCoreAdapter("lightsampling=off").translate("convex_furnace", {"width": 8})
