r"""Time: the camera shutter, keyframed rigid motion and time-varying emission (host side).

Every camera sample carries a time t, uniform over the shutter [t0, t1] (t = t0 for a zero-length shutter); a
whole path lives at that time (light transport is instantaneous), so every intersection, every NEE sample of an
emitter and every emitted radiance of the path is evaluated at the same t.

Motion. A shape with ``motion`` is placed in the world by the rigid map

    x_world = R(t) (x − pivot) + pivot + T(t),

where x is the shape as written in the scene (its object space), T(t) is a translation and R(t) a rotation.
Keyframes (t_k, T_k, q_k) are interpolated between consecutive keys with s = (t − t_k)/(t_{k+1} − t_k):
T linearly, q by spherical linear interpolation (Shoemake, "Animating rotation with quaternion curves",
SIGGRAPH 1985): slerp(q_a, q_b; s) = [sin((1 − s)Ω) q_a + sin(sΩ) q_b] / sin Ω with cos Ω = q_a·q_b, the arc of
constant angular speed about a fixed axis. Consecutive quaternions are put in the same hemisphere (q_a·q_b ≥ 0),
so each segment turns along the shortest arc (< 180°): write more keys for larger turns. Before the first key
and after the last the pose holds (a motion that ended before the shutter opened has no blur). The tracer
intersects a moving shape by carrying the ray into object space at t, o' = R^T (o − pivot − T) + pivot,
d' = R^T d; a rigid map keeps distances, so the hit distance is the same in both spaces.

Emission. ``modulation`` multiplies an emitter's radiance by 1 + a sin(2π t / P + φ) (|a| ≤ 1 keeps it ≥ 0).

JSON:

    "sensor": {..., "shutter": [0, 1]}
    "shapes": [{..., "motion": {"pivot": [0, 0, 0],
                                "keys": [{"t": 0, "translate": [0, 0, 0]},
                                         {"t": 1, "translate": [1, 0, 0], "rotate": {"axis": [0, 0, 1], "angle": 90}}]},
                "emission": {"radiance": 1, "modulation": {"amplitude": 1, "period": 2, "phase": 0}}}]

``angle`` is in degrees about ``axis`` (right-handed), relative to the shape as written.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from . import fields, layout
from .errors import InputError

MOTION_KEY_STRIDE = layout.MOTION_KEY  # t, translate xyz, quaternion xyzw (vector part first)


@dataclass
class Keyframe:
    t: float = 0.0
    translate: tuple[float, float, float] = (0.0, 0.0, 0.0)
    axis: tuple[float, float, float] = (0.0, 0.0, 1.0)
    angle: float = 0.0  # degrees


@dataclass
class Motion:
    keys: list[Keyframe] = field(default_factory=list)
    pivot: tuple[float, float, float] = (0.0, 0.0, 0.0)

    def quaternions(self) -> np.ndarray:
        """(n, 4) unit quaternions (x, y, z, w) of the keys, consecutive ones in the same hemisphere."""
        q = np.array([quat_axis_angle(k.axis, k.angle) for k in self.keys])
        for i in range(1, len(q)):
            if q[i] @ q[i - 1] < 0:
                q[i] = -q[i]
        return q

    def at(self, t: float) -> tuple[np.ndarray, np.ndarray]:
        """(quaternion, translation) at time t, in float64: the numpy twin of motion_at in kernels/motion.cl."""
        ts = np.array([k.t for k in self.keys])
        T = np.array([k.translate for k in self.keys], np.float64)
        q = self.quaternions()
        if t <= ts[0]:
            return q[0], T[0]
        if t >= ts[-1]:
            return q[-1], T[-1]
        j = int(np.searchsorted(ts, t, side="right")) - 1
        s = (t - ts[j]) / (ts[j + 1] - ts[j])
        return slerp(q[j], q[j + 1], s), T[j] + s * (T[j + 1] - T[j])

    def to_world(self, x, t: float) -> np.ndarray:
        """World positions of object-space points x (…, 3) at time t."""
        q, T = self.at(t)
        p = np.asarray(self.pivot, np.float64)
        return quat_rotate(q, np.asarray(x, np.float64) - p) + p + T

    def to_dict(self) -> dict:
        keys = []
        for k in self.keys:
            d: dict[str, Any] = {"t": k.t, "translate": list(k.translate)}
            if k.angle != 0:
                d["rotate"] = {"axis": list(k.axis), "angle": k.angle}
            keys.append(d)
        return {"pivot": list(self.pivot), "keys": keys}

    def scaled(self, s: float) -> "Motion":
        return Motion([Keyframe(k.t, tuple(s * c for c in k.translate), k.axis, k.angle) for k in self.keys],
                      tuple(s * c for c in self.pivot))


@dataclass
class Modulation:
    """L_e(t) = L_e (1 + amplitude · sin(2π t / period + phase)), phase in radians."""

    amplitude: float = 1.0
    period: float = 1.0
    phase: float = 0.0

    def factor(self, t):
        return 1 + self.amplitude * np.sin(2 * np.pi * np.asarray(t, np.float64) / self.period + self.phase)

    def shutter_mean(self, t0: float, t1: float) -> float:
        """(1/(t1 − t0)) ∫_{t0}^{t1} factor(t) dt = 1 + a P [cos(ω t0 + φ) − cos(ω t1 + φ)] / (2π (t1 − t0)),
        ω = 2π/P; the factor at t0 for a zero-length shutter."""
        if t1 == t0:
            return float(self.factor(t0))
        w = 2 * np.pi / self.period
        return float(1 + self.amplitude * (np.cos(w * t0 + self.phase) - np.cos(w * t1 + self.phase))
                     / (w * (t1 - t0)))

    def to_dict(self) -> dict:
        return {"amplitude": self.amplitude, "period": self.period, "phase": self.phase}


# ----------------------------------------------------------------------------------------------------------------
# Quaternions (x, y, z, w), float64.


def quat_axis_angle(axis, angle_deg: float) -> np.ndarray:
    """q = (sin(θ/2) n, cos(θ/2)): the rotation by θ about the unit axis n (right-handed)."""
    n = np.asarray(axis, np.float64)
    n = n / np.linalg.norm(n)
    h = math.radians(angle_deg) / 2
    return np.array([*(math.sin(h) * n), math.cos(h)])


def quat_rotate(q, v) -> np.ndarray:
    """q v q* for a unit quaternion: v + 2w (u × v) + 2 u × (u × v), u the vector part."""
    u, w = np.asarray(q[:3], np.float64), float(q[3])
    v = np.asarray(v, np.float64)
    c = np.cross(u, v)
    return v + 2 * (w * c + np.cross(u, c))


def slerp(a, b, s: float) -> np.ndarray:
    a, b = np.asarray(a, np.float64), np.asarray(b, np.float64)
    c = float(np.clip(a @ b, -1.0, 1.0))
    om = math.acos(c)
    if om < 1e-6:  # nearly equal: the normalized linear blend (error O(Ω²))
        q = a + s * (b - a)
        return q / np.linalg.norm(q)
    return (math.sin((1 - s) * om) * a + math.sin(s * om) * b) / math.sin(om)


# ----------------------------------------------------------------------------------------------------------------
# JSON readers and validation (one-line errors naming the field).


def motion_from(d: Any, path: str) -> Motion | None:
    if d is None:
        return None
    d = fields.obj(d, path, ("pivot", "keys"), ("keys",))
    keys = d["keys"]
    if not isinstance(keys, list):
        raise InputError(f"{path}.keys", "expected a list of keyframes", "write [{\"t\": 0, ...}, ...]")
    out = []
    for i, k in enumerate(keys):
        kp = f"{path}.keys[{i}]"
        k = fields.obj(k, kp, ("t", "translate", "rotate"), ("t",))
        axis, angle = (0.0, 0.0, 1.0), 0.0
        if "rotate" in k:
            r = fields.obj(k["rotate"], f"{kp}.rotate", ("axis", "angle"), ("axis", "angle"))
            axis, angle = r["axis"], r["angle"]
        out.append(Keyframe(t=k["t"], translate=k.get("translate", (0, 0, 0)), axis=axis, angle=angle))
    return Motion(keys=out, pivot=d.get("pivot", (0, 0, 0)))


def modulation_from(d: Any, path: str) -> Modulation | None:
    if d is None:
        return None
    d = fields.obj(d, path, ("amplitude", "period", "phase"), ("period",))
    return Modulation(amplitude=d.get("amplitude", 1.0), period=d["period"], phase=d.get("phase", 0.0))


def validate_motion(m: Motion, path: str) -> None:
    if not isinstance(m, Motion):
        raise InputError(path, "expected a motion object", "write {\"keys\": [{\"t\": 0, ...}]}")
    m.pivot = fields.vec3(m.pivot, f"{path}.pivot")
    if not m.keys:
        raise InputError(f"{path}.keys", "no keyframe", "give at least one keyframe {\"t\": 0}")
    for i, k in enumerate(m.keys):
        kp = f"{path}.keys[{i}]"
        k.t = fields.number(k.t, f"{kp}.t")
        if i > 0 and not k.t > m.keys[i - 1].t:
            raise InputError(f"{kp}.t", f"{k.t} is not after the previous key's time {m.keys[i - 1].t}",
                             "give keyframes in strictly increasing time")
        k.translate = fields.vec3(k.translate, f"{kp}.translate")
        k.axis = fields.vec3(k.axis, f"{kp}.rotate.axis")
        if math.sqrt(sum(c * c for c in k.axis)) == 0:
            raise InputError(f"{kp}.rotate.axis", "zero-length vector", "give a non-zero rotation axis")
        k.angle = fields.number(k.angle, f"{kp}.rotate.angle")
    q = m.quaternions()
    for i in range(1, len(q)):
        if abs(q[i] @ q[i - 1]) < 1e-6:
            raise InputError(f"{path}.keys[{i}].rotate.angle", "turns by 180° from the previous key, an ambiguous "
                             "arc", "add a keyframe in between")


def validate_modulation(m: Modulation, path: str) -> None:
    if not isinstance(m, Modulation):
        raise InputError(path, "expected a modulation object", "write {\"amplitude\": 1, \"period\": 1}")
    m.amplitude = fields.number(m.amplitude, f"{path}.amplitude")
    if abs(m.amplitude) > 1:
        raise InputError(f"{path}.amplitude", f"{m.amplitude} makes the radiance negative",
                         "give an amplitude in [-1, 1]")
    m.period = fields.number(m.period, f"{path}.period")
    if m.period <= 0:
        raise InputError(f"{path}.period", f"{m.period} is not positive", "give a period > 0")
    m.phase = fields.number(m.phase, f"{path}.phase")


def validate_shutter(s: Any, path: str = "sensor.shutter") -> tuple[float, float]:
    if isinstance(s, np.ndarray):
        s = s.tolist()
    if not isinstance(s, (list, tuple)) or len(s) != 2:
        raise InputError(path, "expected [t0, t1]", "write the shutter interval as [open, close]")
    t0, t1 = fields.number(s[0], f"{path}[0]"), fields.number(s[1], f"{path}[1]")
    if t1 < t0:
        raise InputError(path, f"closes at {t1} before it opens at {t0}", "give [t0, t1] with t0 <= t1")
    return (t0, t1)


# ----------------------------------------------------------------------------------------------------------------
# Packing: the time buffers of kernels/time.cl and motion.cl.

TMAP_HEADER = layout.TMAP_HEADER  # offsets of the sphere, disk, rectangle, triangle-mesh and emitter tables


def pack_time(shutter, motions: list[list[Motion | None]], moving_meshes: list, modulations: list[Modulation | None]):
    """tdata (reals): shutter t0, t1, then the records; tmap (ints): TMAP_HEADER table offsets, then the tables:
    per sphere, disk and rectangle the offset of its motion record in tdata (or −1); for the meshes the number M
    of moving meshes and M × (record, BVH root node, first triangle, triangle count); per emitter the offset of
    its modulation record (or −1).

    Motion record: key count n, pivot xyz, then n keys of (t, T xyz, q xyzw). Modulation record: a, P, φ."""
    tdata: list[float] = [float(shutter[0]), float(shutter[1])]
    tables: list[list[int]] = []

    def record(m: Motion) -> int:
        tdata.extend([len(m.keys), *m.pivot])
        for k, q in zip(m.keys, m.quaternions()):
            tdata.extend([k.t, *k.translate, *q])
        return len(tdata) - 4 - MOTION_KEY_STRIDE * len(m.keys)

    for kind in motions:
        tables.append([-1 if m is None else record(m) for m in kind])
    mesh_tab = [len(moving_meshes)]
    for m, root, first, count in moving_meshes:
        mesh_tab += [record(m), root, first, count]
    tables.append(mesh_tab)
    tab = []
    for md in modulations:
        if md is None:
            tab.append(-1)
        else:
            tab.append(len(tdata))
            tdata += [md.amplitude, md.period, md.phase]
    tables.append(tab)
    tmap = [0] * TMAP_HEADER
    for i, tb in enumerate(tables):
        tmap[i] = len(tmap)
        tmap += tb
    return np.array(tdata, np.float64), np.array(tmap, np.int32)
