"""The shape kinds, one module each, behind one registry: ``KINDS`` maps a JSON ``type`` to its class.

The order of KINDS is the order of the device's primitive tables (spheres, disks, rectangles, triangles): the
packer, the feature detection and the probes' surface search walk it. Adding a shape kind is a module with a
`Shape` subclass, its line here, and its kernels/shape_<kind>.cl.
"""

from __future__ import annotations

from .base import COMMON_KEYS, AnalyticShape, Emission, PackContext, Shape, prim_id, unit
from .disk import Disk
from .mesh import Mesh
from .point_light import PointLight
from .rectangle import Rectangle
from .sphere import Sphere

KINDS: dict[str, type[Shape]] = {cls.kind: cls for cls in (Sphere, Disk, Rectangle, Mesh)}


def of_kind(shapes: list, cls: type[Shape]) -> list:
    """The shapes of exactly this kind, in scene order."""
    return [s for s in shapes if type(s) is cls]


def by_kind(shapes: list) -> dict[type[Shape], list]:
    """Every registered kind (in KINDS order) with its shapes, in scene order."""
    return {cls: of_kind(shapes, cls) for cls in KINDS.values()}


__all__ = ["COMMON_KEYS", "KINDS", "AnalyticShape", "Disk", "Emission", "Mesh", "PackContext", "PointLight",
           "Rectangle", "Shape", "Sphere", "by_kind", "of_kind", "prim_id", "unit"]
