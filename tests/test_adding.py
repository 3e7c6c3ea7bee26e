"""The three "adding" recipes performed as their docs state them, each counted against the number of places the
doc gives (docs/adding-a-case.md, docs/adding-a-bsdf.md, docs/adding-an-adapter.md), each then checked where a
user meets the new thing:

- a case: a throwaway module in a temporary package, discovered by the code that discovers analytic_cases/, is
  listed by `fredholm cases`, rendered by `fredholm render` and judged by `fredholm check` (the gate's derived
  row); its docs/cases.md section is the one other place; a module that breaks the protocol is refused;
- a BSDF: two files in a temporary directory and its registration (`reference_renderer.bsdfs.register`, what the
  registry line does), after which the bsdf_furnace case takes it with its own parameter, the gate's derived row
  judges its furnace (and fails against a wrong expectation), and `fredholm brdfs NAME` passes its properties;
- an adapter: a module in the adapters package (a temporary directory on its path) and its REGISTRY line, after
  which `--renderer` lists and accepts it, `fredholm compare` judges it (and calls a planted 3 % bias biased),
  and its spec is the one line docs/cli.md needs.

Each recipe writes its places through `touch`, so that the places it touched are counted, not asserted."""

from __future__ import annotations

import importlib.util
import json
import re
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest

import analytic_cases
from fredholm import adapters, cli, gate
from fredholm.gate import runners
from reference_renderer import bsdfs
from reference_renderer.render import render

from test_docs_cli import _renderer_help, case_doc_problems, renderer_doc_problems   # tests/ is on sys.path

DOCS = Path(__file__).resolve().parents[1] / "docs"


def doc_places(doc: str) -> tuple[int, list[str]]:
    """(N, the places) of an adding-* doc: the count its "**N places**" states and the first backticked path of
    each item of the numbered list after it."""
    text = (DOCS / doc).read_text()
    m = re.search(r"\*\*(\d+) places\*\*", text)
    assert m, f"{doc} states no '**N places**'"
    items = re.findall(r"^\d+\. `([^`]+)`", text[m.end():].split("\n\n\n")[0].split("\n#")[0], re.M)
    return int(m.group(1)), items


def test_doc_places_reads_each_doc_and_fails_on_a_miscount(tmp_path, monkeypatch):
    """The parser finds the three docs' counts and lists; a doc whose count and list disagree is caught by the
    recipe tests' assert (here: a doc stating 2 places with 3 listed)."""
    for doc in ("adding-a-case.md", "adding-a-bsdf.md", "adding-an-adapter.md"):
        n, items = doc_places(doc)
        assert n == len(items) >= 2, (doc, n, items)
    (tmp_path / "x.md").write_text("A thing is **2 places**:\n\n1. `a.py` — one\n2. `b.md` — two\n3. `c.py` — three\n")
    monkeypatch.setattr(sys.modules[__name__], "DOCS", tmp_path)
    n, items = doc_places("x.md")
    assert (n, items) == (2, ["a.py", "b.md", "c.py"]) and n != len(items)


class Places:
    """The places a recipe touched, as the doc names them (a repository path with <name> in it)."""

    def __init__(self, name: str):
        self.name, self.touched = name, []

    def touch(self, place: str) -> None:
        self.touched.append(place)

    def assert_as_documented(self, doc: str) -> None:
        n, items = doc_places(doc)
        assert [i.replace("<name>", self.name) for i in items] == self.touched and n == len(self.touched), \
            (doc, n, items, self.touched)


# A uniform environment L_env seen past nothing: every pixel is L_env exactly (depth 0, no surface hit).
CASE = '''
"""An empty scene in a uniform environment of radiance L_env: each camera ray escapes and returns L_env, so the
image is L_env everywhere (the rendering equation with no surface: L = L_e of the environment)."""

import numpy as np

from analytic_cases.case import Param, resolve
from reference_renderer.scene import Camera, Environment, Integrator, Scene

NAME = "throwaway_sky"
PARAMETERS = {"L_env": Param(0.75, float, "environment radiance", 0.0, None),
              "width": Param(8, int, "image width", 1, None), "height": Param(8, int, "image height", 1, None)}


def params(**overrides):
    return resolve(NAME, PARAMETERS, overrides)


def scene(**overrides):
    p = params(**overrides)
    return Scene(sensor=Camera(fov=30.0, width=p["width"], height=p["height"]),
                 environment=Environment((p["L_env"],) * 3), integrator=Integrator(max_depth=0, rr="off"))


def expected(**overrides):
    p = params(**overrides)
    return np.full((p["height"], p["width"], 3), p["L_env"], np.float64)
'''


