"""Rough dielectric (GGX, Walter et al. 2007), the float64 twin of ``rough_dielectric.cl``.

Reflection f_r = F D G₂ / (4 |cos θ_i| |cos θ_o|) and refraction
f_t = (1 − F) D G₂ |ω_i·h| |ω_o·h| / (|cos θ_i| |cos θ_o| (ω_i·h + (ω_o·h)/e)²) / e², with e the index of ω_i's
side over ω_o's side, h the generalized half vector (Walter eqs. 16, 20, 21), D GGX, G₂ height-correlated Smith,
F the unpolarized dielectric Fresnel reflectance (1 under total internal reflection). Radiance transport: the
factor 1/e² is the radiance scaling across the interface, and f obeys the generalized reciprocity
f(ω_i, ω_o)/η_o² = f(ω_o, ω_i)/η_i² (Veach 1997 eq. 5.14). Sampling: GGX visible normals of ω_o, then reflect
with probability F, refract otherwise; weights G₂/G₁ and G₂/(G₁ e²). η = 1 is no interface: the delta
pass-through ω_i = −ω_o with weight 1 (eval and pdf 0).

========  =======  ============  ==========================================================================
name      default  valid range   meaning and source
========  =======  ============  ==========================================================================
albedo    1        [0, 1] RGB    a tint multiplying both lobes (1 for a clear dielectric)
alpha     0.3      [1e-3, 1]     GGX roughness α (Walter et al. 2007 eq. 33). Below 1e-3 the refraction
                                 lobe's peak is narrower than fp32 can place h: use ``dielectric``
eta       1.5      [1, 10]       index inside (z < 0) over outside (Born & Wolf §1.5); exactly 1 is the
                                 pass-through, (1, 1.01) is refused (the refraction lobe's width α(η−1)/η
                                 collapses below fp32 resolution of h = ω_o + η ω_i)
========  =======  ============  ==========================================================================

Known albedo (what sample() weights average to, the radiance albedo): by Gauss–Legendre quadrature over
microfacet normals of the visible-normal density times the two lobes' weights (`albedo`), on pieces split at
the lobes' kinks (`_cuts`: the mirror and refracted directions' horizons, total internal reflection), error
≤ 1e-6 at every μ (measured ≤ 1e-8 against an adaptive reference, tests/test_quadrature.py). Energy: the power
albedo ∫ f(ω, ω') |cos θ'| dω' ≤ 1 — by reciprocity, the sampled weights with each transmission sample
multiplied by e² (`power_albedo`).
"""

from __future__ import annotations

import numpy as np

from reference_renderer.errors import InputError

from . import _params, microfacet as mf, plans, properties as P

NAME = "rough_dielectric"
PARAMS = {"alpha": _params.Spec(0.3, 1e-3, 1.0, "microfacet roughness α"),
          "eta": _params.Spec(1.5, 1.0, 10.0, "dielectric index η (vacuum outside)")}
DEPS: tuple[str, ...] = ("microfacet.cl",)
MICROFACET = True
TRANSMISSIVE = True


def _read(material, path):
    alpha, eta = _params.read_all(material, path, PARAMS)
    if 1.0 < eta < 1.01:
        raise InputError(f"{path}.eta", f"{eta:g} is in (1, 1.01), where the refraction lobe is narrower than fp32",
                         "use eta = 1 (no interface) or eta >= 1.01")
    return alpha, eta


def check(material, path: str) -> None:
    _read(material, path)


def pack(material) -> list[float]:
    return list(_read(material, "material"))


def _frame(params, wi, wo):
    """Relative index e (ω_i's side over ω_o's), and the pair mirrored so that ω_o.z > 0."""
    eta = params[1]
    wi, wo = np.asarray(wi, np.float64), np.asarray(wo, np.float64)
    wi, wo = np.broadcast_arrays(wi, wo)
    s = np.where(wo[..., 2] < 0, -1.0, 1.0)
    e = np.where(s > 0, eta, 1 / eta)
    fl = lambda w: np.stack([w[..., 0], w[..., 1], s * w[..., 2]], -1)  # noqa: E731
    wi, wo = fl(wi), fl(wo)
    refr = wi[..., 2] < 0
    h = np.where(refr[..., None], wo + e[..., None] * wi, wi + wo)
    with np.errstate(invalid="ignore", divide="ignore"):
        h = h / np.linalg.norm(h, axis=-1, keepdims=True)
    h = np.where(h[..., 2:3] < 0, -h, h)
    oh, ih = np.sum(wo * h, -1), np.sum(wi * h, -1)
    ok = (oh > 0) & (ih * wi[..., 2] > 0) & (wo[..., 2] != 0) & (wi[..., 2] != 0) & (eta != 1)
    return e, wi, wo, h, oh, ih, refr, ok


