"""The mesh furnace (analytic_cases/mesh_furnace.py): its exact pixel coverage against independent estimates,
its mesh, its closed form at depth 0 and beyond, and its image against the closed form."""

import numpy as np
import pytest

from analytic_cases import mesh_furnace as mf
from reference_renderer.errors import InputError

SETTINGS = [{}, {"sides": 3, "tilt": 90.0, "spin": -41.0, "apex": 2.0},
            {"sides": 64, "tilt": 0.0, "spin": 0.0, "apex": 0.1}, {"view": 1.3, "spin": 33.0, "tilt": 55.0}]


def _supersampled(poly, width, view, n):
    """Fraction of each pixel's n × n cell centres inside the convex polygon (all edge cross products ≥ 0)."""
    h = view / width
    d = h / n
    xs = -view / 2 + d * (np.arange(width * n) + 0.5)
    a, b = poly, np.roll(poly, -1, axis=0)
    cov = np.zeros((width, width))
    for i in range(width):
        ys = view / 2 - h * i - d * (np.arange(n) + 0.5)
        X, Y = np.meshgrid(xs, ys)
        inside = np.ones(X.shape, bool)
        for p, q in zip(a, b):
            inside &= (q[0] - p[0]) * (Y - p[1]) - (q[1] - p[1]) * (X - p[0]) >= 0
        cov[i] = inside.reshape(n, width, n).sum(axis=(0, 2)) / n ** 2
    return cov


@pytest.mark.parametrize("o", SETTINGS)
def test_coverage_matches_supersampled_count_within_its_bound(o):
    """A cell whose interior the outline does not cross lies wholly inside or outside, so its centre classifies it
    exactly; an edge (Δx, Δy) crosses at most |Δx|/δ + |Δy|/δ + 3 cells of side δ. The summed absolute error of
    the count over the image is therefore at most δ² Σ_e (|Δx_e|/δ + |Δy_e|/δ + 3), in pixels divided by h²."""
    W, n = 12, 96 if o.get("sides") == 64 else 256
    p = mf.params(**o)
    poly = mf.silhouette(**o)
    exact = mf.polygon_coverage(poly, W, p["view"])
    est = _supersampled(poly, W, p["view"], n)
    h = p["view"] / W
    d = h / n
    e = np.abs(np.diff(np.vstack([poly, poly[:1]]), axis=0))
    bound = d * d * float(np.sum(e[:, 0] / d + e[:, 1] / d + 3)) / (h * h)
    err = np.abs(exact - est)
    assert err.sum() <= bound, (err.sum(), bound)
    assert 0 < exact.sum() and exact.min() >= 0 and exact.max() <= 1


@pytest.mark.parametrize("o", SETTINGS)
def test_coverage_conserves_the_silhouette_area(o):
    """Σ c h² is the area of the silhouette inside the window (the clipped polygon's shoelace area)."""
    p = mf.params(**o)
    V = p["view"]
    poly = mf.silhouette(**o)
    win = poly
    for a, b, c in ((1, 0, V / 2), (-1, 0, V / 2), (0, 1, V / 2), (0, -1, V / 2)):
        win = mf.clip_halfplane(win, a, b, c)
    cov = mf.polygon_coverage(poly, 40, V)
    assert cov.sum() * (V / 40) ** 2 == pytest.approx(mf.shoelace(win), rel=1e-12)


def _below_line(x0, x1, y0, y1, m, q):
    """Area of [x0, x1] × [y0, y1] below y = m x + q: ∫ clip(m x + q − y0, 0, y1 − y0) dx, piecewise linear in x
    with kinks where the line crosses y0 and y1, so the trapezoid rule between kinks is exact."""
    f = lambda x: min(max(m * x + q - y0, 0.0), y1 - y0)  # noqa: E731
    ks = sorted({x0, x1} | {k for k in ((y0 - q) / m, (y1 - q) / m) if x0 < k < x1})
    return sum(0.5 * (f(a) + f(b)) * (b - a) for a, b in zip(ks[:-1], ks[1:]))


