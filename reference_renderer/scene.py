"""The scene: its model (model.py: dataclasses, validation, scaling, Scene.to_dict), its shape kinds (shapes/)
and its JSON form (scene_json.py: scene_from_dict, scene files, ``--set`` overrides), under one name.

A scene is a sensor, a list of shapes (each with a material and an optional area emission), point lights, an
optional constant environment and the integrator settings. Everything is validated when the scene is built, so
the tracer never sees a NaN radiance, a negative albedo or a missing mesh: bad input raises `InputError` naming
the JSON field (for example ``shapes[0].emission.radiance``) and the fix.
"""

from __future__ import annotations

from .model import (Camera, Disk, Emission, Environment, Film, Integrator, IrradianceProbe, Material,
                    Mesh, PointLight, Probe, RadianceProbe, Rectangle, Scene, Sphere, Vec3)
from .scene_json import load_scene, read_scene_json, scene_from_dict, set_path

__all__ = ["Camera", "Disk", "Emission", "Environment", "Film", "Integrator", "IrradianceProbe",
           "Material", "Mesh", "PointLight", "Probe", "RadianceProbe", "Rectangle", "Scene", "Sphere", "Vec3",
           "load_scene", "read_scene_json", "scene_from_dict", "set_path"]
