"""fredholm as a pytest plugin: a renderer's own test suite runs fredholm's gate against that renderer.

Installed with fredholm (entry point `pytest11: fredholm`), and off unless asked for: a project that passes none
of the options below sees no fredholm tests and no change. Asked for, it adds one pytest test per check of the
gate's plan and per BRDF property, with ids a CI log and `-k` can name:

    fredholm::interior_sphere::sphere_rho0.5_rr          a check: one case at one setting and precision
    fredholm::interior_sphere::convergence_slope         log RMSE against log N, when interior_sphere runs
    fredholm::variance_calibration                       the renderer's own per-pixel variances, pooled over
                                                         the checks that ran (after them)
    fredholm::brdfs::lambert[albedo=1]::albedo_known[mu=0.5]   a BRDF property

Options (each also an ini key, `fredholm_renderer = reference` in pytest.ini / [tool.pytest.ini_options]):

    --fredholm-renderer SPEC   the renderer the cases run on: `reference`, `reference:f64`, a registry spec of
                               fredholm.adapters (`exr:DIR` once that adapter is installed), `module:Class` (an
                               Adapter subclass or factory importable from the test run), or any spec a conftest
                               answers in the hook `pytest_fredholm_adapter(config, spec)`
    --fredholm-renderers FILE  a TOML file describing command-line renderers: `--fredholm-renderer cmd:NAME`
                               then runs NAME's command (fredholm/adapters/cmd.py; `cmd:FILE.toml` needs none)
    --fredholm-cases LIST      comma-separated case names or check labels (default: every case of the plan)
    --fredholm-mode quick|full the gate's plan (default quick)
    --fredholm-alpha A         one family-wise false-alarm budget over all the selected fredholm tests (1e-3)
    --fredholm-seed S          the run's seed (default 1); a check's seed depends only on S and its label
                               (fredholm.gate.check_seed), so selecting fewer checks, or a row added to the
                               plan, does not change the others' images
    --fredholm-brdfs LIST      run the BRDF property suite on these models (`all`, or comma-separated names)
    --fredholm-only            run only fredholm's tests, deselecting the project's own
    --fredholm-bsdf-source F   (repeatable) your own OpenCL version of a model file, replacing fredholm's file
                               of the same name (lambert.cl, conductor.cl, microfacet.cl …) in the property
                               suite; or return {name: source} from the hook `pytest_fredholm_bsdf_sources`

The budget: α is split by Šidák between the cases and the BRDF suite when both run (α/2 each, as in
`fredholm check`); the case share is split again by Šidák over the tests the selected checks make (two per
judged channel of a check — the whole-image z-test and the per-pixel Holm–Šidák family — plus the convergence
slope and the variance calibration), counted after `-k`/`-m` deselection; the BRDF share is one Holm–Šidák
step-down over the whole suite of the chosen models.

A check is judged by fredholm.gate.judge, with the renderer's sample-magnitude histogram where its Rendered
carries one (`tail`: the verdict heavy-tailed); its failure names the verdict (non-finite, heavy-tailed,
biased). Where the renderer gives per-pixel variances, each check also gives a variance-calibration term (the
residuals' spread against those variances, fredholm.calibration.residuals), and `variance_calibration` pools
them: it fails when the pooled test rejects, with the ratio (1 when calibrated, ½ for variances 2× too large,
n/(n − 1) for M2/n written for M2/(n − 1)) and what it means; the terminal summary then flags the checks'
verdicts as judged with miscalibrated variances. With no variances (exr:DIR without var.*) it is skipped.
The BRDF suite runs once, during collection (its test ids come from its results), so `--collect-only` with
--fredholm-brdfs takes the suite's time.
"""

from __future__ import annotations

import importlib
from dataclasses import dataclass, field
from pathlib import Path

import pytest

from .brdf_names import result_ids

OPTIONS = (
    # (option, ini key, default, help)
    ("--fredholm-renderer", "fredholm_renderer", None, "run fredholm's analytic cases on this renderer "
     "(reference, reference:f64, exr:DIR, module:Class, or a spec the conftest hook pytest_fredholm_adapter "
     "answers); default: off"),
    ("--fredholm-renderers", "fredholm_renderers", None, "a TOML file of cmd: renderers (command-line renderers) "
     "that --fredholm-renderer cmd:NAME names (docs/cmd.md)"),
    ("--fredholm-cases", "fredholm_cases", None, "comma-separated case names or check labels (default: all)"),
    ("--fredholm-mode", "fredholm_mode", "quick", "the gate's plan: quick (default) or full"),
    ("--fredholm-alpha", "fredholm_alpha", "1e-3", "family-wise false-alarm budget over the fredholm tests"),
    ("--fredholm-seed", "fredholm_seed", "1", "seed of the run (default 1)"),
    ("--fredholm-brdfs", "fredholm_brdfs", None, "run the BRDF property suite on these models (all, or "
     "comma-separated names); default: off"),
)

