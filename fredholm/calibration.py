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

**Residual spread** (another renderer's own variances, where no second independent render exists). With r_i
the residual of pixel i against the closed form, centred on its image mean r̄ (which removes a uniform bias, the
bias tests' business), and v_i the renderer's variance of the pixel mean, E[Σ_i (r_i − r̄)²] = (1 − 1/N) Σ_i E[v_i]
for N independent pixels, whatever the sample law. The ratio of sums

    R = Σ_i (r_i − r̄)² / ((1 − 1/N) Σ_i v_i)

is therefore 1 up to O(1/N) when the variances are right — pixels are not pooled into tiles here, since a ratio
of sums needs no normal pixel means, and a renderer's images are often small and few — with the delta-method
standard error of a ratio of sums of independent terms, se²(R) = Σ_i (q_i − R v'_i)² / (Σ_i v'_i)² (q_i the
squared centred residual, v'_i = (1 − 1/N) v_i), z = (R − 1)/se. A render with fewer than MIN_PIXELS pixels
gives no term (its se would rest on too few terms). The run pools the renders' z by Stouffer's Z = Σ z_k/√m. A
renderer that writes M2/n for M2/(n − 1) shows as R = n/(n − 1), one whose variance is 2× off as ½ or 2.

A tile whose variance and difference are both exactly 0 (a deterministic pixel) carries no information and is
left out; a tile with zero variance but a non-zero difference is a variance that cannot be right, and makes the
term infinite.
"""

from __future__ import annotations

import math

import numpy as np
from scipy import stats

from .stats import Z_POWER, p_value, sidak_level, z_critical, z_test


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
    return {"method": "halves", **chi2_term(d * d, v), "pixels": pixel_sums(ma, mb, channel)}


def pixel_sums(ma, mb, channel: int) -> dict:
    """The sums one check gives its sample-count class (`by_class`): per pixel i, q_i = (a_i − b_i)² of its half
    means and v_i = u_i + w_i of their variances; Q = Σ q, V = Σ v and the second moments Σ q², Σ q v, Σ v² of the
    delta-method standard error. ``n`` is the half's sample count, the class. Deterministic pixels (v = q = 0)
    are left out."""
    n = int(min(ma.n.max(), mb.n.max())) if ma.n.size else 0
    q = ((ma.mean[..., channel] - mb.mean[..., channel]) ** 2).astype(np.float64).ravel()
    v = (ma.variance_of_mean[..., channel] + mb.variance_of_mean[..., channel]).astype(np.float64).ravel()
    keep = (v > 0) | (q > 0)
    q, v = q[keep], v[keep]
    return {"n": n, "pixels": int(q.size), "Q": float(q.sum()), "V": float(v.sum()), "QQ": float(np.sum(q * q)),
            "QV": float(np.sum(q * v)), "VV": float(np.sum(v * v))}


MIN_PIXELS = 64        # pixels a residual-spread term needs
ROUNDING_MARGIN = 10   # a pixel's standard error must exceed this many rounding floors to enter it


def residuals(mean, variance_of_mean, expected, channel: int, rounding: float = 0.0) -> dict:
    """The residual-spread term of one render that supplies its own variances of the pixel means (one
    channel, as for the halves). Pixels whose standard error is below ROUNDING_MARGIN × the precision's rounding
    floor ``rounding``·|E| are left out: there a fixed rounding error of the pixel (the same in every sample,
    so not in its variance) outweighs the noise, and the residual would not measure the variance (an NEE
    estimate in the interior sphere is such a pixel)."""
    r = (np.asarray(mean[..., channel], np.float64) - np.asarray(expected[..., channel], np.float64)).ravel()
    v = np.asarray(variance_of_mean[..., channel], np.float64).ravel()
    e = np.abs(np.asarray(expected[..., channel], np.float64)).ravel()
    keep = ~(v < (ROUNDING_MARGIN * rounding * e) ** 2)   # NaN and Inf stay, to be rejected below
    r, v = r[keep], v[keep]
    N = r.size
    if N < MIN_PIXELS:
        return {"method": "residuals", "ratio": 1.0, "stderr": 0.0, "z": 0.0, "dof": 0}
    q = (r - r.mean()) ** 2
    v = v * (1 - 1 / N)
    if not (np.isfinite(q).all() and np.isfinite(v).all()) or v.sum() <= 0:
        return {"method": "residuals", "ratio": math.inf, "stderr": 0.0, "z": math.inf, "dof": N}
    V = float(v.sum())
    R = float(q.sum()) / V
    se = float(np.sqrt(np.sum((q - R * v) ** 2)) / V)
    z, _ = z_test(R, 1.0, se)
    return {"method": "residuals", "ratio": R, "stderr": se, "z": z, "dof": N}


def pooled(per_check: list[dict | None], level: float) -> dict:
    """The run's test, two-sided at ``level``: for independent halves S = Σ S_k against χ² with K = Σ K_k
    degrees of freedom; for residual spreads Stouffer's Z over the renders' z."""
    terms = [t for t in per_check if t and t["dof"] > 0]
    if not terms:
        return {"name": "variance_calibration", "method": None, "checks": 0, "dof": 0, "ratio": 1.0, "z": 0.0,
                "p_value": 1.0, "level": level, "passed": True, "worst": None}
    method = terms[0]["method"]
    if method == "halves":
        S = float(sum(t["S"] for t in terms))
        K = int(sum(t["dof"] for t in terms))
        ratio = S / K
        if math.isfinite(S):
            sf = float(stats.chi2.sf(S, K))
            p = float(2 * min(stats.chi2.cdf(S, K), sf))
            z = float(stats.norm.isf(sf)) if 0 < sf < 1 else math.copysign(math.inf, S - K)
        else:
            p, z = 0.0, math.inf
        dev = lambda t: (t["S"] - t["dof"]) / math.sqrt(2 * t["dof"])  # noqa: E731  each check's deviation
    else:
        zs = [t["z"] for t in terms]
        K = int(sum(t["dof"] for t in terms))
        z = float(np.sum(zs) / math.sqrt(len(zs))) if all(math.isfinite(x) for x in zs) else math.inf
        p = p_value(z)
        w = np.array([1 / t["stderr"] ** 2 if t["stderr"] > 0 else 0.0 for t in terms])
        ratio = float(np.sum(w * [t["ratio"] for t in terms]) / w.sum()) if w.sum() > 0 else terms[0]["ratio"]
        dev = lambda t: t["z"]  # noqa: E731
    worst = max(terms, key=lambda t: abs(dev(t)) if math.isfinite(t["ratio"]) else math.inf)
    return {"name": "variance_calibration", "method": method, "checks": len(terms), "dof": K, "ratio": ratio,
            "z": z, "p_value": p, "level": level, "passed": bool(p >= level),
            "worst": {"check": worst.get("check"), "ratio": worst["ratio"], "tiles": worst["dof"]}}


def miscalibration_flag(c: dict) -> str:
    """The flag a renderer's rows carry when its pooled variance calibration rejects."""
    return f"variance miscalibrated (ratio {c['ratio']:.3g})"


def describe(c: dict, spp: list[int] | tuple[int, ...] = (), of: str = "row") -> str:
    """One line on a pooled variance calibration (`pooled`): the ratio (S/K of the halves, R of the residuals'
    spread), which is 1 when the variances are right, 1/k for variances k times too large and n/(n − 1) for M2/n
    written for M2/(n − 1); the test, and what a rejection means. ``of`` names what the terms came from (a
    compare row, a gate check); ``spp`` the sample counts judged, for the M2/n hint."""
    if not c.get("checks"):
        return f"variance calibration: not checked (no {of} gave per-pixel variances)"
    R = c["ratio"]
    unit = "tiles" if c.get("method") == "halves" else "pixels"
    head = (f"variance calibration: ratio {R:.4g} over {c['dof']} {unit} of {c['checks']} "
            f"{of}{'s' if c['checks'] != 1 else ''} (1 when calibrated), z = {c['z']:+.2f}, p = {c['p_value']:.3g} "
            f"at level {c['level']:.3g}")
    if c["passed"]:
        return head + ": pass, no miscalibration detected"
    if not math.isfinite(R):
        what = "a zero or non-finite variance where the residuals spread: the variances cannot be right"
    elif R < 1:
        what = (f"the variances are about {1 / R:.3g}× too large: every test's σ is {math.sqrt(1 / R):.3g}× too "
                f"wide and its power lower than stated")
    else:
        what = f"the variances are about {R:.3g}× too small: every z is {math.sqrt(R):.3g}× too large"
        ns = sorted({int(n) for n in spp if n and n > 1})
        # the hint where R lies far nearer n/(n − 1) than 1 (on a log scale)
        if len(ns) == 1 and abs(math.log(R) - math.log(ns[0] / (ns[0] - 1))) < math.log(R) / 2:
            n = ns[0]
            what += f" (M2/n written for M2/(n − 1) gives n/(n − 1) = {n / (n - 1):.4g} at n = {n})"
    w = c.get("worst") or {}
    worst = f"; furthest {of} {w['check']} (ratio {w['ratio']:.4g})" if w.get("check") else ""
    return f"{head}: FAIL, {miscalibration_flag(c)}: {what}{worst}"


# --- sample-count classes ---------------------------------------------------------------------------------------
#
# The pooled χ² above is dominated by the many-sample checks, whose tiles are most of K, and its statistic
# E[z_t²] = E[d²/v] is not exactly 1 where v is noisy: for a tile's v with relative variance c², E[d²/v] ≈ 1 + c²
# (less a covariance term), and c² grows with the samples' kurtosis over the tile's pixels' few samples (the closed
# box at 16 spp reads S/K ≈ 1.1 on correct code). A variance off by n/(n − 1) at small n — M2/n written for
# M2/(n − 1) — hides there. The class test therefore judges each sample-count class (the checks whose halves
# have n samples per pixel) by a ratio of sums over pixels,
#
#     R_n = Σ_i q_i / Σ_i v_i,   q_i = (a_i − b_i)²,   v_i = u_i + w_i,
#
# whose expectation is 1 up to O(1/N) for calibrated variances whatever the sample law, because E[q_i] =
# Var a_i + Var b_i = E[v_i] exactly (s² is unbiased): no kurtosis correction is needed, only its standard error,
# which the delta method takes from the same terms: se²(R) = Σ (q_i − R v_i)² / (Σ v_i)² (the kurtosis enters
# through the spread of q_i). z = (R − 1)/se is normal for many pixels; the test is two-sided. M2/n reads
# R = n/(n − 1) exactly (8/7 at 8 samples a half, a 16-spp check), variances k times off 1/k or k.

MIN_CLASS_TERMS = 1000   # effective terms (Σq)²/Σq² a class needs to be judged


def by_class(per_check: list[dict | None], level: float) -> dict:
    """The class test over the checks' halves terms: one family of the run's Šidák split (``level``), split
    again by Šidák over the classes it judges. Per class: its checks, pixels, R, se, z, p, the ratio it resolves
    with probability 0.9 (`resolves`, 1 + (z_crit + z_0.9)·se) and its verdict. A class whose effective number of
    terms (Σq)²/Σq² is below MIN_CLASS_TERMS is reported and not judged: a few dominant pixels (a mesh outline's
    Bernoulli coverage, a handful of probes) leave R too skewed for the normal tail at the family's level."""
    groups: dict[int, list[dict]] = {}
    for t in per_check:
        px = (t or {}).get("pixels")
        if px and px["pixels"] >= MIN_PIXELS and px["n"] >= 2:
            groups.setdefault(px["n"], []).append({**px, "check": t.get("check")})
    sums = {n: {k: sum(x[k] for x in g) for k in ("Q", "V", "QQ", "QV", "VV")} for n, g in groups.items()}
    neff = {n: (t["Q"] ** 2 / t["QQ"] if t["QQ"] > 0 else 0.0) if math.isfinite(t["QQ"]) else math.inf
            for n, t in sums.items()}
    judged = [n for n in groups if neff[n] >= MIN_CLASS_TERMS]
    each = sidak_level(level, len(judged)) if judged else level
    zc = z_critical(each)
    out = []
    for n in sorted(groups):
        g = groups[n]
        Q, V, QQ, QV, VV = (sums[n][k] for k in ("Q", "V", "QQ", "QV", "VV"))
        N = sum(x["pixels"] for x in g)
        if not all(math.isfinite(x) for x in (Q, V, QQ, QV, VV)) or V <= 0:
            R, se, z = math.inf, 0.0, math.inf
        else:
            R = Q / V
            se = math.sqrt(max(QQ - 2 * R * QV + R * R * VV, 0.0)) / V
            z = (R - 1) / se if se > 0 else (0.0 if R == 1 else math.copysign(math.inf, R - 1))
        p = p_value(z)
        ok = n in judged
        out.append({"n": n, "spp": 2 * n, "checks": [x["check"] for x in g], "pixels": N, "effective": neff[n],
                    "judged": ok, "ratio": R, "stderr": se,
                    "z": z, "p_value": p, "level": each, "passed": bool(p >= each or not ok),
                    "resolves": 1 + (zc + Z_POWER) * se, "m2_over_n": n / (n - 1)})
    return {"name": "variance_calibration_by_count", "level": level, "classes": out,
            "passed": all(c["passed"] for c in out)}


def class_short(c: dict) -> str:
    """One line on one sample-count class."""
    verdict = ("pass" if c["passed"] else "FAIL (variances miscalibrated)") if c.get("judged", True) else \
        f"not judged (effective pixels {c['effective']:.0f} < {MIN_CLASS_TERMS})"
    return (f"{c['spp']} spp ({c['n']} a half): R {c['ratio']:.4f} ± {c['stderr']:.4f} over {c['pixels']} pixels of "
            f"{len(c['checks'])} check{'s' if len(c['checks']) != 1 else ''}, z {c['z']:+.2f}, resolves "
            f"{c['resolves']:.3g} (M2/n: {c['m2_over_n']:.4g}): {verdict}")
