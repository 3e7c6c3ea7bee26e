"""`metrics.flip` (HDR-FLIP through flip-evaluator) against closed forms evaluated by hand in float64.

[F20] P. Andersson, J. Nilsson, T. Akenine-Möller, M. Oskarsson, K. Åström, M. D. Fairchild, "FLIP: A Difference
      Evaluator for Alternating Images", Proc. ACM Comput. Graph. Interact. Tech. 3(2), HPG 2020 (LDR-FLIP).
[H21] P. Andersson, J. Nilsson, P. Shirley, T. Akenine-Möller, "Visualizing Errors in Rendered High Dynamic Range
      Images", Eurographics 2021 short papers (HDR-FLIP).

The reference below is written here from the papers' formulas, in float64; where a paper leaves a constant unstated
(the digits of the D65 white, the luminance weights, the viewing distance) the value flip-evaluator 1.7 uses is
taken and named as such.
The derivation and the tolerance are in the docstring of `test_flip_of_uniform_images_by_hand`.
"""

import math

import numpy as np
import pytest

from fredholm import metrics

# [F20] colour pipeline: the power q_c on HyAB, and the compression's knee p_c (as a fraction of c_max) and p_t
QC, PC, PT = 0.7, 0.4, 0.95
# pixels per degree: flip-evaluator's default viewing condition (0.7 m from a 0.7 m wide, 3840-pixel monitor)
PPD = 0.7 * 3840 / 0.7 * math.pi / 180
# the filter radii at that PPD: flip-evaluator's CSF filters (the Gaussians of [F20]) span 3 standard deviations of
# the widest one (scale parameter b = 0.04 of the blue-yellow channel, σ = √(b / 2π²) degrees), its feature filters
# 3σ with [F20]'s σ = w / 2, w = 0.082°
COLOUR_RADIUS = math.ceil(3 * math.sqrt(0.04 / (2 * math.pi ** 2)) * PPD)  # 10 pixels
FEATURE_RADIUS = math.ceil(3 * 0.5 * 0.082 * PPD)  # 9 pixels

# linear sRGB → CIE XYZ from the sRGB primaries and the D65 white (IEC 61966-2-1), with D65 at the CIE's 5-digit
# chromaticity (0.31271, 0.32902), the white flip-evaluator normalises by (X_n, Z_n = 0.950428545, 1.088900371)
SRGB_PRIMARIES = ((0.64, 0.33), (0.30, 0.60), (0.15, 0.06))
D65 = (0.31271, 0.32902)
# the luminance the exposures of [H21] are taken from: flip-evaluator's BT.709 / sRGB weights on linear sRGB
LUMA = (0.2126, 0.7152, 0.0722)

# float32 error bounds of flip-evaluator (unit roundoff u = 2⁻²⁴ ≈ 6e-8), see test_flip_of_uniform_images_by_hand
FEATURE_RESIDUAL = 2e-3  # ΔE_f on a constant image: (r / √2)^q_f, r ≲ √2 · 2 passes · 19 taps · u ≈ 3e-6 → ≲ 1.5e-3
HYAB_ABS_ERROR = 1e-4  # absolute error of a HyAB distance of L*, a*, b* ≲ 100 (≈ 100·u·tens of operations)


def _xyz(xy):
    x, y = xy
    return np.array([x / y, 1.0, (1.0 - x - y) / y])


_PRIMARIES_XYZ = np.column_stack([_xyz(p) for p in SRGB_PRIMARIES])
WHITE = _xyz(D65)
RGB_TO_XYZ = _PRIMARIES_XYZ * np.linalg.solve(_PRIMARIES_XYZ, WHITE)  # scaled so that RGB (1, 1, 1) ↦ the white