@pytest.mark.parametrize("m,q", [(0.37, 0.11), (-2.9, -0.05), (13.0, 0.4)])
def test_oblique_edge_matches_the_half_plane_closed_form(m, q):
    """A triangle far larger than the window is, inside it, the half-plane below one oblique line: every pixel's
    coverage against the independent closed form of a square under a line."""
    W, V, R = 16, 2.0, 1e3
    poly = mf.convex_hull(np.array([[-R, m * -R + q], [R, m * R + q], [0.0, -3 * R * (1 + abs(m))]]))
    cov = mf.polygon_coverage(poly, W, V)
    h = V / W
    ref = np.array([[_below_line(-V / 2 + j * h, -V / 2 + (j + 1) * h, V / 2 - (i + 1) * h, V / 2 - i * h, m, q)
                     for j in range(W)] for i in range(W)]) / (h * h)
    assert np.max(np.abs(cov - ref)) < 1e-9
    assert 0 < ref.mean() < 1


@pytest.mark.parametrize("o", SETTINGS)
def test_mesh_is_closed_outward_and_puts_every_edge_kind_on_the_equator(o):
    v, f = mf.mesh_arrays(**o)
    n = mf.params(**o)["sides"]
    # closed: every directed edge appears once and its reverse once
    edges = [(t[i], t[(i + 1) % 3]) for t in f for i in range(3)]
    assert len(set(edges)) == len(edges) and all((b, a) in set(edges) for a, b in edges)
    # outward: each face normal points away from the centre (the origin lies inside)
    nrm = np.cross(v[f[:, 1]] - v[f[:, 0]], v[f[:, 2]] - v[f[:, 0]])
    assert np.all(np.einsum("ij,ij->i", nrm, v[f].mean(axis=1)) > 0)
    # equator edges: the kind (0: v1v2, u + v = 1; 1: v0v1, v = 0; 2: v2v0, u = 0) on the two faces differs
    kinds = {}
    for t in f:
        for k, (a, b) in enumerate(((t[1], t[2]), (t[0], t[1]), (t[2], t[0]))):
            if a < n and b < n:
                kinds.setdefault(frozenset((a, b)), []).append(k)
    assert len(kinds) == n and all(len(ks) == 2 and ks[0] != ks[1] for ks in kinds.values())
    assert {k for ks in kinds.values() for k in ks} == {0, 1, 2}
    # the silhouette is the hull of the projected vertices, and holds every equator vertex at small tilt
    if mf.params(**o)["tilt"] == 0:
        assert len(mf.silhouette(**o)) == n


def test_expected_at_depth_zero_and_beyond():
    c = mf.coverage(width=16)
    e0 = mf.expected(width=16, max_depth=0, L_env=2.0, rho=0.3)[..., 1]
    e1 = mf.expected(width=16, max_depth=1, rr="off", L_env=2.0, rho=0.3)[..., 1]
    assert np.allclose(e0, 2.0 * (1 - c), rtol=0, atol=1e-15)
    assert np.allclose(e1, 2.0 * (1 - 0.7 * c), rtol=0, atol=1e-15)
    assert np.array_equal(mf.expected(width=16, rho=1.0)[..., 0], np.full((16, 16), 1.0))


def test_bad_parameters_are_refused_with_the_field():
    with pytest.raises(InputError, match="max_depth"):
        mf.params(rr="off")
    with pytest.raises(InputError, match="apex"):
        mf.params(apex=0.0)
    with pytest.raises(InputError, match="sides"):
        mf.params(sides=2)


@pytest.mark.parametrize("o,precision,seed", [({}, "f32", 1), ({"nee": True}, "f32", 2),
                                              ({"max_depth": 0, "sides": 3, "tilt": 90.0, "apex": 2.0}, "f64", 3),
                                              ({"max_depth": 1, "rr": "off", "view": 1.3, "tilt": 55.0}, "f32", 4)])
def test_image_matches_closed_form(dev, o, precision, seed):
    """The image against L_env[1 − (1 − ρ)c] (or L_env(1 − c) at depth 0) with the gate's own tests."""
    from fredholm import gate
    from reference_renderer.render import render

    o = {**o, "width": 32}
    spp = 256
    r = render(mf.scene(**o), spp, seed=seed, precision=precision, device=dev)
    res = gate.judge(gate.Check("mesh_furnace", mf.NAME, o, precision, spp), r.moments, 1e-3, 0.0)
    assert res.passed, (res.z, res.pixel_failures, res.worst_pixel_z)
