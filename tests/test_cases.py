"""The analytic cases' closed forms (float64 checks of the formulas) and the gate's CLI."""

import json
import os
import subprocess
import sys
import xml.etree.ElementTree as ET

import numpy as np
import pytest

import analytic_cases
from analytic_cases import closed_box, convex_furnace, form_factors


def test_parallel_rectangle_closed_form_equals_contour_integral():
    for a, b, h in ((0.5, 0.8, 0.8), (2.0, 0.3, 0.5), (1.0, 1.0, 3.0)):
        p = form_factors.params(geometry="parallel_rect", a=a, b=b, h=h)
        closed = form_factors.form_factor(p)
        contour = form_factors.polygon_form_factor(np.array([[0, 0, h], [a, 0, h], [a, b, h], [0, b, h]], float))
        assert abs(closed - contour) < 1e-12


def test_disk_form_factor_by_quadrature():
    from scipy import integrate

    a, h = 0.5, 0.8
    # F = ∫∫ cos θ cos θ' / (π d²) dA over the disk, in polar coordinates (float64, error bound 1e-10)
    f, err = integrate.quad(lambda r: 2 * np.pi * r * h * h / (np.pi * (r * r + h * h) ** 2), 0, a, epsabs=1e-12)
    assert abs(f - form_factors.form_factor(form_factors.params(geometry="disk", a=a, h=h))) < 1e-10


def test_perpendicular_rectangle_by_quadrature():
    from scipy import integrate

    a, b, c = 0.5, 0.8, 0.8
    # point at the origin, normal +z; rectangle x = a, y ∈ [0, b], z ∈ [0, c], normal −x
    g = lambda z, y: (z / np.sqrt(a * a + y * y + z * z)) * (a / np.sqrt(a * a + y * y + z * z)) / (  # noqa: E731
        np.pi * (a * a + y * y + z * z))
    f, err = integrate.dblquad(g, 0, b, 0, c, epsabs=1e-12)
    p = form_factors.params(geometry="perpendicular_rect", a=a, b=b, h=c)
    assert abs(f - form_factors.form_factor(p)) < 1e-9


def test_furnace_coverage_exact():
    cov = convex_furnace.coverage(16, 2.5, 1.0)
    assert abs(cov.sum() * (2.5 / 16) ** 2 - np.pi) < 1e-12
    k = 256
    xs = (np.arange(16 * k) + 0.5) / (16 * k) * 2.5 - 1.25
    X, Y = np.meshgrid(xs, -xs)
    brute = (X ** 2 + Y ** 2 <= 1).reshape(16, k, 16, k).mean((1, 3))
    assert np.abs(brute - cov).max() < 2e-3  # the brute-force grid's own error


def test_box_direct_area_mean():
    """The area mean of the direct irradiance over the walls is Φ/S_T (all flux lands on the walls)."""
    p = dict(probes=20000, layout_seed=3)
    d = closed_box.direct(**p)
    S = closed_box._probes(closed_box.params(**p))[1]
    assert abs(d.mean() - 4 * np.pi / S) < 5 * d.std() / np.sqrt(d.size)


def test_interior_sphere_per_channel_closed_form():
    """A colour ρ or L_e: each channel is its own scalar Neumann series, L_k,c = L_e,c Σ_{j≤k} ρ_c^j."""
    from analytic_cases import interior_sphere
    from reference_renderer.errors import InputError

    rho, Le = (0.3, 0.6, 0.9), (1.0, 0.5, 0.25)
    for k in (-1, 0, 4):
        e = interior_sphere.expected(rho=rho, Le=Le, max_depth=k, width=3, height=2)
        assert e.shape == (2, 3, 3) and (e == e[:1, :1]).all()
        series = [le * sum(r ** j for j in range(k + 1 if k >= 0 else 2000)) for r, le in zip(rho, Le)]
        assert np.allclose(e[0, 0], series, rtol=1e-12, atol=0)
    # a grey value and a grey triple give the same image and are judged on G alone
    assert np.array_equal(interior_sphere.expected(rho=0.6), interior_sphere.expected(rho=[0.6, 0.6, 0.6]))
    assert interior_sphere.channels(rho=[0.6, 0.6, 0.6]) == (1,)
    assert interior_sphere.channels(rho=0.6, Le=[1, 2, 3]) == (0, 1, 2)
    for bad in ([0.3, 0.6], [0.3, 1.2, 0.5], [0.3, "a", 0.5]):
        with pytest.raises(InputError):
            interior_sphere.params(rho=bad)


