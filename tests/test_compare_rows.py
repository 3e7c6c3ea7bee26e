"""compare's rows with parameters (--set, --plan), the one adapter interface (adapters.Request, prepare and settle
hooks, the older render call), the verdicts that say what was measured (not translatable, failed) and the
report's layout and report.json record. Fast: the adapters here draw images from the closed form with Gaussian
noise (no OpenCL), except where the reference tracer itself is the subject."""

import json
import math
import os
import subprocess
import sys

import numpy as np
import pytest

import analytic_cases
from fredholm import adapters, cli, compare, report
from reference_renderer.errors import InputError
from reference_renderer.moments import Moments


class Noisy(adapters.Adapter):
    """The closed form times `scale` plus Gaussian noise of per-sample variance s2 per pixel, as moments of n
    samples; records every Request and hook call."""

    fixed_output = False

    def __init__(self, name="noisy", scale=1.0, s2=0.04):
        self.name, self.scale, self.s2 = name, scale, s2
        self.requests, self.calls = [], []

    def prepare(self, req):
        self.calls.append(("prepare", req.label))

    def settle(self):
        self.calls.append(("settle", None))

    def render_request(self, req):
        self.requests.append(req)
        self.calls.append(("render", req.label))
        e = analytic_cases.get(req.case).expected(**req.params)
        n = req.count
        rng = np.random.default_rng(req.seed)
        mean = e * self.scale + rng.standard_normal(e.shape[:2])[..., None] * math.sqrt(self.s2 / n)
        z = np.zeros(e.shape, np.uint64)
        return adapters.Rendered(Moments(np.full(e.shape, n, np.uint64), mean, np.full(e.shape, self.s2 * (n - 1)),
                                         z, z.copy()), 1e-4 * n, 0.0, {"precision": "f32"})


class OldStyle(adapters.Adapter):
    """An adapter written against a removed call, render(case, params, spp, seed, precision), only."""

    name = "old-style"

    def render(self, case, params, spp, seed, precision="f32"):
        return Noisy().render_request(adapters.Request(case, params, "", spp, None, seed, precision))


# ---------------------------------------------------------------------------------------------------------------
# labels and rows


def test_labels_are_derived_from_case_and_parameters():
    """One function names every row: the standard rows keep their labels, a --set row is named by what differs
    from the case's COMPARE_BASE, in name order; the label is a file stem."""
    assert [r.label for r in compare.STANDARD] == ["convex_furnace", "generalized_furnace",
                                                 "interior_sphere_rho0.5", "interior_sphere_rho0.9"]
    assert [r.label for r in compare.STIFF] == ["interior_sphere_rho0.99"]
    assert all(r.label == compare.label_of(r.case, r.params) for r in compare.STANDARD + compare.STIFF)
    assert compare.label_of("interior_sphere", {"width": 32, "height": 32, "rho": 0.9, "max_depth": 1}) == \
        "interior_sphere_max_depth1_rho0.9"
    assert compare.label_of("interior_sphere", {"rho": [0.2, 0.4, 0.6], "nee": True, "width": 16}) == \
        "interior_sphere_neetrue_rho0.2-0.4-0.6_width16"
    assert compare.label_of("closed_box", {"source": "a/b c"}) == "closed_box_sourcea-b-c"
    # the same parameters in another order: the same label
    assert compare.label_of("convex_furnace", {"rho": 0.3, "nee": False}) == \
        compare.label_of("convex_furnace", {"nee": False, "rho": 0.3})


def test_set_rows_and_sweeps():
    rows = compare.plan(sets=["interior_sphere.rho=0.5,0.9,0.99", "interior_sphere.max_depth=1"])
    assert [r.label for r in rows] == [f"interior_sphere_max_depth1_rho{x}" for x in ("0.5", "0.9", "0.99")]
    assert rows[2].params == {"width": 32, "height": 32, "rho": 0.99, "max_depth": 1}
    assert rows[0].counts == compare.SERIES
    # a JSON list is one value (an RGB albedo); two lists are a sweep of two; CASES without --set keep their rows
    rows = compare.plan(["convex_furnace"], sets=["interior_sphere.rho=[0.2,0.4,0.6],[0.5,0.5,0.5]"])
    assert [r.params.get("rho") for r in rows] == [[0.2, 0.4, 0.6], [0.5, 0.5, 0.5], None]
    assert rows[-1].label == "convex_furnace"
    # the product of two sweeps
    rows = compare.plan(sets=["convex_furnace.rho=0.3,0.6", "convex_furnace.nee=true,false"])
    assert len(rows) == 4 and len({r.label for r in rows}) == 4