SECTION = """
## `throwaway_sky`

An empty scene in a uniform environment: every pixel is `L_env`. Parameters: `L_env`, `width`, `height`.
"""


@pytest.fixture
def throwaway(tmp_path, monkeypatch):
    places = Places("throwaway_sky")
    pkg = tmp_path / "throwaway_cases"
    pkg.mkdir()
    (pkg / "__init__.py").write_text("")
    (pkg / "throwaway_sky.py").write_text(textwrap.dedent(CASE))
    places.touch("analytic_cases/throwaway_sky.py")
    (pkg / "_helpers.py").write_text("NAME = 'not a case: private modules are skipped'\n")
    monkeypatch.syspath_prepend(str(tmp_path))
    saved = dict(analytic_cases.CASES)
    found = analytic_cases.discover(pkg, "throwaway_cases")
    yield found, places
    analytic_cases.CASES.clear()
    analytic_cases.CASES.update(saved)
    for m in [m for m in sys.modules if m.startswith("throwaway_cases")]:
        del sys.modules[m]


def test_a_new_module_is_a_case(throwaway, capsys, tmp_path):
    found, places = throwaway
    assert [c.NAME for c in found] == ["throwaway_sky"]
    case = analytic_cases.get("throwaway_sky")
    assert case.per_pixel and case.channels() == (1,) and case.delta_e is None   # the protocol's defaults
    assert cli.main(["cases", "--json"]) == 0
    listed = {c["name"]: c for c in json.loads(capsys.readouterr().out)}
    assert listed["throwaway_sky"]["summary"].startswith("An empty scene in a uniform environment")
    assert cli.main(["render", "throwaway_sky", "--spp", "4", "--json", "--out", str(tmp_path / "sky.exr")]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["case"] == "throwaway_sky" and (tmp_path / "sky.exr").is_file()
    # `fredholm check` judges it in the row the plan derives for a case no row of QUICK renders
    assert [c.label for c in gate.plan("quick", ["throwaway_sky"])] == ["throwaway_sky"]
    assert cli.main(["check", "throwaway_sky", "--out", str(tmp_path / "gate")]) == 0
    assert "verdict: PASS (1 checks, 0 failed)" in capsys.readouterr().out
    # the other place: docs/cases.md's section, which the docs check asks for until it is written
    docs = (DOCS / "cases.md").read_text()
    assert case_doc_problems(docs) == ["no section `throwaway_sky`"]
    assert case_doc_problems(docs + SECTION) == []
    places.touch("docs/cases.md")
    places.assert_as_documented("adding-a-case.md")


def test_the_gate_judges_it_from_a_plan_row(throwaway):
    case = analytic_cases.get("throwaway_sky")
    check = gate.Check("sky", "throwaway_sky", {"L_env": 0.75}, "f32", 16)
    r = render(case.scene(L_env=0.75), 16, seed=3)
    assert gate.judge(check, r.moments, 1e-3, 0.0).passed
    planted = render(case.scene(L_env=0.76), 16, seed=3)          # 1.3 % too bright: no variance to hide in
    assert not gate.judge(check, planted.moments, 1e-3, 0.0).passed


def test_a_module_that_breaks_the_protocol_is_refused(tmp_path, monkeypatch):
    pkg = tmp_path / "broken_cases"
    pkg.mkdir()
    (pkg / "__init__.py").write_text("")
    (pkg / "half.py").write_text('"""Half a case."""\nNAME = "half"\nPARAMETERS = {}\n')
    monkeypatch.syspath_prepend(str(tmp_path))
    saved = dict(analytic_cases.CASES)
    try:
        with pytest.raises(TypeError, match="lacks params, scene, expected"):
            analytic_cases.discover(pkg, "broken_cases")
    finally:
        analytic_cases.CASES.clear()
        analytic_cases.CASES.update(saved)
        sys.modules.pop("broken_cases.half", None)
        sys.modules.pop("broken_cases", None)


# ---- a BSDF: Lambert scaled by a parameter of its own, `scale` (docs/adding-a-bsdf.md)
BSDF = "scaled_lambert"
BSDF_TWIN = '''"""Lambert scaled by a factor of its own (a test's throwaway model): f = scale ρ/π on the same side.

========  =======  ============  ==========
name      default  valid range   meaning
========  =======  ============  ==========
albedo    0.5      [0, 1] RGB    rho
scale     1        [0, 1]        a factor on the albedo
========  =======  ============  ==========
"""
import numpy as np

from brdfs import _params, plans

NAME = "scaled_lambert"
PARAMS = {"scale": _params.Spec(1.0, 0.0, 1.0, "a factor on the albedo")}
DEPS = ()


def check(material, path):
    _params.read_all(material, path, PARAMS)


def pack(material):
    return _params.read_all(material, "material", PARAMS)


def eval(albedo, params, wi, wo):
    same = (np.asarray(wi)[..., 2] * np.asarray(wo)[..., 2]) > 0
    return np.where(same[..., None], params[0] * np.asarray(albedo, np.float64) / np.pi, 0.0)


def pdf(params, wi, wo):
    same = (np.asarray(wi)[..., 2] * np.asarray(wo)[..., 2]) > 0
    return np.where(same, np.abs(np.asarray(wi)[..., 2]) / np.pi, 0.0)


def albedo(rho, params, mu):
    return np.broadcast_to(params[0] * np.asarray(rho, np.float64), np.shape(mu) + np.shape(rho))


PLAN = plans.Plan(configs=(plans.Config({"scale": 0.5}),),
                  properties=lambda c: plans.reflection(c, known=lambda mu: float(albedo(1.0, c.params, mu))),
                  furnace=(plans.Furnace({"scale": 1.0}, lossless=True),))
'''


def _scaled_cl(text: str) -> str:
    return (text.replace("lambert_", f"{BSDF}_")
            .replace("mul(b->albedo, (real)INV_PI)", "mul(mul(b->albedo, b->p[0]), (real)INV_PI)")
            .replace("s.weight = (s.pdf > 0) ? b->albedo :", "s.weight = (s.pdf > 0) ? mul(b->albedo, b->p[0]) :"))


@pytest.fixture(scope="module")
def new_bsdf(tmp_path_factory):
    from brdfs import HERE

    places, d = Places(BSDF), tmp_path_factory.mktemp("bsdf")
    cl = _scaled_cl((HERE / "lambert.cl").read_text())
    assert cl.count("b->p[0]") == 2
    (d / f"{BSDF}.cl").write_text(cl)
    places.touch(f"brdfs/{BSDF}.cl")
    (d / f"{BSDF}.py").write_text(BSDF_TWIN)
    places.touch(f"brdfs/{BSDF}.py")
    spec = importlib.util.spec_from_file_location(BSDF, d / f"{BSDF}.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    model = bsdfs.register(mod)   # what the line in brdfs/registry.py's MODELS does for an installed model
    places.touch("brdfs/registry.py")
    yield model, places
    bsdfs.unregister(BSDF)


def test_a_new_bsdf_is_three_places_and_a_furnace_row(new_bsdf, capsys, tmp_path):
    model, places = new_bsdf
    places.assert_as_documented("adding-a-bsdf.md")
    # bsdf_furnace takes it with its own parameter, read from its declaration
    assert cli.main(["cases", "--json"]) == 0
    furnace = {c["name"]: c for c in json.loads(capsys.readouterr().out)}["bsdf_furnace"]["parameters"]
    assert BSDF in furnace["bsdf"]["choices"] and furnace["scale"] == {
        "default": 1.0, "doc": f"a factor on the albedo ({BSDF})", "min": 0.0, "max": 1.0, "choices": None}
    case = analytic_cases.get("bsdf_furnace")
    with pytest.raises(Exception, match=r"scale: 1.5 is outside \[0.0, 1.0\]"):
        case.params(bsdf=BSDF, scale=1.5)
    assert np.allclose(case.expected(bsdf=BSDF, scale=0.5, probes=4)[:4, 0], 0.8 * 0.5)
    # the gate judges its furnace in the row the plan derives for a model no row names
    row = next(c for c in gate.plan("quick", ["bsdf_furnace"]) if c.label == f"bsdf_furnace_{BSDF}")
    assert row.params == {"bsdf": BSDF}
    rendered, _, _ = runners.queue_check(row, seed=1).fetch()   # the row's two halves merged, as `fredholm check`
    res = gate.judge(row, rendered.moments, 1e-4, 0.0)
    assert res.passed, (res.z, res.expected_mean, res.measured_mean)
    # against a closed form 3 % off (the model judged at scale 0.97) the same render fails
    wrong = gate.Check(row.label, row.case, {**row.params, "scale": 0.97}, row.precision, row.spp)
    assert not gate.judge(wrong, rendered.moments, 1e-4, 0.0).passed


def test_registered_model_gets_the_next_id_and_a_dispatch_case(new_bsdf):
    model, _ = new_bsdf
    assert model.type_id == len(bsdfs.names()) - 1 and bsdfs.names()[-1] == BSDF
    prelude = bsdfs.dispatch_prelude([BSDF])
    assert f"#define BSDF_ID_SCALED_LAMBERT {model.type_id}" in prelude
    assert f"X({BSDF}, BSDF_ID_SCALED_LAMBERT)" in prelude and "X(lambert," not in prelude
    with pytest.raises(ValueError, match="twice"):
        bsdfs.register(model.twin)


def _furnace(typ, **params):
    from reference_renderer.scene import Camera, Environment, Integrator, Material, Scene, Sphere

    return Scene(sensor=Camera(type="orthographic", position=(0, 0, 3), look_at=(0, 0, 0), view_width=2.5,
                               width=12, height=12),
                 materials={"m": Material(typ, albedo=(0.9, 0.6, 0.3), params=params)},
                 shapes=[Sphere(radius=1.0, material="m")],
                 environment=Environment(0.7), integrator=Integrator(nee=False, max_depth=16)).validate()


def test_new_model_at_scale_1_renders_the_image_of_lambert(dev, new_bsdf):
    """At its default scale 1 the model is Lambert (× 1.0 is exact in IEEE arithmetic): the same bits."""
    a, b = render(_furnace("lambert"), 32, seed=5, device=dev), render(_furnace(BSDF), 32, seed=5, device=dev)
    assert f"-DBSDF_{BSDF.upper()}" in b.build.options and "-DBSDF_LAMBERT" not in b.build.options
    assert np.array_equal(a.moments.mean, b.moments.mean) and np.array_equal(a.moments.m2, b.moments.m2)
    assert a.vertices == b.vertices and (a.moments.mean < 0.7).all()


def test_scene_json_takes_the_model_and_names_it_when_unknown(new_bsdf):
    from reference_renderer.errors import InputError
    from reference_renderer.scene import scene_from_dict

    d = {"materials": {"m": {"type": BSDF, "albedo": 0.5, "scale": 0.5}},
         "shapes": [{"type": "sphere", "material": "m"}], "camera": {}}
    assert scene_from_dict(d).materials["m"].type == BSDF
    d["materials"]["m"]["scale"] = 2.0
    with pytest.raises(InputError, match="materials.m.scale"):
        scene_from_dict(d)
    d["materials"]["m"]["type"] = "scaled_lambertt"
    with pytest.raises(InputError, match=f"materials.m.type.*{BSDF}"):
        scene_from_dict(d)


def test_a_new_bsdf_passes_its_properties_and_the_suite_catches_a_planted_bug(new_bsdf, capsys):
    """`fredholm brdfs NAME` runs the model's own plan and passes; the same plan with the eval's 1/π dropped
    (f π times too large) fails."""
    from fredholm import brdf_suite

    assert cli.main(["brdfs", BSDF, "--quick"]) == 0
    out = capsys.readouterr().out
    mine = {line.split("|")[3].strip() for line in out.splitlines() if line.startswith(f"| {BSDF} |")}
    assert mine >= {"finite_nonnegative", "consistency", "reciprocity", "twin_agreement", "albedo_le_1",
                    "albedo_known", "chi2_sampling"}, out
    bug = {f"{BSDF}.cl": lambda t: t.replace("mul(mul(b->albedo, b->p[0]), (real)INV_PI)",
                                             "mul(b->albedo, b->p[0])")}
    failed = {r.property for r in brdf_suite.results([BSDF], quick=True, seed=0, transforms=bug) if not r.passed}
    assert failed & {"consistency", "twin_agreement"}, failed


# ---- an adapter: the reference tracer under another name, with a planted bias (docs/adding-an-adapter.md)
ADAPTER = "toy"
ADAPTER_MODULE = '''"""`toy[:bright]` — the reference tracer under another name (a test's throwaway adapter); `toy:bright`
scales every sample by 1.03 (a planted 3 % bias)."""
import analytic_cases
from reference_renderer.render import render

from fredholm.adapters.base import Adapter, Rendered


class ToyAdapter(Adapter):
    def __init__(self, arg=None):
        self.gain = 1.03 if arg == "bright" else 1.0
        self.name = "toy" + (f":{arg}" if arg else "")

    def render_request(self, req):
        r = render(analytic_cases.get(req.case).scene(**req.params), samples=req.sample_range, seed=req.seed,
                   precision=req.precision)
        m = r.moments
        m.mean, m.m2 = m.mean * self.gain, m.m2 * self.gain ** 2
        return Rendered(m, r.render_seconds, r.build.seconds, {"renderer": "toy", "gain": self.gain})
'''


@pytest.fixture
def new_adapter(tmp_path, monkeypatch):
    places, d = Places(ADAPTER), tmp_path / "adapters"
    d.mkdir()
    (d / f"{ADAPTER}.py").write_text(ADAPTER_MODULE)    # a module of the package: its path has d on it
    monkeypatch.setattr(adapters, "__path__", [*adapters.__path__, str(d)])
    places.touch(f"fredholm/adapters/{ADAPTER}.py")
    monkeypatch.setitem(adapters.REGISTRY, ADAPTER,
                        adapters.Entry("toy:ToyAdapter", "toy[:bright]", "a test's throwaway renderer"))
    places.touch("fredholm/adapters/__init__.py")
    yield places
    sys.modules.pop(f"fredholm.adapters.{ADAPTER}", None)


def test_a_new_adapter_is_three_places_and_a_renderer(new_adapter, tmp_path):
    assert "toy[:bright] (a test's throwaway renderer)" in _renderer_help()   # the help follows the registry
    out = tmp_path / "cmp"
    rc = cli.main(["compare", "convex_furnace", "--renderer", "toy,toy:bright", "--counts", "64", "--out", str(out),
                   "--quiet"])
    verdicts: dict[str, set] = {}
    for r in json.loads((out / "report.json").read_text())["runs"]:
        verdicts.setdefault(r["renderer"], set()).add(r["verdict"])
    assert verdicts == {"toy": {"no bias detected"}, "toy:bright": {"biased"}}, verdicts
    assert rc == 1   # a renderer named biased
    # the third place: docs/cli.md's --renderer row, which the docs check asks for until it names the spec
    docs = (DOCS / "cli.md").read_text()
    assert renderer_doc_problems(docs, _renderer_help(), [ADAPTER]) == ["docs/cli.md: --renderer does not list toy"]
    row = next(line for line in docs.splitlines() if line.startswith("| `--renderer SPECS` | required"))
    assert renderer_doc_problems(docs.replace(row, row.removesuffix(" |") + ", `toy[:bright]` |"), _renderer_help(),
                                 [ADAPTER]) == []
    new_adapter.touch("docs/cli.md")
    new_adapter.assert_as_documented("adding-an-adapter.md")
