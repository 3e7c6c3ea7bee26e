"""Float64 twin of ``microfacet.cl``: Fresnel equations, GGX and Beckmann distributions, Smith masking, and
the quadratures that give the known single-scattering albedo E(μ) of a microfacet conductor.

Sources: Walter et al., EGSR 2007 (D, Jacobians); Heitz, JCGT 3(2) 2014 (Λ, G₂ height-correlated, the weak
white furnace ∫G₁(ω_o,m) max(0, ω_o·m) D(m) dm = cos θ_o); Heitz & d'Eon, EGSR 2014 (visible normals);
Born & Wolf, Principles of Optics §1.5, §14.2 (Fresnel). The conductor Fresnel here uses complex arithmetic
(r_s = (cos θ − √(η² − sin²θ))/(cos θ + √(η² − sin²θ)), r_p = (η² cos θ − √·)/(η² cos θ + √·), η = n + ik):
a formulation independent of the a, b form the OpenCL code uses, so their agreement checks both.
"""

from __future__ import annotations

import numpy as np
from scipy.special import erfc

GGX, BECKMANN = 0, 1


def fresnel_dielectric(cos_i, eta):
    """Unpolarized reflectance for cos θ_i ≥ 0 on the incident side and η = η_t/η_i (1 beyond critical)."""
    c = np.asarray(cos_i, np.float64)
    eta = np.asarray(eta, np.float64)
    s2t = (1 - c * c) / (eta * eta)
    ct = np.sqrt(np.maximum(0.0, 1 - s2t))
    rs = (c - eta * ct) / (c + eta * ct)
    rp = (eta * c - ct) / (eta * c + ct)
    return np.where(s2t >= 1, 1.0, (rs * rs + rp * rp) / 2)


def fresnel_conductor(cos_i, n, k):
    """Unpolarized reflectance of a conductor of complex index n + ik from vacuum (complex form)."""
    c = np.clip(np.asarray(cos_i, np.float64), 0, 1).astype(np.complex128)
    eta = n + 1j * k
    s = np.sqrt(eta * eta - (1 - c * c))
    with np.errstate(invalid="ignore", divide="ignore"):
        rs = (c - s) / (c + s)
        dp = eta * eta * c + s
        rp = np.where(dp == 0, rs, (eta * eta * c - s) / np.where(dp == 0, 1, dp))   # n = k = 0 at normal incidence
    return ((np.abs(rs) ** 2 + np.abs(rp) ** 2) / 2).real


def conductor_F0(n, k):
    """Normal incidence: ((n − 1)² + k²)/((n + 1)² + k²)."""
    return ((n - 1) ** 2 + k * k) / ((n + 1) ** 2 + k * k)


def dielectric_F0(eta):
    return ((eta - 1) / (eta + 1)) ** 2


def brewster_angle(eta):
    """tan θ_B = η: the p-polarized reflectance vanishes, F = r_s²/2."""
    return np.arctan(eta)


def critical_angle(eta):
    """From the denser side (relative index 1/η, η > 1): sin θ_c = 1/η, beyond it F = 1."""
    return np.arcsin(1 / eta)


def dielectric_hemispherical_average(eta):
    """2∫₀¹ F(μ) μ dμ in closed form for η > 1, light incident from the rarer side. The formula is the classic
    one of Walton (1961, via Stern 1964), quoted e.g. in d'Eon & Irving, "A quantized-diffusion model for
    rendering translucent materials", SIGGRAPH 2011, and Kulla & Conty 2017:
      ½ + (η−1)(3η+1)/(6(η+1)²) + η²(η²−1)²/(η²+1)³ · ln((η−1)/(η+1))
        − 2η³(η²+2η−1)/((η²+1)(η⁴−1)) + 8η⁴(η⁴+1)/((η²+1)(η⁴−1)²) · ln η."""
    e = np.asarray(eta, np.float64)
    e2, e4 = e * e, e ** 4
    return (0.5 + (e - 1) * (3 * e + 1) / (6 * (e + 1) ** 2)
            + e2 * (e2 - 1) ** 2 / (e2 + 1) ** 3 * np.log((e - 1) / (e + 1))
            - 2 * e ** 3 * (e2 + 2 * e - 1) / ((e2 + 1) * (e4 - 1))
            + 8 * e4 * (e4 + 1) / ((e2 + 1) * (e4 - 1) ** 2) * np.log(e))


