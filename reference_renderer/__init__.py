"""fredholm's reference tracer: scene model, feature detection, program assembly, launch, moments, EXR I/O."""

from .errors import FredholmError, InputError, PlatformError
from .moments import Moments
from .scene import (Camera, Disk, Emission, Environment, Integrator, IrradianceProbe, Material, Mesh, PointLight,
                    Probe, RadianceProbe, Rectangle, Scene, Sphere, load_scene, scene_from_dict)

__all__ = ["FredholmError", "InputError", "PlatformError", "Moments", "Camera", "Disk", "Emission", "Environment",
           "Integrator", "IrradianceProbe", "Material", "Mesh", "PointLight", "Probe", "RadianceProbe", "Rectangle",
           "Scene", "Sphere", "load_scene", "scene_from_dict", "render"]


def render(*args, **kwargs):
    """See reference_renderer.render.render (imported lazily so that scene handling needs no OpenCL)."""
    from .render import render as _render

    return _render(*args, **kwargs)
