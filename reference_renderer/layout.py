"""The host/device record layouts: every constant pack.py and the kernels share, in one table.

Each constant is written once, here; the host reads the module attributes and the kernels receive the ones in
`SHARED` as ``#define``s (`prelude`, put before the kernel sources by features.py), so no .cl file copies a
number that the host also writes. A record is a run of reals (integers are stored as exact reals, below
2^24: MAX_RECORDS); its stride is the number of reals per record.
"""

from __future__ import annotations

# Primitive ids (kernels/hit.cl): kind << PRIM_SHIFT | index.
PRIM_SPHERE = 0           # primitive kind: sphere
PRIM_DISK = 1             # primitive kind: disk
PRIM_RECT = 2             # primitive kind: rectangle (parallelogram)
PRIM_TRI = 3              # primitive kind: triangle of a mesh
PRIM_SHIFT = 28           # bits of the index below the kind in a primitive id

# Shape records (reals per record).
SPHERE_STRIDE = 12        # center xyz, radius, orientation ±1, material, emitter, cap material, cap axis, cap cos
DISK_STRIDE = 12          # center xyz, normal xyz, radius, material, emitter, area, -, -
RECT_STRIDE = 24          # corner, edge u, edge v, normal, dual u, dual v, area, material, emitter, ...
TRI_STRIDE = 9            # v0, e1 = v1 − v0, e2 = v2 − v0
NODE_STRIDE = 6           # bounding box min xyz, max xyz



class Records:
    """Where an analytic shape kind's records go: its primitive kind, reals per record, the packed buffer and the
    kernel's count argument (pack.py, render.py)."""

    def __init__(self, prim: int, stride: int, buffer: str):
        self.prim, self.stride, self.buffer, self.count = prim, stride, buffer, "n_" + buffer


SHAPE_RECORDS = {"sphere": Records(PRIM_SPHERE, SPHERE_STRIDE, "spheres"),
                 "disk": Records(PRIM_DISK, DISK_STRIDE, "disks"),
                 "rectangle": Records(PRIM_RECT, RECT_STRIDE, "rects")}

# Emitters (kernels/emitters.cl).
EMITTER_STRIDE = 16       # radiance rgb, axis xyz, cos cap, area, centre xyz, -, two-sided, - ...
EMITTER_INFO = 4          # ints per emitter: kind, primitive id, profile, triangle count
EMIT_AREA = 0             # emitter kind: an area emitter on a shape
EMIT_ENV = 2              # emitter kind: the constant environment
PROFILE_UNIFORM = 0       # emission profile: uniform
PROFILE_CAP = 1           # emission profile: a spherical cap
EMIT_TRI_STRIDE = 10      # v0, e1, e2, triangle id in the BVH order

# Materials (kernels/bsdf.cl).
MATERIAL_STRIDE = 64      # type id, albedo rgb, up to 60 model parameters

# Sensors (kernels/camera.cl).
CAMERA_STRIDE = 20        # type, position, forward, right, up, half extents x y, 2 h_x / W, 2 h_y / H
CAMERA_PERSPECTIVE_ID = 0   # camera type: perspective
CAMERA_ORTHOGRAPHIC_ID = 1  # camera type: orthographic
# kind (0 radiance ray; 1 irradiance in free space; 2 + primitive kind: irradiance on that primitive),
# origin/point, direction/normal, primitive index
PROBE_STRIDE = 8

# Time (kernels/time.cl, motion.cl; the tables of motion.pack_time).
MOTION_KEY = 8            # reals per motion keyframe: t, T xyz, q xyzw
TMAP_HEADER = 5           # offsets of the sphere, disk, rectangle, triangle-mesh and emitter tables in tmap
TMAP_EMITTERS = 4         # the slot of the emitter table's offset in the tmap header

# The constants the kernels receive (`prelude`).
SHARED = (
    "PRIM_SPHERE", "PRIM_DISK", "PRIM_RECT", "PRIM_TRI", "PRIM_SHIFT", "SPHERE_STRIDE", "DISK_STRIDE",
    "RECT_STRIDE", "TRI_STRIDE", "NODE_STRIDE", "EMITTER_STRIDE", "EMITTER_INFO", "EMIT_AREA", "EMIT_ENV",
    "PROFILE_UNIFORM", "PROFILE_CAP", "EMIT_TRI_STRIDE", "MATERIAL_STRIDE", "CAMERA_STRIDE",
    "CAMERA_PERSPECTIVE_ID", "CAMERA_ORTHOGRAPHIC_ID", "PROBE_STRIDE", "MOTION_KEY", "TMAP_HEADER",
    "TMAP_EMITTERS",
)

# Offsets inside an emitter record (host side; the kernels index the record with the same numbers).
EMIT_RADIANCE, EMIT_AXIS, EMIT_COS_CAP, EMIT_AREA_SLOT, EMIT_CENTER, EMIT_TWO_SIDED = 0, 3, 6, 7, 8, 12

MAX_RECORDS = 1 << 24  # indices are stored as exact fp32 reals


def prelude() -> str:
    """The #defines of SHARED, the first piece of every program (features.py)."""
    values = globals()
    return "".join(f"#define {name} {values[name]}\n" for name in SHARED)
