r"""Variance calibration: are the per-pixel variances the tests divide by the variances of the pixel means?

Every z of the gate is (x̄ − E)/σ with σ² from the per-pixel sample variances, so a variance k times too large
silently lowers every test's power (the detectable bias grows by √k) and one k times too small inflates every z
by √k. Neither moves a mean, so no bias test can see it. This module tests the variances themselves, with its own
share of the run's α.

**Independent halves** (fredholm's own tracer). A check's samples [0, n) are rendered as the disjoint ranges
[0, n/2) and [n/2, n) (counter-based random numbers make them independent; their moments merge exactly into the
whole render's). Consecutive pixels are pooled into tiles of at least CAL_TILE_SAMPLES samples per half (as the
per-pixel tests pool theirs), so that each tile's half means are close to normal. For tile t with half means
a_t, b_t (sums over its pixels) and half variances u_t, w_t (sums of the pixels' s²/n),

    z_t = (a_t − b_t) / √(u_t + w_t)

is N(0, 1) when the variances are right, whatever the sample distribution (E[(a − b)²] = Var a + Var b, and s²
is unbiased). A variance k times too large makes z_t² average 1/k, one k times too small k. A check's term is
S = Σ_t z_t² over its K tiles, reported as the ratio S/K; the run sums S and K over its checks and tests S
against the χ² law with K degrees of freedom, two-sided, at its own Šidák level.

**Residual spread** (another renderer's own variances, where no second independent render exists). The tiles'
residuals r_t against the closed form, centred on their mean r̄ (which removes a uniform bias, the bias tests'
business), give S = Σ_t (r_t − r̄)² / v_t with v_t the renderer's variance of the tile sum, χ² with K − 1 degrees
of freedom for K tiles of equal size. A renderer that writes M2/n for M2/(n − 1) shows as S/(K − 1) ≈ n/(n − 1),
one whose variance is 2× off as ½ or 2.

A tile whose variance and difference are both exactly 0 (a deterministic pixel) carries no information and is
left out; a tile with zero variance but a non-zero difference is a variance that cannot be right, and makes the
term infinite.
"""

from __future__ import annotations

import math

import numpy as np
from scipy import stats


CAL_TILE_SAMPLES = 4096   # samples per half in a calibration tile, at least


def tiles(a: np.ndarray, spp: int) -> np.ndarray:
    """Sums over tiles of g consecutive pixels, g·spp ≥ CAL_TILE_SAMPLES (the remainder pixels are left out)."""
    a = np.asarray(a, np.float64).ravel()
    g = max(1, math.ceil(CAL_TILE_SAMPLES / max(spp, 1)))
    k = a.size // g
    if k == 0:
        return a[:0]
    return a[: k * g].reshape(k, g).sum(1)


def chi2_term(sq: np.ndarray, v: np.ndarray, dof_loss: int = 0) -> dict:
    """S = Σ sq/v over the informative tiles, their number K and the degrees of freedom K − dof_loss."""
    keep = (v > 0) | (sq > 0)
    sq, v = sq[keep], v[keep]
    if not (np.isfinite(sq).all() and np.isfinite(v).all()) or not (v > 0).all():
        return {"S": math.inf, "dof": max(int(sq.size) - dof_loss, 0), "ratio": math.inf}
    dof = max(int(sq.size) - dof_loss, 0)
    S = float(np.sum(sq / v)) if dof > 0 else 0.0
    return {"S": S, "dof": dof, "ratio": S / dof if dof else 1.0}


def halves(ma, mb, channel: int) -> dict:
    """The independent-halves term of one check on one channel, from the Moments of [0, n/2) and [n/2, n).
    One channel per check (G, or Y): the channels of a pixel share its paths, so their z are dependent and a
    sum over them would not follow the χ² law."""
    spp = int(min(ma.n.max(), mb.n.max())) if ma.n.size else 0
    d = tiles(ma.mean[..., channel], spp) - tiles(mb.mean[..., channel], spp)
    v = tiles(ma.variance_of_mean[..., channel], spp) + tiles(mb.variance_of_mean[..., channel], spp)
    return {"method": "halves", **chi2_term(d * d, v)}


def residuals(mean, variance_of_mean, expected, channel: int, spp: int) -> dict:
    """The residual-spread term of one render that supplies its own variances of the pixel means (one
    channel, as for the halves)."""
    r = tiles(np.asarray(mean[..., channel], np.float64) - np.asarray(expected[..., channel], np.float64), spp)
    if r.size < 2:
        return {"method": "residuals", "S": 0.0, "dof": 0, "ratio": 1.0}
    v = tiles(variance_of_mean[..., channel], spp) * (1 - 1 / r.size)
    return {"method": "residuals", **chi2_term((r - r.mean()) ** 2, v, dof_loss=1)}


def pooled(per_check: list[dict | None], level: float) -> dict:
    """The run's test: S = Σ S_k against χ² with K = Σ K_k degrees of freedom, two-sided at ``level``."""
    terms = [t for t in per_check if t and t["dof"] > 0]
    S = float(sum(t["S"] for t in terms))
    K = int(sum(t["dof"] for t in terms))
    if K == 0:
        return {"name": "variance_calibration", "checks": 0, "S": 0.0, "dof": 0, "ratio": 1.0, "z": 0.0,
                "p_value": 1.0, "level": level, "passed": True, "worst": None}
    if math.isfinite(S):
        p = float(2 * min(stats.chi2.cdf(S, K), stats.chi2.sf(S, K)))
        z = float(stats.norm.isf(stats.chi2.sf(S, K))) if 0 < stats.chi2.sf(S, K) < 1 else math.copysign(math.inf, S - K)
    else:
        p, z = 0.0, math.inf
    zk = lambda t: (t["S"] - t["dof"]) / math.sqrt(2 * t["dof"])  # noqa: E731  each check's own deviation
    worst = max(terms, key=lambda t: abs(zk(t)) if math.isfinite(t["S"]) else math.inf)
    return {"name": "variance_calibration", "method": terms[0]["method"], "checks": len(terms), "S": S, "dof": K,
            "ratio": S / K, "z": z, "p_value": p, "level": level, "passed": bool(p >= level),
            "worst": {"check": worst.get("check"), "ratio": worst["ratio"], "tiles": worst["dof"]}}
