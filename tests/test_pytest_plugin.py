"""fredholm's pytest plugin as a renderer's project meets it: tests/sample_renderer/ (a conftest hook, a
user-defined adapter class, the project's own test) run through pytester. The plugin is off unless asked; it
passes on the reference tracer and fails exactly the test id of a planted bias or a planted BSDF bug."""

from pathlib import Path

import pytest

# pytester's in-process runs forget the modules first imported inside them; numpy (and so everything that
# imports it) cannot be loaded twice in one process, so the plugin's imports happen here, once.
import analytic_cases  # noqa: F401,E402
import brdfs.suite  # noqa: F401,E402
import fredholm.adapters  # noqa: F401,E402
import fredholm.adapters.cmd  # noqa: F401,E402
import fredholm.brdf_suite  # noqa: F401,E402
import fredholm.gate  # noqa: F401,E402
import reference_renderer.render  # noqa: F401,E402

FURNACE = ["fredholm::convex_furnace::" + n for n in
           ("furnace", "furnace_f64", "furnace_bsdf_only", "furnace_white_invisible")]
CAL = "fredholm::variance_calibration"


def _outcomes(rec):
    passed, skipped, failed = rec.listoutcomes()
    return [r.nodeid for r in passed], [r.nodeid for r in failed]


def test_off_by_default(project):
    rec = project.inline_run("-p", "no:cacheprovider")
    passed, failed = _outcomes(rec)
    assert passed == ["test_own.py::test_own_unit_test"] and not failed


def test_cases_pass_on_reference_and_fail_on_planted_bias(project):
    # the reference by its registry spec, and a user's class by module:Class (scale 1: unbiased)
    for spec in ("reference", "my_renderer:ScaledReference"):
        rec = project.inline_run("-p", "no:cacheprovider", "--fredholm-renderer", spec,
                                 "--fredholm-cases", "convex_furnace")
        passed, failed = _outcomes(rec)
        assert not failed, (spec, failed)
        assert sorted(passed) == sorted(FURNACE + [CAL, "test_own.py::test_own_unit_test"]), passed
    # the conftest hook's adapter: 1 % too bright with NEE off; only that check fails, by its id
    rec = project.inline_run("-p", "no:cacheprovider", "--fredholm-renderer", "biased",
                             "--fredholm-cases", "convex_furnace")
    passed, failed = _outcomes(rec)
    assert failed == ["fredholm::convex_furnace::furnace_bsdf_only"], failed
    rep = rec.matchreport("furnace_bsdf_only", when="call")
    assert "closed form" in str(rep.longrepr) and "z = +" in str(rep.longrepr)
    # -k selects fredholm tests like any other
    rec = project.inline_run("-p", "no:cacheprovider", "--fredholm-renderer", "biased",
                             "--fredholm-cases", "convex_furnace", "-k", "furnace_f64")
    assert _outcomes(rec) == (["fredholm::convex_furnace::furnace_f64"], [])
    # --fredholm-only leaves the project's own tests out
    rec = project.inline_run("-p", "no:cacheprovider", "--fredholm-renderer", "reference", "--fredholm-only",
                             "--fredholm-cases", "furnace_white_invisible")
    assert _outcomes(rec) == (["fredholm::convex_furnace::furnace_white_invisible", CAL], [])
    assert len(rec.getcalls("pytest_deselected")[0].items) == 1


def test_brdf_properties_pass_and_fail_on_planted_source(project):
    from brdfs import mutants

    rec = project.inline_run("-p", "no:cacheprovider", "--fredholm-brdfs", "lambert")
    passed, failed = _outcomes(rec)
    assert not failed, failed
    ids = [p for p in passed if p.startswith("fredholm::brdfs::")]
    assert len(ids) == len(set(ids)) == 18   # with lambert::oracle (brdfs/oracles)
    assert "fredholm::brdfs::lambert[albedo=1]::albedo_known[mu=0.5]" in ids
    assert "fredholm::brdfs::lambert[albedo=1]::reciprocity" in ids
    # the user's own lambert.cl, here with the catalogue's planted bug (the 1/π missing from eval)
    m = mutants.BY_NAME["missing_inv_pi"]
    src = (Path(mutants.__file__).parent / "lambert.cl").read_text()
    (project.path / "lambert.cl").write_text(mutants.transforms(m)["lambert.cl"](src))
    rec = project.inline_run("-p", "no:cacheprovider", "--fredholm-brdfs", "lambert",
                             "--fredholm-bsdf-source", "lambert.cl")
    passed, failed = _outcomes(rec)
    caught = {f.rsplit("::", 1)[1].split("[")[0] for f in failed}
    assert caught & set(m.catches), failed
    assert all(f.startswith("fredholm::brdfs::lambert[") for f in failed), failed
    assert "test_own.py::test_own_unit_test" in passed


