import numpy as np

from analytic_cases import interior_sphere
from reference_renderer.render import render


def test_same_seed_bitwise_identical_any_work_group_size(dev):
    sc = interior_sphere.scene(rho=0.8, nee=True, width=19, height=13)  # 247 pixels: not a multiple of 8 or 64
    ref = render(sc, 16, seed=5, device=dev)
    for ls in (1, 8, 64):
        r = render(sc, 16, seed=5, device=dev, local_size=ls)
        assert np.array_equal(r.moments.mean, ref.moments.mean)
        assert np.array_equal(r.moments.m2, ref.moments.m2)


def test_batches_are_independent_and_merge(dev):
    sc = interior_sphere.scene(rho=0.6, width=16, height=16)
    one = render(sc, samples=(0, 64), seed=9, device=dev, samples_per_launch=256 * 16)
    a = render(sc, samples=(0, 32), seed=9, device=dev, samples_per_launch=256 * 16)
    b = render(sc, samples=(32, 64), seed=9, device=dev, samples_per_launch=256 * 16)
    m = a.moments.merge(b.moments)
    assert np.array_equal(m.n, one.moments.n)
    assert np.allclose(m.mean, one.moments.mean, rtol=1e-12)
    assert np.allclose(m.m2, one.moments.m2, rtol=1e-9)
    assert not np.array_equal(a.moments.mean, b.moments.mean)


def test_different_seeds_differ_and_pixels_decorrelated(dev):
    sc = interior_sphere.scene(rho=0.9, width=32, height=32)
    a = render(sc, 8, seed=1, device=dev).moments.mean[..., 0].ravel()
    b = render(sc, 8, seed=2, device=dev).moments.mean[..., 0].ravel()
    assert not np.array_equal(a, b)
    # neighbouring pixels and the two seeds are uncorrelated (|r| < 5/√N for N = 1024 is far from a false alarm)
    assert abs(np.corrcoef(a, b)[0, 1]) < 5 / np.sqrt(a.size)
    assert abs(np.corrcoef(a[:-1], a[1:])[0, 1]) < 5 / np.sqrt(a.size)


def test_blocks_bitwise_identical_whatever_the_number_of_work_items(dev, monkeypatch):
    """A launch's blocks (render.py, kernels/render.cl) are summed by whichever work-item takes them, each in
    sample order: two probes with 64 blocks per launch give the same bits from 4096, 64 or 1 work-item, and the
    blocks' tree merge agrees with the samples' moments of one block per launch to rounding."""
    from analytic_cases import form_factors
    from reference_renderer import render as rmod

    sc = form_factors.scene(nee=True)   # two probes
    ref = render(sc, 4096, seed=3, device=dev)
    for items in (64, 1):
        monkeypatch.setattr(rmod, "MAX_ITEMS", items)
        r = render(sc, 4096, seed=3, device=dev)
        assert np.array_equal(r.moments.mean, ref.moments.mean) and np.array_equal(r.moments.m2, ref.moments.m2)
    monkeypatch.setattr(rmod, "MAX_ITEMS", 4096)
    one = render(sc, 4096, seed=3, device=dev, samples_per_launch=2 * rmod.BLOCK_SAMPLES)   # one block per launch
    assert np.array_equal(one.moments.n, ref.moments.n)
    assert np.allclose(one.moments.mean, ref.moments.mean, rtol=1e-12)
    assert np.allclose(one.moments.m2, ref.moments.m2, rtol=1e-9)
