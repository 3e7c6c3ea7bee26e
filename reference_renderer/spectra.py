r"""Spectra on the host: the scene's spectral reflectances and radiances, the CIE 1931 2° film, and their packing
for the device.

Every spectrum is a piecewise-linear function of the wavelength λ (nm) given by its nodes (λ_i, v_i), λ
non-decreasing; a repeated node λ_i = λ_{i+1} is a jump (the value right of it is v_{i+1}), and outside
[λ_0, λ_{n−1}] the end values continue. That one form holds every kind the scene syntax offers exactly:

- ``constant``: one node;
- ``tabulated``: the nodes of a table; colour-science's tables (the 24 ColorChecker reflectances of
  "ColorChecker N Ohta", the CIE illuminants D65, A and FL1…FL12) are used exactly at their own nodes (5 nm;
  1 nm for the CMFs) and linearly interpolated between them (colour-science would interpolate a regular table
  with Sprague's polynomial; the difference is inside the ΔE gap the ColorChecker case reports, ≤ 0.05);
- ``blackbody``: Planck's law through colour-science (``colour.sd_blackbody``) tabulated at 1 nm; the linear
  interpolant differs from Planck's law by at most h²/8 · max|B''/B| relative (h = 1 nm): about 1.5·10⁻³ at
  360 nm for 1000 K, ~10⁻⁵ for 6500 K. Renders and closed forms use the same tabulated function, so this is
  only the distance to the exact Planck curve, not an error of any check;
- ``steps``: a piecewise-constant function with jumps at given wavelengths;
- ``line``: a box line of a given width (down to 1 nm or less) and height, i.e. four nodes.

The device evaluates the very same nodes (kernels/spectrum.cl, binary search and linear interpolation), so a
1-nm line, a step at 550 nm or a table are represented exactly: there is no resampling and no resolution to lose
a line at. The expected values of the analytic cases integrate the same functions.

Film. The CIE 1931 2° colour-matching functions come from colour-science (``MSDS_CMFS``, 1 nm from 360 to
830 nm) and are linearly interpolated between their nodes, on the device as here. The film measures

    X = ∫ L(λ) x̄(λ) dλ / ∫ ȳ(λ) dλ   (Y, Z alike), λ ∈ [360, 830] nm,

so that a constant spectral radiance 1 gives Y = 1, the value an RGB render of grey radiance 1 shows. Linear sRGB
is M·XYZ with colour-science's matrix ``RGB_COLOURSPACES['sRGB'].matrix_XYZ_to_RGB`` (no chromatic adaptation).

Integrals. ``integrate`` splits [360, 830] at every node of the CMF table and of the spectra involved; between
two breakpoints each factor is a polynomial of degree ≤ 1 in λ, so an integrand that is a product of up to
15 of them is integrated exactly by 8-point Gauss–Legendre on each piece (exact to degree 15); for the rational
integrands of the interior sphere (L_e/(1 − ρ) with linearly varying ρ) the error is below 1e-12 relative
(measured by doubling the order: see tests/test_spectral.py); for piecewise-constant ρ it is exact.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache
from typing import Any

import numpy as np

from . import fields
from .errors import InputError

LAMBDA_MIN, LAMBDA_MAX = 360.0, 830.0
LAMBDA_RANGE = LAMBDA_MAX - LAMBDA_MIN
KINDS = ("constant", "tabulated", "colorchecker", "illuminant", "blackbody", "steps", "line")
ILLUMINANTS = ("D65", "A") + tuple(f"FL{i}" for i in range(1, 13))
CHECKER = "ColorChecker N Ohta"


def _colour():
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        import colour
    return colour


@dataclass(frozen=True)
class Spectrum:
    """A piecewise-linear spectrum (see the module docstring); ``source`` is its JSON form."""

    wavelengths: tuple[float, ...]
    values: tuple[float, ...]
    source: Any = None

    def __call__(self, lam) -> np.ndarray:
        """Values at the wavelengths ``lam`` (float64), right-continuous at jumps."""
        lam = np.asarray(lam, np.float64)
        w = np.asarray(self.wavelengths)
        v = np.asarray(self.values)
        if len(w) == 1:
            return np.full(lam.shape, v[0])
        i = np.clip(np.searchsorted(w, lam, side="right") - 1, 0, len(w) - 2)
        a, b = w[i], w[i + 1]
        with np.errstate(invalid="ignore", divide="ignore"):
            t = np.where(b > a, (lam - a) / np.where(b > a, b - a, 1), 1.0)
        t = np.clip(t, 0.0, 1.0)
        out = v[i] + t * (v[i + 1] - v[i])
        return np.where(lam < w[0], v[0], np.where(lam >= w[-1], v[-1], out))

    @property
    def max(self) -> float:
        return float(max(self.values))

    @property
    def min(self) -> float:
        return float(min(self.values))

    def breakpoints(self) -> np.ndarray:
        return np.asarray(self.wavelengths, np.float64)

    def scaled(self, s: float) -> "Spectrum":
        return Spectrum(self.wavelengths, tuple(s * v for v in self.values), self.source)

    def is_constant(self) -> bool:
        return len(set(self.values)) == 1

    def to_json(self):
        return self.source if self.source is not None else {
            "spectrum": "tabulated", "wavelengths": list(self.wavelengths), "values": list(self.values)}


# ---------------------------------------------------------------------------------------------------------------
# The film: CMFs, integration, XYZ → sRGB


@lru_cache(maxsize=1)
def cmf_table() -> tuple[np.ndarray, np.ndarray]:
    """(λ (471,), x̄ȳz̄ (471, 3)) of the CIE 1931 2° observer from colour-science, 1 nm over [360, 830]."""
    c = _colour().MSDS_CMFS["CIE 1931 2 Degree Standard Observer"]
    lam = np.asarray(c.wavelengths, np.float64)
    vals = np.asarray(c.values, np.float64)
    sel = (lam >= LAMBDA_MIN) & (lam <= LAMBDA_MAX)
    lam, vals = lam[sel], vals[sel]
    assert lam[0] == LAMBDA_MIN and lam[-1] == LAMBDA_MAX and np.all(np.diff(lam) == 1.0)
    return lam, vals


def cmf(lam) -> np.ndarray:
    """x̄, ȳ, z̄ at ``lam`` (shape + (3,)), linear between the 1-nm nodes, 0 outside [360, 830]."""
    nodes, vals = cmf_table()
    lam = np.asarray(lam, np.float64)
    out = np.stack([np.interp(lam, nodes, vals[:, k], left=0.0, right=0.0) for k in range(3)], axis=-1)
    return out


_GL_X, _GL_W = np.polynomial.legendre.leggauss(8)


def _gauss_pieces(breakpoints=(), order: int = 8) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The pieces of [360, 830] between the CMF nodes and the given breakpoints, with ``order``-point
    Gauss–Legendre nodes and weights on each: (piece midpoints (P,), nodes (P, order), weights (P, order))."""
    nodes, _ = cmf_table()
    b = np.unique(np.concatenate([nodes, np.clip(np.asarray(breakpoints, np.float64).ravel(),
                                                 LAMBDA_MIN, LAMBDA_MAX)]))
    x, w = (_GL_X, _GL_W) if order == 8 else np.polynomial.legendre.leggauss(order)
    mid, half = 0.5 * (b[:-1] + b[1:]), 0.5 * (b[1:] - b[:-1])
    return mid, mid[:, None] + half[:, None] * x[None, :], half[:, None] * w[None, :]