def D(dist, alpha, m):
    m = np.asarray(m, np.float64)
    x, y, z = m[..., 0], m[..., 1], m[..., 2]
    r2, a2, z2 = x * x + y * y, alpha * alpha, z * z
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        if dist == GGX:
            d = a2 / (np.pi * (r2 + a2 * z2) ** 2)
        else:
            d = np.exp(-r2 / (z2 * a2)) / (np.pi * a2 * z2 * z2)
    return np.where(z > 0, d, 0.0)


def lam(dist, alpha, w):
    w = np.asarray(w, np.float64)
    z2 = w[..., 2] ** 2
    r2 = w[..., 0] ** 2 + w[..., 1] ** 2
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        if dist == GGX:
            t = alpha * alpha * r2 / z2
            out = (np.sqrt(1 + t) - 1) / 2
        else:
            a = np.abs(w[..., 2]) / (alpha * np.sqrt(r2))
            out = (np.exp(-a * a) / (a * np.sqrt(np.pi)) - erfc(a)) / 2
    out = np.where(z2 <= 0, np.inf, out)
    return np.where(r2 <= 0, 0.0, out)


def G1(dist, alpha, w):
    return 1 / (1 + lam(dist, alpha, w))


def G2(dist, alpha, wi, wo):
    return 1 / (1 + lam(dist, alpha, wi) + lam(dist, alpha, wo))


def pdf_visible(dist, alpha, wo, m):
    wo, m = np.asarray(wo, np.float64), np.asarray(m, np.float64)
    om = np.sum(wo * m, -1)
    with np.errstate(divide="ignore", invalid="ignore"):
        v = G1(dist, alpha, wo) * om * D(dist, alpha, m) / wo[..., 2]
    return np.where((om > 0) & (wo[..., 2] > 0), v, 0.0)


def normal_grid(alpha, n_t=256, n_phi=256):
    """Gauss–Legendre nodes and weights (dω) on the upper hemisphere of normals, with θ_m mapped so that
    tan θ_m = α tan(πs/2): the nodes follow the width of the distribution for any α."""
    s, ws = np.polynomial.legendre.leggauss(n_t)
    s, ws = (s + 1) / 2, ws / 2
    p, wp = np.polynomial.legendre.leggauss(n_phi)
    p, wp = np.pi * (p + 1), wp * np.pi
    q = np.tan(np.pi * s / 2)
    th = np.arctan(alpha * q)
    dth = alpha * (np.pi / 2) * (1 + q * q) / (1 + (alpha * q) ** 2)
    TH, PH = np.meshgrid(th, p, indexing="ij")
    W = np.outer(ws * dth * np.sin(th), wp)
    m = np.stack([np.sin(TH) * np.cos(PH), np.sin(TH) * np.sin(PH), np.cos(TH)], -1)
    return m, W