STATE = pytest.StashKey["_State"]()


@dataclass
class _State:
    adapter: object = None
    alpha_cases: float = 1e-3
    level: float = 1e-3
    seed: int = 1
    mode: str = "quick"
    brdf_report: dict = field(default_factory=dict)
    results: dict = field(default_factory=dict)       # check label -> gate.Result, as the checks run
    calibration: dict | None = None                   # the pooled variance calibration, once it ran


def pytest_addhooks(pluginmanager):
    from . import pytest_hookspecs

    pluginmanager.add_hookspecs(pytest_hookspecs)


def pytest_addoption(parser):
    g = parser.getgroup("fredholm", "fredholm: analytic cases and BRDF properties against your renderer")
    for opt, ini, default, help_ in OPTIONS:
        g.addoption(opt, dest=ini, default=None, help=help_)
        parser.addini(ini, help_, default=default)
    g.addoption("--fredholm-only", action="store_true", default=False,
                help="run only fredholm's tests (the project's own are deselected)")
    g.addoption("--fredholm-bsdf-source", dest="fredholm_bsdf_source", action="append", default=[],
                metavar="FILE.cl", help="your OpenCL version of a model file for the BRDF suite (repeatable)")


def _opt(config, ini: str):
    v = config.getoption(ini)
    return v if v is not None else (config.getini(ini) or None)


def _usage(option: str, problem: str, fix: str):
    return pytest.UsageError(f"{option}: {problem}; {fix}")


def resolve_adapter(config, spec: str):
    """The adapter for a --fredholm-renderer spec: the conftest hook first, then fredholm's registry, then
    `module:Class` (a class or factory called without arguments)."""
    from .adapters import REGISTRY, Adapter, get
    from reference_renderer.errors import InputError

    a = config.hook.pytest_fredholm_adapter(config=config, spec=spec)
    described = _opt(config, "fredholm_renderers")
    if described:
        from .adapters import cmd_renderers

        path = Path(described)
        if not path.is_absolute():   # an ini value is relative to the ini file's directory, an option to the cwd
            path = (config.inipath.parent if config.getoption("fredholm_renderers") is None and config.inipath
                    else config.invocation_params.dir) / path
        try:
            cmd_renderers.describe(cmd_renderers.load(path, "--fredholm-renderers"))
        except InputError as e:
            raise _usage(e.field, e.problem, e.fix) from None
    if a is None:
        kind, _, arg = spec.partition(":")
        if kind in REGISTRY:
            try:
                a = get(spec)
            except InputError as e:
                raise _usage("--fredholm-renderer", e.problem, e.fix) from None
        elif arg:
            try:
                obj = getattr(_import(config, kind), arg)
            except (ImportError, AttributeError) as e:
                raise _usage("--fredholm-renderer", f"cannot load {spec!r} ({e})",
                             "give module:Class importable from the test run or from the directory pytest runs "
                             "in") from None
            a = obj() if callable(obj) and not isinstance(obj, Adapter) else obj
        else:
            raise _usage("--fredholm-renderer", f"unknown renderer {spec!r}",
                         "use " + ", ".join(f"{k}[:ARG]" for k in REGISTRY) + ", module:Class, or answer the "
                         "spec in the conftest hook pytest_fredholm_adapter")
    if not isinstance(a, Adapter):
        raise _usage("--fredholm-renderer", f"{spec!r} gave {type(a).__name__}, which is not an adapter",
                     "return a fredholm.adapters.Adapter (subclass it and implement render_request)")
    if type(a).render_request is Adapter.render_request:
        raise _usage("--fredholm-renderer", f"{spec!r} gave {type(a).__name__}, which has no render_request",
                     "implement render_request(request) -> Rendered (docs/ci.md)")
    ok, why = a.available()
    if not ok:
        raise _usage("--fredholm-renderer", f"{spec!r} is not available here: {why}", "install it or drop the option")
    return a