def test_bad_options_are_usage_errors(project):
    for args, word in ((["--fredholm-renderer", "nosuch"], "--fredholm-renderer"),
                       (["--fredholm-renderer", "reference", "--fredholm-cases", "nosuch"], "--fredholm-cases"),
                       (["--fredholm-renderer", "nomodule:Cls"], "cannot load"),
                       (["--fredholm-renderer", "reference", "--fredholm-alpha", "2"], "--fredholm-alpha")):
        r = project.runpytest_inprocess("-p", "no:cacheprovider", *args)
        assert r.ret == pytest.ExitCode.USAGE_ERROR, (args, r.ret)
        assert word in "\n".join(r.errlines + r.outlines), args


@pytest.mark.parametrize("with_variance", [True, False])
def test_exr_directory_renderer(project, tmp_path, with_variance):
    """`--fredholm-renderer exr:DIR`: a renderer's images, one per check label. Images that scatter about the
    closed form pass; the one planted 1 % too bright fails by its id — with per-pixel variances, and without them
    (then the between-pixel spread is the standard error)."""
    import numpy as np

    from fredholm import gate
    from fredholm.adapters.exr_dir import write_image

    rng = np.random.default_rng(5)
    n = 1024
    for c in gate.plan("quick", ["convex_furnace"]):
        e = analytic_cases.get(c.case).expected(**c.params)
        sd = 0.5 * e + 0.05                       # per-sample standard deviation
        mean = e * (1.01 if c.label == "furnace_bsdf_only" else 1.0) + rng.normal(size=e.shape) * sd / np.sqrt(n)
        write_image(tmp_path / f"{c.label}.exr", mean, sd ** 2 if with_variance else None, spp=n)
    rec = project.inline_run("-p", "no:cacheprovider", "--fredholm-renderer", f"exr:{tmp_path}",
                             "--fredholm-cases", "convex_furnace")
    passed, failed = _outcomes(rec)
    assert failed == ["fredholm::convex_furnace::furnace_bsdf_only"], (failed, passed)
    assert sorted(passed) == sorted([f for f in FURNACE if not f.endswith("bsdf_only")]
                                    + ["test_own.py::test_own_unit_test"] + ([CAL] if with_variance else []))
    # without variances there is nothing to calibrate: the item says so by skipping
    assert [r.nodeid for r in rec.listoutcomes()[1]] == ([] if with_variance else [CAL])


def test_items_behave_like_pytest_items(project):
    """The project's conftest reads item.fixturenames, markers, keywords, location and report info of every
    item in pytest_collection_modifyitems (as real conftests do): fredholm's items answer like ordinary ones,
    and the marker ``fredholm`` selects them or leaves them out."""
    args = ("-p", "no:cacheprovider", "--fredholm-renderer", "reference", "--fredholm-cases", "convex_furnace")
    passed, failed = _outcomes(project.inline_run(*args))
    assert not failed and set(FURNACE) <= set(passed) and "test_own.py::test_own_unit_test" in passed
    passed, failed = _outcomes(project.inline_run(*args, "-m", "not fredholm"))
    assert passed == ["test_own.py::test_own_unit_test"] and not failed
    passed, failed = _outcomes(project.inline_run(*args, "-m", "fredholm_case"))
    assert not failed and set(passed) == set(FURNACE)


def _junit_levels(path):
    import xml.etree.ElementTree as ET

    cases = ET.parse(path).getroot().iter("testcase")
    return {c.get("classname") + "." + c.get("name"): {p.get("name"): p.get("value") for p in c.iter("property")}
            for c in cases}


# the xdist-only split is a subset of the second (the same two workers, shuffled and under a timeout): slow
@pytest.mark.parametrize("extra", [pytest.param(("-n", "2"), id="xdist", marks=pytest.mark.slow),
                                   pytest.param(("-n", "2", "-p", "randomly", "--timeout", "900"),
                                                id="xdist-randomly-timeout")])
def test_under_xdist_randomly_and_timeout(project, extra):
    """Split over two xdist workers, shuffled by pytest-randomly, under pytest-timeout: the same checks pass at
    the same per-test level as in one process (one family-wise α whatever the split: each worker collects every
    item), and the variance calibration is pooled over both workers by the controller."""
    base = ("-p", "no:cacheprovider", "--fredholm-renderer", "reference", "--fredholm-cases", "convex_furnace")
    one = project.runpytest_subprocess(*base, "--junitxml", "one.xml")
    many = project.runpytest_subprocess(*base, *extra, "--junitxml", "many.xml")
    assert one.ret == 0 and many.ret == 0, many.stdout.str()[-3000:]
    a, b = _junit_levels(project.path / "one.xml"), _junit_levels(project.path / "many.xml")
    levels = {k: v["level"] for k, v in a.items() if "convex_furnace" in k}
    assert len(levels) == len(FURNACE) and levels == {k: v["level"] for k, v in b.items() if "convex_furnace" in k}
    assert all(v.get("seen_by_conftest") == "True" for k, v in b.items() if "convex_furnace" in k)
    many.stdout.fnmatch_lines(["*variance_calibration (pooled over the workers): passed*"])


