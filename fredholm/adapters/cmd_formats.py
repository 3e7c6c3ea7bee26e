"""The scene formats a `cmd:` renderer reads (fredholm/adapters/cmd.py): how a case's scene is written for it,
what it cannot express, and what its image is judged against.

| format | the files written in the scratch directory | not translatable | judged against |
|---|---|---|---|
| `fredholm` | `scene.json` (reference_renderer's JSON) and its meshes `meshes/scene_mesh_NNN.obj` (fredholm/export.py's `scene_json`) | nothing: the JSON is the tracer's own scene | the case's closed form |
| `pbrt` | `scene.pbrt`, a pbrt-v4 scene file rendering to the image file, with the sample count and seed (fredholm/adapters/pbrt.py) | what `pbrt.translate` refuses, with its reason | pbrt's model definition (`pbrt.model_definition`): the case's closed form; a spectral case's sRGB image is turned into CIE XYZ by pbrt's matrix, without variances (a matrix mixes channels whose covariance is unknown) |
| `mitsuba` | `scene.xml`, a Mitsuba 3 scene with the sample count and seed, and its PLY meshes under `meshes/` (fredholm/adapters/mitsuba_scene.py, mitsuba_xml.py) | what `mitsuba_scene.translate` refuses; scenes with irradiance probes (Mitsuba renders each in a scene of its own, a `cmd:` renderer one scene) | Mitsuba's model definitions for the description's `variant` (fredholm/adapters/mitsuba_models.py) |

`FORMATS` is the one table of them; a format is a `SceneFormat`: four functions and
what its files carry (the sample count and seed, which a renderer then need not take on its command line).
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path
from typing import Callable

import numpy as np

from reference_renderer.files import write_atomic
from reference_renderer.moments import Moments

from .base import NotTranslatable

SEED_LIMIT = 2 ** 31   # seeds written into scene files are in [0, 2^31) (pbrt-v4's "integer seed" is an int)


@dataclass(frozen=True)
class SceneFormat:
    """`write(scene, dir, image, spp, seed, variant)` writes the scene into `dir` for a render to the file named
    `image` and returns its file name (raises NotTranslatable); `model_definition(case, params, variant)` and
    `expected(case, params, variant)` are the renderer model (None: the case's closed form, as in
    fredholm/adapters/model.py); `judged(moments, scene)` turns the image's moments into what is judged."""

    write: Callable
    carries: frozenset = frozenset()     # what the format writes into the scene file: "spp", "seed"
    model_definition: Callable = lambda case, params, variant: None
    expected: Callable = lambda case, params, variant: None
    judged: Callable = lambda moments, scene: moments


def _fredholm(scene, d: Path, image: str, spp: int, seed: int, variant) -> str:
    from ..export import scene_json

    write_atomic(d / "scene.json", json.dumps(scene_json(scene, d, "scene"), indent=1) + "\n")
    return "scene.json"


def _pbrt(scene, d: Path, image: str, spp: int, seed: int, variant) -> str:
    from . import pbrt

    write_atomic(d / "scene.pbrt", pbrt.translate(scene, image, spp, seed % SEED_LIMIT,
                                                  "written by fredholm's cmd: adapter"))
    return "scene.pbrt"


def _pbrt_model(case: str, params: dict, variant) -> str:
    import analytic_cases

    from . import pbrt

    return pbrt.model_definition(analytic_cases.get(case).scene(**params))


def _pbrt_judged(m: Moments, scene) -> Moments:
    """A spectral case's image in pbrt's sRGB, turned into the CIE XYZ its closed form is in (no variance)."""
    from . import pbrt

    if not scene.spectral:
        return m
    M = pbrt.srgb_xyz_from_rgb()
    return Moments.from_pixel_means(m.mean @ M.T, m.n + m.nan + m.inf)


def _mitsuba(scene, d: Path, image: str, spp: int, seed: int, variant) -> str:
    from .mitsuba_scene import sensor_scenes, translate
    from .mitsuba_xml import to_xml

    desc = translate(scene, spp, mesh_dir=d / "meshes", mesh_prefix="scene_mitsuba", variant=variant or "scalar_rgb")
    parts = sensor_scenes(desc)
    if len(parts) != 1:
        raise NotTranslatable("irradiance probes: Mitsuba renders each in a scene of its own, and a cmd: renderer "
                              "renders one scene file")
    part = parts[0][0]
    for v in part.values():
        if isinstance(v, dict) and isinstance(v.get("sampler"), dict):
            v["sampler"]["seed"] = int(seed % SEED_LIMIT)
    write_atomic(d / "scene.xml", to_xml(part))
    return "scene.xml"


def _mitsuba_model(case: str, params: dict, variant) -> str:
    from .mitsuba_models import model_definition

    return model_definition(case, params, variant or "scalar_rgb")


def _mitsuba_expected(case: str, params: dict, variant) -> np.ndarray:
    from .mitsuba_models import expected

    return expected(case, params, variant or "scalar_rgb")


FORMATS: dict[str, SceneFormat] = {
    "fredholm": SceneFormat(_fredholm),
    "pbrt": SceneFormat(_pbrt, frozenset({"spp", "seed"}), _pbrt_model, judged=_pbrt_judged),
    "mitsuba": SceneFormat(_mitsuba, frozenset({"spp", "seed"}), _mitsuba_model, _mitsuba_expected),
}
