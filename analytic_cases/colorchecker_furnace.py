r"""The 24 ColorChecker patches as Lambertian convex spheres in a D65 furnace, against colour-science.

Scene: as ``convex_furnace`` (a sphere of radius R seen by an orthographic camera, square view of width
``view``·R; by default 1.2 R, inside the silhouette, so that every pixel sees the patch), with the albedo the reflectance ρ(λ) of one patch of colour-science's "ColorChecker N Ohta" and a
constant environment of spectral radiance D65(λ), scaled to film luminance Y = 1; the film records CIE XYZ.

Closed form. A convex object does not see itself, so light leaves it after one Lambertian bounce: at every
wavelength a pixel covering the fraction c of the silhouette (the exact disk–square area of convex_furnace) has
L(λ) = D65(λ)[1 − (1 − ρ(λ)) c], and its XYZ is linear in c:

    XYZ = (1 − c) XYZ[D65] + c XYZ[ρ·D65],   XYZ[f] = ∫ f (x̄, ȳ, z̄) dλ / ∫ ȳ dλ,

exact in float64 (products of piecewise-linear factors are integrated exactly, spectra.integrate). Roulette and
NEE do not change it. Roulette starts after the second scattering event by default (``rr_start`` = 2): a path
leaves the convex sphere after its one bounce, so roulette from the first would only add noise, the more the
darker the patch (survival ≈ ρ: the black patch's detectable bias was 20 % with it and is 1.6 % without). The gate
tests the render against it on all three channels: the whole-image test always, the per-pixel (tile) tests
once a tile can gather 65536 samples (not at the quick gate's 8×8 × 1024 samples, one tile's worth).

Against colour-science. ``reference(patch)`` is colour-science's own colorimetry of the patch under D65,
``colour.sd_to_XYZ(ρ, cmfs, D65)/100`` (ASTM E308), i.e. normalized to Y[D65] = 1 as the film is, and its CIELAB
with the D65 white. ``delta_e(moments)`` takes the pixels fully inside the silhouette (c = 1), their mean XYZ and
its standard error σ_c per channel, and computes ΔE2000 (``colour.delta_E``) between the render and colour-science's
Lab. The bound is set by the noise: ΔE_bound = Σ_c ΔE00(ref, ref + z σ_c e_c) + ΔE00(ref, exact), the first term the
change a z-sigma error in each channel makes (summed over channels, so it holds whatever their correlation,
to first order) with z the gate's two-sided threshold at its per-test level, the second the fixed difference
between colour-science's ASTM E308 tables and the exact integral of the linear interpolants (≤ 0.06 for these
24 patches; reported in each row). A third term is the float32 floor: every renderer judged here hands back
float32 values (the tracer's f32 film, an outside renderer's EXR), so a mean is known only to about one ulp,
u = 2⁻²³ relative, in the channels it was stored in — XYZ for the tracer, linear sRGB for an RGB renderer whose
image is carried into XYZ here by M = srgb→XYZ — i.e. to δ_c = u max(|XYZ_c|, Σ_j |M_cj| |RGB_j|) in XYZ; the
floor is Σ_c ΔE00(ref, ref + δ_c e_c), about 2e-5. Without it a noise-free render (one Lambertian bounce in a
furnace has almost no variance) whose only error is its float32 rounding reads as biased by a few 1e-7. Errors
of a renderer's float32 arithmetic beyond its last rounding are not credited.
"""

from __future__ import annotations

import numpy as np

from reference_renderer import spectra
from reference_renderer.scene import Camera, Environment, Film, Integrator, Material, Scene, Sphere

from ._params import Param, resolve
from .convex_furnace import coverage

NAME = "colorchecker_furnace"
CHANNELS = (0, 1, 2)
TESSELLATION = ("convex furnace: the view lies inside the icosphere's silhouette (coverage 1 in every pixel, as the "
                "sphere's)")
PARAMETERS = {
    "patch": Param(0, int, "ColorChecker patch index (colour-science's order: 0 = dark skin)", 0, 23),
    "view": Param(1.2, float, "view width in units of R (≤ √2: every pixel inside the silhouette)", 0.0, None,
                  open_lo=True),
    "nee": Param(True, bool, "next-event estimation with MIS"),
    "rr_start": Param(2, int, "scattering events before roulette starts (2: none on a convex sphere)", 0, None),
    "width": Param(8, int, "image width (= height)", 1, 4096),
}


def params(**o) -> dict:
    return resolve(NAME, PARAMETERS, o)


def scene(**o) -> Scene:
    p = params(**o)
    return Scene(name=NAME,
                 sensor=Camera(type="orthographic", position=(0, 0, 3), look_at=(0, 0, 0), up=(0, 1, 0),
                               view_width=p["view"], width=p["width"], height=p["width"]),
                 materials={"m": Material("lambert", albedo=spectra.colorchecker(p["patch"]))},
                 shapes=[Sphere(radius=1.0, material="m")],
                 environment=Environment(spectra.illuminant("D65")),
                 integrator=Integrator(nee=p["nee"], rr_start=p["rr_start"]), film=Film(mode="spectral")).validate()


def _xyz_pair(patch: int) -> tuple[np.ndarray, np.ndarray]:
    rho, d65 = spectra.colorchecker(patch), spectra.illuminant("D65")
    bp = np.concatenate([rho.breakpoints(), d65.breakpoints()])
    return spectra.xyz_of(d65, bp), spectra.xyz_of(lambda l: rho(l) * d65(l), bp)


def expected(**o) -> np.ndarray:
    p = params(**o)
    c = coverage(p["width"], p["view"], 1.0)
    white, patch = _xyz_pair(p["patch"])
    return (1 - c)[..., None] * white + c[..., None] * patch


