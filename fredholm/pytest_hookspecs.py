"""Hooks of fredholm's pytest plugin (fredholm/pytest_plugin.py) that a renderer's conftest.py may implement."""

import pytest


@pytest.hookspec(firstresult=True)
def pytest_fredholm_adapter(config, spec):
    """Return a `fredholm.adapters.Adapter` for the renderer spec given to --fredholm-renderer, or None to leave
    the spec to fredholm (`reference`, `reference:f64`, the registry's `exr:DIR` …, or `module:Class`)."""


@pytest.hookspec(firstresult=True)
def pytest_fredholm_bsdf_sources(config):
    """Return {file name: OpenCL source} to run the BRDF property suite on your own version of a model: each
    source replaces fredholm's file of that name (brdfs/lambert.cl, brdfs/conductor.cl, brdfs/microfacet.cl …)
    in the probe program, so it must keep that file's OpenCL interface. None: fredholm's own models."""
