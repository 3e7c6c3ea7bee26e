"""Image error metrics against a case's closed-form (expected) image, and the convergence figures.

Every function takes the rendered image x and the expected image e as float arrays of one shape (H, W, C) and
returns a float (NaN/Inf in x propagate: a metric of an image with a NaN is NaN, never a number made up by
zeroing it; `finite_count` says how many pixels were non-finite).

- RMSE = √(mean (x − e)²)
- relMSE = mean (x − e)² / (e² + ε), ε = 1e-2 (Rousselle et al. 2011, "Adaptive sampling and reconstruction
  using greedy error minimization", the ε that keeps near-black pixels from dominating)
- SMAPE = mean 2|x − e| / (|x| + |e|), a pixel with x = e = 0 contributing 0 (its error is exactly zero)
- PSNR = 10 log₁₀(R² / MSE) and SSIM (Wang et al. 2004) through scikit-image with the data range stated:
  R = max(e) − min(0, min(e)), the expected image's peak above zero (a constant expected image has no
  max − min range, so the range is taken from zero). SSIM uses scikit-image's default 7×7 uniform window on
  the channels and is None for images smaller than 7×7 (probe sensors).
- FLIP (Andersson et al. 2021, HDR-FLIP, "Visualizing errors in rendered high dynamic range images") through the
  `flip-evaluator` package in HDR mode, on linear sRGB; None for images smaller than 7×7.
- ΔE2000 (CIE 2000 colour difference, Sharma et al. 2005) through colour-science: linear sRGB → CIE XYZ
  (D65) → CIE L*a*b*, with the reference white scaled to the expected image's largest luminance Y (so that
  L* = 100 there); the mean over pixels. Meaningful for spectral and colour cases.
- efficiency = 1 / (MSE · t), t the render seconds (the inverse of the work needed for a unit of error).
- convergence slope: the least-squares slope of log error against log N (or log t); −½ for an unbiased Monte
  Carlo estimator of RMSE, a plateau (slope → 0) means bias.
"""

from __future__ import annotations

import math

import numpy as np

RELMSE_EPS = 1e-2


def _pair(x, e):
    x = np.asarray(x, np.float64)
    e = np.asarray(e, np.float64)
    if x.shape != e.shape:
        raise ValueError(f"image shapes differ: {x.shape} vs {e.shape}")
    return x, e


def finite_count(x) -> int:
    """Number of non-finite values (NaN or ±Inf) in x.

    >>> finite_count([1.0, float("nan"), float("inf")])
    2
    """
    return int(np.size(x) - np.isfinite(np.asarray(x, np.float64)).sum())


def mse(x, e) -> float:
    """MSE = mean (x − e)² over every pixel and channel.

    >>> mse([[[1.0], [3.0]]], [[[1.0], [2.0]]])
    0.5
    """
    x, e = _pair(x, e)
    return float(np.mean((x - e) ** 2))


def rmse(x, e) -> float:
    """RMSE = √MSE; NaN where the MSE is not finite.

    >>> rmse([[[1.0], [3.0]]], [[[1.0], [2.0]]]) == 0.5 ** 0.5
    True
    >>> rmse([[[float("nan")], [3.0]]], [[[1.0], [2.0]]])
    nan
    """
    return math.sqrt(mse(x, e)) if math.isfinite(mse(x, e)) else float("nan")


def relmse(x, e, eps: float = RELMSE_EPS) -> float:
    """relMSE = mean (x − e)² / (e² + ε), ε = RELMSE_EPS: here (0 + 1/(4 + 0.01))/2.

    >>> round(relmse([[[1.0], [3.0]]], [[[1.0], [2.0]]]), 6)
    0.124688
    """
    x, e = _pair(x, e)
    return float(np.mean((x - e) ** 2 / (e * e + eps)))


def smape(x, e) -> float:
    """SMAPE = mean 2|x − e| / (|x| + |e|), a pixel with x = e = 0 contributing 0: here (0 + 2·2/4)/2.

    >>> smape([0.0, 1.0], [0.0, 3.0])
    0.5
    """
    x, e = _pair(x, e)
    num = 2.0 * np.abs(x - e)
    den = np.abs(x) + np.abs(e)
    with np.errstate(invalid="ignore", divide="ignore"):
        r = np.where(den > 0, num / np.where(den > 0, den, 1.0), np.where(num == 0, 0.0, np.nan))
    r = np.where(np.isfinite(x), r, np.nan)
    return float(np.mean(r))


def data_range(e) -> float:
    """The data range R stated for PSNR and SSIM: max(e) − min(0, min(e)), from zero for a positive image.

    >>> data_range([1.0, 2.0]), data_range([-1.0, 2.0])
    (2.0, 3.0)
    """
    e = np.asarray(e, np.float64)
    return float(e.max() - min(0.0, float(e.min())))


def psnr(x, e) -> float:
    """PSNR = 10 log₁₀(R² / MSE) in dB, R = `data_range` (e): here 10 log₁₀(4/0.5) = 10 log₁₀ 8; inf when x = e.

    >>> round(psnr([[[1.0], [3.0]]], [[[1.0], [2.0]]]), 4)
    9.0309
    >>> psnr([1.0, 2.0], [1.0, 2.0])
    inf
    """
    x, e = _pair(x, e)
    m = mse(x, e)
    if not math.isfinite(m):
        return float("nan")
    return float("inf") if m == 0 else 10.0 * math.log10(data_range(e) ** 2 / m)