def integrate(f, breakpoints=(), order: int = 8) -> float | np.ndarray:
    """∫_{360}^{830} f(λ) dλ, f vectorized (may return shape (n,) + extra), by ``order``-point Gauss–Legendre
    on every piece between the CMF nodes and the given breakpoints (exact for piecewise polynomials of degree
    ≤ 2·order − 1)."""
    _, lam, wts = _gauss_pieces(breakpoints, order)
    vals = np.asarray(f(lam.ravel()), np.float64)
    vals = vals.reshape(lam.shape + vals.shape[1:])
    return np.tensordot(wts, vals, axes=([0, 1], [0, 1]))


@lru_cache(maxsize=1)
def y_integral() -> float:
    """∫ ȳ dλ over [360, 830] of the linearly interpolated table (the film's normalization)."""
    return float(integrate(lambda l: cmf(l)[..., 1]))


def xyz_of(f, breakpoints=(), order: int = 8) -> np.ndarray:
    """XYZ = ∫ f(λ) (x̄, ȳ, z̄)(λ) dλ / ∫ ȳ dλ of a spectral radiance f (float64)."""
    return integrate(lambda l: f(l)[:, None] * cmf(l), breakpoints, order) / y_integral()


def xyz_of_spectrum(s: Spectrum) -> np.ndarray:
    return xyz_of(s, s.breakpoints())


