r"""Heavy tails told from bias: the tail index of a check's samples, from their magnitude histogram.

An estimator can be unbiased and still fail a z-test: when the variance of one sample is infinite, the sample
variance underestimates the spread (most runs never meet the rare huge samples that carry the mean), the mean of
a run lies below E more often than not, and z is neither normal nor bounded. Such a check is *heavy-tailed*, not
biased: more samples do not make its verdict trustworthy, a better estimator does.

The tracer counts a check's finite samples by binary order of magnitude, summed over its pixels
(kernels/render.cl: bin 1 + ilogb|x| + TAIL_OFFSET, bin 0 the zeros). Where the survival function has a power
tail, P(|X| > x) ∝ x^(−α), the bin offsets k = j − j₀ of the samples at or above bin j₀ are geometric,
P(k) = (1 − r) r^k with r = 2^(−α); the maximum-likelihood estimate from N tail samples with offsets summing to M
is r̂ = M / (N + M), so α̂ = −log₂ r̂, with standard error se(r̂) = √(r(1 − r)²/N) by the Fisher information and
se(α̂) = se(r̂)/(r ln 2) (the binned form of Hill's estimator; Hill 1975, "A simple general approach to inference
about the tail of a distribution"). The threshold j₀ is the highest bin with at least TAIL_SAMPLES samples at or
above it: the deepest part of the tail that still holds enough samples to estimate it.

The variance is infinite for α < 2 and the variance of the variance for α < 4. A light tail gives a large α̂: an
exponential one (roulette path lengths) about log₂(1/f) at the level f of its threshold (≈ 7-10 here), a
bounded one ∞ (all tail samples in one bin). A check with α̂ < HEAVY_TAIL_INDEX is judged heavy-tailed; the gate
fails it, since its σ — and so its z and its detectable bias — cannot be trusted.
"""

from __future__ import annotations

import math

import numpy as np

HEAVY_TAIL_INDEX = 2.5   # between the infinite-variance index 2 and the infinite-kurtosis index 4
TAIL_SAMPLES = 64        # samples the threshold leaves in the tail, at least
TAIL_FRACTION = 1e-3     # and at least this fraction of all samples


def tail_index(hist) -> dict:
    """α̂ ± se from a magnitude histogram (bins by power of two; bin 0 the zeros), with the threshold and the
    number of samples above it; α̂ = inf where the tail samples lie in one bin, None where there are too few."""
    h = np.asarray(hist, np.float64).copy()
    h[0] = 0.0                                  # zeros carry no tail
    total = float(h.sum())
    need = max(TAIL_SAMPLES, math.ceil(TAIL_FRACTION * total))
    if total < need:
        return {"alpha": None, "alpha_se": None, "tail_samples": int(total), "threshold_bin": None}
    above = np.cumsum(h[::-1])[::-1]            # samples at or above each bin
    j0 = int(np.nonzero(above >= need)[0].max())
    k = np.arange(h.size - j0)
    N = float(above[j0])
    M = float((h[j0:] * k).sum())
    if M == 0:
        return {"alpha": math.inf, "alpha_se": 0.0, "tail_samples": int(N), "threshold_bin": j0}
    r = M / (N + M)
    alpha = -math.log2(r)
    se = math.sqrt(r * (1 - r) ** 2 / N) / (r * math.log(2))
    return {"alpha": alpha, "alpha_se": se, "tail_samples": int(N), "threshold_bin": j0}


def heavy(t: dict | None) -> bool:
    return bool(t and t.get("alpha") is not None and t["alpha"] < HEAVY_TAIL_INDEX)
