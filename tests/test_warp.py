"""The kernels' own cosine and sine (warp.cl `sincos_turn`), against numpy in float64."""

import numpy as np
import pytest

from reference_renderer.features import KERNELS


@pytest.mark.parametrize("precision,ulps", [("f32", 12), ("f64", 12)])
def test_sincos_turn_is_within_a_few_ulps(dev, precision, ulps):
    """cos 2πu and sin 2πu from the polynomials of warp.cl, over 2²⁰ u covering [0, 1) (both ends included, and the
    points where a value crosses 0 or reaches ±1), are close to the exact value (float64 numpy of the u the kernel
    received): |error| ≤ 12 · 2⁻²⁴ (fp32) or 12 · 2⁻⁵³ (fp64). The truncation of the series is far below that
    (warp.cl); the error is the rounding of h = π(u − ½) (relative u, times |d cos 2πu / dh| ≤ 2 and |h| ≤ π/2: ≈ 3u)
    and of the Horner steps and the double-angle step (a few u); measured 8.3 · 2⁻²⁴ and 9 · 2⁻⁵³. For the sampling it
    is nothing: u carries 24 (fp32) or 32 (fp64) random bits, so 2πu is itself quantised at 2π · 2⁻²⁴ ≈ 3.7e-7 and
    2π · 2⁻³² ≈ 1.5e-9."""
    import pyopencl as cl

    real = np.float64 if precision == "f64" else np.float32
    opts = ["-DREAL_FP64"] if precision == "f64" else ["-cl-single-precision-constant"]
    src = (KERNELS / "real.cl").read_text() + (KERNELS / "warp.cl").read_text() + """
    __kernel void turn(__global const real* u, __global real* c, __global real* s) {
        int i = get_global_id(0);
        real2 v = sincos_turn(u[i]);
        c[i] = v.x; s[i] = v.y;
    }"""
    prg = cl.Program(dev.context, src).build(options=opts)
    n = 1 << 20
    u = np.concatenate([np.linspace(0, 1, n - 9, endpoint=False), [0, 0.125, 0.25, 0.375, 0.5, 0.75,
                                                                      np.nextafter(real(1), real(0)), 0.999, 1e-7]])
    u = u.astype(real)
    mf = cl.mem_flags
    du = cl.Buffer(dev.context, mf.READ_ONLY | mf.COPY_HOST_PTR, hostbuf=u)
    dc, ds = (cl.Buffer(dev.context, mf.WRITE_ONLY, u.nbytes) for _ in range(2))
    prg.turn(dev.queue, (u.size,), None, du, dc, ds)
    c, s = np.empty_like(u), np.empty_like(u)
    cl.enqueue_copy(dev.queue, c, dc)
    cl.enqueue_copy(dev.queue, s, ds)
    x = 2 * np.pi * u.astype(np.float64)
    eps = 2.0 ** -24 if precision == "f32" else 2.0 ** -53
    assert np.abs(c - np.cos(x)).max() <= ulps * eps
    assert np.abs(s - np.sin(x)).max() <= ulps * eps