@lru_cache(maxsize=1)
def xyz_to_srgb_matrix() -> np.ndarray:
    return np.asarray(_colour().RGB_COLOURSPACES["sRGB"].matrix_XYZ_to_RGB, np.float64)


def xyz_to_linear_srgb(xyz) -> np.ndarray:
    """Linear sRGB (no transfer function, no adaptation) from XYZ, colour-science's matrix."""
    return np.asarray(xyz, np.float64) @ xyz_to_srgb_matrix().T


# ---------------------------------------------------------------------------------------------------------------
# Constructors and the JSON syntax


def constant(v: float) -> Spectrum:
    return Spectrum((LAMBDA_MIN,), (float(v),), {"spectrum": "constant", "value": float(v)})


def _from_sd(sd, source, scale=1.0) -> Spectrum:
    lam = np.asarray(sd.wavelengths, np.float64)
    val = np.asarray(sd.values, np.float64) * scale
    return Spectrum(tuple(lam.tolist()), tuple(val.tolist()), source)


def checker_names() -> list[str]:
    return list(_colour().SDS_COLOURCHECKERS[CHECKER])


def colorchecker(patch: int | str) -> Spectrum:
    """Reflectance of a ColorChecker patch (index 0…23 or colour-science's name, e.g. "dark skin")."""
    names = checker_names()
    name = names[patch] if isinstance(patch, int) else patch
    return _from_sd(_colour().SDS_COLOURCHECKERS[CHECKER][name], {"spectrum": "colorchecker", "patch": patch})


def _normalized(s: Spectrum, scale: float, source) -> Spectrum:
    """``s`` scaled so that its film luminance Y is ``scale``."""
    y = float(xyz_of_spectrum(s)[1])
    return Spectrum(s.wavelengths, tuple(v * scale / y for v in s.values), source)


def illuminant(name: str, scale: float = 1.0) -> Spectrum:
    """A CIE illuminant of colour-science, normalized to film luminance Y = ``scale``."""
    sd = _colour().SDS_ILLUMINANTS[name]
    return _normalized(_from_sd(sd, None), scale, {"spectrum": "illuminant", "name": name, "scale": scale})


def blackbody(temperature: float, scale: float = 1.0) -> Spectrum:
    """Planck's law (colour.sd_blackbody) at 1 nm over [360, 830], normalized to film luminance Y = ``scale``."""
    c = _colour()
    sd = c.sd_blackbody(temperature, c.SpectralShape(LAMBDA_MIN, LAMBDA_MAX, 1))
    return _normalized(_from_sd(sd, None), scale,
                       {"spectrum": "blackbody", "temperature": temperature, "scale": scale})


def steps(edges, values) -> Spectrum:
    """values[0] below edges[0], values[i] in [edges[i−1], edges[i]), values[-1] above edges[-1]."""
    edges, values = [float(e) for e in edges], [float(v) for v in values]
    lam, val = [LAMBDA_MIN], [values[0]]
    for e, a, b in zip(edges, values[:-1], values[1:]):
        lam += [e, e]
        val += [a, b]
    lam.append(LAMBDA_MAX)
    val.append(values[-1])
    return Spectrum(tuple(lam), tuple(val), {"spectrum": "steps", "edges": edges, "values": values})


def line(center: float, width: float, value: float, base: float = 0.0) -> Spectrum:
    """A box line: ``value`` on [center − width/2, center + width/2), ``base`` elsewhere."""
    a, b = center - width / 2, center + width / 2
    return Spectrum((a, a, b, b), (base, value, value, base),
                    {"spectrum": "line", "center": center, "width": width, "value": value, "base": base})


def tabulated(wavelengths, values) -> Spectrum:
    return Spectrum(tuple(float(x) for x in wavelengths), tuple(float(v) for v in values),
                    {"spectrum": "tabulated", "wavelengths": list(wavelengths), "values": list(values)})


_KEYS = {"constant": ("value",), "tabulated": ("wavelengths", "values"), "colorchecker": ("patch",),
         "illuminant": ("name", "scale"), "blackbody": ("temperature", "scale"), "steps": ("edges", "values"),
         "line": ("center", "width", "value", "base")}
_REQUIRED = {"constant": ("value",), "tabulated": ("wavelengths", "values"), "colorchecker": ("patch",),
             "illuminant": ("name",), "blackbody": ("temperature",), "steps": ("edges", "values"),
             "line": ("center", "width", "value")}