def _big_enough(x) -> bool:
    return x.ndim >= 2 and min(x.shape[0], x.shape[1]) >= 7


def ssim(x, e) -> float | None:
    """Mean SSIM (Wang et al. 2004; scikit-image, 7×7 window, data range `data_range` (e)); None below 7×7.

    >>> import numpy as np
    >>> ssim(np.full((7, 7, 3), 0.5), np.full((7, 7, 3), 0.5)), ssim(np.ones((2, 2, 3)), np.ones((2, 2, 3)))
    (1.0, None)
    """
    from skimage.metrics import structural_similarity

    x, e = _pair(x, e)
    if not _big_enough(x):
        return None
    if not np.isfinite(x).all():
        return float("nan")
    ch = {"channel_axis": -1} if x.ndim == 3 else {}
    return float(structural_similarity(e, x, data_range=data_range(e), **ch))


def flip(x, e) -> float | None:
    """Mean HDR-FLIP error of x against the reference e (linear sRGB, non-negative); None below 7×7.

    >>> import numpy as np
    >>> flip(np.full((7, 7, 3), 0.5), np.full((7, 7, 3), 0.5))
    0.0
    """
    import flip_evaluator

    x, e = _pair(x, e)
    if not _big_enough(x):
        return None
    if not np.isfinite(x).all():
        return float("nan")
    rgb = lambda a: np.ascontiguousarray(np.repeat(a[..., None], 3, -1) if a.ndim == 2 else a[..., :3],  # noqa: E731
                                         np.float32)
    _, mean_err, _ = flip_evaluator.evaluate(rgb(np.maximum(e, 0)), rgb(np.maximum(x, 0)), "HDR",
                                             applyMagma=False)
    return float(mean_err)


def delta_e2000(x, e) -> float:
    """Mean CIE ΔE2000 over pixels; x, e linear sRGB (..., 3). Equal images differ by 0; a grey 10 % brighter
    than the reference white by about 2.1 (L* = 100 is the reference's luminance).

    >>> import numpy as np
    >>> grey = np.full((2, 2, 3), 0.5)
    >>> delta_e2000(grey, grey), round(delta_e2000(1.1 * grey, grey), 2)
    (0.0, 2.11)
    """
    import colour

    x, e = _pair(x, e)
    if x.shape[-1] != 3:
        raise ValueError("ΔE2000 needs RGB images")
    if not np.isfinite(x).all():
        return float("nan")
    cs = colour.RGB_COLOURSPACES["sRGB"]
    to_xyz = lambda a: colour.RGB_to_XYZ(a, cs, apply_cctf_decoding=False)  # noqa: E731
    xe, xx = to_xyz(e), to_xyz(x)
    ymax = float(xe[..., 1].max())
    if ymax <= 0:
        ymax = 1.0
    wp = cs.whitepoint
    lab = lambda a: colour.XYZ_to_Lab(a / ymax, wp)  # noqa: E731
    return float(np.mean(colour.delta_E(lab(xe), lab(xx), method="CIE 2000")))


def efficiency(x, e, seconds: float) -> float:
    """1/(MSE·t), t in seconds; inf for an exact image, NaN without a positive time.

    >>> efficiency([[[1.0], [3.0]]], [[[1.0], [2.0]]], seconds=2.0)
    1.0
    """
    m = mse(x, e)
    if not math.isfinite(m) or seconds <= 0:
        return float("nan")
    return float("inf") if m == 0 else 1.0 / (m * seconds)


def convergence_slope(n, err) -> float:
    """Least-squares slope of log err against log n (n: sample counts or seconds); NaN with fewer than two
    usable points. An RMSE that halves when the samples quadruple has slope −½.

    >>> round(convergence_slope([16, 64, 256], [0.4, 0.2, 0.1]), 12)
    -0.5
    """
    n = np.asarray(n, np.float64)
    err = np.asarray(err, np.float64)
    ok = (n > 0) & (err > 0) & np.isfinite(err)
    if ok.sum() < 2:
        return float("nan")
    return float(np.polyfit(np.log(n[ok]), np.log(err[ok]), 1)[0])


def all_metrics(x, e, seconds: float | None = None, colour_case: bool = True) -> dict:
    """Every metric of the module, as a dict of floats (None where a metric does not apply).

    >>> m = all_metrics([[[1.0], [3.0]]], [[[1.0], [2.0]]], seconds=2.0, colour_case=False)
    >>> m["mse"], m["efficiency"], m["ssim"], m["delta_e2000"], m["non_finite"]
    (0.5, 1.0, None, None, 0)
    """
    x, e = _pair(x, e)
    d = {"rmse": rmse(x, e), "mse": mse(x, e), "relmse": relmse(x, e), "smape": smape(x, e), "psnr": psnr(x, e),
         "ssim": ssim(x, e), "flip": flip(x, e), "data_range": data_range(e), "non_finite": finite_count(x)}
    d["delta_e2000"] = delta_e2000(x, e) if colour_case and x.shape[-1] == 3 else None
    if seconds is not None:
        d["seconds"] = seconds
        d["efficiency"] = efficiency(x, e, seconds)
    return d
