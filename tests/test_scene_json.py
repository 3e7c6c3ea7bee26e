"""The scene's JSON form for every shape kind of the registry (reference_renderer.shapes.KINDS): read, written
back, scaled and refused with one line naming the field."""

from __future__ import annotations

import json

import pytest

from reference_renderer.errors import InputError
from reference_renderer.features import detect
from reference_renderer.scene import scene_from_dict
from reference_renderer.shapes import KINDS

SCENE = {
    "name": "every_kind",
    "sensor": {"type": "perspective", "position": [0, 0, 5], "look_at": [0, 0, 0], "up": [0, 1, 0], "fov": 40,
               "width": 4, "height": 3},
    "materials": {"w": {"type": "lambert", "albedo": 0.5}, "b": {"type": "lambert", "albedo": 0.25}},
    "shapes": [
        {"type": "sphere", "center": [0, 0, 0], "radius": 1.5, "orientation": "inward", "material": "w",
         "cap_material": "b", "cap_axis": [0, 0, 1], "cap_cos": 0.5,
         "emission": {"radiance": 2.0, "profile": "cap", "axis": [0, 0, 1], "cos_theta": 0.5}},
        {"type": "disk", "center": [1, 0, 0], "normal": [0, 0, 1], "radius": 0.5, "material": "b"},
        {"type": "rectangle", "corner": [0, 1, 0], "edge_u": [1, 0, 0], "edge_v": [0, 0, 2], "material": "w",
         "emission": {"radiance": [1, 1, 1], "two_sided": True}},
        {"type": "mesh", "vertices": [[0, 0, 0], [1, 0, 0], [0, 1, 0]], "faces": [[0, 1, 2]], "scale": 2.0,
         "translate": [0, 0, -1], "flip_normals": True, "material": "b"},
    ],
    "lights": [{"type": "point", "position": [0, 2, 0], "intensity": 3.0}],
}


def _scene():
    return scene_from_dict(json.loads(json.dumps(SCENE)))


def test_every_kind_round_trips_and_is_detected():
    assert {s["type"] for s in SCENE["shapes"]} == set(KINDS)
    sc = _scene()
    d = sc.to_dict()
    assert scene_from_dict(json.loads(json.dumps(d))).to_dict() == d
    f = detect(sc)
    assert (f.n_spheres, f.n_disks, f.n_rects, f.meshes, f.sphere_caps, f.emit_cap) == (1, 1, 1, True, True, True)


def test_scaled_multiplies_every_kinds_lengths():
    d, d2 = _scene().to_dict(), _scene().scaled(2.0).to_dict()
    sph, disk, rect, mesh = d["shapes"]
    sph2, disk2, rect2, mesh2 = d2["shapes"]
    assert sph2["radius"] == 2 * sph["radius"] and disk2["center"] == [2 * c for c in disk["center"]]
    assert rect2["edge_v"] == [2 * c for c in rect["edge_v"]] and mesh2["scale"] == 2 * mesh["scale"]
    assert mesh2["translate"] == [2 * c for c in mesh["translate"]]
    assert d2["lights"][0]["intensity"] == [4 * c for c in d["lights"][0]["intensity"]]   # I/d² unchanged


@pytest.mark.parametrize("path, value, field, words", [
    ("type", "cone", "shapes[1].type", "use one of sphere, disk, rectangle, mesh"),
    ("corner", [0, 0, 0], "shapes[1].corner", "unknown key"),
    ("radius", -1, "shapes[1].radius", "is not positive"),
    ("normal", [0, 0, 0], "shapes[1].normal", "zero-length vector"),
])
def test_bad_shape_fields_are_refused_naming_the_field(path, value, field, words):
    d = json.loads(json.dumps(SCENE))
    d["shapes"][1][path] = value
    with pytest.raises(InputError) as e:
        scene_from_dict(d)
    assert e.value.field == field and words in str(e.value)