def _plan_file(tmp_path, text):
    p = tmp_path / "plan.toml"
    p.write_text(text)
    return str(p)


PLAN = '''
[[row]]
case = "interior_sphere"
label = "direct_lighting"
parameters = { rho = 0.7, max_depth = 1, rr = "off" }
counts = [8, 32]
[row.renderer.noisy]
counts = [4, 16]
quality = "high"

[[row]]
case = "convex_furnace"
parameters = { rho = 0.3 }
'''


def test_set_and_plan_rows_reach_the_adapter(tmp_path):
    """Every Request carries the row's case, parameters, label, count, seed and, from --plan, the renderer's
    own settings (compare's keys stripped); the adapter's prepare runs once per row before its renders and
    settle before every render."""
    ad = Noisy()
    rows = compare.plan(sets=["interior_sphere.rho=0.6,0.8"], counts=(4, 16))
    rep = compare.run([ad], rows, seed=3, image_metrics=False)
    got = [(q.case, q.params, q.label, q.count) for q in ad.requests]
    want = [(r.case, r.params, r.label, n) for r in rows for n in (4, 16)]
    assert got == want
    assert [r.verdict for r in rep["runs"]] == ["no bias detected"] * 2
    assert ad.calls[:4] == [("prepare", rows[0].label), ("settle", None), ("render", rows[0].label),
                            ("settle", None)]
    assert [c for c in ad.calls if c[0] == "prepare"] == [("prepare", r.label) for r in rows]
    ad = Noisy()
    rows = compare.plan(plan_file=_plan_file(tmp_path, PLAN))
    assert [r.label for r in rows] == ["direct_lighting", "convex_furnace_rho0.3"]
    rep = compare.run([ad], rows, seed=3, image_metrics=False)
    q = ad.requests
    assert [(x.label, x.count) for x in q] == [("direct_lighting", 4), ("direct_lighting", 16)] + [
        ("convex_furnace_rho0.3", n) for n in compare.SERIES]
    assert q[0].params == {"width": 32, "height": 32, "rho": 0.7, "max_depth": 1, "rr": "off"}
    assert q[0].settings == {"quality": "high"} and q[-1].settings == {}
    js = report.to_json(rep, "t")["runs"]
    assert js[0]["label"] == "direct_lighting" and js[0]["parameters"]["max_depth"] == 1


def test_an_adapter_without_render_request_fails_its_rows():
    """render_request(request) is the one render call: an adapter that implements only a method of another name
    is driven by nothing else, and compare reports its rows failed with the method it lacks."""
    rows = [compare.Row("sph", "interior_sphere", {"rho": 0.5, "width": 8, "height": 8}, (4, 8))]
    rep = compare.run([OldStyle()], rows, seed=1, image_metrics=False)
    run = rep["runs"][0]
    assert run.verdict == "failed" and rep["failed_renderers"] == ["old-style"]
    assert run.reason == "NotImplementedError: OldStyle does not implement render_request(request)"
    with pytest.raises(ValueError):
        adapters.Request("convex_furnace", spp=4, samples=(0, 4))


def test_a_render_of_the_wrong_kind_or_resolution_fails_its_row():
    """The runner (fredholm/runner.py) checks what an adapter returns before judging it: not a Rendered, or an
    image of another resolution than the case's, and the row is `failed` with what was wrong."""

    class Small(Noisy):
        def render_request(self, req):
            r = super().render_request(req)
            r.moments = Moments.from_pixel_means(r.moments.mean[:4, :4], req.count)
            return r

    class Bare(Noisy):
        def render_request(self, req):
            return super().render_request(req).moments

    rows = [compare.Row("cf", "convex_furnace", {"width": 8}, (4,))]
    rep = compare.run([Small("small"), Bare("bare")], rows, seed=2, image_metrics=False)
    v = {r.renderer: r for r in rep["runs"]}
    assert v["small"].verdict == "failed" and "image is 4x4; case convex_furnace" in v["small"].reason
    assert v["bare"].reason == "BadRender: the adapter returned Moments, not fredholm.adapters.Rendered"
    assert rep["failed_renderers"] == ["bare", "small"]