def lab_hunt(rgb, hunt=True):
    """CIE L*a*b* of linear sRGB (D65 white) with [F20]'s Hunt adjustment a*, b* ← 0.01 L* · (a*, b*)."""
    t = RGB_TO_XYZ @ np.asarray(rgb, np.float64) / WHITE
    d = 6 / 29
    f = np.where(t > d ** 3, np.cbrt(t), t / (3 * d * d) + 4 / 29)
    L, a, b = 116 * f[1] - 16, 500 * (f[0] - f[1]), 200 * (f[1] - f[2])
    h = 0.01 * L if hunt else 1.0
    return np.array([L, h * a, h * b])


def hyab(p, q):
    """HyAB distance (Abasi et al. 2020, [F20]): city-block in L*, Euclidean in (a*, b*)."""
    return abs(p[0] - q[0]) + math.hypot(p[1] - q[1], p[2] - q[2])


def ldr_flip_uniform(r, t, qc=QC, pc=PC, pt=PT, hunt=True):
    """[F20] LDR-FLIP of a uniform test colour t against a uniform reference r (linear RGB in [0, 1]): the
    compressed colour difference ΔE_c, the feature term being 0. Returns (ΔE_c, the HyAB distance)."""
    cmax = hyab(lab_hunt((0, 1, 0), hunt), lab_hunt((0, 0, 1), hunt)) ** qc  # pure green vs pure blue
    d = hyab(lab_hunt(r, hunt), lab_hunt(t, hunt))
    e, knee = d ** qc, pc * cmax
    return (pt * e / knee if e < knee else pt + (1 - pt) * (e - knee) / (cmax - knee)), d


def aces(x):
    """Narkowicz's fit of the ACES filmic curve, (2.51 y² + 0.03 y) / (2.43 y² + 0.59 y + 0.14) at y = 0.6 x."""
    y = 0.6 * np.asarray(x, np.float64)
    return y * (2.51 * y + 0.03) / (y * (2.43 * y + 0.59) + 0.14)


def x_085():
    """The exposed value x that the tone mapper maps to 0.85: with y = 0.6 x, aces = 0.85 is the quadratic
    (2.51 − 0.85·2.43) y² + (0.03 − 0.85·0.59) y − 0.85·0.14 = 0, whose roots have opposite signs; the positive one."""
    a, b, c = 2.51 - 0.85 * 2.43, 0.03 - 0.85 * 0.59, -0.85 * 0.14
    return (-b + math.sqrt(b * b - 4 * a * c)) / (2 * a) / 0.6


def exposures(y_max, y_median):
    """[H21]: c_start = log₂(x₀.₈₅ / Y_max), c_stop = log₂(x₀.₈₅ / Y_median), N = max(2, ⌈c_stop − c_start⌉)
    exposures c_i = c_start + i (c_stop − c_start) / (N − 1), i = 0 … N − 1."""
    start, stop = math.log2(x_085() / y_max), math.log2(x_085() / y_median)
    n = max(2, math.ceil(stop - start))
    return start + (stop - start) * np.arange(n) / (n - 1)


def tone_map(rgb, c):
    """[H21]'s LDR image at exposure c: clamp(aces(2^c · rgb), 0, 1)."""
    return np.clip(aces(2.0 ** c * np.asarray(rgb, np.float64)), 0.0, 1.0)


def hdr_flip_uniform(r, t, cs, **kw):
    """[H21] HDR-FLIP of uniform colours: the maximum of LDR-FLIP over the exposures cs. Returns (value, HyAB at
    the maximising exposure)."""
    return max(ldr_flip_uniform(tone_map(r, c), tone_map(t, c), **kw) for c in cs)


def luminance(rgb):
    return float(np.dot(LUMA, rgb))


def assert_flip_close(got, want, d):
    """got (float32 flip-evaluator) against want (float64 closed form), d the HyAB distance:
    want (1 − ε) ≤ got ≤ want^(1 − ΔE_f,max) (1 + ε), ε = 1e-5 + q_c · δ_HyAB / d."""
    eps = 1e-5 + QC * HYAB_ABS_ERROR / d
    lo, hi = want * (1 - eps), want ** (1 - FEATURE_RESIDUAL) * (1 + eps)
    assert lo <= got <= hi, (got, want, lo, hi)