def expected_reduced(reduce, **o) -> np.ndarray:
    """The closed form for a renderer that reduces the spectra to three channels first (``reduce(spectrum,
    "reflectance" | "emission")`` → 3-vector): per channel the pixel is L_c[(1 − c) + c ρ_c] (one bounce off the
    convex sphere, the same argument per channel); (width, width, 3)."""
    p = params(**o)
    c = coverage(p["width"], p["view"], 1.0)[..., None]
    rho = np.asarray(reduce(spectra.colorchecker(p["patch"]), "reflectance"), np.float64)
    le = np.asarray(reduce(spectra.illuminant("D65"), "emission"), np.float64)
    return le * ((1 - c) + c * rho)


def _colour():
    return spectra._colour()


def reference(patch: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """colour-science's XYZ (Y[D65] = 1) and CIELAB of the patch under D65, and the D65 white point xy."""
    c = _colour()
    cmfs = c.MSDS_CMFS["CIE 1931 2 Degree Standard Observer"]
    d65 = c.SDS_ILLUMINANTS["D65"]
    sd = c.SDS_COLOURCHECKERS[spectra.CHECKER][spectra.checker_names()[patch]]
    import warnings

    with warnings.catch_warnings():   # colour-science announces that it aligns the patch to the CMFs' shape:
        warnings.simplefilter("ignore")   # that is the ASTM E308 computation meant here (gap bounded above)
        xyz = np.asarray(c.sd_to_XYZ(sd, cmfs, d65), np.float64) / 100
        white = np.asarray(c.sd_to_XYZ(c.sd_ones(d65.shape), cmfs, d65), np.float64) / 100
    wxy = c.XYZ_to_xy(white)
    return xyz, np.asarray(c.XYZ_to_Lab(xyz, wxy)), wxy


def delta_e(moments, z: float, expected=None, **o) -> dict:
    """ΔE2000 of the render's fully covered pixels against colour-science, and its noise bound (docstring).
    ``expected`` is the image the render is judged against: the closed form, or an outside renderer's own
    (an RGB renderer's reduction of the spectra), whose own ΔE2000 from colour-science is the method gap."""
    p = params(**o)
    c = _colour()
    inside = coverage(p["width"], p["view"], 1.0) >= 1.0
    if not inside.any():   # a view wider than the silhouette's inscribed square at this resolution: no pixel
        return {"delta_e_pixels": 0}   # shows the patch alone, so there is no ΔE to take (the XYZ tests stand)
    m = moments.mean[..., :3][inside]
    vm = moments.variance_of_mean[..., :3][inside]
    if np.isfinite(vm).all():
        se, sigma_from = np.sqrt(vm.sum(0)) / inside.sum(), "per-pixel variances"
    elif len(m) >= 2:
        # a renderer that gives no variance: the fully covered pixels share one expected value (each sees the
        # whole patch sphere in the furnace), so the spread between them gives the standard error of their mean
        se, sigma_from = m.std(0, ddof=1) / np.sqrt(len(m)), "between-pixel spread"
    else:
        return {"delta_e_pixels": int(inside.sum())}   # one pixel and no variance: no bound to judge by
    xyz_ref, lab_ref, wxy = reference(p["patch"])
    lab = lambda x: np.asarray(c.XYZ_to_Lab(x, wxy))  # noqa: E731
    de = float(c.delta_E(lab(m.mean(0)), lab_ref, method="CIE 2000"))
    exact = _xyz_pair(p["patch"])[1] if expected is None else np.asarray(expected)[..., :3][inside].mean(0)
    gap = float(c.delta_E(lab(exact), lab_ref, method="CIE 2000"))
    shift = lambda d: sum(float(c.delta_E(lab(xyz_ref + d[k] * np.eye(3)[k]), lab_ref, method="CIE 2000"))  # noqa: E731
                          for k in range(3))
    noise = shift(z * se)
    floor = shift(float32_floor(exact))
    return {"delta_e": de, "delta_e_bound": noise + gap + floor, "delta_e_method_gap": gap,
            "delta_e_float32_floor": floor, "delta_e_pixels": int(inside.sum()), "delta_e_sigma_from": sigma_from}


# one float32 ulp, relative (docstring: the float32 floor)
FLOAT32_ULP = 2.0 ** -23


def float32_floor(xyz) -> np.ndarray:
    """δ_c: how far a float32-stored mean may sit from the value it stands for, per XYZ channel, whether it was
    stored as XYZ or as linear sRGB carried into XYZ (docstring)."""
    xyz = np.abs(np.asarray(xyz, np.float64))
    to_rgb = spectra.xyz_to_srgb_matrix()
    rgb = np.abs(to_rgb @ xyz)
    return FLOAT32_ULP * np.maximum(xyz, np.abs(np.linalg.inv(to_rgb)) @ rgb)


def tessellated(expected, ex, **o) -> np.ndarray:
    """`expected` where the icosphere's projection covers every pixel exactly as the disk does (a view inside
    both silhouettes: c = 1 everywhere, to the clipping's rounding of 1e-15); NoClosedForm elsewhere."""
    from .case import NoClosedForm
    from .mesh_furnace import projected_coverage

    (sh,) = ex.shapes
    mesh = projected_coverage(sh.vertices, ex.sensor)
    disk = coverage(ex.sensor.width, ex.sensor.view_width, 1.0)
    if np.max(np.abs(mesh - disk)) > 1e-12:
        raise NoClosedForm(f"{NAME}: the view reaches the silhouette, where the icosphere's coverage is not the "
                           "sphere's (the closed form takes the sphere's)")
    return expected
