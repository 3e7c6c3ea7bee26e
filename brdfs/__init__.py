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

from . import lambert

HERE = Path(__file__).resolve().parent

# Reals in one material record: [type, albedo r, g, b, params...].
MATERIAL_STRIDE = 16
PARAM_SLOTS = MATERIAL_STRIDE - 4


@dataclass(frozen=True)
class BsdfModel:
    name: str
    type_id: int
    params: tuple[str, ...]
    twin: ModuleType
    check: Callable  # check(material, json_path) -> None, raises InputError
    pack: Callable  # pack(material) -> list[float] of at most PARAM_SLOTS values

    @property
    def flag(self) -> str:
        return "BSDF_" + self.name.upper()

    @property
    def cl_file(self) -> Path:
        return HERE / f"{self.name}.cl"

    def check_params(self, material, path: str) -> None:
        self.check(material, path)


MODELS: dict[str, BsdfModel] = {
    "lambert": BsdfModel("lambert", 0, lambert.PARAMS, lambert, lambert.check, lambert.pack),
}


def get(name: str) -> BsdfModel:
    return MODELS[name]
