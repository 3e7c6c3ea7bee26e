"""fredholm's BSDF models, in type-id order: the entry point of the ``fredholm.bsdfs`` group (pyproject.toml).
Adding a model is its two files (``<name>.cl``, ``<name>.py``) and one line here (docs/adding-a-bsdf.md)."""

from . import compensated_conductor, conductor, dielectric, lambert, mirror, oren_nayar, phong, rough_dielectric

MODELS = [
    lambert,
    oren_nayar,
    phong,
    conductor,
    dielectric,
    mirror,
    rough_dielectric,
    compensated_conductor,
]