def parse(d: dict, path: str) -> Spectrum:
    """A spectrum from its JSON form {"spectrum": KIND, ...}; InputError names the field and the fix."""
    kind = d.get("spectrum")
    if kind not in KINDS:
        raise InputError(f"{path}.spectrum", f"unknown spectrum kind {fields.shown(kind)}",
                         "use one of " + ", ".join(KINDS))
    for k in d:
        if k != "spectrum" and k not in _KEYS[kind]:
            raise InputError(f"{path}.{k}", f"unknown key for a {kind} spectrum",
                             "remove it; allowed keys are " + ", ".join(_KEYS[kind]))
    for k in _REQUIRED[kind]:
        if k not in d:
            raise InputError(f"{path}.{k}", f"missing for a {kind} spectrum", "add it")
    if kind == "constant":
        return constant(fields.number(d["value"], f"{path}.value"))
    if kind == "tabulated":
        lam = fields.numbers(d["wavelengths"], f"{path}.wavelengths")
        val = fields.numbers(d["values"], f"{path}.values")
        if len(lam) != len(val):
            raise InputError(f"{path}.values", f"{len(val)} values for {len(lam)} wavelengths",
                             "give one value per wavelength")
        if any(b < a for a, b in zip(lam[:-1], lam[1:])):
            raise InputError(f"{path}.wavelengths", "not in increasing order", "sort the wavelengths")
        return tabulated(lam, val)
    if kind == "colorchecker":
        p = d["patch"]
        names = checker_names()
        if isinstance(p, bool) or not ((isinstance(p, int) and 0 <= p < 24) or p in names):
            raise InputError(f"{path}.patch", f"unknown patch {fields.shown(p)}",
                             "give an index 0..23 or a name such as \"dark skin\"")
        return colorchecker(p)
    if kind == "illuminant":
        if d["name"] not in ILLUMINANTS:
            raise InputError(f"{path}.name", f"unknown illuminant {fields.shown(d['name'])}",
                             "use one of " + ", ".join(ILLUMINANTS))
        s = fields.number(d.get("scale", 1.0), f"{path}.scale")
        if s < 0:
            raise InputError(f"{path}.scale", f"{s} is negative", "give a scale >= 0")
        return illuminant(d["name"], s)
    if kind == "blackbody":
        t = fields.number(d["temperature"], f"{path}.temperature")
        if not 1000.0 <= t <= 1e6:
            raise InputError(f"{path}.temperature", f"{t} K is outside [1000, 1e6]", "give a temperature in kelvin")
        s = fields.number(d.get("scale", 1.0), f"{path}.scale")
        if s < 0:
            raise InputError(f"{path}.scale", f"{s} is negative", "give a scale >= 0")
        return blackbody(t, s)
    if kind == "steps":
        edges = fields.numbers(d["edges"], f"{path}.edges")
        vals = fields.numbers(d["values"], f"{path}.values")
        if len(vals) != len(edges) + 1:
            raise InputError(f"{path}.values", f"{len(vals)} values for {len(edges)} edges",
                             "give one value more than edges")
        if any(b <= a for a, b in zip(edges[:-1], edges[1:])):
            raise InputError(f"{path}.edges", "not strictly increasing", "sort the edges")
        return steps(edges, vals)
    c, w = fields.number(d["center"], f"{path}.center"), fields.number(d["width"], f"{path}.width")
    if w <= 0:
        raise InputError(f"{path}.width", f"{w} nm is not positive", "give a line width > 0 nm (e.g. 1)")
    if c + w / 2 <= LAMBDA_MIN or c - w / 2 >= LAMBDA_MAX:
        raise InputError(f"{path}.center", f"the line at {c} nm lies outside [360, 830] nm",
                         "give a center within the film's range")
    return line(c, w, fields.number(d["value"], f"{path}.value"), fields.number(d.get("base", 0.0), f"{path}.base"))


def check_range(s: Spectrum, path: str, lo: float, hi: float | None, what: str) -> Spectrum:
    if s.min < lo:
        raise InputError(path, f"{what} spectrum has the value {s.min:g} < {lo:g}", f"give a {what} >= {lo:g}")
    if hi is not None and s.max > hi:
        raise InputError(path, f"{what} spectrum reaches {s.max:g} > {hi:g}",
                         f"give a {what} in [{lo:g}, {hi:g}], or set \"non_physical\": true in the scene")
    return s


