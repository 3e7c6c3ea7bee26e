"""Renders against closed forms (z-tests; |z| ≤ 5 has a false-alarm probability of 6e-7 per test)."""

import numpy as np
import pytest

from analytic_cases import interior_sphere
from reference_renderer.render import render
from reference_renderer.scene import (Camera, Disk, Emission, Environment, Integrator, IrradianceProbe, Material,
                                      PointLight, Probe, RadianceProbe, Scene, Sphere)

Z = 5.0


def _z(m, se, e):
    return np.abs((np.asarray(m) - e) / np.hypot(se, 1e-5 * abs(e)))


@pytest.mark.parametrize("prec", ["f32", "f64"])
@pytest.mark.parametrize("kw", [dict(rho=0.5), dict(rho=0.8, nee=True), dict(rho=0.6, max_depth=0),
                                dict(rho=0.6, max_depth=4, nee=True), dict(rho=0.95, rr_start=0)])
def test_interior_sphere(dev, prec, kw):
    sc = interior_sphere.scene(width=16, height=16, **kw)
    r = render(sc, 128, seed=3, precision=prec, device=dev)
    m, se = r.moments.image_mean()
    e = interior_sphere.expected_value(kw["rho"], 1.0, kw.get("max_depth", -1))
    assert r.moments.nan_count == 0 and r.moments.inf_count == 0
    assert (_z(m, se, e) < Z).all(), (m, se, e)


@pytest.mark.parametrize("scale", [1e-4, 1.0, 1e4])
def test_scale_invariance(dev, scale):
    sc = interior_sphere.scene(rho=0.7, nee=True, width=16, height=16).scaled(scale)
    sc.sensor.position = (0.3 * scale, 0.1 * scale, -0.2 * scale)  # off-centre camera
    for prec in ("f32", "f64"):
        m, se = render(sc, 128, seed=4, precision=prec, device=dev).moments.image_mean()
        assert (_z(m, se, 1 / 0.3) < Z).all(), (scale, prec, m)


def test_emitting_cap_rank_one(dev):
    """L(x) = L_e(x) + ρ⟨L_e⟩/(1 − ρ), ⟨L_e⟩ = L_e (1 − cos θ_c)/2 (the sphere's kernel is rank one)."""
    rho, ct = 0.6, 0.5
    dirs = [(0, 0, 1), (0.3, 0.2, 0.93), (0, 0, -1), (1, 0, 0), (0.1, -0.9, 0.2)]
    sc = Scene(sensor=Probe(rays=[RadianceProbe((0, 0, 0), d) for d in dirs]),
               materials={"w": Material("lambert", albedo=rho)},
               shapes=[Sphere(radius=2.0, orientation="inward", material="w",
                              emission=Emission(radiance=3.0, profile="cap", axis=(0, 0, 1), cos_theta=ct))],
               integrator=Integrator(nee=True)).validate()
    r = render(sc, 20000, seed=5, device=dev)
    mean_le = 3.0 * (1 - ct) / 2
    inside = np.array([np.dot(d, (0, 0, 1)) / np.linalg.norm(d) >= ct for d in dirs])
    e = np.where(inside, 3.0, 0.0) + rho * mean_le / (1 - rho)
    m, se = r.moments.mean[0, :, 0], np.sqrt(r.moments.variance_of_mean[0, :, 0])
    assert (_z(m, se, e) < Z).all(), (m, e)


def test_point_light_in_sphere(dev):
    """L(x) = (ρ/π)[I cos θ / d² + ρΦ/(A(1 − ρ))], Φ = 4πI, A = 4πR²."""
    rho, I, R, p0 = 0.5, 2.0, 1.0, np.array([0.2, -0.3, 0.1])
    dirs = np.array([(0, 0, 1), (0.6, 0.0, 0.8), (0, -1, 0), (-0.48, 0.6, -0.64)])
    sc = Scene(sensor=Probe(rays=[RadianceProbe((0, 0, 0), tuple(d)) for d in dirs]),
               materials={"w": Material("lambert", albedo=rho)},
               shapes=[Sphere(radius=R, orientation="inward", material="w")],
               point_lights=[PointLight(tuple(p0), I)], integrator=Integrator()).validate()
    r = render(sc, 20000, seed=6, device=dev)
    x = dirs * R
    dv = p0 - x
    d = np.linalg.norm(dv, axis=1)
    cos = np.einsum("ij,ij->i", -x / R, dv / d[:, None])
    e = rho / np.pi * (I * cos / d ** 2 + rho * 4 * np.pi * I / (4 * np.pi * R * R * (1 - rho)))
    m, se = r.moments.mean[0, :, 0], np.sqrt(r.moments.variance_of_mean[0, :, 0])
    assert (_z(m, se, e) < Z).all(), (m, e)


@pytest.mark.parametrize("nee", [False, True])
def test_disk_form_factor_irradiance(dev, nee):
    """A Lambertian disk emitter of radius a at height h over the probe: E = π L a²/(a² + h²)."""
    a, h, L = 0.5, 0.8, 2.0
    sc = Scene(sensor=Probe(irradiance=[IrradianceProbe((0, 0, 0), (0, 0, 1))]),
               materials={"black": Material("lambert", albedo=0.0)},
               shapes=[Disk(center=(0, 0, h), normal=(0, 0, -1), radius=a, material="black",
                            emission=Emission(radiance=L))],
               integrator=Integrator(max_depth=1, nee=nee, rr="off")).validate()
    r = render(sc, 200000, seed=7, device=dev)
    e = np.pi * L * a * a / (a * a + h * h)
    m, se = r.moments.mean[0, 0, 0], np.sqrt(r.moments.variance_of_mean[0, 0, 0])
    assert _z(m, se, e) < Z, (m, e)


def test_environment_irradiance_and_ortho_furnace(dev):
    """Open sky: E = π L_env. A white Lambertian sphere in a constant environment is invisible (furnace)."""
    sc = Scene(sensor=Probe(irradiance=[IrradianceProbe((0, 0, 0), (0, 1, 0))]), shapes=[],
               environment=Environment(1.5), integrator=Integrator(nee=True)).validate()
    r = render(sc, 4096, seed=8, device=dev)
    assert _z(r.moments.mean[0, 0, 0], np.sqrt(r.moments.variance_of_mean[0, 0, 0]), np.pi * 1.5) < Z
    sc = Scene(sensor=Camera(type="orthographic", position=(0, 0, 3), look_at=(0, 0, 0), view_width=2.5,
                             width=16, height=16),
               materials={"white": Material("lambert", albedo=1.0)}, shapes=[Sphere(radius=1.0, material="white")],
               environment=Environment(0.7), integrator=Integrator(nee=True, max_depth=-1)).validate()
    r = render(sc, 64, seed=9, device=dev)
    m, se = r.moments.image_mean()
    assert (_z(m, se, 0.7) < Z).all(), m
