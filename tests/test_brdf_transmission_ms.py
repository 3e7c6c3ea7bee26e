"""The rough dielectric (Walter 2007) and the Kulla–Conty compensated conductor: their closed forms and tables,
parameter ranges, and the χ² failure plot."""

import numpy as np
import pytest

from brdfs import compensated_conductor as cc, microfacet as mf, properties as P, rough_dielectric as rd
from brdfs.probe import Probe
from fredholm import brdf_suite
from reference_renderer.errors import InputError
from reference_renderer.scene import Material


@pytest.mark.parametrize("name,bad", [("rough_dielectric", {"eta": 0.5}), ("rough_dielectric", {"eta": 1.005}),
                                      ("rough_dielectric", {"alpha": 1e-4}), ("rough_dielectric", {"eta": 11}),
                                      ("compensated_conductor", {"alpha": 0.0}),
                                      ("compensated_conductor", {"eta": -1}), ("compensated_conductor", {"k": 11})])
def test_out_of_range_parameters_are_input_errors(dev, name, bad):
    with pytest.raises(InputError, match=list(bad)[0]):
        Probe(name, "f32", dev).record(0.5, **bad)


def test_rough_dielectric_twin_generalized_reciprocity_and_energy():
    """float64: η_i² f(ω_i, ω_o) = η_o² f(ω_o, ω_i) over the whole sphere; the power albedo is ≤ 1 from both
    sides and the radiance albedo is its refracted part scaled by 1/e²."""
    rng = np.random.default_rng(3)
    a, b = P.random_directions(rng, 5000), P.random_directions(rng, 5000)
    for alpha, eta in ((0.3, 1.5), (0.05, 2.4), (1.0, 10.0)):
        n2 = lambda w: np.where(w[:, 2:3] < 0, eta * eta, 1.0)  # noqa: E731
        f1, f2 = n2(a) * rd.eval(1.0, [alpha, eta], a, b), n2(b) * rd.eval(1.0, [alpha, eta], b, a)
        scale = np.maximum(np.maximum(f1, f2), 1e-4 * max(f1.max(), f2.max()))
        assert np.max(np.abs(f1 - f2) / scale) < 1e-9
        for mu in (1.0, 0.3, -0.3, -0.9):
            assert rd.power_albedo(1.0, [alpha, eta], mu) <= 1 + 1e-6
    # η = 1 is no interface: the radiance albedo is exactly 1
    assert rd.albedo(1.0, [0.3, 1.0], 0.5) == 1.0


def test_rough_dielectric_albedo_quadrature_converged():
    """The default nodes against twice as many per piece: below 1e-8 (the pieces are analytic; the bound 1e-6
    against an independent reference is tests/test_quadrature.py's)."""
    for mu in (1.0, 0.5, 0.05, -0.5, -0.9):
        a = rd.power_albedo(1.0, [0.3, 1.5], mu)
        dvis, F, w_r, w_t, e = rd._lobes([0.3, 1.5], mu, 128, 64)
        assert abs(a - float(np.sum(dvis * (F * w_r + (1 - F) * w_t)))) < 1e-8, mu


def test_ideal_reflector_fresnel_is_one(dev):
    """n = k = 0: r_s = r_p = 1 at every angle, in the twin and in microfacet.cl (normal incidence included)."""
    c = np.linspace(0, 1, 101)
    assert np.allclose(mf.fresnel_conductor(c, 0.0, 0.0), 1.0, atol=1e-12)
    p = Probe("compensated_conductor", "f32", dev)
    rec = p.record(1.0, alpha=1e-4, eta=0.0, k=0.0)
    _, w, pdf, _ = p.sample(rec, np.tile([0.0, 0.0, 1.0], (64, 1)), np.full((64, 3), 0.5))
    assert np.isfinite(w).all() and np.allclose(w[:, 0], 1.0, atol=1e-4)