def _import(config, module: str):
    """The module of a `module:Class` spec, found as `python -m pytest` finds it whichever way pytest was
    started: on the test run's sys.path, else in the directory pytest was invoked from, then its rootdir (plain
    `pytest` does not put the working directory on sys.path; `python -m pytest` does)."""
    import sys

    try:
        return importlib.import_module(module)
    except ModuleNotFoundError as e:
        if e.name != module.partition(".")[0]:
            raise   # the module was found, and something it imports is missing: say that
    for d in dict.fromkeys((config.invocation_params.dir, config.rootpath)):
        if str(d) not in sys.path:
            sys.path.insert(0, str(d))
            try:
                return importlib.import_module(module)
            except ModuleNotFoundError as e:
                sys.path.remove(str(d))
                if e.name != module.partition(".")[0]:
                    raise
    return importlib.import_module(module)


def _enabled(config) -> bool:
    return bool(_opt(config, "fredholm_renderer") or _opt(config, "fredholm_brdfs"))


def _split(text: str | None) -> list[str]:
    return [x.strip() for x in (text or "").split(",") if x.strip()]


def _selected_checks(config, mode: str):
    """The checks of the plan in the --fredholm-cases selection (case names or check labels)."""
    import analytic_cases

    from . import gate

    full = gate.plan(mode)
    want = _split(_opt(config, "fredholm_cases"))
    labels = {c.label for c in full}
    bad = [w for w in want if w not in analytic_cases.CASES and w not in labels]
    if bad:
        raise _usage("--fredholm-cases", f"unknown case or check {bad[0]!r}",
                     "use case names (" + ", ".join(analytic_cases.CASES) + ") or check labels of `fredholm check`")
    return [c for c in full if not want or c.case in want or c.label in want]


@pytest.hookimpl(tryfirst=True)  # before -k / -m deselection, which then applies to fredholm's tests too
def pytest_collection_modifyitems(session, config, items):
    if not _enabled(config):
        return
    from .stats import sidak_level

    mode = _opt(config, "fredholm_mode")
    if mode not in ("quick", "full"):
        raise _usage("--fredholm-mode", f"unknown mode {mode!r}", "use quick or full")
    try:
        alpha, seed = float(_opt(config, "fredholm_alpha")), int(_opt(config, "fredholm_seed"))
    except ValueError as e:
        raise _usage("--fredholm-alpha/--fredholm-seed", str(e), "give a number such as 1e-3 and an integer seed") \
            from None
    if not 0 < alpha < 1:
        raise _usage("--fredholm-alpha", f"{alpha} is outside (0, 1)", "give a budget such as 1e-3")
    if not 0 <= seed < 2 ** 32:
        raise _usage("--fredholm-seed", f"{seed} is outside [0, 2^32)", "give a non-negative 32-bit seed")
    spec, brdfs_opt = _opt(config, "fredholm_renderer"), _opt(config, "fredholm_brdfs")
    st = _State(seed=seed, mode=mode)
    config.stash[STATE] = st
    both = bool(spec) and bool(brdfs_opt)
    share = sidak_level(alpha, 2) if both else alpha
    st.alpha_cases = share
    root = FredholmRoot.from_parent(session, name="fredholm", nodeid="fredholm")
    new = []
    if spec:
        st.adapter = resolve_adapter(config, spec)
        by_case: dict[str, CaseCollector] = {}
        for c in _selected_checks(config, mode):
            col = by_case.get(c.case) or by_case.setdefault(c.case, CaseCollector.from_parent(root, name=c.case))
            new.append(CheckItem.from_parent(col, name=c.label, check=c))
        if "interior_sphere" in by_case:
            new.append(ConvergenceItem.from_parent(by_case["interior_sphere"], name="convergence_slope"))
        if by_case:  # after the checks, whose terms it pools
            new.append(CalibrationItem.from_parent(root, name="variance_calibration"))
    if brdfs_opt:
        new += _brdf_items(config, root, brdfs_opt, share, seed, mode)
    if config.getoption("fredholm_only"):
        config.hook.pytest_deselected(items=list(items))
        items[:] = []
    items.extend(new)