def colour(x: Any, path: str, *, lo: float = 0.0, hi: float | None = None, what: str = "radiance"):
    """A colour value: a scalar (grey), an RGB triple, each component in [lo, hi], or a spectrum
    ({"spectrum": ...}, `parse`) with every value in [lo, hi]."""
    if isinstance(x, dict):
        x = parse(x, path)
    if isinstance(x, Spectrum):
        return check_range(x, path, lo, hi, what)
    if isinstance(x, (int, float)) and not isinstance(x, bool):
        x = [x, x, x]
    c = fields.vec3(x, path)
    for i, v in enumerate(c):
        if v < lo:
            raise InputError(f"{path}[{i}]" if len(set(c)) > 1 else path, f"{what} {v} is negative",
                             f"give a {what} >= {lo}")
        if hi is not None and v > hi:
            raise InputError(f"{path}[{i}]" if len(set(c)) > 1 else path, f"{what} {v} is above {hi}",
                             f"give a {what} in [{lo}, {hi}], or set \"non_physical\": true in the scene")
    return c


def to_json(c):
    """The JSON form of a colour value: an RGB list or a spectrum's source."""
    return c.to_json() if isinstance(c, Spectrum) else list(c)


def reflectance_to_rgb(s: Spectrum) -> np.ndarray:
    """The linear-sRGB albedo an RGB render uses for a reflectance spectrum: M · XYZ(ρ·D65) / Y(D65), so that a
    white reflectance gives (1, 1, 1) (sRGB's white is D65)."""
    d65 = illuminant("D65")
    xyz = xyz_of(lambda l: s(l) * d65(l), np.concatenate([s.breakpoints(), d65.breakpoints()]))
    return xyz_to_linear_srgb(xyz)


def radiance_to_rgb(s: Spectrum) -> np.ndarray:
    """The linear-sRGB radiance an RGB render uses for an emission spectrum: M · XYZ(L)."""
    return xyz_to_linear_srgb(xyz_of_spectrum(s))


# ---------------------------------------------------------------------------------------------------------------
# Device packing


def pack_table(spectra: list[Spectrum]) -> tuple[np.ndarray, list[int]]:
    """One float64 array holding each spectrum as [n, λ_0 … λ_{n−1}, v_0 … v_{n−1}] and the offsets of the
    records (kernels/spectrum.cl)."""
    parts, offsets, pos = [], [], 0
    for s in spectra:
        n = len(s.wavelengths)
        rec = np.concatenate([[n], s.wavelengths, s.values]).astype(np.float64)
        offsets.append(pos)
        parts.append(rec)
        pos += len(rec)
    return (np.concatenate(parts) if parts else np.zeros(1)), offsets


def pack_cmf() -> np.ndarray:
    """The CMF table for the device: 471 rows of x̄, ȳ, z̄ divided by ∫ȳ dλ (the film's normalization)."""
    return np.concatenate([(cmf_table()[1] / y_integral()).ravel(), np.zeros(3)])  # + a zero guard row


# share of the wavelength pdf kept uniform whatever the emitters (defensive sampling, Hesterberg 1995): the
# weight 1/(4 p) stays below 470/(4 · DEFENSIVE) and no wavelength a reflectance or a bin needs is starved
DEFENSIVE = 0.25


# The albedo factor of the wavelength pdf: a closed enclosure of albedo ρ(λ) has radiance L_e(λ) S_k(ρ(λ)) (the
# interior sphere's Neumann series, truncated at k bounces), so the pdf follows S_k(ρ̂(λ)) with ρ̂ the largest albedo
# of the scene's materials at λ, capped here so that a white material (ρ → 1) does not take every sample.
ALBEDO_CAP = 0.95


