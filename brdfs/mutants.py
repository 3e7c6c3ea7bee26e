"""A catalogue of planted BSDF bugs: each a one-line textual variant of a real model's `.cl` source, applied to
the probe's program (never to the tracer's files), with the property meant to catch it.

`transforms(m)` gives the probe transform (and `twin_transform(m)` the twin's, for a mutant made alike in both);
the harness's `fredholm.brdf_suite.caught(m, seed)` runs the model's
suite on the mutant and returns the failing properties. tests/test_brdf_mutants.py asserts that each mutant is
caught by its property.
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class Mutant:
    name: str
    model: str
    file: str
    old: str
    new: str
    catches: tuple[str, ...]      # properties meant to catch it (any one suffices)
    params: dict
    width: float | None = None
    twin: tuple[str, str] | None = None   # (old, new): the same change in the model's twin (reference_renderer.bsdfs)


CATALOGUE = [
    Mutant("missing_inv_pi", "lambert", "lambert.cl", "mul(b->albedo, (real)INV_PI)", "b->albedo",
           ("consistency", "twin_agreement"), {}),
    Mutant("pdf_1pct_too_large", "phong", "phong.cl", "return (n + 1) * (real)(0.5 * INV_PI)",
           "return (real)1.01 * (n + 1) * (real)(0.5 * INV_PI)", ("chi2_sampling", "albedo_known"),
           {"exponent": 20.0}, 0.5),
    Mutant("sample_alpha_differs", "conductor", "conductor.cl", "mf_sample_visible(dist, alpha, w, u)",
           "mf_sample_visible(dist, alpha * (real)1.1, w, u)", ("chi2_sampling",),
           {"alpha": 0.3, "distribution": 0, "eta": 0.2, "k": 3.0}, 0.6),
    Mutant("non_reciprocal", "oren_nayar", "oren_nayar.cl", "real t = s > 0 ? fmax(ci, co) : 1;",
           "real t = s > 0 ? co : 1;", ("reciprocity",), {"roughness": 1.0}),
    Mutant("fresnel_eta_inverted", "dielectric", "dielectric.cl", "real F = fresnel_dielectric(co, eta);",
           "real F = fresnel_dielectric(co, 1 / eta);", ("fresnel_probe", "lobe_probability"), {"eta": 1.5}),
    Mutant("G1_for_G2", "conductor", "conductor.cl", "mf_G2(dist, alpha, wi, wo) / (4 * wi.z * wo.z)",
           "mf_G1(dist, alpha, wo) / (4 * wi.z * wo.z)", ("reciprocity", "albedo_known"),
           {"alpha": 0.5, "distribution": 1, "eta": 1.5, "k": 0.0}),
    Mutant("weight_missing_cosine", "oren_nayar", "oren_nayar.cl",
           "oren_nayar_eval(b, s.wi, wo), fabs(s.wi.z) / s.pdf)",
           "oren_nayar_eval(b, s.wi, wo), 1 / s.pdf)",
           ("consistency", "albedo_known"), {"roughness": 0.5}),
    Mutant("vndf_wrong_jacobian", "conductor", "conductor.cl",
           "return mf_G1(dist, alpha, wo) * mf_D(dist, alpha, h) / (4 * wo.z);",
           "return mf_G1(dist, alpha, wo) * mf_D(dist, alpha, h) / (4 * wo.z * dot(wo, h));",
           ("chi2_sampling", "consistency"), {"alpha": 0.3, "distribution": 0, "eta": 0.2, "k": 3.0}, 0.6),
    Mutant("energy_gain_0.5pct", "conductor", "conductor.cl", "    return mul(b->albedo, v);",
           "    return mul(b->albedo, v * (real)1.005);", ("albedo_known",),
           {"alpha": 0.2, "distribution": 0, "eta": 0.2, "k": 3.0}),
    Mutant("beckmann_slope_variance", "conductor", "microfacet.cl", "sqrt(-log(1 - u.y))",
           "sqrt(-2 * log(1 - u.y))", ("chi2_sampling",),
           {"alpha": 0.3, "distribution": 1, "eta": 0.2, "k": 3.0}, 0.6),
    # rough dielectric (Walter 2007): the radiance scaling 1/e² of refraction left out (the importance BTDF
    # used for radiance), the refraction Jacobian without its |ω_i·h|, the transmission pdf 1 % too large
    Mutant("missing_eta2", "rough_dielectric", "rough_dielectric.cl", "return mul(b->albedo, v / (e * e));",
           "return mul(b->albedo, v);", ("generalized_reciprocity", "albedo_known", "albedo_le_1"),
           {"alpha": 0.3, "eta": 1.5}, 24),
    Mutant("refraction_jacobian_wrong", "rough_dielectric", "rough_dielectric.cl",
           "return (1 - F) * dvis * oh * fabs(ih) / (den * den);", "return (1 - F) * dvis * oh / (den * den);",
           ("chi2_sampling", "albedo_known"), {"alpha": 0.3, "eta": 1.5}, 24),
    Mutant("transmission_pdf_1pct_too_large", "rough_dielectric", "rough_dielectric.cl",
           "return (1 - F) * dvis * oh * fabs(ih) / (den * den);",
           "return (real)1.01 * (1 - F) * dvis * oh * fabs(ih) / (den * den);", ("chi2_sampling", "albedo_known"),
           {"alpha": 0.3, "eta": 1.5}, 24),
    # Kulla–Conty: the compensation lobe normalised with an E_avg 5 % off (M_avg·1.05), and the mixture pdf
    # without the (1 − q) of the single-scattering lobe
    # the same error in the kernel and in its twin: every property that compares the two passes, the oracle
    # outside the model (brdfs/oracles) does not
    Mutant("sigma_from_degrees", "oren_nayar", "oren_nayar.cl", "real sigma = b->p[0];",
           "real sigma = b->p[0] * (real)(PI / 180);", ("oracle",), {"roughness": 1.0},
           twin=("    sigma = params[0]\n", "    sigma = params[0] * np.pi / 180\n")),
    Mutant("compensation_wrong_Eavg", "compensated_conductor", "compensated_conductor.cl",
           "    real mavg = b->p[4];\n    if (!(mavg > 0)) return f;",
           "    real mavg = b->p[4] * (real)1.05;\n    if (!(mavg > 0)) return f;", ("albedo_known_flat",),
           {"alpha": 1.0, "eta": 0.0, "k": 0.0}),
    Mutant("mixture_pdf_missing_1_minus_q", "compensated_conductor", "compensated_conductor.cl",
           "return (1 - q) * conductor_pdf(b, wi, wo)", "return conductor_pdf(b, wi, wo)",
           ("chi2_sampling",), {"alpha": 1.0, "eta": 0.0, "k": 0.0}),
]
BY_NAME = {m.name: m for m in CATALOGUE}


def twin_transform(m: Mutant):
    """The change of the model's twin source (for reference_renderer.bsdfs.twin_replaced), or None."""
    if m.twin is None:
        return None
    old, new = m.twin

    def f(text):
        if text.count(old) != 1:
            raise ValueError(f"mutant {m.name}: {old!r} not exactly once in the twin of {m.model}")
        return text.replace(old, new)
    return f


def transforms(m: Mutant) -> dict:
    def f(text, m=m):
        if m.old not in text:
            raise ValueError(f"mutant {m.name}: {m.old!r} not in {m.file}")
        return text.replace(m.old, m.new, 1)
    return {m.file: f}
