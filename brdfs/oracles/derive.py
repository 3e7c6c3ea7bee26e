"""The frozen oracle values of brdfs/oracles (the entries of `ORACLES` whose source is this script), computed
here by a method that shares nothing with the models' twins: a float64 Gauss–Legendre product rule over the
directions ω_i of the hemisphere, of each model's definition as published, written out again here (no import of
brdfs' models or of brdfs/microfacet.py).

The twins integrate differently: Oren–Nayar in closed form, Phong in a frame around the mirror direction with a
closed-form azimuth, the microfacet models over microfacet normals with the visible-normal density. This rule
integrates f(ω_i, ω_o) cos θ_i over (cos θ_i, φ_i) directly, split where the integrand has a kink:

  Oren–Nayar  θ_i at θ_o (t = max(cos θ_i, cos θ_o) changes branch) and φ_i at ±π/2 (s changes sign, and with
              it whether t is 1);
  Phong       none on the hemisphere (cosⁿα vanishes to order n where α reaches 90°);
  GGX metal   none (F of a conductor with k > 0 is smooth; D and G₂ are analytic in ω_i); Beckmann likewise;
  GGX glass   from outside (ω_o above, index η below): the reflected lobe over the upper hemisphere, the
              refracted one over the lower (eq. 21 of Walter et al. 2007), split at |cos θ_i| = μ/η, where
              η ω_i + ω_o crosses the horizon and the refracted lobe ends.

Error bound: each value is computed at N and at 2N nodes per piece and per axis; the rule converges
geometrically for analytic integrands, so |I_2N − I| ≤ |I_2N − I_N|, and the bound frozen is
max(10 |I_2N − I_N|, 1e-12) rounded up to a power of ten — at least a factor 10 of margin over the difference
itself (a difference this small is the summation's rounding: float64 sums of 10⁵ terms of order 1).

Run once; the printed values and bounds are frozen in `ORACLES` (brdfs/oracles/__init__.py):

    python -m brdfs.oracles.derive
"""

from __future__ import annotations

import math

import numpy as np

from . import fresnel_conductor_real


def _gl(a: float, b: float, n: int):
    x, w = np.polynomial.legendre.leggauss(n)
    return (a + b) / 2 + (b - a) / 2 * x, (b - a) / 2 * w


def _rule(c_cuts, p_cuts, n):
    """Product nodes (c = cos θ_i, φ_i) and weights dc dφ on the pieces between the cuts."""
    cs, wc = zip(*[_gl(a, b, n) for a, b in zip(c_cuts[:-1], c_cuts[1:])])
    ps, wp = zip(*[_gl(a, b, n) for a, b in zip(p_cuts[:-1], p_cuts[1:])])
    c, wc = np.concatenate(cs), np.concatenate(wc)
    p, wp = np.concatenate(ps), np.concatenate(wp)
    C, P = np.meshgrid(c, p, indexing="ij")
    return C, P, np.outer(wc, wp)


def _directions(C, P):
    s = np.sqrt(np.maximum(0.0, 1 - C * C))
    return np.stack([s * np.cos(P), s * np.sin(P), C], -1)


def _wo(mu):
    return np.array([math.sqrt(max(0.0, 1 - mu * mu)), 0.0, mu])


def integrate(f, mu, c_cuts=(0.0, 1.0), p_cuts=(-math.pi, math.pi), n=200) -> float:
    """∫ f(ω_i, ω_o) cos θ_i dω_i over the upper hemisphere, ω_o at cos θ_o = μ in the xz plane."""
    C, P, W = _rule(c_cuts, p_cuts, n)
    wi = _directions(C, P)
    return float(np.sum(f(wi, _wo(mu)) * C * W))


# --- the definitions, as published ------------------------------------------------------------------------

def oren_nayar_fujii(sigma):
    """Fujii 2012: f = A + B s/t (ρ = 1), A = 1/(π + (π/2 − 2/3)σ), B = σA, s = ω_i·ω_o − cos θ_i cos θ_o,
    t = max(cos θ_i, cos θ_o) where s > 0, else 1."""
    A = 1.0 / (math.pi + (math.pi / 2 - 2.0 / 3.0) * sigma)
    B = sigma * A

    def f(wi, wo):
        s = wi @ wo - wi[..., 2] * wo[2]
        t = np.where(s > 0, np.maximum(wi[..., 2], wo[2]), 1.0)
        return A + B * s / t
    return f