def test_reference_adapter_takes_sample_ranges():
    """Request(samples=(a, b)) renders the indices [a, b): the halves [0, n/2) and [n/2, n) merge into [0, n)."""
    ad = adapters.ReferenceAdapter()
    p = {"rho": 0.5, "width": 8, "height": 8}
    whole = adapters.render(ad, adapters.Request("interior_sphere", p, "s", 64, None, 9))
    a = adapters.render(ad, adapters.Request("interior_sphere", p, "s", None, (0, 32), 9))
    b = adapters.render(ad, adapters.Request("interior_sphere", p, "s", None, (32, 64), 9))
    m = a.moments.merge(b.moments)
    assert np.allclose(m.mean, whole.moments.mean, rtol=1e-6, atol=1e-7)
    assert int(m.n.max()) == 64


def test_not_translatable_and_failed_verdicts(tmp_path):
    """A renderer that cannot express the case is `not translatable` with its reason; one that raises is `failed`
    with its error in one line (exit status 4 through the CLI path); report.json holds the record of each."""

    class Refuses(Noisy):
        def render_request(self, req):
            raise adapters.NotTranslatable("motion blur: no keyframed shapes")

    class Crashes(Noisy):
        def render_request(self, req):
            raise RuntimeError("segmentation\nfault in kernel")

    ok, no, bad = Noisy("ok"), Refuses("refuses"), Crashes("crashes")
    rows = [compare.Row("cf", "convex_furnace", {"width": 8}, (4, 16))]
    rep = compare.run([ok, no, bad], rows, seed=2, image_metrics=False)
    v = {r.renderer: r for r in rep["runs"]}
    assert v["refuses"].verdict == "not translatable" and "motion blur" in v["refuses"].verdict_text
    assert v["crashes"].verdict == "failed" and v["crashes"].reason == "RuntimeError: segmentation fault in kernel"
    assert rep["failed_renderers"] == ["crashes"] and rep["biased_renderers"] == []
    paths = report.write(rep, tmp_path, "fredholm compare")
    js = json.loads(paths["json"].read_text())
    keys = {"case", "parameters", "label", "renderer", "verdict", "rel_bias", "stderr", "z", "p_value",
            "min_detectable_bias", "spp", "seconds", "model"}
    for r in js["runs"]:
        assert keys <= set(r), keys - set(r)
    rec = {r["renderer"]: r for r in js["runs"]}
    assert rec["ok"]["model"] == "fredholm closed form" and rec["ok"]["spp"] == 16
    g = v["ok"].gate
    assert rec["ok"]["rel_bias"] == pytest.approx(g["measured_mean"] / g["expected_mean"] - 1)
    assert rec["ok"]["stderr"] == pytest.approx(g["stderr"] / g["expected_mean"])
    assert rec["refuses"]["verdict"] == "not translatable" and rec["refuses"]["rel_bias"] is None
    md = paths["md"].read_text()
    assert "| cf | no bias detected; detects" in md and "| not translatable | failed |" in md
    assert "unbiased" not in md.replace("not a proof of unbiasedness", "")


def test_adapter_model_definition_is_judged_and_recorded():
    """An adapter that names its model definition has it in the record; its expected image, where it differs
    from the case's, is judged (or, while the judge takes no expected image, the row says why not)."""

    class Own(Noisy):
        def model_definition(self, case, params):
            return "Mitsuba's own"

    class Other(Own):
        def expected(self, case, params):
            return analytic_cases.get(case).expected(**params) * 1.01

    rows = [compare.Row("cf", "convex_furnace", {"width": 8}, (16,))]
    rep = compare.run([Own("own"), Other("other", scale=1.01)], rows, seed=2, image_metrics=False)
    v = {r.renderer: r for r in rep["runs"]}
    assert v["own"].summary()["model"] == "Mitsuba's own" and v["own"].verdict == "no bias detected"
    assert v["other"].verdict == "no bias detected"   # 1 % brighter, judged against its own 1 % brighter model