def f32(rgb):
    """The colour as flip-evaluator receives it (metrics.flip hands it float32)."""
    return np.float32(rgb).astype(np.float64)


GREY = (1.0, 1.0, 1.0)

UNIFORM_PAIRS = [  # (expected / reference colour, rendered / test colour), linear sRGB
    (0.18 * np.array(GREY), 0.19 * np.array(GREY)),  # grey, small difference (ΔE ≈ 0.03)
    (0.18 * np.array(GREY), 0.5 * np.array(GREY)),  # grey, large difference
    (4.0 * np.array(GREY), 5.0 * np.array(GREY)),  # HDR grey above 1
    (2.0 * np.array(GREY), 50.0 * np.array(GREY)),  # HDR: the test saturates the tone mapper (the clamp at 1 acts)
    (1.0 * np.array(GREY), 0.001 * np.array(GREY)),  # near black: CIELab's linear segment, ΔE above the knee
    (np.array([0.6, 0.3, 0.1]), np.array([0.62, 0.3, 0.1])),  # chromatic, small difference (ΔE ≈ 0.017)
    (np.array([0.8, 0.2, 0.1]), np.array([0.1, 0.3, 0.9])),  # chromatic, large difference (orange vs blue)
    (np.array([3.0, 1.5, 0.5]), np.array([2.5, 1.8, 0.4])),  # chromatic HDR above 1
]


@pytest.mark.parametrize("e,x", UNIFORM_PAIRS, ids=["grey-small", "grey-large", "hdr-grey", "hdr-saturating",
                                                   "near-black", "chroma-small", "chroma-large", "hdr-chroma"])
