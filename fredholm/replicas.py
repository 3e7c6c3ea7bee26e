r"""Per-pixel variance for renderers that give none: R independent renders (replicas) with distinct seeds.

Replica r gives per pixel a mean m_r over n_r samples (counts may differ per pixel and replica: LuxCore's
SAMPLECOUNT). With per-sample variance σ², m_r has mean μ and variance σ²/n_r, and the replicas are independent.
The pooled mean and its variance are

    m̄ = Σ n_r m_r / N   (N = Σ n_r: the mean of all N samples),    Var(m̄) = σ²/N,

and σ² is estimated from the spread of the replicas about m̄ (the between-group sum of squares of a one-way
analysis of variance: E[Σ n_r (m_r − m̄)²] = (R − 1) σ² for any fixed counts n_r):

    σ̂² = Σ n_r (m_r − m̄)² / (R − 1),     Var̂(m̄) = σ̂²/N,   with R − 1 degrees of freedom.

For normal replica means the studentised (m̄ − μ)/√Var̂(m̄) is Student t with R − 1 degrees of freedom, not
normal: with R = 16 its two-sided 1e-7 quantile is 9.48 against the normal's 5.33, so a
normal reference would fire on most correct renders at the Holm–Šidák tail. fredholm.gate.judge takes the
degrees of freedom (`dof`): a tile of pixels pools their variances, Σ Var̂_i, whose degrees of freedom are
Welch–Satterthwaite's ν = (Σ Var̂_i)² / Σ (Var̂_i²/(R − 1)) (g(R − 1) for g equal pixels), and its z is
referred to Student t with ν. The moments returned carry N, m̄ and M2 = σ̂²(N − 1), so that Moments.
variance_of_mean is Var̂(m̄).

The budget. A request of n samples per pixel renders R replicas of ⌈n/R⌉ each (at least MIN_SPP), so a
replicated row costs what one render of n would, and the whole-image test (pixels × (R − 1) degrees of
freedom, effectively normal) detects the same bias. DEFAULT_REPLICAS = 16: the per-pixel tests hold their level
for any R ≥ 2 (the t reference is exact for normal replica means; the gate's tiles of at least
MIN_TILE_SAMPLES samples keep the means close to normal), and 16 keeps most of their power (a tile of g pixels
has g·15 degrees of freedom). tests/test_replicas.py shows the false-alarm rate over many seeds, what a normal
reference does instead, and the power against a 0.5 % bias, with planted adapters.
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np

from reference_renderer.moments import Moments

from .adapters.base import Rendered

DEFAULT_REPLICAS = 16
MIN_SPP = 4


def replica_seed(seed: int, r: int) -> int:
    """A distinct 32-bit seed per replica (a multiplicative hash of (seed, r), not seed + r: neighbouring row
    seeds must not share replicas)."""
    return (seed * 2654435761 + (r + 1) * 40503 * 65599) % 2 ** 32


def combine(parts: list[Moments]) -> tuple[Moments, np.ndarray]:
    """(pooled moments, degrees of freedom per pixel and channel) of R replicas' pixel means (the formulas above).
    A pixel with a non-finite replica mean keeps the NaN/Inf counts and a NaN mean."""
    R = len(parts)
    if R < 2:
        raise ValueError("replicas: at least two renders are needed for a variance")
    n = np.stack([p.n.astype(np.float64) for p in parts])
    m = np.stack([np.asarray(p.mean, np.float64) for p in parts])
    N = n.sum(0)
    with np.errstate(invalid="ignore", divide="ignore"):
        mbar = (n * m).sum(0) / N
        s2 = (n * (m - mbar) ** 2).sum(0) / (R - 1)
    nan = sum(p.nan for p in parts)
    inf = sum(p.inf for p in parts)
    mom = Moments(N.astype(np.uint64), mbar, s2 * (N - 1), nan.astype(np.uint64), inf.astype(np.uint64))
    return mom, np.full(mbar.shape, float(R - 1))


def per_replica(count: int, R: int) -> int:
    return max(MIN_SPP, math.ceil(count / R))


def total(count: int, R: int) -> int:
    """The samples per pixel R replicas of a request for `count` render (what the budget must count)."""
    return R * per_replica(count, R)


def render(ad, req, R: int) -> Rendered:
    """R renders of `req` at per_replica(count, R) samples each, distinct seeds, pooled (`combine`); the render
    and build seconds are the replicas' sums; Rendered.dof carries the degrees of freedom."""
    k = per_replica(req.count or 0, R)
    seeds = [replica_seed(req.seed, r) for r in range(R)]
    outs = ad.render_replicas(replace(req, spp=k, samples=None), k, seeds)
    mom, dof = combine([o.moments for o in outs])
    info = dict(outs[-1].info)
    info["replicas"] = {"R": R, "spp_per_replica": k, "dof_per_pixel": R - 1,
                        "seeds": [replica_seed(req.seed, r) for r in range(R)],
                        "variance": "between-replica spread, Student t with Welch-Satterthwaite dof (fredholm/replicas.py)"}
    secs = [o.render_seconds for o in outs]
    info["samples_per_second"] = (float(mom.n[..., 0].sum()) / sum(secs)) if sum(secs) > 0 else None
    return Rendered(mom, sum(secs), sum(o.build_seconds for o in outs), info, None, dof)


def count_of(ad) -> int | None:
    """The replicas an adapter asks for (its `replicas` attribute: a renderer without per-pixel variance), or
    None (it gives its own variance, or replicas are off)."""
    r = ad.replicas
    return int(r) if r and int(r) >= 2 else None