def _run(*args):
    return subprocess.run([sys.executable, "-m", "fredholm", *args], capture_output=True, text=True,
                          env={**os.environ, "OPENBLAS_NUM_THREADS": "1"})


def test_cases_json_lists_needs_and_parameters():
    p = _run("cases", "--json")
    assert p.returncode == 0, p.stderr
    d = {c["name"]: c for c in json.loads(p.stdout)}
    assert set(d) == set(analytic_cases.CASES)
    assert "SENSOR_PROBE" in d["closed_box"]["needs"] and "POINT_LIGHTS" in d["closed_box"]["needs"]
    assert d["interior_sphere"]["parameters"]["rho"]["max"] == 1.0


def test_check_subset_writes_json_and_junit(tmp_path):
    p = _run("check", "form_factors", "convex_furnace", "--out", str(tmp_path / "r"), "--json",
             str(tmp_path / "c.json"), "--junit", str(tmp_path / "j.xml"))
    assert p.returncode == 0, p.stdout + p.stderr
    rep = json.loads((tmp_path / "c.json").read_text())
    assert rep["passed"] is True
    for c in rep["cases"]:
        for k in ("name", "passed", "expected_mean", "measured_mean", "z", "p_value", "min_detectable_bias",
                  "seconds"):
            assert k in c
    suite = ET.parse(tmp_path / "j.xml").getroot()
    assert suite.tag == "testsuite" and int(suite.get("failures")) == 0
    # and the variance calibration, its sample-count classes and the efficiency family
    assert len(suite.findall("testcase")) == len(rep["cases"]) + 3
    assert (tmp_path / "r" / "check.md").exists()


def test_check_unknown_case_is_input_error(tmp_path):
    p = _run("check", "no_such_case", "--out", str(tmp_path / "r"))
    assert p.returncode == 2 and len(p.stderr.strip().splitlines()) == 1 and "interior_sphere" in p.stderr


def test_bsdf_furnace_albedo_quadrature_converged():
    """The twins' albedo quadratures used as closed forms agree with twice the nodes to 1e-6."""
    from brdfs import phong

    for mu in (0.05, 0.5, 1.0):
        a = phong.albedo(1.0, [20.0], mu)
        b = phong.albedo(1.0, [20.0], mu, n_a=800, n_phi=800)
        assert abs(float(a) - float(b)) < 1e-6
    from brdfs import microfacet as mf

    for alpha in (1e-4, 0.3):
        for mu in (0.05, 0.7):
            F = lambda c: mf.fresnel_conductor(c, 1.5, 0.3)  # noqa: E731
            a = mf.single_scatter_albedo(0, alpha, mu, F)
            b = mf.single_scatter_albedo(0, alpha, mu, F, n_t=512, n_phi=512)
            assert abs(a - b) < 1e-6, (alpha, mu, a, b)


def test_dielectric_furnace_needs_lossless():
    from reference_renderer.errors import InputError

    with pytest.raises(InputError):
        analytic_cases.get("bsdf_furnace").params(bsdf="dielectric", albedo=0.5)


def test_brdfs_command(tmp_path):
    p = _run("brdfs", "lambert", "mirror", "--quick", "--json", str(tmp_path / "b.json"), "--plots",
             str(tmp_path / "plots"))
    assert p.returncode == 0, p.stdout + p.stderr
    rep = json.loads((tmp_path / "b.json").read_text())
    assert rep["plots"] == [] and not (tmp_path / "plots").exists()   # a pass writes no χ² plot
    assert rep["passed"] is True and {r["brdf"] for r in rep["results"]} >= {"lambert", "mirror"}
    for r in rep["results"]:
        for k in ("brdf", "params", "property", "passed", "statistic", "p_value"):
            assert k in r
    assert "| lambert |" in p.stdout
    p = _run("brdfs", "velvet")
    assert p.returncode == 2 and len(p.stderr.strip().splitlines()) == 1 and "lambert" in p.stderr