# ---------------------------------------------------------------------------------------------------------------
# Quadrature over microfacet normals that follows the integrand's kinks.
#
# With ω_o = (sin θ_o, 0, μ) in the xz plane, a normal m = (sin θ cos φ, sin θ sin φ, cos θ) has
#   ω_o·m = R cos(θ − β),  R = √(sin²θ_o cos²φ + μ²),  β = atan2(sin θ_o cos φ, μ) ∈ (−π/2, π/2),
# so on every azimuth the sets that bound the integrands are intervals of θ with closed-form ends:
#   ω_o·m > 0 (visible)             ⇔ θ < θ_v(φ) = π/2 + β,
#   mirror direction above horizon  ⇔ (ω_i)_z = 2(ω_o·m) m_z − μ = R' cos(2θ − β) > 0 ⇔ θ < θ_v/2
#                                      (at normal incidence θ_v/2 = 45°: the kink of E(1)),
#   ω_o·m = c (a square-root kink of a Fresnel factor at total internal reflection) ⇔ θ = β ± arccos(c/R).
# The rule integrates φ ∈ [0, π] (twice: the integrands are even in φ) and, for each azimuth node, θ from 0 to
# the end of the support with the interior kinks as breakpoints, Gauss–Legendre on each smooth piece. Inside a
# piece the integrands are analytic: D and G₂ are analytic in m, and G₂ stays analytic in (ω_i)_z down to 0, where
# it vanishes linearly (GGX: G₂ = 2z/(z(1 + 2Λ_o) + √(z² + α²(1 − z²))); Beckmann: aΛ(a) is entire), so the
# Gauss–Legendre error falls geometrically with the nodes per piece. Three substitutions keep the pieces smooth
# in their variables: θ in s ∈ [0, 1] with tan θ = α tan(πs/2), which follows the width of D for any α;
# within a piece [a, b] of s, s = a + (b − a)(1 − cos πu)/2, which turns square-root ends (Fresnel at total
# internal reflection, events in φ) into analytic ones; and φ = π/2 + c sinh t, c = μ/sin θ_o, which resolves
# the steep change of θ_v near φ = π/2 at grazing μ (width ~ μ) and stays linear as μ → 1.
# The error bounds of the rules that use this are measured against an independent adaptive reference
# (tests/test_quadrature.py); see single_scatter_albedo.


def _gauss01(n):
    x, w = np.polynomial.legendre.leggauss(n)
    return (x + 1) / 2, w / 2


def _smooth_ends(n):
    """Nodes and weights on [0, 1] for τ = (1 − cos πu)/2, u Gauss–Legendre: g(τ) with √τ or √(1 − τ) end
    behaviour becomes analytic in u (dτ = (π/2) sin πu du)."""
    u, w = _gauss01(n)
    return (1 - np.cos(np.pi * u)) / 2, w * (np.pi / 2) * np.sin(np.pi * u)


def visible_tilt(mu, phi):
    """(β, R) of ω_o·m = R cos(θ − β) for ω_o at cos θ_o = μ ≥ 0 in the xz plane and normals of azimuth φ."""
    so = np.sqrt(max(0.0, 1 - mu * mu))
    c = so * np.cos(phi)
    return np.arctan2(c, mu), np.hypot(c, mu)


def cos_cuts(mu, phi, c) -> list:
    """The polar angles θ (nan where none) on azimuth φ at which ω_o·m = c."""
    beta, R = visible_tilt(mu, phi)
    with np.errstate(invalid="ignore", divide="ignore"):
        a = np.arccos(c / R)
    return [beta + a, beta - a]


def cos_events(mu, c) -> list:
    """Azimuths where the cuts ω_o·m = c appear: R(φ) = c, i.e. cos φ = ±√(c² − μ²)/sin θ_o (only for μ < c;
    for μ ≥ c they exist on every azimuth). Beyond them the θ-window between the two cuts opens like √Δφ."""
    so = np.sqrt(max(0.0, 1 - mu * mu))
    if not (mu < c and so > 0):
        return []
    x = min(1.0, np.sqrt(c * c - mu * mu) / so)
    return [float(np.arccos(x)), float(np.arccos(-x))]


def azimuth_rule(mu, n, events=()):
    """Nodes φ ∈ [0, π] and weights (doubled: the mirror half) in t, φ = π/2 + c sinh t, c = μ/sin θ_o; pieces
    split at π/2 and at ``events`` (azimuths where a breakpoint of θ appears or vanishes), n nodes each."""
    so = np.sqrt(max(0.0, 1 - mu * mu))
    c = mu / so if so > 0 else np.inf
    if c > 1e6:       # near normal incidence nothing depends on φ on the scale c: plain Gauss–Legendre
        def fwd(phi):
            return phi - np.pi / 2

        def inv(t):
            return np.pi / 2 + t, np.ones_like(t)
    else:
        def fwd(phi):
            return np.arcsinh((phi - np.pi / 2) / c)

        def inv(t):
            return np.pi / 2 + c * np.sinh(t), c * np.cosh(t)
    ev = [float(p) for p in events if 0 < p < np.pi]
    tb = np.unique(fwd(np.array([0.0, np.pi / 2, np.pi] + ev)))
    u, wu = _smooth_ends(n)
    t = (tb[:-1, None] + np.diff(tb)[:, None] * u).ravel()
    phi, dphi = inv(t)
    return phi, 2 * (np.diff(tb)[:, None] * wu).ravel() * dphi