def test_flip_of_uniform_images_by_hand(e, x):
    """HDR-FLIP of a uniform test image x against a uniform reference e, in closed form.

    HDR-FLIP [H21]: with Y the luminance (0.2126 R + 0.7152 G + 0.0722 B) of the reference,
    c_start = log₂(x₀.₈₅ / max Y), c_stop = log₂(x₀.₈₅ / median Y), x₀.₈₅ the value the tone mapper maps to 0.85
    (the positive root of a quadratic, `x_085`), N = max(2, ⌈c_stop − c_start⌉) exposures c_i evenly from c_start to
    c_stop; at each, LDR images clamp(T(2^{c_i} ·), 0, 1) with T Narkowicz's ACES fit at 0.6 x (flip-evaluator's
    default tone mapper, its coefficients 0.6²·2.51, 0.6·0.03, 0, 0.6²·2.43, 0.6·0.59, 0.14); HDR-FLIP is the
    per-pixel maximum of LDR-FLIP over the exposures; `metrics.flip` is its mean over the pixels.
    For a uniform reference max Y = median Y = Y_e, so c_start = c_stop = c = log₂(x₀.₈₅ / Y_e), N = 2 identical
    exposures, and the LDR pair is r = clamp(T(x₀.₈₅ e / Y_e)), t = clamp(T(x₀.₈₅ x / Y_e)): the reference's
    luminance goes to ≈ 0.85 whatever its scale (a grey reference becomes exactly 0.85 in every channel).

    LDR-FLIP [F20] of (r, t):
    1. linear RGB → XYZ → YyCxCz (Yy = 116 Y/Y_n − 16, Cx = 500 (X/X_n − Y/Y_n), Cz = 200 (Y/Y_n − Z/Z_n)), a linear
       map; each channel is convolved with its CSF filter (Gaussians, a sum of two for Cz), normalised to unit sum.
       Uniform images: every tap sees the same colour, so filtering returns it unchanged. At the border
       flip-evaluator pads by clamping the index to the image (edge replication, `min(max(0, x + i), w − 1)`), so
       the border taps also see the same colour: no border effect, even for an 8×8 image narrower than the
       21-pixel filter.
    2. back to linear RGB (the inverse map: r, t again), clamped to [0, 1] (no-op here), → CIELab (D65),
       Hunt adjustment (a*, b*) ← 0.01 L* (a*, b*), HyAB distance d = |ΔL*| + ‖Δ(a*, b*)‖.
    3. ΔE = d^{q_c}, q_c = 0.7, compressed with c_max = HyAB(green, blue)^{q_c} (pure linear-RGB green and blue,
       Hunt-adjusted) and knee p_c c_max, p_c = 0.4: ΔE_c = p_t ΔE / (p_c c_max) below the knee, else
       p_t + (1 − p_t)(ΔE − p_c c_max) / (c_max − p_c c_max), p_t = 0.95.
    4. feature term: edges and points of Yy normalised to [0, 1], by the first and second derivatives of a Gaussian
       (σ = 0.5 · 0.082° · PPD), whose weights sum to 0: on a uniform image (again with edge-replicated borders)
       both responses are 0 for reference and test, so ΔE_f = (max(|Δedge|, |Δpoint|) / √2)^{q_f} = 0.
    5. FLIP = ΔE_c^{1 − ΔE_f} = ΔE_c. Both exposures give it; the maximum and the mean over pixels are ΔE_c too.

    Tolerance (flip-evaluator is float32, unit roundoff u = 2⁻²⁴): (i) the colour path carries L*, a*, b* ≲ 100
    with absolute errors ≈ 100 u × tens of operations ≲ δ = 1e-4 on d, so ΔE_c has a relative error
    ≤ ε = 1e-5 + q_c δ / d (1e-5 for c_max, the powers and the mean); (ii) the derivative weights sum to 0 only up to
    rounding, so a uniform image leaves edge/point magnitudes r ≲ √2 × 2 passes × 19 taps × u ≈ 3e-6 instead of 0,
    and q_f = 0.5 turns that into ΔE_f = (r / √2)^{q_f} ≲ 1.5e-3 (the observed values imply ΔE_f ≈ 4e-5 … 3e-4):
    FLIP = ΔE_c^{1 − ΔE_f} ≥ ΔE_c, larger by a relative ΔE_f |ln ΔE_c|. Hence
    want (1 − ε) ≤ got ≤ want^{1 − 2e-3} (1 + ε) (`assert_flip_close`). Observed: got − want is positive in every
    case, as (ii) predicts, + 9e-6 (ΔE_c ≈ 0.97) … + 1.2e-3 (the small chromatic pair, ΔE_c ≈ 0.017) relative, at
    most 14 % of the allowed excess. Planted in the reference, a wrong q_c (0.75 or 0.65), p_t (0.9), p_c (0.5),
    a missing Hunt adjustment or a 0.8 exposure target fails every pair (by 0.2 % … 42 %); dropping the clamp fails
    the saturating pair (by 10 %); swapping e and x in the call (the exposure is the reference's) fails every pair.

    What uniform images cannot see: the 0.6 pre-scale of the tone mapper (the exposure normalisation x₀.₈₅ / Y_e
    absorbs any scale of the tone mapper's argument; the next test checks it through the exposures), the digits
    of the D65 white ((0.3127, 0.3290) instead of (0.31271, 0.32902) moves the values by ≤ 2e-5 relative) and the
    exposure's luminance weights (the derived matrix's Y row instead of BT.709's: ≤ 5e-5), both inside the float32
    tolerance; the viewing distance (PPD) only sets the filter radii, which uniform images do not see. No formula of
    the papers had to be bent for these inputs.
    """
    e, x = f32(e), f32(x)
    want, d = hdr_flip_uniform(e, x, exposures(luminance(e), luminance(e)))
    ones = np.ones((8, 8, 1))
    got = metrics.flip(ones * x, ones * e)
    assert_flip_close(got, want, d)


