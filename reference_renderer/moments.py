"""Per-pixel moments: sample count, mean, M2 = Σ(x − mean)² and NaN/Inf counts, per pixel and channel.

Everything is float64. Launches and batches merge exactly with the pairwise update of Chan, Golub & LeVeque
("Updating formulae and a pairwise algorithm for computing sample variances", 1979):
    n = n_a + n_b,  δ = m_b − m_a,  m = m_a + δ n_b / n,  M2 = M2_a + M2_b + δ² n_a n_b / n.
NaN and Inf samples are counted, not added: ``n`` counts the finite samples; the gate fails on any NaN/Inf.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass
class Moments:
    n: np.ndarray     # (H, W, C) uint64 finite samples
    mean: np.ndarray  # (H, W, C) float64
    m2: np.ndarray    # (H, W, C) float64
    nan: np.ndarray   # (H, W, C) uint64
    inf: np.ndarray   # (H, W, C) uint64

    @classmethod
    def empty(cls, height: int, width: int, channels: int = 3) -> "Moments":
        shape = (height, width, channels)
        z = lambda dt: np.zeros(shape, dt)  # noqa: E731
        return cls(z(np.uint64), z(np.float64), z(np.float64), z(np.uint64), z(np.uint64))

    @classmethod
    def from_shifted_sums(cls, shape, shift, s1, s2, n, nan, inf) -> "Moments":
        """From the kernel's sums about a shift K: mean = K + S1/n, M2 = S2 − S1²/n."""
        shift, s1, s2 = (np.asarray(a, np.float64).reshape(shape) for a in (shift, s1, s2))
        n = np.asarray(n).reshape(shape).astype(np.uint64)
        nf = n.astype(np.float64)
        with np.errstate(invalid="ignore", divide="ignore"):
            mean = np.where(n > 0, shift + s1 / np.maximum(nf, 1), 0.0)
            m2 = np.where(n > 0, np.maximum(s2 - s1 * s1 / np.maximum(nf, 1), 0.0), 0.0)
        return cls(n, mean, m2, np.asarray(nan).reshape(shape).astype(np.uint64),
                   np.asarray(inf).reshape(shape).astype(np.uint64))

    @classmethod
    def from_pixel_means(cls, mean, samples, variance=None) -> "Moments":
        """From a renderer's per-pixel means (H, W, C), each over ``samples`` samples (a count, or one per pixel
        and channel), and optionally the unbiased per-sample variance s² of each pixel.

        A NaN or Inf mean is counted as one NaN or Inf sample (a renderer's mean does not say how many of its
        samples were), and ``n`` counts the finite samples as everywhere in Moments: n = samples − NaN − Inf, so
        that n + NaN + Inf is the number of samples drawn, as in the tracer's own moments. M2 = s²·(n − 1);
        without a variance M2 is NaN (the renderer gives none: Rendered.has_variance is False)."""
        mean = np.asarray(mean, np.float64)
        nan, inf = np.isnan(mean).astype(np.uint64), np.isinf(mean).astype(np.uint64)
        drawn = np.broadcast_to(np.asarray(samples, np.uint64), mean.shape)
        n = np.where(drawn >= nan + inf, drawn - nan - inf, 0).astype(np.uint64)
        if variance is None:
            m2 = np.full(mean.shape, np.nan)
        else:
            m2 = np.asarray(variance, np.float64) * np.maximum(n.astype(np.float64) - 1, 0)
        return cls(n, mean, m2, nan, inf)

    def merge(self, other: "Moments") -> "Moments":
        if self.mean.shape != other.mean.shape:
            raise ValueError(f"cannot merge moments of shapes {self.mean.shape} and {other.mean.shape}")
        na, nb = self.n.astype(np.float64), other.n.astype(np.float64)
        n = na + nb
        with np.errstate(invalid="ignore", divide="ignore"):
            delta = other.mean - self.mean
            frac = np.where(n > 0, nb / np.where(n > 0, n, 1), 0.0)
            mean = self.mean + delta * frac
            m2 = self.m2 + other.m2 + np.where(n > 0, delta * delta * na * frac, 0.0)
        return Moments(self.n + other.n, mean, m2, self.nan + other.nan, self.inf + other.inf)

    def tree_merge(self) -> "Moments":
        """The moments of a stack (axis 0) merged into one: neighbours pairwise, level by level, an odd last one
        carried up; a fixed order for a given stack size, so the result is reproducible bit for bit."""
        m = self
        while m.mean.shape[0] > 1:
            k = m.mean.shape[0] // 2
            head = Moments(*(a[0:2 * k:2] for a in m.fields())).merge(Moments(*(a[1:2 * k:2] for a in m.fields())))
            if m.mean.shape[0] % 2:
                head = Moments(*(np.concatenate([a, b[-1:]]) for a, b in zip(head.fields(), m.fields())))
            m = head
        return Moments(*(a[0] for a in m.fields()))

    def fields(self) -> tuple:
        return self.n, self.mean, self.m2, self.nan, self.inf

    @property
    def shape(self) -> tuple[int, ...]:
        return self.mean.shape

    @property
    def variance(self) -> np.ndarray:
        """Unbiased sample variance s² = M2/(n − 1); +inf where fewer than two finite samples."""
        nf = self.n.astype(np.float64)
        with np.errstate(invalid="ignore", divide="ignore"):
            return np.where(self.n > 1, self.m2 / (nf - 1), np.inf)

    @property
    def variance_of_mean(self) -> np.ndarray:
        """s²/n, the variance of each pixel mean."""
        with np.errstate(invalid="ignore", divide="ignore"):
            return np.where(self.n > 1, self.variance / self.n.astype(np.float64), np.inf)

    @property
    def nan_count(self) -> int:
        return int(self.nan.sum())

    @property
    def inf_count(self) -> int:
        return int(self.inf.sum())

    def image_mean(self) -> tuple[np.ndarray, np.ndarray]:
        """Per channel: the mean of the pixel means and its standard error (pixels are independent)."""
        npix = self.mean.shape[0] * self.mean.shape[1]
        m = self.mean.reshape(npix, -1).mean(0)
        se = np.sqrt(self.variance_of_mean.reshape(npix, -1).sum(0)) / npix
        return m, se