def well_conditioned(params, wi, wo, margin=1e-2, margin_t=5e-2):
    """Pairs whose value fp32 can reproduce: |ω_i·h|, |ω_o·h| ≥ margin and, for refraction, cos θ_t on the
    microfacet ≥ margin_t from total internal reflection (at cos θ_t = 0.01 fp32 inputs move f by ~4e-3). Near those edges f is ill-conditioned (the condition
    number grows like 1/|ω·h| and 1/cos²θ_t: cos θ_t = √(1 − sin²θ_t) of a cancellation), so the inputs'
    fp32 rounding alone moves it by more than any fixed relative tolerance."""
    e, wi, wo, h, oh, ih, refr, ok = _frame(params, wi, wo)
    s2t = (1 - np.clip(oh, 0, 1) ** 2) / (e * e)
    return (np.abs(oh) >= margin) & (np.abs(ih) >= margin) & (np.sqrt(np.maximum(0, 1 - s2t)) >= margin_t)


def eval(albedo, params, wi, wo):
    alpha = params[0]
    e, wi, wo, h, oh, ih, refr, ok = _frame(params, wi, wo)
    with np.errstate(invalid="ignore", divide="ignore"):
        F = mf.fresnel_dielectric(np.clip(oh, 0, 1), e)
        DG = mf.D(mf.GGX, alpha, h) * mf.G2(mf.GGX, alpha, wi, wo)
        fr = F * DG / (4 * wi[..., 2] * wo[..., 2])
        den = ih + oh / e
        ft = (1 - F) * DG * np.abs(ih) * oh / (np.abs(wi[..., 2]) * wo[..., 2] * den * den) / (e * e)
    v = np.where(ok, np.where(refr, ft, fr), 0.0)
    return np.asarray(albedo, np.float64) * v[..., None]


def pdf(params, wi, wo):
    alpha = params[0]
    e, wi, wo, h, oh, ih, refr, ok = _frame(params, wi, wo)
    with np.errstate(invalid="ignore", divide="ignore"):
        F = mf.fresnel_dielectric(np.clip(oh, 0, 1), e)
        dvis = mf.G1(mf.GGX, alpha, wo) * mf.D(mf.GGX, alpha, h) / wo[..., 2]
        den = ih + oh / e
        v = np.where(refr, (1 - F) * dvis * oh * np.abs(ih) / (den * den), F * dvis / 4)
    return np.where(ok, v, 0.0)


def _cuts(mu, e):
    """Breakpoints in θ of the two lobes' integrands on each azimuth φ, and the azimuths where one appears or
    vanishes. With ω_o·m = R cos(θ − β) (`microfacet.visible_tilt`): the mirror direction's horizon θ_v/2;
    from the denser side (e < 1), total internal reflection at ω_o·m = c₀ = √(1 − e²), where F and the
    refracted weight have square-root kinks (θ = β ± arccos(c₀/R), present for R > c₀: the events
    cos φ = ±√(c₀² − μ²)/sin θ_o); and the refracted direction's horizon: ω_t horizontal makes m ∥ ω_o + e ω_t,
    whose azimuth is φ when e sin(ψ − φ) = sin θ_o sin φ, so tan θ = (sin θ_o cos φ ± √(e² − sin²θ_o sin²φ))/μ
    (present for e ≥ sin θ_o |sin φ|: the events sin φ = e/sin θ_o). Candidates that are not edges of the
    support in a given configuration are harmless extra breakpoints."""
    so = np.sqrt(max(0.0, 1 - mu * mu))
    events = mf.cos_events(mu, np.sqrt(1 - e * e)) if e < 1 else []
    if so > e:
        events += [np.arcsin(e / so), np.pi - np.arcsin(e / so)]

    def cuts(phi):
        out = [mf.reflect_top(mu)(phi)]
        if e < 1:
            out += mf.cos_cuts(mu, phi, np.sqrt(1 - e * e))
        with np.errstate(invalid="ignore"):
            r = np.sqrt(e * e - (so * np.sin(phi)) ** 2)
        out += [np.arctan2(so * np.cos(phi) + r, mu), np.arctan2(so * np.cos(phi) - r, mu)]
        return out
    return cuts, events


