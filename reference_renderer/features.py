"""Feature detection and program assembly.

A scene's needs decide what is compiled: the kernel is assembled from the ``kernels/*.cl`` pieces (and the
.cl files of the BSDF models, bsdfs.py) that the scene uses, with ``-D`` flags for the switches inside shared
files. Code for absent features is neither included nor compiled; the flags a render used are part of its output.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from . import bsdfs, layout, mutants, program
from .model import Probe, Scene
from .shapes import by_kind

KERNELS = program.KERNELS
# work-items per group of a lockstep kernel: 8 × the 8 fp32 lanes LLVM vectorises with on 256-bit SIMD
# (render.cl; docs/architecture.md, "The lockstep tracer")
LOCKSTEP_GROUP = 64


@dataclass(frozen=True)
class Features:
    precision: str = "f32"
    acc_fp64: bool = True
    # how many spheres, disks, rectangles and point lights: compile-time constants (N_SPHERES=k, ...), so that
    # the loops over them unroll; 0 where the kind is absent (HAS_SPHERES … follow from them)
    n_spheres: int = 0
    n_disks: int = 0
    n_rects: int = 0
    n_points: int = 0
    n_materials: int = 0     # material and emitter records (N_MATERIALS, N_EMITTERS): a kind with one is read from
    n_emitters: int = 0      # the record cache (kernels/hit.cl) and its index folds to 0 (real.cl, RECORD_INDEX)
    meshes: bool = False
    bsdfs: tuple[str, ...] = ()
    area_emitters: bool = False
    emit_cap: bool = False
    sphere_caps: bool = False
    env: bool = False
    nee: bool = False
    rr: bool = False
    sensor: str = "perspective"
    spectral: bool = False     # wavelength sampling and the XYZ film (spectrum.cl, film.cl)
    spectral_bins: int = 0     # equal spectral bins recorded beside XYZ
    time: bool = False       # a time per sample (TIME): something in the scene depends on t
    motion: bool = False     # keyframed rigid motion (MOTION)
    emit_time: bool = False  # time-varying emission L_e(t) (EMIT_TIME)
    grey: bool = False       # every colour of an RGB scene is grey: one channel carries the path (GREY)
    lockstep: bool = True    # the work-group advances its paths in lockstep (LOCKSTEP, render.cl)

    @property
    def spheres(self) -> bool:
        return self.n_spheres > 0

    @property
    def disks(self) -> bool:
        return self.n_disks > 0

    @property
    def rects(self) -> bool:
        return self.n_rects > 0

    @property
    def point_lights(self) -> bool:
        return self.n_points > 0

    @property
    def channels(self) -> int:
        """Channels per pixel: RGB, or XYZ and the spectral bins."""
        return 3 + self.spectral_bins if self.spectral else 3

    def defines(self) -> list[str]:
        flags = []
        if self.precision == "f64":
            flags.append("REAL_FP64")
        if self.acc_fp64:
            flags.append("ACC_FP64")
        if self.grey:
            flags.append("GREY")
        for on, name in ((self.spheres, "HAS_SPHERES"), (self.disks, "HAS_DISKS"), (self.rects, "HAS_RECTS"),
                         (self.meshes, "HAS_MESHES"), (self.area_emitters, "HAS_AREA_EMITTERS"),
                         (self.emit_cap, "EMIT_CAP"), (self.sphere_caps, "SPHERE_CAPS"), (self.env, "HAS_ENV"), (self.point_lights, "POINT_LIGHTS"),
                         (self.nee, "NEE"), (self.rr, "RR"), (self.time, "TIME"), (self.motion, "MOTION"),
                         (self.emit_time, "EMIT_TIME"), (self.lockstep, "LOCKSTEP")):
            if on:
                flags.append(name)
        for n, name in ((self.n_spheres, "N_SPHERES"), (self.n_disks, "N_DISKS"), (self.n_rects, "N_RECTS"),
                        (self.n_points, "N_POINTS")):
            if n:
                flags.append(f"{name}={n}")
        flags += [f"N_MATERIALS={self.n_materials}", f"N_EMITTERS={self.n_emitters}"]
        if self.spectral:
            flags.append("SPECTRAL")
            if self.spectral_bins:
                flags.append(f"SPECTRAL_BINS={self.spectral_bins}")
        flags += [bsdfs.get(b).flag for b in self.bsdfs]
        flags.append({"perspective": "CAMERA_PERSPECTIVE", "orthographic": "CAMERA_ORTHOGRAPHIC",
                      "probe": "SENSOR_PROBE"}[self.sensor])
        return flags

    def build_options(self) -> list[str]:
        opts = [f"-D{f}" for f in self.defines()]
        if self.precision == "f32":
            opts.append("-cl-single-precision-constant")
        return opts

    def files(self) -> list[Path]:
        """The .cl pieces, in dependency order."""
        k = lambda n: KERNELS / n  # noqa: E731
        out = [k("real.cl"), k("rng.cl")] + ([k("spectrum.cl")] if self.spectral else [])
        out += [k("frame.cl"), k("warp.cl"), k("hit.cl")]
        out += [k(f) for on, f in ((self.time, "time.cl"), (self.motion, "motion.cl")) if on]
        out += [k(f) for on, f in ((self.spheres, "shape_sphere.cl"), (self.disks, "shape_disk.cl"),
                                    (self.rects, "shape_rect.cl"), (self.meshes, "shape_mesh.cl")) if on]
        if self.motion and self.meshes:
            out.append(k("motion_mesh.cl"))
        out.append(k("scene.cl"))
        if self.area_emitters or self.env:
            out.append(k("emitters.cl"))
        out.append(k("bsdf.cl"))
        out += bsdfs.cl_files(self.bsdfs)
        out += [k("bsdf_dispatch.cl"), k("camera.cl"), k("integrator.cl")]
        out += ([k("film.cl")] if self.spectral else []) + [k("render.cl")]
        return out

    def source(self, mutant: str | None = None) -> str:
        """The assembled program text; ``mutant`` plants a bug from reference_renderer.mutants. Before
        bsdf_dispatch.cl: the generated BSDF ids and dispatch list of the compiled models (bsdfs.py)."""
        if mutant is not None and mutant not in mutants.BY_NAME:
            raise KeyError(f"unknown mutant {mutant!r}")
        pieces = []
        for f in self.files():
            if f.name == "bsdf_dispatch.cl":
                pieces.append(("bsdf_models (generated)", bsdfs.dispatch_prelude(self.bsdfs)))
            pieces.append((f.name, mutants.apply(f.name, f.read_text(), mutant)))
        return layout.prelude() + "\n" + program.assemble(pieces)   # first the host/device constants (layout.py)


def _grey(scene: Scene) -> bool:
    """True when the scene renders in RGB and every colour in it (albedos, emitted radiance, the environment,
    point-light intensities) has three equal channels: then the three channels of every path are equal, and
    the kernel carries one (GREY) and writes it to all three."""
    from . import spectra

    if scene.spectral:
        return False
    colours = [m.albedo for m in scene.materials.values()]
    colours += [s.emission.radiance for s in scene.shapes if s.emission is not None]
    colours += [p.intensity for p in scene.point_lights]
    if scene.environment is not None:
        colours.append(scene.environment.radiance)
    for c in colours:
        if isinstance(c, spectra.Spectrum):
            return False
        v = [float(x) for x in (c if isinstance(c, (list, tuple)) else (c, c, c))]
        if not (v[0] == v[1] == v[2]):
            return False
    return True


def detect(scene: Scene, precision: str = "f32", acc_fp64: bool = True) -> Features:
    """Exactly what this scene needs."""
    shapes = scene.shapes
    used = sorted({scene.materials[m].type for s in shapes for m in s.materials_used()})
    shape_features: dict = {}   # each kind's own (N_SPHERES, SPHERE_CAPS, HAS_MESHES, ...): shapes/
    for cls, of_kind in by_kind(shapes).items():
        shape_features.update(cls.features(of_kind))
    irradiance = isinstance(scene.sensor, Probe) and bool(scene.sensor.irradiance)
    if irradiance and "lambert" not in used:  # the irradiance probe's virtual vertex is white Lambertian
        used = sorted(set(used) | {"lambert"})
    area = any(s.emission is not None for s in shapes)
    env = scene.environment is not None
    sensor = scene.sensor.type   # perspective, orthographic or probe (sensors.py)
    motion = any(s.motion is not None for s in shapes)
    emit_time = any(s.emission is not None and s.emission.modulation is not None for s in shapes)
    return Features(
        time=motion or emit_time,
        motion=motion,
        emit_time=emit_time,
        grey=_grey(scene),
        precision=precision,
        acc_fp64=acc_fp64,
        **shape_features,
        n_points=len(scene.point_lights),
        # a mesh's BVH traversal is a loop inside the step, which keeps the step scalar: the lockstep driver's
        # barriers and context traffic then cost a quarter of the speed, and the plain loop runs it
        lockstep=not shape_features.get("meshes", False),
        n_materials=len(scene.materials),
        n_emitters=sum(s.emission is not None for s in shapes) + env,
        bsdfs=tuple(used),
        area_emitters=area,
        emit_cap=any(s.emission is not None and s.emission.profile == "cap" for s in shapes),
        env=env,
        nee=scene.integrator.nee and (area or env),
        rr=scene.integrator.rr != "off",
        sensor=sensor,
        spectral=scene.spectral,
        spectral_bins=scene.film.bins if scene.spectral else 0,
    )