def crossings(mu, top, cuts, n=4096) -> list:
    """Azimuths in (0, π) where two breakpoints of θ (0 and the support's end ``top`` among them) cross inside
    the support: there the integral over θ has a kink in φ. Found on n azimuths spaced like `azimuth_rule`'s nodes
    (denser near π/2 at grazing μ) and refined by bisection to full precision."""
    so = np.sqrt(max(0.0, 1 - mu * mu))
    c = mu / so if so > 0 else np.inf
    if c > 1e6:
        return []
    t = np.linspace(np.arcsinh(-np.pi / 2 / c), np.arcsinh(np.pi / 2 / c), n)
    phi = np.pi / 2 + c * np.sinh(t)

    def curves(ph):
        hi = np.clip(top(ph), 0.0, np.pi / 2)
        return hi, [np.zeros_like(ph), hi] + [np.asarray(x, np.float64) * np.ones_like(ph) for x in cuts(ph)]

    hi, cv = curves(phi)
    out = []
    for i in range(len(cv)):
        for j in range(i + 1, len(cv)):
            d = cv[i] - cv[j]
            inside = np.isfinite(d) & (cv[j] >= 0) & (cv[j] <= hi)
            k = np.flatnonzero((np.sign(d[:-1]) * np.sign(d[1:]) < 0) & np.isfinite(d[:-1]) & np.isfinite(d[1:])
                               & (inside[:-1] | inside[1:]))
            if k.size == 0:
                continue
            a, b = t[k], t[k + 1]
            da = d[k]
            for _ in range(60):
                m = (a + b) / 2
                ph = np.pi / 2 + c * np.sinh(m)
                dm = curves(ph)[1][i] - curves(ph)[1][j]
                left = np.sign(dm) == np.sign(da)
                a, b = np.where(left, m, a), np.where(left, b, m)
            out += list(np.pi / 2 + c * np.sinh((a + b) / 2))
    return out


def normal_rule(alpha, mu, top, cuts=(), n_t=64, n_phi=32, events=()):
    """Nodes m (N, 3) and weights W (N,) with Σ W g(m) ≈ ∫ g dω_m over the normals of azimuth φ ∈ [0, 2π) and
    polar angle θ ∈ [0, top(φ)], for g even in φ (ω_o in the xz plane). ``top(φ)`` is the end of g's support
    and ``cuts(φ)`` a list of arrays of θ at which g has kinks (nan or outside [0, top]: ignored; a superfluous
    cut costs nodes, not accuracy): n_t nodes per piece of θ, n_phi per piece of φ (see the comment above)."""
    if cuts:
        events = list(events) + crossings(mu, top, cuts)
    phi, wphi = azimuth_rule(mu, n_phi, events)
    hi = np.clip(top(phi), 0.0, np.pi / 2)
    cs = [np.clip(np.nan_to_num(np.asarray(x, np.float64), nan=0.0), 0.0, hi) for x in cuts(phi)] if cuts else []
    th = np.stack([np.zeros_like(hi), hi] + cs, 1)
    with np.errstate(divide="ignore"):
        s = np.where(th >= np.pi / 2, 1.0, (2 / np.pi) * np.arctan(np.tan(th) / alpha))
    sb = np.sort(s, 1)
    d = np.diff(sb, axis=1)
    u, wu = _smooth_ends(n_t)
    S = (sb[:, :-1, None] + d[..., None] * u).reshape(phi.size, -1)
    WS = (d[..., None] * wu).reshape(phi.size, -1)
    q = np.tan(np.pi * S / 2)
    theta = np.arctan(alpha * q)
    dth = alpha * (np.pi / 2) * (1 + q * q) / (1 + (alpha * q) ** 2)
    PH = np.broadcast_to(phi[:, None], theta.shape)
    st = np.sin(theta)
    m = np.stack([st * np.cos(PH), st * np.sin(PH), np.cos(theta)], -1).reshape(-1, 3)
    return m, (WS * dth * st * wphi[:, None]).ravel()


