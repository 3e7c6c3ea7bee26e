"""Helpers the Cycles tests share (tests/test_cycles_*.py): a case's translation, the point-lit square and its
closed form, the dielectric's Fresnel reflectance."""

import numpy as np

from fredholm import adapters


def job(case, spec="cycles", **params):
    return adapters.get(spec).translate(case, params)


def _point_lit_rectangle(n=8, rho=0.5, intensity=2.0, src=(0.2, -0.1, 0.5)):
    """A Lambertian square [−1, 1]² at z = 0 under a point source, seen orthographically from above, depth 1
    (direct light only), and its closed form per pixel: the pixel mean of (ρ/π) I cos θ/d² = (ρ/π) I h/d³
    (16 × 16 Gauss–Legendre per pixel; the integrand is smooth, error < 1e-12)."""
    from reference_renderer.scene import Integrator, Material, PointLight, Rectangle, Scene
    from reference_renderer.sensors import Camera

    sc = Scene(name="point_lit", sensor=Camera(type="orthographic", position=(0, 0, 3), look_at=(0, 0, 0),
                                               up=(0, 1, 0), width=n, height=n, view_width=2.0),
               materials={"w": Material("lambert", albedo=rho)},
               shapes=[Rectangle(corner=(-1, -1, 0), edge_u=(2, 0, 0), edge_v=(0, 2, 0), material="w")],
               point_lights=[PointLight(tuple(src), intensity)], integrator=Integrator(max_depth=1)).validate()
    x, w = np.polynomial.legendre.leggauss(16)
    e = np.zeros((n, n))
    for r in range(n):
        for c in range(n):
            X, Y = np.meshgrid(-1 + 2 * (c + (x + 1) / 2) / n, 1 - 2 * (r + (x + 1) / 2) / n)
            d = np.sqrt((X - src[0]) ** 2 + (Y - src[1]) ** 2 + src[2] ** 2)
            e[r, c] = np.sum(np.outer(w, w) / 4 * rho / np.pi * intensity * src[2] / d ** 3)
    return sc, e


def _fresnel_dielectric(c, eta):
    ct = np.sqrt(np.maximum(1 - (1 - c * c) / eta ** 2, 0))
    rs, rp = (c - eta * ct) / (c + eta * ct), (eta * c - ct) / (eta * c + ct)
    return (rs * rs + rp * rp) / 2