def _lobes(params, mu, n_t=64, n_phi=32, masking=None):
    """Quadrature nodes over microfacet normals m for ω_o at cos θ_o = μ: the visible-normal density times dω_m,
    and the weights G(ω, ω_o)/G₁(ω_o) of the reflected and refracted directions ω (0 where they leave on the
    wrong side). The rule (`microfacet.normal_rule`) covers the visible normals, θ < θ_v(φ), split at the
    breakpoints of `_cuts`. `masking` (ω, ω_o) → G replaces the height-correlated G₂ of this model (`albedo`)."""
    alpha, eta = params[0], params[1]
    G = masking if masking is not None else (lambda w, v: mf.G2(mf.GGX, alpha, w, v))  # noqa: E731
    e = eta if mu > 0 else 1 / eta
    mu = abs(float(mu))
    wo = np.array([np.sqrt(max(0.0, 1 - mu * mu)), 0.0, mu])
    cuts, events = _cuts(mu, e)
    m, W = mf.normal_rule(alpha, mu, mf.visible_top(mu), cuts, n_t, n_phi, events)
    om = m @ wo
    with np.errstate(invalid="ignore", divide="ignore"):
        dvis = np.where(om > 0, mf.G1(mf.GGX, alpha, wo) * om * mf.D(mf.GGX, alpha, m) / mu, 0.0) * W
        F = mf.fresnel_dielectric(np.clip(om, 0, 1), e)
        wr = 2 * om[..., None] * m - wo
        ct = np.sqrt(np.maximum(0, 1 - (1 - om * om) / (e * e)))
        wt = -wo / e + (om / e - ct)[..., None] * m
        wt = wt / np.linalg.norm(wt, axis=-1, keepdims=True)
        okr, okt = (wr[..., 2] > 0) & (om > 0), (wt[..., 2] < 0) & (om > 0) & (F < 1)
        g1 = mf.G1(mf.GGX, alpha, wo)
        w_r = np.where(okr, G(np.where(okr[..., None], wr, wo), wo) / g1, 0.0)
        w_t = np.where(okt, G(np.where(okt[..., None], wt, wo), wo) / g1, 0.0)
    return dvis, F, w_r, w_t, e


def albedo(rho, params, mu, masking=None):
    """The radiance albedo E[weight] = ∫ f(ω_i, ω_o) |cos θ_i| dω_i at cos θ_o = μ (μ < 0: from inside), per
    channel: ∫ D_ωo(m) [F w_r + (1 − F) w_t / e²] dω_m over normals (`_lobes`), error ≤ 1e-6 for |μ| ∈ (0, 1],
    α ∈ [1e-3, 1] (the breakpoints make every piece analytic; tested at μ = ±1, near 1 and grazing).
    `masking`, a function (ω, ω_o) → G of direction arrays, gives the albedo of the same lobes with another
    masking–shadowing term (another renderer's definition; smooth in the directions, so the breakpoints hold);
    None is this model's height-correlated G₂."""
    if params[1] == 1.0:
        return np.asarray(rho, np.float64) * 1.0
    dvis, F, w_r, w_t, e = _lobes(params, mu, masking=masking)
    return np.asarray(rho, np.float64) * float(np.sum(dvis * (F * w_r + (1 - F) * w_t / (e * e))))


def power_albedo(rho, params, mu, masking=None):
    """The power albedo ∫ f(ω, ω') |cos θ'| dω' (ω incident at cos θ = μ): the same quadrature without the
    1/e² of the refracted weights (by generalized reciprocity). ≤ 1; the deficit is the single-scattering loss.
    `masking` as in `albedo`."""
    if params[1] == 1.0:
        return np.asarray(rho, np.float64) * 1.0
    dvis, F, w_r, w_t, e = _lobes(params, mu, masking=masking)
    return np.asarray(rho, np.float64) * float(np.sum(dvis * (F * w_r + (1 - F) * w_t)))


