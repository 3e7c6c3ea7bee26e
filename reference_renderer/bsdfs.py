"""The BSDF registry: every model the tracer can compile, each declared once by its own twin module.

A model is two files side by side: ``<name>.cl`` (the OpenCL code the tracer runs) and a Python module, its
float64 twin, that declares (see `TwinModule`)

    NAME     the model's name, the ``type`` of a scene material
    PARAMS   its parameters beyond ``albedo``: name -> spec (default, lo, hi, doc, choices, kind; brdfs/_params.Spec)
    DEPS     the shared .cl files it needs, in order, relative to the module's directory (e.g. microfacet.cl)
    check    check(material, path): range-check the parameters (InputError naming ``<path>.<param>``)
    pack     pack(material) -> the model's reals of the material record (at most 60)
    eval, pdf, albedo   the twin: f, the sampling density and the directional albedo in float64
    PLAN     the model's property plan, run by the BRDF suite (brdfs/suite.py; opaque to the tracer)

Models reach the registry through the entry-point group ``fredholm.bsdfs`` (each entry point names a list of
twin modules, fredholm's own in brdfs/__init__.py), loaded on the first lookup, and through `register` from
anywhere (a test, a user's model). A model's type id is its position in the registry; the ids, the kernel's
``BSDF_ID_*`` defines and its dispatch (`dispatch_prelude`) follow from it.
"""

from __future__ import annotations

from contextlib import contextmanager
from dataclasses import dataclass
from importlib import metadata
from pathlib import Path
from types import ModuleType
from typing import Any, Callable, Protocol

from . import fields
from .errors import InputError

ENTRY_POINTS = "fredholm.bsdfs"


class TwinModule(Protocol):
    """What a model's twin module declares. Directions are local (z = normal), arrays of shape (..., 3), both
    pointing away from the surface; ``albedo`` is RGB, ``params`` the model's reals of the material record."""

    NAME: str
    PARAMS: dict[str, Any]    # name -> brdfs._params.Spec, in the order of the record
    DEPS: tuple[str, ...]
    PLAN: Any

    def check(self, material, path: str) -> None: ...
    def pack(self, material) -> list[float]: ...
    def eval(self, albedo, params, wi, wo): ...      # f(ω_i, ω_o), (..., 3)
    def pdf(self, params, wi, wo): ...               # solid-angle density of sampling ω_i given ω_o, (...)
    def albedo(self, rho, params, mu): ...           # a(μ) = ∫ f |cos θ_i| dω_i for cos θ_o = μ, per channel


REQUIRED = ("NAME", "PARAMS", "DEPS", "PLAN", "check", "pack", "eval", "pdf", "albedo")


@dataclass(frozen=True)
class Model:
    name: str
    type_id: int
    params: tuple[str, ...]
    specs: dict[str, Any]     # the twin's PARAMS: each parameter's default, range, choices, meaning
    cl_file: Path
    deps: tuple[Path, ...]
    check: Callable[[Any, str], None]
    pack: Callable[[Any], list[float]]
    twin: ModuleType
    plan: Any

    @property
    def flag(self) -> str:
        """The -D flag that records that the model is compiled in."""
        return "BSDF_" + self.name.upper()

    @property
    def id_macro(self) -> str:
        return "BSDF_ID_" + self.name.upper()

    def files(self) -> list[Path]:
        """The model's .cl files, shared ones first."""
        return [*self.deps, self.cl_file]

    def check_params(self, material, path: str) -> None:
        self.check(material, path)

    def param_in(self, name: str, value: float, unit: str) -> float:
        """A scene's value of the parameter ``name`` (in its declared unit, ``specs[name].unit``) expressed in
        ``unit``: what an adapter sends a renderer that wants that unit. A ValueError for a unit of another
        dimension (reference_renderer.fields.convert)."""
        return fields.convert(value, getattr(self.specs[name], "unit", "1"), unit)


_MODELS: dict[str, Model] = {}
_LOADED = False


