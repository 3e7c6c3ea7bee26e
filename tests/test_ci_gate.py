"""`fredholm check` as a CI job meets it: exit codes, JUnit XML and JSON, the log summary, and kernel caches
that survive between runs."""

import functools
import json
import os
import subprocess
import sys
import xml.etree.ElementTree as ET

from fredholm import cli, gate

FREDHOLM = [sys.executable, "-m", "fredholm"]


def run(*args, **env):
    """The CLI in a fresh process; an env value of None removes that variable."""
    e = {**os.environ, "OPENBLAS_NUM_THREADS": "1", **env}
    return subprocess.run(FREDHOLM + list(args), capture_output=True, text=True,
                          env={k: v for k, v in e.items() if v is not None})


def test_check_passes_exit_0_with_junit_json_and_a_readable_log(tmp_path):
    out = tmp_path / "ci"  # --junit and --json may live in the --out directory, which the run creates
    p = run("check", "convex_furnace", "--out", str(out), "--junit", str(out / "junit.xml"), "--json",
            str(out / "gate.json"))
    assert p.returncode == 0, p.stdout + p.stderr
    rep = json.loads((out / "gate.json").read_text())
    assert rep == json.loads((out / "check.json").read_text()) and rep["passed"] is True
    names = [c["name"] for c in rep["cases"]]
    assert names == [c.label for c in gate.plan("quick", ["convex_furnace"])]
    suite = ET.parse(out / "junit.xml").getroot()
    cases = suite.findall("testcase")
    # one test case per check, then the run's variance calibration, its sample-count classes and the efficiency
    # family (no convergence check without interior_sphere)
    assert [c.get("name") for c in cases] == names + ["variance_calibration", "variance_calibration_by_count",
                                                      "efficiency"]
    assert int(suite.get("tests")) == len(names) + 3
    assert int(suite.get("failures")) == 0 and not suite.findall("testcase/failure")
    assert all(float(c.get("time")) >= 0 for c in cases)
    assert {p.get("name") for p in suite.findall("properties/property")} >= {"seed", "alpha", "device"}
    # the log: no markdown table, one fixed-width row per check, and the verdict
    lines = p.stdout.splitlines()
    assert not any(line.startswith("|") for line in lines)
    assert all(any(line.startswith(n + " ") for line in lines) for n in names)
    assert "verdict: PASS (4 checks, 0 failed)" in p.stdout and "junit.xml" in lines[-1]
    assert max(len(line) for line in lines[:-1]) <= 120  # the last line names the report files


def test_check_fails_exit_1_naming_the_check(tmp_path, monkeypatch, capsys):
    # a planted tracer bug (NaN BSDF weights on 1 % of the samples) through the command line the CI job runs
    # `fredholm check` calls the runners' run (fredholm/gate/runners.py)
    monkeypatch.setattr(gate.runners, "run", functools.partial(gate.run, mutant="nan_weight"))
    rc = cli.main(["check", "convex_furnace", "--out", str(tmp_path), "--junit", str(tmp_path / "j.xml")])
    out = capsys.readouterr().out
    assert rc == 1 and "verdict: FAIL (4 checks, 4 failed)" in out
    names = [c.label for c in gate.plan("quick", ["convex_furnace"])]
    # each row ends with its verdict: FAIL and what was measured (non-finite: NaN samples)
    assert all(any(line.startswith(n + " ") and line.endswith("FAIL non-finite") for line in out.splitlines())
               for n in names)
    suite = ET.parse(tmp_path / "j.xml").getroot()
    failed = [c.get("name") for c in suite.findall("testcase") if c.find("failure") is not None]
    assert failed == names and int(suite.get("failures")) == 4
    assert all("NaN" in f.get("message") and f.text for f in suite.findall("testcase/failure"))
    assert json.loads((tmp_path / "check.json").read_text())["passed"] is False


def test_junit_one_testcase_per_check_and_brdf_property(dev):
    from fredholm import brdf_suite

    rep = gate.run(seed=1, device=dev, cases=["convex_furnace"])
    brep = brdf_suite.run(["lambert"], quick=True, seed=1)
    rep["brdfs"] = {k: brep[k] for k in ("passed", "alpha", "seconds", "results")}
    suite = ET.fromstring(gate.junit(rep))
    cases = suite.findall("testcase")
    # + the calibration, its sample-count classes and the efficiency family
    assert len(cases) == len(rep["cases"]) + 3 + len(brep["results"]) == int(suite.get("tests"))
    keys = [(c.get("classname"), c.get("name")) for c in cases]
    assert len(set(keys)) == len(keys)  # CI services merge test cases of equal names: each must be unique
    assert ("fredholm.brdfs.lambert", "lambert[albedo=1]::chi2_sampling[mu_o=0.05]") in keys


def test_check_bad_input_exit_2_one_line(tmp_path, capsys):
    p = run("check", "--alpha", "2", "--out", str(tmp_path / "r"))  # one real process, the rest in-process
    err = p.stderr.strip().splitlines()
    assert p.returncode == 2 and len(err) == 1 and "--alpha" in err[0] and "Traceback" not in p.stderr, p.stderr
    for args, field in ((["--junit", str(tmp_path / "no" / "j.xml")], "--junit"), (["no_such_case"], "CASES"),
                        (["--fast"], "unrecognized arguments: --fast"), (["--seed", "-1"], "--seed")):
        rc = cli.main(["check", *args, "--out", str(tmp_path / "r")])
        err = capsys.readouterr().err.strip().splitlines()
        assert rc == 2 and len(err) == 1 and field in err[0], (args, err)
    assert not (tmp_path / "r").exists()


def test_check_without_opencl_exit_3(tmp_path):
    p = run("check", "convex_furnace", "--out", str(tmp_path / "r"), OCL_ICD_VENDORS=str(tmp_path / "none"))
    err = p.stderr.strip().splitlines()
    assert p.returncode == 3 and len(err) == 1 and "OpenCL" in err[0], p.stderr
    assert not (tmp_path / "r" / "check.json").exists()


def test_kernel_cache_survives_between_runs(tmp_path):
    """A second process building the same feature set finds its binaries in FREDHOLM_CACHE_DIR (the directory a
    CI job keeps between runs) and adds nothing to it."""
    cache = tmp_path / "cache"
    args = ("render", "interior_sphere", "--set", "rho=0.3", "--set", "max_depth=2", "--set", "rr=off", "--spp", "1",
            "--width", "4", "--height", "4", "--json")

    def once(name):
        p = run(*args, "--out", str(tmp_path / name), FREDHOLM_CACHE_DIR=str(cache), POCL_CACHE_DIR=None,
                PYOPENCL_NO_CACHE=None)
        assert p.returncode == 0, p.stderr
        # PoCL keeps the binaries (pyopencl leaves source caching to a driver that has one); its temporary
        # files and access stamps are not binaries
        files = {f.relative_to(cache) for f in cache.rglob("*") if f.is_file() and f.suffix == ".so"}
        return files

    files1 = once("a.exr")
    assert files1 and all(f.parts[0] == "pocl" for f in files1), files1
    files2 = once("b.exr")
    assert files2 == files1  # a hit: no new binary (how much faster a hit builds is bench's, not a test's)
