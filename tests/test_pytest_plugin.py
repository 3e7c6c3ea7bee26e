"""fredholm's pytest plugin as a renderer's project meets it: tests/sample_renderer/ (a conftest hook, a
user-defined adapter class, the project's own test) run through pytester. The plugin is off unless asked; it
passes on the reference tracer and fails exactly the test id of a planted bias or a planted BSDF bug."""

import shutil
from pathlib import Path

import pytest

# pytester's in-process runs forget the modules first imported inside them; numpy (and so everything that
# imports it) cannot be loaded twice in one process, so the plugin's imports happen here, once.
import analytic_cases  # noqa: F401,E402
import brdfs.suite  # noqa: F401,E402
import fredholm.adapters  # noqa: F401,E402
import fredholm.brdf_cli  # noqa: F401,E402
import fredholm.gate  # noqa: F401,E402
import reference_renderer.render  # noqa: F401,E402

SAMPLE = Path(__file__).parent / "sample_renderer"
FURNACE = ["fredholm::convex_furnace::" + n for n in
           ("furnace", "furnace_f64", "furnace_bsdf_only", "furnace_white_invisible")]
CAL = "fredholm::variance_calibration"


@pytest.fixture
def project(pytester):
    for f in SAMPLE.glob("*.py"):
        shutil.copy(f, pytester.path / f.name)
    pytester.syspathinsert()
    return pytester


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
    assert len(ids) == len(set(ids)) == 17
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