def test_html_leads_with_the_verdict_matrix(tmp_path):
    """The HTML report opens with the matrix (rows × renderers, cells coloured by verdict, bias ± s.e. or the
    detectable bias, each a link to its row's detail), then the error against time; the rows' details (the
    headline figures per renderer), the flags and metrics are folded."""
    rows = [compare.Row("cf", "convex_furnace", {"width": 8}, (16, 64)),
            compare.Row("sph", "interior_sphere", {"rho": 0.5, "width": 8, "height": 8}, (16, 64))]
    rep = compare.run([Noisy("good"), Noisy("bright", scale=1.2)], rows, seed=1)
    page = report.write(rep, tmp_path, "fredholm compare")["html"].read_text()
    i_matrix = page.index('<table class="matrix">')
    i_plot = page.index('alt="error_vs_time.png"')
    i_fold = page.index("<details")
    i_metrics = page.index("Metrics at every sample count")
    assert i_matrix < i_plot < i_fold < page.index("detectable bias (power 0.9)") < i_metrics
    assert page.index("Build flags") > i_fold
    assert f'background:{report.COLOURS["biased"]}" title="biased"><a href="#cf--bright">biased +' in page
    assert f'background:{report.COLOURS["no bias detected"]}" title="no bias detected"><a href="#cf--good">' \
        'no bias detected; detects' in page


# ---------------------------------------------------------------------------------------------------------------
# the command line


def _cli(capsys, *args):
    rc = cli.main(list(args))
    return rc, capsys.readouterr().err


@pytest.mark.parametrize("args, field", [
    (("--set", "rho=0.9"), "--set"),
    (("--set", "interior_sphere.rho"), "--set"),
    (("--set", "nosuch.rho=1"), "--set nosuch.rho"),
    (("--set", "interior_sphere.rho=2"), "--set interior_sphere.rho"),
    (("--set", "interior_sphere.rho=0.5,1.5"), "--set interior_sphere.rho"),
    (("--set", "interior_sphere.colour=1"), "--set interior_sphere.colour"),
    (("--set", "interior_sphere.rho=0.5", "--set", "interior_sphere.rho=0.6"), "--set interior_sphere.rho"),
    (("--detect", "abc"), "--detect"),
    (("--detect", "150%"), "--detect"),
    (("--detect", "0.1%", "--max-seconds", "-3"), "--max-seconds"),
])
def test_cli_bad_rows_exit_2(tmp_path, capsys, args, field):
    out = tmp_path / "r"
    rc, err = _cli(capsys, "compare", "--renderer", "reference", "--out", str(out), "--quiet", *args)
    assert rc == 2, err
    assert len(err.strip().splitlines()) == 1 and field in err and "Traceback" not in err, err
    assert not out.exists()


@pytest.mark.parametrize("text, field", [
    ("[[row]\ncase = 1", "--plan"),
    ("[[row]]\nparameters = { rho = 0.5 }\n", "--plan row[0].case"),
    ("[[row]]\ncase = \"interior_sphere\"\nparamters = { rho = 0.5 }\n", "--plan row[0].paramters"),
    ("[[row]]\ncase = \"interior_sphere\"\nparameters = { rho = 1.5 }\n", "--plan row[0].parameters.rho"),
    ("[[row]]\ncase = \"nosuch\"\n", "--plan row[0].case"),
    ("[[row]]\ncase = \"convex_furnace\"\nlabel = \"a/b\"\n", "--plan row[0].label"),
    ("[[row]]\ncase = \"convex_furnace\"\ncounts = [64, 16]\n", "--plan row[0].counts"),
    ("[[row]]\ncase = \"convex_furnace\"\n[row.renderer.povray]\nspp = 1\n", "renderer.povray"),
    ("[[row]]\ncase = \"convex_furnace\"\n[row.renderer.reference]\nmax_seconds = -1\n",
     "--plan row[0].renderer.reference.max_seconds"),
    ("[[row]]\ncase = \"convex_furnace\"\n[[row]]\ncase = \"convex_furnace\"\n", "--plan"),
    ("title = 1\n", "--plan title"),
])
def test_cli_bad_plan_exit_2(tmp_path, capsys, text, field):
    out = tmp_path / "r"
    rc, err = _cli(capsys, "report", "--plan", _plan_file(tmp_path, text), "--out", str(out), "--quiet")
    assert rc == 2, err
    assert len(err.strip().splitlines()) == 1 and field in err and "Traceback" not in err, err
    assert not out.exists()
    rc, err = _cli(capsys, "report", "--plan", str(tmp_path / "none.toml"), "--out", str(out))
    assert rc == 2 and "no such file" in err


