"""The scene's JSON form: reading it (`scene_from_dict`), scene files (`read_scene_json`, `load_scene`) and the
command line's ``--set key=value`` overrides (`set_path`). The writing direction is Scene.to_dict; each shape
kind reads its own keys (shapes/).

Every key is checked where it is read (unknown keys are refused, naming the allowed ones); the values are checked
by Scene.validate, which every scene built here goes through.
"""

from __future__ import annotations

import json
import os
import re
from pathlib import Path
from typing import Any

from . import bsdfs, fields, sensors
from .errors import InputError
from .motion import motion_from
from .model import Camera, Environment, Film, Integrator, Material, Probe, Scene
from .shapes import COMMON_KEYS, KINDS, Emission, PointLight


def scene_from_dict(d: Any, base_dir: Path | None = None, name: str = "scene") -> Scene:
    """Build and validate a Scene from its JSON form. ``base_dir`` resolves relative mesh paths."""
    d = fields.obj(d, "", ("name", "sensor", "camera", "materials", "shapes", "lights", "integrator",
                           "non_physical", "film"))
    non_physical = fields.boolean(d.get("non_physical", False), "non_physical")
    mats: dict[str, Material] = {}
    md = d.get("materials", {"default": {"type": "lambert", "albedo": 0.5}})
    if not isinstance(md, dict):
        raise InputError("materials", "expected an object of named materials", "write {\"white\": {...}}")
    for k, m in md.items():
        p = f"materials.{k}"
        if not isinstance(m, dict):
            raise InputError(p, "expected a JSON object", "write {\"type\": \"lambert\", \"albedo\": 0.5}")
        typ = fields.choice(m.get("type", "lambert"), f"{p}.type", bsdfs.names())
        allowed = ("type", "albedo") + tuple(bsdfs.get(typ).params)
        fields.obj(m, p, allowed)
        mats[k] = Material(type=typ, albedo=m.get("albedo", 0.5),
                           params={q: m[q] for q in m if q not in ("type", "albedo")})
    shapes: list = []
    for p, s, typ in fields.typed_items(d.get("shapes", []), "shapes", tuple(KINDS)):
        cls = KINDS[typ]
        mat = s.get("material", next(iter(mats)) if mats else "default")
        em = Emission.from_json(s.get("emission"), f"{p}.emission")
        fields.obj(s, p, COMMON_KEYS + cls.keys)
        shape = cls.from_json(s, p, mat, em, base_dir)
        shape.motion = motion_from(s.get("motion"), f"{p}.motion")
        shapes.append(shape)
    points: list[PointLight] = []
    env = None
    for p, l, typ in fields.typed_items(d.get("lights", []), "lights", ("point", "environment")):
        if typ == "point":
            points.append(PointLight.from_json(l, p))
        else:
            fields.obj(l, p, ("type", "radiance"), ("radiance",))
            if env is not None:
                raise InputError(p, "a second environment", "keep one environment light")
            env = Environment(radiance=l["radiance"])
    it = fields.obj(d.get("integrator", {}), "integrator", ("max_depth", "nee", "rr", "rr_start"))
    integ = Integrator(max_depth=it.get("max_depth", -1), nee=it.get("nee", False), rr=it.get("rr", "throughput"),
                       rr_start=it.get("rr_start", 1))
    sd = d.get("sensor", d.get("camera", {}))
    sd = fields.obj(sd, "sensor", sensors.KEYS)
    sensor = (Probe if sd.get("type", "perspective") == "probe" else Camera).from_json(sd)
    nm = d.get("name", name)
    if not isinstance(nm, str):
        raise InputError("name", "expected a string", "give the scene a name")
    fd = fields.obj(d.get("film", {}), "film", ("mode", "bins"))
    film = Film(mode=fd.get("mode", "auto"), bins=fd.get("bins", 0))
    return Scene(sensor=sensor, shapes=shapes, materials=mats, point_lights=points, environment=env,
                 integrator=integ, non_physical=non_physical, name=nm, film=film).validate()


def read_scene_json(path: str | os.PathLike) -> dict:
    """The JSON object of a scene file; errors name the file and the syntax position."""
    p = Path(path)
    if not p.is_file():
        raise InputError("SCENE", f"file {str(p)!r} not found", "give a scene .json file or a case name")
    try:
        d = json.loads(p.read_text())
    except json.JSONDecodeError as exc:
        raise InputError(p.name, f"malformed JSON at line {exc.lineno} column {exc.colno}: {exc.msg}",
                         "fix the JSON syntax")
    except UnicodeDecodeError:
        raise InputError(p.name, "not a text file", "give a UTF-8 JSON scene file")
    if not isinstance(d, dict):
        raise InputError(p.name, "the top level is not an object", "write the scene as {\"shapes\": [...], ...}")
    return d


def load_scene(path: str | os.PathLike, sets: list[tuple[str, Any]] = ()) -> Scene:
    """Read a scene JSON file, apply ``--set`` overrides (dotted paths), build and validate it."""
    p = Path(path)
    d = read_scene_json(p)
    for k, v in sets:
        set_path(d, k, v)
    return scene_from_dict(d, base_dir=p.parent, name=p.stem)


def set_path(d: dict, dotted: str, value: Any) -> None:
    """Apply ``--set a.b[2].c=value`` to a JSON dict (used for scene files)."""
    parts = re.findall(r"[^.\[\]]+|\[\d+\]", dotted)
    if not parts:
        raise InputError("--set", f"empty key in {dotted!r}", "write --set key=value")
    cur: Any = d
    for i, part in enumerate(parts):
        last = i == len(parts) - 1
        key: Any = int(part[1:-1]) if part.startswith("[") else part
        if isinstance(key, int):
            if not isinstance(cur, list) or key >= len(cur):
                raise InputError("--set", f"{dotted}: no element {key}", "index an existing list element")
        elif not isinstance(cur, dict):
            raise InputError("--set", f"{dotted}: {part!r} is not inside an object", "check the key path")
        if last:
            cur[key] = value
        else:
            if isinstance(key, str) and key not in cur:
                cur[key] = {}
            cur = cur[key]