def _brdf_items(config, root, names_opt: str, alpha: float, seed: int, mode: str):
    from reference_renderer import bsdfs

    from . import brdf_suite   # OpenCL, only when the BRDF suite runs

    names = None if names_opt.strip() == "all" else _split(names_opt)
    bad = [n for n in names or [] if n not in bsdfs.names()]
    if bad:
        raise _usage("--fredholm-brdfs", f"unknown BRDF {bad[0]!r}", "use all or some of " + ", ".join(bsdfs.names()))
    sources = dict(config.hook.pytest_fredholm_bsdf_sources(config=config) or {})
    for f in config.getoption("fredholm_bsdf_source") or []:
        p = Path(f)
        if not p.is_file():
            raise _usage("--fredholm-bsdf-source", f"{f!r} is not a file", "give the path of your .cl file")
        sources[p.name] = p.read_text()
    known = {f.name for m in bsdfs.models() for f in m.files()}
    bad = [f for f in sources if f not in known]
    if bad:
        raise _usage("--fredholm-bsdf-source", f"{bad[0]!r} names no file of fredholm's models",
                     "name it after the file it replaces: " + ", ".join(sorted(known)))
    transforms = {f: (lambda _text, s=s: s) for f, s in sources.items()} or None
    rep = brdf_suite.run(names, quick=(mode == "quick"), seed=seed, alpha=alpha, transforms=transforms)
    config.stash[STATE].brdf_report = rep
    out, models = [], {}
    suite = BrdfCollector.from_parent(root, name="brdfs")
    for row, (model, prop) in zip(rep["results"], result_ids(rep["results"])):
        col = models.get(model) or models.setdefault(model, BrdfCollector.from_parent(suite, name=model))
        out.append(BrdfItem.from_parent(col, name=prop, row=row))
    return out


def _plain(d: dict) -> dict:
    """A JSON-safe copy (xdist sends user properties between processes)."""
    return {k: (float(v) if isinstance(v, (float, int)) and not isinstance(v, bool) else v) for k, v in d.items()}


def pytest_configure(config):
    config.addinivalue_line("markers", "fredholm: a test added by fredholm's plugin (a check, the convergence "
                            "slope, the variance calibration, a BRDF property)")
    config.addinivalue_line("markers", "fredholm_case(name): the analytic case a fredholm check renders")
    if _enabled(config):
        config.pluginmanager.register(_Order(), "fredholm-order")
        if config.pluginmanager.hasplugin("dsession") or getattr(config.option, "numprocesses", None):
            config.pluginmanager.register(_XdistCalibration(config), "fredholm-xdist-calibration")


class _Order:
    """After every other plugin's reordering (pytest-randomly shuffles the items): the variance calibration
    moves behind the checks whose terms it pools; the checks keep their seeds (a check's seed depends on its
    label, not on its place in the run)."""

    @pytest.hookimpl(trylast=True)
    def pytest_collection_modifyitems(self, session, config, items):
        cal = [it for it in items if isinstance(it, CalibrationItem)]
        if cal:
            items[:] = [it for it in items if not isinstance(it, CalibrationItem)] + cal


class _XdistCalibration:
    """On an xdist controller: the checks' calibration terms arrive with their reports; pooled once at the end
    at the level the workers computed (the same on every worker: each collects every item), so one
    family-wise α holds whatever the split."""

    def __init__(self, config):
        self.config, self.terms, self.level = config, [], None

    def pytest_runtest_logreport(self, report):
        if report.when != "call":
            return
        props = dict(report.user_properties)
        if "calibration_term" in props and props.get("verdict") != "non-finite":
            self.terms.append(props["calibration_term"])
            self.level = props.get("level", self.level)

    def pytest_sessionfinish(self, session, exitstatus):
        if hasattr(self.config, "workerinput") or not self.terms or self.level is None:
            return
        from . import calibration

        c = calibration.pooled(self.terms, self.level)
        tr = self.config.pluginmanager.get_plugin("terminalreporter")
        line = ("fredholm::variance_calibration (pooled over the workers): "
                + ("passed, " + f"ratio {c['ratio']:.4f} over {c['checks']} checks" if c["passed"]
                   else "FAILED, " + calibration.describe(c, [], of="check")))
        if tr is not None:
            tr.write_sep("-", "fredholm")
            tr.write_line(line)
        if not c["passed"]:
            session.exitstatus = pytest.ExitCode.TESTS_FAILED


def pytest_collection_finish(session):
    """The per-test level over the fredholm tests left after deselection (Šidák)."""
    st = session.config.stash.get(STATE, None)
    if st is None:
        return
    from .gate import tests_per_check
    from .stats import sidak_level

    n = sum(tests_per_check(it.check) if isinstance(it, CheckItem) else 1 for it in session.items
            if isinstance(it, (CheckItem, ConvergenceItem, CalibrationItem)))
    st.level = sidak_level(st.alpha_cases, max(n, 1))