@pytest.mark.parametrize("alpha", [1.0, 0.3, 0.05, 1e-3])
def test_kulla_conty_table_bound_and_average(alpha):
    """The table's stated bound holds at random μ against the quadrature at twice the nodes per piece, and M_avg
    is the exact 2∫M_lin μ dμ of the interpolant (checked by a 2e5-step trapezoid rule)."""
    M, mavg, bound = cc.table(alpha)
    mus = np.random.default_rng(7).uniform(cc.MU0, 1, 12)
    ref = cc._missing_many(alpha, mus, 128, 64)   # microfacet.single_scatter_albedo at twice the nodes
    err = np.abs(ref - cc.interp(M, mus))
    assert (err <= [cc.bound_at(alpha, m) for m in mus]).all() and err.max() <= bound
    x = np.unique(np.concatenate([np.linspace(0, 1, 200001), cc.NODES]))   # trapezoid, nodes included: exact
    y = 2 * x * cc.interp(M, x)                                            # but for O(h²) of the quadratic
    assert abs(float(np.sum((y[1:] + y[:-1]) / 2 * np.diff(x))) - mavg) < 1e-8


def test_kulla_conty_white_albedo_is_flat_and_tinted_matches_mc(dev):
    """Twin: with F ≡ 1 the albedo is 1 − (E − E_lin) (flat to the bound); OpenCL: a tinted RGB conductor's mean
    weight per channel matches the twin's albedo (F_ms non-linear in the tint) within 4.5 standard errors."""
    mat = Material("compensated_conductor", 1.0, {"alpha": 0.5, "eta": 0.0, "k": 0.0})
    pk = cc.pack(mat)
    for mu in (1.0, 0.5, 0.1):
        assert abs(float(cc.albedo(1.0, pk, mu)) - 1) <= cc.bound_at(0.5, mu)
    p = Probe("compensated_conductor", "f32", dev)
    tint = (0.95, 0.7, 0.3)
    rec = p.record(tint, alpha=0.5, eta=0.2, k=3.0)
    n = 200000
    rng = np.random.default_rng(11)
    _, w, _, _ = p.sample(rec, np.tile(P.direction(0.6), (n, 1)), rng.random((n, 3)))
    known = cc.albedo(np.array(tint), list(rec[4:]), 0.6)
    se = w.std(0) / np.sqrt(n)
    assert (np.abs(w.mean(0) - known) < 4.5 * se).all(), (w.mean(0), known, se)


def test_chi2_failure_writes_a_png_and_a_pass_writes_none(dev, tmp_path):
    from brdfs import mutants
    from brdfs.plots import write_failure_plots

    m = mutants.BY_NAME["mixture_pdf_missing_1_minus_q"]
    bad = Probe(m.model, "f32", dev, transforms=mutants.transforms(m))
    good = Probe(m.model, "f32", dev)
    rec = good.record(1.0, **m.params)
    wo = P.direction(0.5, 0.3)
    res = [P.chi2_sampling(good, rec, wo, n=20000, seed=1), P.chi2_sampling(bad, rec, wo, n=20000, seed=1)]
    brdf_suite.decide(res, 1e-3)
    assert res[0].passed and not res[1].passed
    files = write_failure_plots(res, tmp_path / "plots")
    assert len(files) == 1 and res[1].detail["plot"] == files[0] and "plot" not in res[0].detail
    assert open(files[0], "rb").read(8) == b"\x89PNG\r\n\x1a\n"
    assert not list((tmp_path / "plots").glob("*.tmp"))
    clean = tmp_path / "clean"
    assert write_failure_plots(res[:1], clean) == [] and not clean.exists()


def test_furnace_needs_a_disk_for_a_refracting_rough_dielectric():
    import analytic_cases

    case = analytic_cases.get("bsdf_furnace")
    with pytest.raises(InputError, match="geometry"):
        case.params(bsdf="rough_dielectric", albedo=1.0, eta=1.5)
    p = case.params(bsdf="rough_dielectric", albedo=1.0, eta=1.5, geometry="disk", probes=3)
    e = case.expected(**p)[0, :, 0]
    assert e.shape == (6,) and (e[:3] < 1).all() and e[-1] > 1   # from inside at normal incidence: > 1 (η²)