def phong_normalized(n_exp):
    """Lafortune & Willems 1994 / Lewis 1994: f = (n + 2)/(2π) cosⁿα, α the angle between ω_i and the mirror
    direction r = (−ω_o.x, −ω_o.y, ω_o.z) of ω_o (ρ = 1)."""
    def f(wi, wo):
        r = wo * np.array([-1.0, -1.0, 1.0])
        return (n_exp + 2) / (2 * math.pi) * np.maximum(0.0, wi @ r) ** n_exp
    return f


def ggx_conductor(alpha, n, k):
    """Walter et al. 2007 / Heitz 2014: f = F(ω_i·h) D(h) G₂(ω_i, ω_o)/(4 cos θ_i cos θ_o), h ∝ ω_i + ω_o,
    D = α²/(π cos⁴θ_h (α² + tan²θ_h)²), G₂ = 1/(1 + Λ(ω_i) + Λ(ω_o)) (height-correlated Smith),
    Λ(ω) = (√(1 + α² tan²θ) − 1)/2 (ρ = 1)."""
    def lam(cz):
        t2 = (1 - cz * cz) / (cz * cz)
        return (np.sqrt(1 + alpha * alpha * t2) - 1) / 2

    def f(wi, wo):
        h = wi + wo
        h = h / np.linalg.norm(h, axis=-1, keepdims=True)
        ch = h[..., 2]
        t2 = (1 - ch * ch) / (ch * ch)
        D = alpha * alpha / (math.pi * ch ** 4 * (alpha * alpha + t2) ** 2)
        G2 = 1 / (1 + lam(wi[..., 2]) + lam(wo[2]))
        F = fresnel_conductor_real(np.sum(wi * h, -1), n, k)
        return F * D * G2 / (4 * wi[..., 2] * wo[2])
    return f


def beckmann_conductor(alpha, n, k):
    """Walter et al. 2007 with Beckmann's D = exp(−tan²θ_h/α²)/(π α² cos⁴θ_h) and its exact Smith
    Λ(ω) = (erf(a) − 1)/2 + exp(−a²)/(2a√π), a = 1/(α tan θ) (ρ = 1)."""
    def lam(cz):
        a = cz / (alpha * np.sqrt(np.maximum(1e-300, 1 - cz * cz)))
        return (np.vectorize(math.erf)(a) - 1) / 2 + np.exp(-a * a) / (2 * a * math.sqrt(math.pi))

    def f(wi, wo):
        h = wi + wo
        h = h / np.linalg.norm(h, axis=-1, keepdims=True)
        ch = h[..., 2]
        t2 = (1 - ch * ch) / (ch * ch)
        D = np.exp(-t2 / (alpha * alpha)) / (math.pi * alpha * alpha * ch ** 4)
        G2 = 1 / (1 + lam(wi[..., 2]) + lam(wo[2]))
        F = fresnel_conductor_real(np.sum(wi * h, -1), n, k)
        return F * D * G2 / (4 * wi[..., 2] * wo[2])
    return f


def fresnel_dielectric_amplitudes(c, eta):
    """Unpolarized R of light meeting a dielectric of relative index η (> 1) at cos θ = c from the rarer side,
    from the amplitudes r_s = (c − η c_t)/(c + η c_t), r_p = (η c − c_t)/(η c + c_t) (Born & Wolf §1.5)."""
    ct = np.sqrt(1 - (1 - c * c) / (eta * eta))
    rs = (c - eta * ct) / (c + eta * ct)
    rp = (eta * c - ct) / (eta * c + ct)
    return (rs * rs + rp * rp) / 2