def wavelength_cdf(emission: list[Spectrum], grid: float | None = None,
                   albedo: list[Spectrum] | None = None, max_depth: int = -1) -> np.ndarray:
    """The CDF (471 values, C_0 = 0 … C_470 = 1) of the wavelength pdf the kernel samples the hero wavelength from
    (kernels/spectrum.cl): piecewise constant over the 470 1-nm bins of [360, 830),
        p_b = (1 − a) g_b / Σ g + a / 470,   g_b = ∫_bin Σ_e L_e(λ) (x̄ + ȳ + z̄)(λ) S_k(ρ̂(λ)) dλ,   a = DEFENSIVE,
    with ρ̂(λ) = min(ALBEDO_CAP, max_m ρ_m(λ)) over the ``albedo`` spectra of the scene's materials (0 without
    them) and S_k(ρ) = Σ_{j≤k} ρ^j = (1 − ρ^{k+1})/(1 − ρ) for ``max_depth`` k (1/(1 − ρ) unbounded). So
    wavelengths go where the emitters put light the observer sees (a 1-nm line gets most samples) and where the
    scene's reflectances let it survive more bounces: exactly proportional to the radiance times the observer's
    sum for a closed enclosure of one material (L_k = L_e S_k(ρ), the interior sphere), a heuristic elsewhere; a
    quarter stays uniform. Only the pdf's shape is a heuristic: the kernel weights each wavelength by
    the p it was drawn with, so the estimator is unbiased for any g. g is integrated by Gauss–Legendre on every piece
    between the CMF nodes and the spectra's breakpoints (exact without albedo spectra, where the integrand is
    quadratic). No emission, or none the observer sees: uniform.
    ``grid``: round the CDF to multiples of the random numbers' resolution (2⁻²⁴ in fp32, 2⁻³² in fp64, rng.cl), so
    that the probability of a uniform u on that grid falling in bin b is exactly C_{b+1} − C_b, the p the kernel
    weights with; every bin keeps far more than one grid step (p_b ≥ a/470 ≈ 5e-4)."""
    albedo = list(albedo or [])
    mid, lam, wts = _gauss_pieces(np.concatenate([[LAMBDA_MIN]] + [e.breakpoints() for e in emission + albedo]))
    f = sum((e(lam) for e in emission), np.zeros_like(lam)) * cmf(lam).sum(-1)
    if albedo:
        rho = np.clip(np.max([np.asarray(a(lam), np.float64) for a in albedo], axis=0), 0.0, ALBEDO_CAP)
        f = f * ((1 - rho ** (max_depth + 1)) / (1 - rho) if max_depth >= 0 else 1 / (1 - rho))
    g = np.bincount(np.minimum((mid - LAMBDA_MIN).astype(int), 469), weights=(wts * f).sum(1), minlength=470)
    total = g.sum()
    n = int(LAMBDA_MAX - LAMBDA_MIN)
    p = (1 - DEFENSIVE) * g / total + DEFENSIVE / n if total > 0 and np.isfinite(total) else np.full(n, 1.0 / n)
    cdf = np.concatenate([[0.0], np.cumsum(p)])
    cdf /= cdf[-1]
    if grid is not None:
        cdf = np.round(cdf / grid) * grid
    return cdf


def sample_wavelengths(cdf: np.ndarray, u) -> tuple[np.ndarray, np.ndarray]:
    """The host twin of kernels/spectrum.cl's sampling, in float64: for uniform numbers u, the four hero
    wavelengths λ_j = C⁻¹((u + j/4) mod 1) (shape u.shape + (4,)) and their pdf p(λ_j)."""
    uj = (np.asarray(u, np.float64)[..., None] + np.arange(4) / 4) % 1
    b = np.minimum(np.searchsorted(cdf, uj, side="right") - 1, 469)
    p = cdf[b + 1] - cdf[b]
    return LAMBDA_MIN + b + (uj - cdf[b]) / p, p


def bin_edges(bins: int) -> np.ndarray:
    return np.linspace(LAMBDA_MIN, LAMBDA_MAX, bins + 1)


def bin_centers(bins: int) -> np.ndarray:
    e = bin_edges(bins)
    return 0.5 * (e[:-1] + e[1:])


def bin_means(f, bins: int, breakpoints=()) -> np.ndarray:
    """(1/w_b) ∫_bin f dλ for the film's equal bins."""
    e = bin_edges(bins)
    w = e[1] - e[0]
    return np.array([integrate(lambda l, a=a, b=b: np.where((l >= a) & (l < b), f(l), 0.0),
                               np.concatenate([np.asarray(breakpoints, float).ravel(), [a, b]])) / w
                     for a, b in zip(e[:-1], e[1:])])


def fichet_channel(lam: float) -> str:
    """The emissive channel name of Fichet, Pacanowski & Wilkie, "An OpenEXR Layout for Spectral Images",
    JCGT 10(3), 2021: Stokes component S0, a dot, the wavelength with a comma as decimal separator (a dot
    separates layers in EXR), and the unit: ``S0.550,000000nm``."""
    return "S0." + f"{lam:.6f}".replace(".", ",") + "nm"
