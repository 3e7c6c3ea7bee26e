import numpy as np

from reference_renderer.moments import Moments


def _from_samples(x):
    """Moments of samples x (N, H, W, C) by the two-pass textbook formula."""
    n = np.full(x.shape[1:], x.shape[0], np.uint64)
    mean = x.mean(0)
    m2 = ((x - mean) ** 2).sum(0)
    z = np.zeros(x.shape[1:], np.uint64)
    return Moments(n, mean, m2, z, z.copy())


def test_shifted_sums_equal_two_pass():
    rng = np.random.default_rng(1)
    x = 1e4 + rng.normal(size=(300, 2, 3, 3))  # a large offset: the naive Σx² would cancel
    K = x[0]
    m = Moments.from_shifted_sums((2, 3, 3), K, (x - K).sum(0), ((x - K) ** 2).sum(0), np.full((2, 3, 3), 300),
                                  np.zeros((2, 3, 3)), np.zeros((2, 3, 3)))
    ref = _from_samples(x)
    assert np.allclose(m.mean, ref.mean, rtol=1e-14)
    assert np.allclose(m.variance, x.var(0, ddof=1), rtol=1e-9)


def test_chan_merge_is_exact_to_rounding():
    rng = np.random.default_rng(2)
    x = rng.exponential(size=(1000, 4, 5, 3))
    parts = [_from_samples(x[a:b]) for a, b in ((0, 1), (1, 400), (400, 1000))]
    m = parts[0].merge(parts[1]).merge(parts[2])
    ref = _from_samples(x)
    assert np.array_equal(m.n, ref.n)
    assert np.allclose(m.mean, ref.mean, rtol=1e-13)
    assert np.allclose(m.m2, ref.m2, rtol=1e-11)


def test_merge_with_empty_and_counts():
    e = Moments.empty(2, 2)
    x = np.random.default_rng(3).random((10, 2, 2, 3))
    a = _from_samples(x)
    a.nan[0, 0, 0] = 2
    m = e.merge(a)
    assert np.allclose(m.mean, a.mean) and np.allclose(m.m2, a.m2) and m.nan_count == 2
    assert np.isinf(Moments.empty(1, 1).variance).all()  # fewer than two samples: no variance estimate


def test_from_pixel_means_counts_a_non_finite_mean_as_one_sample_of_those_drawn():
    """A renderer's pixel means (the outside adapters, exr:DIR): a NaN or Inf mean is one NaN or Inf sample and
    n counts the finite rest, so that n + NaN + Inf is the count drawn, as in the tracer's own moments; the
    per-sample variance s² comes back as Moments.variance, and without one M2 is NaN."""
    mean = np.ones((2, 2, 3))
    mean[0, 0, 1], mean[1, 1, 2] = np.nan, -np.inf
    samples = np.full((2, 2, 3), 64, np.uint64)
    samples[1, 0] = 16                                     # per-pixel counts (LuxCore's SAMPLECOUNT)
    m = Moments.from_pixel_means(mean, samples, variance=np.full((2, 2, 3), 0.25))
    assert m.nan[0, 0, 1] == 1 and m.inf[1, 1, 2] == 1 and m.nan_count == 1 and m.inf_count == 1
    assert np.array_equal(m.n + m.nan + m.inf, samples)
    assert m.n[0, 0, 1] == 63 and m.n[1, 0, 0] == 16 and m.n[0, 1, 0] == 64
    assert np.allclose(m.variance[np.isfinite(mean)], 0.25, rtol=1e-15)
    grey = Moments.from_pixel_means(np.full((1, 2, 3), np.nan), 0)   # no samples said: never below zero
    assert grey.n.max() == 0 and np.isnan(grey.m2).all()
    assert Moments.from_pixel_means(mean, 64).n.dtype == np.uint64