def test_xdist_controller_fails_a_miscalibrated_renderer(project):
    """Variances 2× too large, split over two workers: no worker alone may judge the calibration, and the
    controller's pooled test fails the run with the ratio (≈ ½)."""
    r = project.runpytest_subprocess("-p", "no:cacheprovider", "-n", "2", "--fredholm-renderer", "variance_x2",
                                     "--fredholm-cases", "interior_sphere")
    assert r.ret == 1, r.stdout.str()[-3000:]
    r.stdout.fnmatch_lines(["*variance_calibration (pooled over the workers): FAILED*ratio 0.*"])


# a user's adapter, written into the project as closed_form.py: it renders nothing, so a large check is instant
CLOSED_FORM = '''
import numpy as np

import analytic_cases
from fredholm.adapters import Adapter, Rendered
from reference_renderer.moments import Moments


class ClosedForm(Adapter):
    """The case's closed form with a noise of per-sample variance 0.01 per pixel, as moments of spp samples."""

    name = "closed-form"

    def render_request(self, request):
        e = analytic_cases.get(request.case).expected(**request.params)
        n = request.spp
        mean = e + np.random.default_rng(request.seed).standard_normal(e.shape[:2])[..., None] * (0.01 / n) ** 0.5
        return Rendered(Moments.from_pixel_means(mean, n, np.full(e.shape, 0.01)), 1.0)
'''


def test_verbose_ids_keep_the_dots_of_a_label(project):
    """Under -v the line of a check reads its node id as it is: interior_sphere at ρ = 0.5 is
    `fredholm::interior_sphere::sphere_rho0.5_rr`, not `sphere_rho0::5_rr` (pytest turns each '.' of an item's
    domain into '::' when the id ends with the domain)."""
    (project.path / "closed_form.py").write_text(CLOSED_FORM)
    r = project.runpytest("-p", "no:cacheprovider", "-v", "--fredholm-renderer", "closed_form:ClosedForm",
                          "--fredholm-cases", "sphere_rho0.5_rr", "--fredholm-only")
    out = r.stdout.str()
    assert "fredholm::interior_sphere::sphere_rho0.5_rr PASSED" in out, out
    assert "0::5" not in out, out


def test_plain_pytest_imports_a_module_class_adapter_from_where_it_runs(tmp_path):
    """`pytest` (the console script, which does not put the working directory on sys.path as `python -m pytest`
    does) finds a module:Class adapter in the directory it runs in: the sample renderer's my_renderer.py beside
    a tests/ folder that does not import it. Collection only (a few seconds)."""
    import os
    import shutil
    import subprocess
    import sys

    sample = Path(__file__).parent / "sample_renderer"
    shutil.copy(sample / "my_renderer.py", tmp_path)
    (tmp_path / "tests").mkdir()
    shutil.copy(sample / "test_own.py", tmp_path / "tests")
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
    r = subprocess.run([str(Path(sys.executable).with_name("pytest")), "-p", "no:cacheprovider", "--co", "-q",
                        "--fredholm-renderer", "my_renderer:ScaledReference", "--fredholm-cases", "convex_furnace"],
                       cwd=tmp_path, env=env, capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stdout + r.stderr
    assert "fredholm::convex_furnace::furnace_bsdf_only" in r.stdout and "tests/test_own.py" in r.stdout


def test_cmd_renderer_runs_under_the_plugin(project):
    """A command-line renderer (the stand-in, tests/standin_renderer/) described in the project's TOML file: it
    passes as it is and fails exactly the check's id with every sample 1 % too bright."""
    standin = Path(__file__).parent / "standin_renderer"
    command = f"{{python}} {standin}/standin.py {{scene}} --out {{out}} --spp {{spp}} --seed {{seed}}"
    project.path.joinpath("renderers.toml").write_text(
        f'[plugin_standin]\ncommand = "{command}"\nimage = {{ variance = ["var.R", "var.G", "var.B"] }}\n\n'
        f'[plugin_bright]\ncommand = "{command}"\nenv = {{ STANDIN_SCALE = "1.01" }}\n'
        'image = { variance = ["var.R", "var.G", "var.B"] }\n')
    check = "fredholm::convex_furnace::furnace_bsdf_only"
    for name, want_failed in (("plugin_standin", []), ("plugin_bright", [check])):
        rec = project.inline_run("-p", "no:cacheprovider", "--fredholm-renderers", "renderers.toml",
                                 "--fredholm-renderer", f"cmd:{name}", "--fredholm-cases", "furnace_bsdf_only")
        passed, failed = _outcomes(rec)
        assert failed == want_failed, (name, failed)
        assert set(passed) >= {"test_own.py::test_own_unit_test"} | ({check} if not want_failed else set())