def transmission_albedo(rho, params, mu, fresnel=True, masking=None):
    """The refracted lobe's part of `power_albedo` alone: ∫ D_ωo(m) (1 − F) w_t dω_m, or with ``fresnel=False``
    ∫ D_ωo(m) w_t dω_m over the normals that refract (F < 1: no total internal reflection), the power albedo of
    Walter's transmission lobe without its Fresnel factor (another renderer's refraction-only closure). The
    same rule and breakpoints (the TIR kink is one), so the same error bound. `masking` as in `albedo`."""
    dvis, F, w_r, w_t, e = _lobes(params, mu, masking=masking)
    return np.asarray(rho, np.float64) * float(np.sum(dvis * ((1 - F) if fresnel else 1.0) * w_t))


ROUGH_MUS = (1.0, 0.5, 0.05, -0.5, -0.9)   # cos θ_o of the suite's tests; < 0: from inside


def properties(c):
    """Generalized reciprocity; twin agreement; the power albedo ≤ 1 and = its quadrature; χ² over the whole
    sphere from both sides; η = 1: the exact pass-through."""
    p, p64, rec, eta = c.p, c.p64, c.rec, c.kw["eta"]
    if eta == 1.0:
        return [P.pass_through(p, rec, seed=c.seed), P.pass_through(p64, rec, seed=c.seed)]
    params = list(rec[4:])
    # fp32 compares the well-conditioned pairs only (well_conditioned: |ω·h| ≥ 0.01 and cos θ_t on the
    # microfacet ≥ 0.05; nearer those edges the inputs' rounding alone moves f by up to ~1e-2), to 1e-3 (D at its
    # peak amplifies the rounding of h ∝ ω_o + e ω_i); the fp64 build compares every pair to 1e-9
    wc = lambda wi, wo: well_conditioned(params, wi, wo)  # noqa: E731
    out = [P.reciprocity(p, rec, seed=c.seed, eta=eta, rtol=1e-3, compare=wc),
           P.reciprocity(p64, rec, seed=c.seed, eta=eta)]
    te, tp = plans.twin(c.twin, rec[1:4], params)
    out.append(P.twin_agreement(p, rec, te, tp, seed=c.seed, rtol=1e-3, compare=wc))
    out.append(P.twin_agreement(p64, rec, te, tp, seed=c.seed))
    for mu in ROUGH_MUS:
        e = eta if mu > 0 else 1 / eta
        known = float(np.ravel(power_albedo(1.0, params, mu))[0]) * c.albedo
        out += P.albedo(p, rec, mu, known, n=c.n_alb, seed=c.draw(), transmission_scale=e * e)
    for mu in ROUGH_MUS:
        wo = P.direction(abs(mu), 0.3, 1.0 if mu > 0 else -1.0)
        grid = P.SphereGrid(n_bands=c.width or 24, n_phi=c.width or 24)
        out.append(P.chi2_sampling(p, rec, wo, n=c.n_chi, seed=c.draw(), grid=grid, pdf_probe=p64))
    return out


# χ² over the whole sphere (both lobes at once) on an equal-area grid about the normal; the width entry is its
# number of bands (= cells per band): 48 × 48 for the narrower lobes of α = 0.1. (A lobe-centred grid cannot
# serve both lobes: the other one falls near its far pole, in wide cells whose quadrature nodes can miss it.)
PLAN = plans.Plan(
    configs=(plans.Config({"alpha": 1.0, "eta": 1.5}, 24), plans.Config({"alpha": 0.3, "eta": 1.5}, 24),
             plans.Config({"alpha": 0.1, "eta": 2.4}, 48),
             plans.Config({"alpha": 0.3, "eta": 1.0})),          # no interface: the delta pass-through
    properties=properties,
    extremes=({"alpha": 1e-3, "eta": 10.0}, {"alpha": 1.0, "eta": 1.01}),
    furnace=(plans.Furnace({"alpha": 0.3, "eta": 1.5}),))