def reflect_top(mu):
    """θ_v(φ)/2: the normals whose mirror reflection of ω_o leaves above the horizon (see the comment above)."""
    return lambda phi: (np.pi / 2 + visible_tilt(mu, phi)[0]) / 2


def visible_top(mu):
    return lambda phi: np.pi / 2 + visible_tilt(mu, phi)[0]


# Measured error of single_scatter_albedo at the default nodes (64 per piece of θ, 32 per piece of φ) against an
# adaptive float64 reference (tests/test_quadrature.py), GGX and Beckmann, α ∈ [1e-4, 1], F ≡ 1 and conductors,
# μ ∈ {1, 1 − 1e-6, 0.5, 0.0152, 1e-3, 1e-5}: ≤ 1e-7. The stated bound is ERROR_BOUND.
ERROR_BOUND = 1e-6


def light_cuts(mu, phi, c) -> list:
    """The polar angles θ (nan where none) on azimuth φ of the normals whose mirror direction of ω_o has
    cos θ_i = c: (ω_i)_z = 2(ω_o·m) m_z − μ = R cos(2θ − β) (R cos β = μ), so θ = (β ± arccos(c/R))/2, half the
    angles of `cos_cuts`; they appear at the same azimuths (`cos_events`)."""
    return [x / 2 for x in cos_cuts(mu, phi, c)]


def single_scatter_albedo(dist, alpha, mu, fresnel=lambda c: np.ones_like(c), n_t=64, n_phi=32, kink=None,
                          lam=None, light_kink=None):
    """E(μ) = ∫ f cos θ_i dω_i of the single-scattering microfacet BRDF (F = 1 unless given), integrated over
    microfacet normals: dω_i = 4 (ω_o·h) dω_h, so E = ∫ F D G₂ (ω_o·h)/cos θ_o dω_h over ω_i·z > 0, i.e. over
    θ_h < θ_v(φ)/2 (`normal_rule`; ``kink``: a cosine ω_o·h at which F has a square-root kink, e.g. a conductor
    with k = 0 and n < 1 at √(1 − n²), split there too). Error ≤ ERROR_BOUND = 1e-6 for 0 < μ ≤ 1 and
    α ∈ [1e-4, 1] (measured ≤ 1e-7 against an adaptive reference, tests/test_quadrature.py): the support's edge,
    the 45° kink at normal incidence, is a breakpoint, not a line through the grid. μ = 0 is not defined (the
    1/cos θ_o), only its limit.

    ``lam`` replaces the Smith Λ(ω) of `dist` in G₂ = 1/(1 + Λ(ω_i) + Λ(ω_o)) by another function of the
    direction (an outside renderer's approximation); ``light_kink`` is a cosine θ_i at which that Λ has a kink
    or a jump (split there: `light_cuts`). Without them the rule and its numbers are the model's own."""
    mu = float(mu)
    wo = np.array([np.sqrt(max(0.0, 1 - mu * mu)), 0.0, mu])
    if light_kink is None:
        cuts = (lambda phi: cos_cuts(mu, phi, kink)) if kink is not None else None
        events = cos_events(mu, kink) if cuts else ()
    else:
        def cuts(phi):
            return (cos_cuts(mu, phi, kink) if kink is not None else []) + light_cuts(mu, phi, light_kink)
        events = (cos_events(mu, kink) if kink is not None else []) + cos_events(mu, light_kink)
    m, W = normal_rule(alpha, mu, reflect_top(mu), cuts, n_t, n_phi, events)
    om = m @ wo
    wiz = 2 * om * m[:, 2] - mu
    ok = (om > 0) & (wiz > 0)
    wi = 2 * om[:, None] * m - wo
    with np.errstate(invalid="ignore", divide="ignore"):
        wl = np.where(ok[:, None], wi, wo)
        g2 = G2(dist, alpha, wl, wo) if lam is None else 1 / (1 + lam(wl) + lam(wo))
        g = np.where(ok, fresnel(np.clip(om, 0, 1)) * D(dist, alpha, m) * g2 * om / mu, 0.0)
    return float(np.sum(g * W))
