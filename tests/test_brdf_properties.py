"""The property suite: every real model passes, and each property's closed forms are right."""

import numpy as np
import pytest

from brdfs import oren_nayar, phong, properties as P
from fredholm import brdf_suite


@pytest.fixture(scope="module")
def suite_results(dev):
    return brdf_suite.results(quick=True, seed=0)


def test_every_model_passes_the_quick_suite(suite_results):
    failed = [(r.brdf, r.params, r.property, r.statistic, r.worst) for r in suite_results if not r.passed]
    assert not failed, failed


def test_suite_covers_every_property(suite_results):
    props = {r.property for r in suite_results}
    assert props >= {"finite_nonnegative", "reciprocity", "albedo_le_1", "albedo_known", "chi2_sampling",
                     "lobe_probability", "consistency", "D_normalization", "weak_white_furnace",
                     "fresnel_closed_forms", "fresnel_probe", "twin_agreement", "generalized_reciprocity",
                     "pass_through", "albedo_known_flat", "oracle"}
    assert {r.brdf for r in suite_results} >= {"lambert", "oren_nayar", "phong", "conductor", "dielectric",
                                               "rough_dielectric", "compensated_conductor"}


def test_fujii_closed_form_albedo_matches_quadrature_of_the_twin():
    x, w = np.polynomial.legendre.leggauss(300)
    for mu in (1.0, 0.7, 0.2, 0.01):
        wo = P.direction(mu)
        th, ph = np.meshgrid((x + 1) * np.pi / 4, (x + 1) * np.pi, indexing="ij")
        wi = np.stack([np.sin(th) * np.cos(ph), np.sin(th) * np.sin(ph), np.cos(th)], -1)
        f = oren_nayar.eval([1, 1, 1], [0.8], wi, np.broadcast_to(wo, wi.shape))[..., 0]
        q = np.sum(f * np.cos(th) * np.sin(th) * np.outer(w * np.pi / 4, w * np.pi))
        assert abs(q - float(np.ravel(oren_nayar.albedo(1.0, [0.8], mu))[0])) < 2e-4


def test_phong_albedo_is_rho_at_normal_incidence():
    assert abs(phong.albedo(1.0, [50.0], 1.0) - 1) < 1e-6   # 400² Gauss–Legendre


def test_fresnel_closed_forms():
    r = P.fresnel_closed_forms()
    assert r.passed, r


def test_holm_sidak_decision():
    rs = [P.Result("x", {}, "t", None, 0, p) for p in (1e-6, 0.0004, 0.3, 0.9)]
    brdf_suite.decide(rs, 1e-3)
    assert [r.passed for r in rs] == [False, True, True, True]   # 0.0004 > 1 − (1 − 1e-3)^{1/3}


def test_chi2_rejects_samples_where_pdf_is_zero(dev):
    from brdfs.probe import Probe

    src = """
    INLINE spec bad_eval(const Bsdf* b, real3 wi, real3 wo) { return spec_fill(0); }
    INLINE real bad_pdf(const Bsdf* b, real3 wi, real3 wo) { return (wi.z > 0) ? wi.z * (real)INV_PI : 0; }
    INLINE BsdfSample bad_sample(const Bsdf* b, real3 wo, real3 u) {
        BsdfSample s; s.wi = square_to_sphere(v2(u.x, u.y)); s.pdf = (real)INV_4PI; s.weight = spec_fill(0);
        s.flags = 0; return s; }
    """
    p = Probe.from_source("bad", src, "f32", device=dev)
    r = brdf_suite.decide([P.chi2_sampling(p, p.record(), P.direction(1.0), n=20000)])[0]
    assert not r.passed and "pdf() = 0" in r.detail["outright_failure"]


@pytest.mark.slow
def test_full_suite_1e6_samples(dev):
    res = brdf_suite.results(quick=False, seed=1)
    assert all(r.passed for r in res), [(r.brdf, r.property, r.worst) for r in res if not r.passed]