def test_flip_of_a_two_region_image_away_from_the_edge_by_hand():
    """HDR-FLIP with several exposures: a reference made of two uniform vertical bands, A (columns 0–31, chromatic,
    luminance Y_A ≈ 2.14) and B (columns 32–95, grey 0.03), and a test with other uniform colours in the same bands.

    Exposures [H21]: max Y = Y_A; B covers 2/3 of the pixels, so both middle values of the sorted luminances are
    Y_B and the median is Y_B whichever convention takes it (flip-evaluator 1.7 takes the upper middle value of
    the sorted luminances; older versions the mean of the two middle ones: the median of an even count, but not of
    an odd one, a deviation these inputs avoid). So c_start = log₂(x₀.₈₅ / Y_A), c_stop = log₂(x₀.₈₅ / Y_B),
    N = ⌈log₂(Y_A / Y_B)⌉ = 7 exposures, and HDR-FLIP at a pixel of a band is max_i LDR-FLIP_i of its colours. A's
    maximum is at c_start (A at 0.85), B's (dark, 1.2× brighter in the test) at the fourth exposure, c₃: B's value
    checks the exposures' range and spacing (planted in the reference: the mean luminance for the median moves it
    by 16 %, only c_start and c_stop by 74 %; N + 1 exposures by 0.3 %, inside the tolerance, but the reported
    number of exposures catches that), and the reported c_start, c_stop check the tone mapper's 0.6 pre-scale
    (without it both shift by log₂ 0.6).
    Away from the band edge (farther than the CSF filter radius, 10 pixels, and the feature filter radius, 9, at
    67 PPD; 16 taken) every filter tap sees the band's colour (the image border replicates it, as in the uniform
    test), so the closed form of `test_flip_of_uniform_images_by_hand` holds per band and per exposure. Near the
    edge the value is not a closed form, so `metrics.flip`'s mean is checked through the error map of the call it
    makes (flip_evaluator.evaluate(e, x, "HDR", applyMagma=False)): the exposures it reports, the map's bands,
    and that metrics.flip is that map's mean (with e as the reference: swapping changes the exposures).
    """
    import flip_evaluator

    ref_a, ref_b = f32([3.0, 2.0, 1.0]), f32([0.03, 0.03, 0.03])
    test_a, test_b = f32([2.4, 2.2, 1.3]), f32([0.036, 0.036, 0.036])
    h, w, w_a = 8, 96, 32
    e = np.empty((h, w, 3))
    x = np.empty((h, w, 3))
    e[:, :w_a], e[:, w_a:] = ref_a, ref_b
    x[:, :w_a], x[:, w_a:] = test_a, test_b

    cs = exposures(luminance(ref_a), luminance(ref_b))
    assert len(cs) == 7
    # the inputs' point: band B's error peaks at an inner exposure, so the exposures' number and spacing matter
    peak_b = np.argmax([ldr_flip_uniform(tone_map(ref_b, c), tone_map(test_b, c))[0] for c in cs])
    assert 0 < peak_b < len(cs) - 1

    fmap, _, params = flip_evaluator.evaluate(np.ascontiguousarray(e, np.float32),
                                              np.ascontiguousarray(x, np.float32), "HDR", applyMagma=False)
    # in stops; float32 log₂ of x₀.₈₅ / Y is good to ≈ 1e-6
    assert params["startExposure"] == pytest.approx(cs[0], abs=1e-5)
    assert params["stopExposure"] == pytest.approx(cs[-1], abs=1e-5)
    assert params["numExposures"] == len(cs)

    margin = 16
    assert margin > max(COLOUR_RADIUS, FEATURE_RADIUS)
    fmap = np.asarray(fmap, np.float64).reshape(h, w)
    for band, ref, test in ((fmap[:, :w_a - margin], ref_a, test_a), (fmap[:, w_a + margin:], ref_b, test_b)):
        want, d = hdr_flip_uniform(ref, test, cs)
        assert np.ptp(band) == 0.0  # a band's interior is uniform
        assert_flip_close(float(band[0, 0]), want, d)

    assert metrics.flip(x, e) == pytest.approx(float(fmap.mean()), rel=1e-5)