def ggx_dielectric_from_outside(alpha, eta):
    """Walter et al. 2007, ω_o outside (index 1), radiance transport: reflection as `ggx_conductor` with the
    dielectric's R(ω_o·h); refraction into ω_i inside (index η), eq. 21 with η_o = 1, η_i = η:
    f_t = |ω_i·h||ω_o·h|/(|cos θ_i| cos θ_o) (1 − R(ω_o·h)) D(h) G₂/(η ω_i·h + ω_o·h)², h ∝ −(η ω_i + ω_o)
    turned to +z, where ω_i·h < 0 < ω_o·h (else 0). Returns f on the upper and on the lower hemisphere of ω_i
    (given as its mirror image (x, y, −z) above)."""
    def lam(cz):
        cz = np.abs(cz)
        t2 = (1 - cz * cz) / (cz * cz)
        return (np.sqrt(1 + alpha * alpha * t2) - 1) / 2

    def D(ch):
        t2 = (1 - ch * ch) / (ch * ch)
        return alpha * alpha / (math.pi * ch ** 4 * (alpha * alpha + t2) ** 2)

    def upper(wi, wo):
        h = wi + wo
        h = h / np.linalg.norm(h, axis=-1, keepdims=True)
        G2 = 1 / (1 + lam(wi[..., 2]) + lam(wo[2]))
        return fresnel_dielectric_amplitudes(h @ wo, eta) * D(h[..., 2]) * G2 / (4 * wi[..., 2] * wo[2])

    def lower(wi_up, wo):
        wi = wi_up * np.array([1.0, 1.0, -1.0])
        h = -(eta * wi + wo)
        h = h / np.linalg.norm(h, axis=-1, keepdims=True)
        h = np.where(h[..., 2:3] < 0, -h, h)
        ih, oh = np.sum(wi * h, -1), h @ wo
        ok = (ih < 0) & (oh > 0)
        G2 = 1 / (1 + lam(wi[..., 2]) + lam(wo[2]))
        ft = (np.abs(ih) * np.abs(oh) / (np.abs(wi[..., 2]) * wo[2]) * (1 - fresnel_dielectric_amplitudes(oh, eta))
              * D(h[..., 2]) * G2 / (eta * ih + oh) ** 2)
        return np.where(ok, ft, 0.0)
    return upper, lower


# --- the frozen entries: (model, params, μ, definition, cuts) -----------------------------------------------

def _on_cuts(mu):
    return (0.0, mu, 1.0), (-math.pi, -math.pi / 2, math.pi / 2, math.pi)


ENTRIES = [
    ("oren_nayar", {"roughness": 1.0}, mu, lambda: oren_nayar_fujii(1.0), _on_cuts(mu)) for mu in (0.2, 0.5, 0.9)
] + [
    ("oren_nayar", {"roughness": 0.5}, 0.5, lambda: oren_nayar_fujii(0.5), _on_cuts(0.5)),
    ("phong", {"exponent": 20.0}, 0.5, lambda: phong_normalized(20.0), ((0.0, 1.0), (-math.pi, math.pi))),
    ("phong", {"exponent": 20.0}, 0.1, lambda: phong_normalized(20.0), ((0.0, 1.0), (-math.pi, math.pi))),
] + [
    ("conductor", {"alpha": 0.5, "distribution": 0, "eta": 0.2, "k": 3.0}, mu,
     lambda: ggx_conductor(0.5, 0.2, 3.0), ((0.0, 1.0), (-math.pi, math.pi))) for mu in (0.3, 0.7, 1.0)
]


ENTRIES += [
    ("conductor", {"alpha": 0.3, "distribution": 1, "eta": 0.2, "k": 3.0}, mu,
     lambda: beckmann_conductor(0.3, 0.2, 3.0), ((0.0, 1.0), (-math.pi, math.pi))) for mu in (0.4, 1.0)
] + [
    # both hemispheres of ω_i: the reflected and the refracted lobe, each integrated on its own; the refracted
    # one vanishes where η ω_i + ω_o turns below the horizon, |cos θ_i| < μ/η: a kink, split there
    ("rough_dielectric", {"alpha": 0.5, "eta": 1.5}, mu, lambda: ggx_dielectric_from_outside(0.5, 1.5),
     ((0.0, mu / 1.5, 1.0), (-math.pi, math.pi))) for mu in (0.5, 1.0)
]


def _value(make, mu, cc, pc, n):
    f = make()
    if isinstance(f, tuple):
        return sum(integrate(g, mu, cc, pc, n) for g in f)
    return integrate(f, mu, cc, pc, n)


def derive(n=200):
    out = []
    for model, params, mu, make, (cc, pc) in ENTRIES:
        a, b = _value(make, mu, cc, pc, n), _value(make, mu, cc, pc, 2 * n)
        bound = 10.0 ** math.ceil(math.log10(max(10 * abs(b - a), 1e-12)))
        out.append((model, params, mu, b, bound))
    return out


if __name__ == "__main__":
    for model, params, mu, v, bound in derive():
        print(f"    ({model!r}, {params!r}, {mu!r}, {v!r}, {bound:.1e}),")
