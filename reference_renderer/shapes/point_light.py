"""The point light: an isotropic point source of radiant intensity ``intensity`` (W/sr per channel) at
``position``. It is a light, not a shape (scene.point_lights, JSON ``lights`` of type ``point``); its device
record is its position and its intensity's device form (6 reals, kernels/integrator.cl)."""

from __future__ import annotations

from dataclasses import dataclass

from .. import fields, spectra
from ..errors import InputError
from .base import Vec3

KEYS = ("type", "position", "intensity")


@dataclass
class PointLight:
    """An isotropic point source of radiant intensity ``intensity`` (W/sr per channel)."""

    position: Vec3 = (0.0, 0.0, 0.0)
    intensity: Vec3 = (1.0, 1.0, 1.0)

    @classmethod
    def from_json(cls, d: dict, path: str) -> "PointLight":
        fields.obj(d, path, KEYS, ("position", "intensity"))
        return cls(position=d["position"], intensity=d["intensity"])

    def to_dict(self) -> dict:
        return {"type": "point", "position": list(self.position), "intensity": list(self.intensity)}

    def validate(self, path: str) -> None:
        self.position = fields.vec3(self.position, f"{path}.position")
        if isinstance(self.intensity, dict):
            raise InputError(f"{path}.intensity", "point lights take a grey or RGB intensity",
                             "give a number (a spectral scene treats it as a constant spectrum)")
        self.intensity = spectra.colour(self.intensity, f"{path}.intensity", what="intensity")

    def rescale(self, s: float) -> None:
        """Its position times s and its intensity times s², so that its irradiance I/d² is unchanged."""
        self.position, self.intensity = tuple(s * c for c in self.position), tuple(c * s * s for c in self.intensity)

    def limit_checks(self, path: str):
        return [("coords", self.position, f"{path}.position"), ("radiometric", self.intensity, f"{path}.intensity")]

    def record(self, colour_of) -> list[float]:
        return [*self.position, *colour_of(self.intensity, False)]
