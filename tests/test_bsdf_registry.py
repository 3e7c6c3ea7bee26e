"""The BSDF registry's own refusals (reference_renderer/bsdfs.py). Adding a model through it — two files and one
registration, then rendering, scenes, the furnace case, the gate and the BRDF suite — is tests/test_adding.py."""

import types

import pytest

from reference_renderer import bsdfs
from reference_renderer.errors import InputError


def test_an_install_without_the_entry_point_says_how_to_fix_it(monkeypatch):
    """An environment whose metadata predates the fredholm.bsdfs entry point (or a tree used from sys.path
    without installing it) knows no model: one line names the group and the fix, instead of every scene
    failing on "unknown value 'lambert'"."""
    monkeypatch.setattr(bsdfs, "_LOADED", False)
    monkeypatch.setattr(bsdfs, "_MODELS", {})
    monkeypatch.setattr(bsdfs.metadata, "entry_points", lambda group: [])
    with pytest.raises(InputError, match="no BSDF model is installed.*reinstall fredholm"):
        bsdfs.names()


def test_a_twin_that_lists_parameter_names_without_their_specs_is_refused():
    """PARAMS declares each parameter's default and range (brdfs/_params.Spec): a bare list of names would leave
    the furnace case and the checks without them."""
    lambert = bsdfs.get("lambert").twin
    mod = types.ModuleType("named_only")
    for a in bsdfs.REQUIRED:
        setattr(mod, a, getattr(lambert, a))
    mod.__file__, mod.NAME, mod.PARAMS = lambert.__file__, "named_only", ("alpha",)
    with pytest.raises(TypeError, match="PARAMS is a mapping name -> brdfs._params.Spec"):
        bsdfs.register(mod)
    assert "named_only" not in bsdfs.names()
