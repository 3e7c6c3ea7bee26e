r"""Time-varying emission in the interior sphere: L_e(t) = L₀ (1 + a sin(2π t / P + φ)), the sphere moving.

Scene: the interior sphere of ``interior_sphere`` (radius R, Lambertian albedo ρ, camera at the origin) whose
emission is modulated in time, seen through the shutter [t0, t1]. The sphere also moves rigidly during the
shutter: it translates by (shift·R, 0, 0) and turns by ``angle`` degrees about z (keys at t0 and t1), so that
intersections and the NEE samples of the emitter must both be taken at the path's time.

Closed form. A path lives at one time t (light transport is instantaneous at the scale of the shutter), and at
a fixed t the scene is the interior sphere with emission L_e(t), seen from a camera inside it (|shift| < 1
keeps the origin inside at every t; the interior-sphere solution holds for any camera position inside and does
not depend on the sphere's pose; with ``shape`` = mesh the enclosure is an inward icosphere, and the same
solution holds for any closed enclosure of uniform L_e and ρ: L ≡ L_e/(1 − ρ) solves L = L_e + ρ E/π with
E = πL, the generalized furnace argument; shift ≤ 0.9 keeps the origin inside its inscribed sphere):

    L(t) = L_e(t) (1 − ρ^{k+1}) / (1 − ρ)        (k = max_depth; L_e(t)/(1 − ρ) unbounded).

A sample's time is uniform over the shutter, so every pixel expects the shutter average,

    I = (1 − ρ^{k+1})/(1 − ρ) · L₀ [1 + a P (cos(2π t0/P + φ) − cos(2π t1/P + φ)) / (2π (t1 − t0))],

since ∫ sin(ω t + φ) dt = −cos(ω t + φ)/ω with ω = 2π/P (reference_renderer.motion.Modulation.shutter_mean),
and I = L(t0) for a zero-length shutter. Over a whole number of periods the modulation averages out.
"""

from __future__ import annotations

import numpy as np

from reference_renderer.errors import InputError
from reference_renderer.motion import Keyframe, Modulation, Motion
from reference_renderer.scene import Camera, Emission, Integrator, Material, Mesh, Scene, Sphere

from ._params import Param, resolve
from .interior_sphere import expected_value

NAME = "time_emission"
PARAMETERS = {
    "rho": Param(0.8, float, "Lambertian albedo ρ", 0.0, 1.0),
    "L0": Param(1.0, float, "mean emitted radiance L₀", 0.0, None),
    "amplitude": Param(1.0, float, "modulation amplitude a", -1.0, 1.0),
    "period": Param(2.0, float, "modulation period P", 0.0, None, open_lo=True),
    "phase": Param(0.7, float, "modulation phase φ (radians)"),
    "t0": Param(0.0, float, "shutter open"),
    "t1": Param(0.8, float, "shutter close (>= t0)"),
    "shift": Param(0.4, float, "translation along x over the shutter, in units of R", -0.99, 0.99),
    "angle": Param(60.0, float, "turn about z over the shutter, degrees", -179.0, 179.0),
    "nee": Param(True, bool, "next-event estimation with MIS"),
    "max_depth": Param(-1, int, "scattering events, -1 = unbounded", -1, 100000),
    "radius": Param(1.0, float, "sphere radius R", 0.0, None, open_lo=True),
    "width": Param(16, int, "image width (= height)", 1, 4096),
    "shape": Param("sphere", str, "the enclosure: a sphere, or an inward icosphere mesh (320 triangles)",
                   choices=("sphere", "mesh")),
}


def params(**o) -> dict:
    p = resolve(NAME, PARAMETERS, o)
    if p["t1"] < p["t0"]:
        raise InputError("t1", f"{p['t1']} is before t0 = {p['t0']}", "give t1 >= t0")
    if p["max_depth"] < 0 and p["rho"] >= 1.0:
        raise InputError("rho", "albedo 1 with unbounded depth has no finite solution (L = L_e/(1 − ρ))",
                         "give rho < 1, or max_depth >= 0")
    return p


def scene(**o) -> Scene:
    p = params(**o)
    R = p["radius"]
    k1 = p["t1"] if p["t1"] > p["t0"] else p["t0"] + 1.0
    motion = Motion(keys=[Keyframe(p["t0"]), Keyframe(k1, (p["shift"] * R, 0.0, 0.0), (0.0, 0.0, 1.0), p["angle"])])
    return Scene(name=NAME,
                 sensor=Camera(type="perspective", position=(0, 0, 0), look_at=(0, 0, -1), up=(0, 1, 0), fov=90.0,
                               width=p["width"], height=p["width"], shutter=(p["t0"], p["t1"])),
                 materials={"wall": Material("lambert", albedo=p["rho"])},
                 shapes=[_enclosure(p, motion)],
                 integrator=Integrator(max_depth=p["max_depth"], nee=p["nee"])).validate()


def _enclosure(p, motion):
    R = p["radius"]
    em = Emission(radiance=p["L0"], modulation=Modulation(p["amplitude"], p["period"], p["phase"]))
    if p["shape"] == "mesh":
        import trimesh

        ico = trimesh.creation.icosphere(subdivisions=2, radius=R)
        return Mesh(vertices=np.asarray(ico.vertices), faces=np.asarray(ico.faces), flip_normals=True,
                    material="wall", emission=em, motion=motion)
    return Sphere(center=(0, 0, 0), radius=R, orientation="inward", material="wall", emission=em, motion=motion)


def expected(**o) -> np.ndarray:
    p = params(**o)
    mean = Modulation(p["amplitude"], p["period"], p["phase"]).shutter_mean(p["t0"], p["t1"])
    v = expected_value(p["rho"], p["L0"] * mean, p["max_depth"])
    return np.full((p["width"], p["width"], 3), v)