def pytest_terminal_summary(terminalreporter, exitstatus, config):
    """Beside the checks' verdicts: the variance calibration's flag when it rejected."""
    st = config.stash.get(STATE, None)
    if st is None or not st.calibration or st.calibration["passed"]:
        return
    from .calibration import miscalibration_flag

    terminalreporter.write_sep("-", "fredholm")
    terminalreporter.write_line(
        f"fredholm: {miscalibration_flag(st.calibration)}: the verdicts of {len(st.results)} checks "
        f"({', '.join(st.results)}) were judged with per-pixel variances the calibration rejects")


def pytest_report_header(config):
    if not _enabled(config):
        return None
    return (f"fredholm: renderer {_opt(config, 'fredholm_renderer') or '-'}, cases "
            f"{_opt(config, 'fredholm_cases') or 'all'}, brdfs {_opt(config, 'fredholm_brdfs') or '-'}, "
            f"mode {_opt(config, 'fredholm_mode')}, α = {_opt(config, 'fredholm_alpha')}, "
            f"seed {_opt(config, 'fredholm_seed')}")


# ---------------------------------------------------------------------------------------------------------------
class FredholmRoot(pytest.Collector):
    def collect(self):
        return []


class CaseCollector(FredholmRoot):
    pass


class BrdfCollector(FredholmRoot):
    pass


class FredholmFailure(Exception):
    """A fredholm test's verdict: the lines that explain it."""


class _Item(pytest.Item):
    """A fredholm test as other plugins and conftests expect a pytest item to look: it carries the marker
    ``fredholm`` (so ``-m "not fredholm"`` and keyword selection work), an empty fixture list (conftests read
    ``item.fixturenames`` in pytest_collection_modifyitems), its location and report info, and its figures as
    user properties (JUnit XML)."""

    def __init__(self, **kw):
        super().__init__(**kw)
        self.fixturenames: list[str] = []   # fredholm's tests take no fixtures
        self.funcargs: dict = {}
        self.add_marker("fredholm")

    def reportinfo(self):
        # the domain names the test in headlines; pytest's verbose line shows the node id itself unless the id
        # ends with the domain, in which case it turns each '.' of the domain into '::' (a Python module path),
        # so the domain must not be the id's tail: a check's label keeps its dots (sphere_rho0.5_rr)
        return self.path, None, "fredholm: " + self.nodeid.removeprefix("fredholm::")

    def repr_failure(self, excinfo, style=None):
        if isinstance(excinfo.value, FredholmFailure):
            return str(excinfo.value)
        return super().repr_failure(excinfo, style)


class CheckItem(_Item):
    """One check of the gate's plan, judged by fredholm.gate.judge at the run's Šidák level."""

    def __init__(self, *, check, **kw):
        super().__init__(**kw)
        self.check = check
        self.add_marker(pytest.mark.fredholm_case(check.case))

    def runtest(self):
        from . import compare, runner

        st = self.config.stash[STATE]
        # the runner of the gate and compare (fredholm/runner.py): one Request through the adapter interface at
        # the check's seed, the adapter prepared and settled before the timed render, replicated where it asks
        # (a renderer without per-pixel variances), judged by fredholm.gate.judge against the adapter's model
        # (compare.model_of: Mitsuba's rough conductor, say) or the case's closed form; without per-pixel
        # variances the whole-image test takes the between-pixel spread and no per-pixel tests run, and the
        # tail histogram, where the adapter's Rendered carries one, gives the verdict heavy-tailed
        out = runner.run(st.adapter, self.check, st.seed, st.level,
                         runner.Options(model=compare.model_of))
        if out.status in ("not translatable", "skipped"):   # the renderer cannot express the case: say why
            pytest.skip(f"{out.status}: {out.reason}")
        if isinstance(out.error, runner.BadRender):
            raise FredholmFailure(str(out.error))
        out.raise_error()
        res, c, seed = out.result, out.check, out.points[-1]["seed"]
        if out.model not in (None, compare.DEFAULT_MODEL):
            self.user_properties.append(("model", out.model))
        st.results[c.label] = res
        d = res.as_dict()
        for k in ("verdict", "expected_mean", "measured_mean", "z", "p_value", "level", "min_detectable_bias",
                  "pixel_failures", "nan_count", "inf_count"):
            self.user_properties.append((k, d[k]))
        if res.calibration:
            self.user_properties.append(("calibration_ratio", res.calibration["ratio"]))
            # the term itself, for the pooled test wherever it runs (this process, or an xdist controller)
            self.user_properties.append(("calibration_term", _plain(res.calibration)))
        if not res.passed:
            from . import tails

            why = []
            if res.nan_count or res.inf_count:
                why.append(f"{res.nan_count} NaN and {res.inf_count} Inf samples (any fails)")
            if res.verdict == "heavy-tailed":
                t = res.tail
                why.append(f"tail index {t['alpha']:.2f} ± {t['alpha_se']:.2f} from the largest {t['tail_samples']} "
                           f"samples, below {tails.HEAVY_TAIL_INDEX:g}: a sample's variance is infinite or not yet "
                           f"estimable, so σ and z = {res.z:+.2f} cannot be trusted (a better estimator is needed, "
                           f"not more samples)")
            if not (res.p_value >= res.level):
                why.append(f"image mean {res.measured_mean:.6g}, closed form {res.expected_mean:.6g}: "
                           f"z = {res.z:+.2f}, p = {res.p_value:.3g} below the level {res.level:.3g}")
            if res.pixel_failures:
                why.append(f"{res.pixel_failures} of {res.pixel_tests} pixel tiles reject (max |z| "
                           f"{res.worst_pixel_z:.2f}, Holm–Šidák at {res.level:.3g})")
            raise FredholmFailure(
                f"{res.verdict}: {c.case} {c.params} {c.precision} {c.spp} spp seed {seed}: " + "; ".join(why) +
                f". The test detects a relative bias of {100 * res.min_detectable_bias:.3g} % with probability 0.9.")


