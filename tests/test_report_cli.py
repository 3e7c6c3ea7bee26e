"""`fredholm report` and `fredholm compare` as a user runs them: the files written, report.json's record and
environment, a planted biased EXR directory named biased with exit status 1."""

import json
import os
import subprocess
import sys

from fredholm import compare

from test_report_verdicts import _planted_dir

FREDHOLM = [sys.executable, "-m", "fredholm"]


def run(*args):
    return subprocess.run(FREDHOLM + list(args), capture_output=True, text=True,
                          env={**os.environ, "OPENBLAS_NUM_THREADS": "1"})


def test_report_and_compare_cli(tmp_path):
    out = tmp_path / "rep"
    p = run("report", "interior_sphere", "--counts", "4,16", "--renderer", "reference", "--out", str(out), "--quiet")
    assert p.returncode == 0, p.stderr
    for f in ("report.html", "report.md", "report.json", "error_vs_time.png", "images_interior_sphere_rho0.5.png"):
        assert (out / f).is_file(), f
    d = json.loads((out / "report.json").read_text())
    env = d["environment"]
    assert env["device"]["platform"] and env["pocl"] and env["packages"]["numpy"]
    r0 = d["runs"][0]
    assert [p["spp"] for p in r0["points"]] == [4, 16] and r0["gate"]["min_detectable_bias"] > 0
    assert r0["info"]["precision"] == "f32" and r0["info"]["build_options"]
    for k in ("rmse", "relmse", "smape", "psnr", "ssim", "flip", "delta_e2000", "efficiency"):
        assert k in r0["points"][0]["metrics"]
    page = (out / "report.html").read_text()
    assert "data:image/png;base64," in page and 'src="http' not in page
    # compare: a planted biased EXR directory is named biased, exit 1
    planted = _planted_dir(tmp_path / "exr", compare.plan(["interior_sphere"]), 1.01, 0)
    p = run("compare", "interior_sphere", "--renderer", f"reference,exr:{planted}", "--counts", "16,64",
            "--out", str(tmp_path / "cmp"), "--quiet")
    assert p.returncode == 1, p.stderr
    assert f"exr:{planted}" in p.stdout and "biased: +" in p.stdout
    md = (tmp_path / "cmp" / "report.md").read_text()
    assert "Biased: exr:" in md