def test_cli_set_and_plan_end_to_end(tmp_path):
    """`fredholm compare --set` through the command line: report.json names each swept row and its parameters."""
    out = tmp_path / "cmp"
    p = subprocess.run([sys.executable, "-m", "fredholm", "compare", "--renderer", "reference",
                        "--set", "interior_sphere.rho=0.3,0.6", "--set", "interior_sphere.width=8",
                        "--set", "interior_sphere.height=8", "--counts", "4,16", "--out", str(out), "--quiet"],
                       capture_output=True, text=True, env={**os.environ, "OPENBLAS_NUM_THREADS": "1"})
    assert p.returncode == 0, p.stderr
    js = json.loads((out / "report.json").read_text())
    assert js["rows"] == ["interior_sphere_height8_rho0.3_width8", "interior_sphere_height8_rho0.6_width8"]
    assert [r["parameters"]["rho"] for r in js["runs"]] == [0.3, 0.6]
    assert all(r["verdict"] == "no bias detected" and r["spp"] == 16 for r in js["runs"])
    assert "interior_sphere_height8_rho0.3_width8" in p.stdout


def test_input_errors_are_not_failures():
    """An adapter's InputError (bad input, e.g. a missing EXR) stays bad input: it is raised, not a `failed` row."""

    class Missing(Noisy):
        def render_request(self, req):
            raise InputError("exr:DIR", "no cf.exr", "write one EXR per row")

    with pytest.raises(InputError, match="cf.exr"):
        compare.run([Missing()], [compare.Row("cf", "convex_furnace", {"width": 8}, (4,))], image_metrics=False)


def test_a_set_for_every_named_case_runs_only_its_rows():
    """`compare convex_furnace --set convex_furnace.width=8`: the one row of the --set, not the standard rows too."""
    rows = compare.plan(["convex_furnace"], sets=["convex_furnace.width=8"])
    assert [(r.case, r.params.get("width")) for r in rows] == [("convex_furnace", 8)]
    both = compare.plan(["convex_furnace", "interior_sphere"], sets=["convex_furnace.width=8"])
    assert {r.case for r in both} == {"convex_furnace", "interior_sphere"} and len(both) > 1


def test_the_renderers_plan_has_the_scale_sweep_and_it_translates():
    """reports/renderers/plan.toml's scale sweep (generalized_furnace at scale 1e-4 … 1e4, interior_point at
    radius 1e-4 and 1e4) loads, and each renderer translates each of its rows exactly where it translates the
    row at scale 1 (translations without the renderers: Mitsuba's description, the Cycles and LuxCore jobs, the
    pbrt-v4 file), with clip planes that bracket the scene (tests/test_scene_export.py)."""
    from pathlib import Path

    from fredholm.adapters import NotTranslatable, get
    from fredholm.adapters import pbrt as pb

    plan = Path(__file__).resolve().parent.parent / "reports" / "renderers" / "plan.toml"
    rows = compare.load_plan(str(plan))
    sweep = {(r.case, r.params.get("scale", r.params.get("radius"))) for r in rows
             if r.case in ("generalized_furnace", "interior_point")}
    assert {1e-4, 1e-2, 1e2, 1e4} <= {s for c, s in sweep if c == "generalized_furnace"}
    assert {1e-4, 1e4} <= {s for c, s in sweep if c == "interior_point"}

    def translates(spec, case, params):
        try:
            if spec == "pbrt":
                pb.translate(analytic_cases.get(case).scene(**params))
            else:
                get(spec).translate(case, params)
        except NotTranslatable:
            return False
        return True

    for r in rows:
        key = "scale" if r.case == "generalized_furnace" else "radius"
        if r.case not in ("generalized_furnace", "interior_point"):
            continue
        unit = {**r.params, key: 1.0}
        for spec in ("mitsuba:scalar_rgb", "cycles", "luxcore", "pbrt"):
            assert translates(spec, r.case, r.params) == translates(spec, r.case, unit), (r.label, spec)
    assert translates("mitsuba:scalar_rgb", "interior_point", {"radius": 1e4})
    assert translates("cycles", "generalized_furnace", {"scale": 1e-4})
