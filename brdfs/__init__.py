"""BSDF models: each is ``<name>.cl`` (the code the tracer runs) and ``<name>.py`` (its float64 numpy twin).

A model registers itself in `MODELS` with its OpenCL type id, the ``-D`` flag that compiles it in, the names of
its parameters beyond ``albedo``, and a packer that turns a material into the flat parameter record the kernel
reads (see ``reference_renderer/kernels/bsdf.cl`` for the record layout and the OpenCL interface).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from types import ModuleType
from typing import Callable

from reference_renderer import layout

from . import compensated_conductor, conductor, dielectric, lambert, mirror, oren_nayar, phong, rough_dielectric

HERE = Path(__file__).resolve().parent

# Reals in one material record: [type, albedo r, g, b, params...]; 60 parameter slots hold the compensated
# conductor's 48-value table (compensated_conductor.py).
MATERIAL_STRIDE = layout.MATERIAL_STRIDE   # re-exported; the record layout is reference_renderer/layout.py
PARAM_SLOTS = MATERIAL_STRIDE - 4


@dataclass(frozen=True)
class BsdfModel:
    name: str
    type_id: int
    params: tuple[str, ...]
    twin: ModuleType
    check: Callable  # check(material, json_path) -> None, raises InputError
    pack: Callable  # pack(material) -> list[float] of at most PARAM_SLOTS values
    deps: tuple[str, ...] = ()  # shared .cl files of brdfs/ this model needs, in order (e.g. microfacet.cl)

    @property
    def flag(self) -> str:
        return "BSDF_" + self.name.upper()

    @property
    def cl_file(self) -> Path:
        return HERE / f"{self.name}.cl"

    def check_params(self, material, path: str) -> None:
        self.check(material, path)


def _model(name, type_id, mod, deps=()):
    return BsdfModel(name, type_id, mod.PARAMS, mod, mod.check, mod.pack, deps)


# type ids match the BSDF_ID_* defines of reference_renderer/kernels/bsdf.cl
MODELS: dict[str, BsdfModel] = {
    "lambert": _model("lambert", 0, lambert),
    "oren_nayar": _model("oren_nayar", 1, oren_nayar),
    "phong": _model("phong", 2, phong),
    "conductor": _model("conductor", 3, conductor, ("microfacet.cl",)),
    "dielectric": _model("dielectric", 4, dielectric, ("microfacet.cl",)),
    "mirror": _model("mirror", 5, mirror, ("microfacet.cl",)),
    "rough_dielectric": _model("rough_dielectric", 6, rough_dielectric, ("microfacet.cl",)),
    "compensated_conductor": _model("compensated_conductor", 7, compensated_conductor,
                                    ("microfacet.cl", "conductor.cl")),
}


def cl_files(names) -> list[Path]:
    """The brdfs/ .cl files that the models ``names`` need, shared ones first, each once."""
    out: list[Path] = []
    for n in names:
        for f in [HERE / d for d in MODELS[n].deps] + [MODELS[n].cl_file]:
            if f not in out:
                out.append(f)
    shared = [f for f in out if f.name not in MODELS and f.stem not in MODELS]
    return shared + [f for f in out if f not in shared]


def get(name: str) -> BsdfModel:
    return MODELS[name]