def _model(mod: ModuleType, type_id: int) -> Model:
    missing = [a for a in REQUIRED if not hasattr(mod, a)]
    if missing:
        raise TypeError(f"BSDF module {mod.__name__} lacks {', '.join(missing)} (see reference_renderer/bsdfs.py)")
    if not hasattr(mod.PARAMS, "items") and len(mod.PARAMS):
        raise TypeError(f"BSDF module {mod.__name__}: PARAMS is a mapping name -> brdfs._params.Spec(default, lo, "
                        "hi, doc), not a list of names")
    here = Path(mod.__file__).resolve().parent
    cl = here / f"{mod.NAME}.cl"
    if not cl.is_file():
        raise TypeError(f"BSDF module {mod.__name__}: {cl.name} is not beside it in {here}")
    return Model(mod.NAME, type_id, tuple(mod.PARAMS), dict(mod.PARAMS or {}), cl, tuple(here / d for d in mod.DEPS), mod.check,
                 mod.pack, mod, mod.PLAN)


def _add(mod: ModuleType) -> Model:
    if mod.NAME in _MODELS:
        raise ValueError(f"BSDF {mod.NAME!r} is registered twice")
    m = _model(mod, len(_MODELS))
    _MODELS[m.name] = m
    return m


def _load() -> None:
    """The models of every installed distribution's ``fredholm.bsdfs`` entry points, by entry-point name."""
    global _LOADED
    if _LOADED:
        return
    _LOADED = True
    eps = sorted(metadata.entry_points(group=ENTRY_POINTS), key=lambda e: e.name)
    if not eps:
        _LOADED = False
        raise InputError(ENTRY_POINTS, "no BSDF model is installed: the package metadata has no entry point in "
                         "this group (an install made before it existed, or the tree on sys.path uninstalled)",
                         "reinstall fredholm: pip install -e . (make reinstalls when pyproject.toml changes)")
    for ep in eps:
        for mod in ep.load():
            _add(mod)


def register(mod: ModuleType) -> Model:
    """Add the model that the twin module ``mod`` declares (after the installed ones); returns its record."""
    _load()
    return _add(mod)


def unregister(name: str) -> None:
    """Remove the last registered model (a test's throwaway model); the ids of the others stay as they are."""
    if not _MODELS or next(reversed(_MODELS)) != name:
        raise ValueError(f"{name!r} is not the last registered BSDF")
    del _MODELS[name]


@contextmanager
def twin_replaced(name: str, transform: Callable[[str], str]):
    """For the duration, the model ``name`` declared by a fresh module built from its twin's source as
    ``transform`` returns it (a planted bug in the twin: reference_renderer/mutants.py), with the same type id
    and .cl files; the model as registered afterwards. Whatever reads the registry (pack, the cases' expected
    values, the oracle check) sees the changed twin."""
    _load()
    old = get(name)
    src = Path(old.twin.__file__).read_text(encoding="utf-8")
    mod = ModuleType(old.twin.__name__)
    mod.__file__, mod.__package__ = old.twin.__file__, old.twin.__package__
    exec(compile(transform(src), old.twin.__file__, "exec"), mod.__dict__)   # noqa: S102 (our own source)
    _MODELS[name] = _model(mod, old.type_id)
    try:
        yield _MODELS[name]
    finally:
        _MODELS[name] = old


def names() -> tuple[str, ...]:
    """The registered models, in type-id order."""
    _load()
    return tuple(_MODELS)


def models() -> tuple[Model, ...]:
    _load()
    return tuple(_MODELS.values())


def get(name: str, field: str = "type") -> Model:
    """The model ``name``; an InputError naming ``field`` when there is none."""
    _load()
    if name not in _MODELS:
        raise InputError(field, f"unknown BSDF {name!r}", "use one of " + ", ".join(_MODELS))
    return _MODELS[name]


def cl_files(names_: list[str] | tuple[str, ...]) -> list[Path]:
    """The .cl files that the models ``names_`` need, each once: the shared files first (those that are no
    model's own), then the models' own in the order they are needed (a model's deps before it)."""
    out: list[Path] = []
    for n in names_:
        for f in get(n).files():
            if f not in out:
                out.append(f)
    own = {m.cl_file for m in models()}
    return [f for f in out if f not in own] + [f for f in out if f in own]


def dispatch_prelude(compiled: list[str] | tuple[str, ...]) -> str:
    """The generated piece before bsdf_dispatch.cl: ``BSDF_ID_<NAME>`` of every registered model and
    ``BSDF_MODELS(X)``, the X-macro list ``X(name, id)`` of the models ``compiled``, one switch case each."""
    lines = [f"#define {m.id_macro} {m.type_id}" for m in models()]
    lines.append("#define BSDF_MODELS(X) " + " ".join(f"X({get(n).name}, {get(n).id_macro})" for n in compiled))
    return "\n".join(lines) + "\n"