class CalibrationItem(_Item):
    """The renderer's per-pixel variances, tested once over the checks that ran before it: their residual-spread
    terms pooled by fredholm.calibration.pooled at the run's Šidák level (one test of the split)."""

    def runtest(self):
        from . import calibration

        st = self.config.stash[STATE]
        if hasattr(self.config, "workerinput"):
            # under pytest-xdist each worker sees only its own checks: the controller pools every worker's terms
            # at the end of the session (pytest_sessionfinish) and fails the run if the pooled test rejects
            pytest.skip("variance calibration: pooled over all workers by the xdist controller at session end")
        # non-finite checks (already failed) give no term: their NaN residuals say nothing about the variances
        used = [r for r in st.results.values() if r.calibration and r.verdict != "non-finite"]
        c = calibration.pooled([r.calibration for r in used], st.level)
        if not c["checks"]:
            pytest.skip("variance calibration: no check that ran gave per-pixel variances")
        st.calibration = c
        for k in ("ratio", "z", "p_value", "level", "checks", "dof"):
            self.user_properties.append((k, c[k]))
        if not c["passed"]:
            spp = [r.check.spp for r in used]
            raise FredholmFailure(calibration.describe(c, spp, of="check"))


class ConvergenceItem(_Item):
    """The gate's convergence check (fredholm.gate.convergence_slope) on the renderer: log RMSE against log N
    for the interior sphere (ρ = 0.7, NEE) over independent seeds, slope −½ for an unbiased estimator; a plateau
    (slope above −0.4) means bias."""

    def runtest(self):
        from . import gate, runner
        from .adapters import Request

        st = self.config.stash[STATE]

        def mean(n, seed):
            req = Request(gate.CONVERGENCE_CASE, dict(gate.CONVERGENCE_PARAMS), "", n, None, seed, "f32")
            try:
                return runner.render(st.adapter, req).moments.mean
            except runner.BadRender as exc:
                raise FredholmFailure(str(exc)) from None

        cv = gate.convergence_slope(mean, st.seed)
        self.user_properties.append(("slope", cv["slope"]))
        if not cv["passed"]:
            raise FredholmFailure(f"log RMSE against log N over N = {cv['counts']}: slope {cv['slope']:+.3f}, "
                                  f"expected −0.5 (pass in [−0.6, −0.4]); RMSE {cv['rmse']}")


class BrdfItem(_Item):
    """One BRDF property, decided with the others by the suite's Holm–Šidák step-down."""

    def __init__(self, *, row, **kw):
        super().__init__(**kw)
        self.row = row

    def runtest(self):
        r = self.row
        self.user_properties += [("statistic", r["statistic"]), ("p_value", r["p_value"])]
        if not r["passed"]:
            p = "" if r["p_value"] is None else f", p = {r['p_value']:.3g}"
            raise FredholmFailure(f"{r['brdf']} {r['params']} {r['property']}: statistic {r['statistic']:.4g}{p}; "
                                  f"worst case: {r['worst']}")
