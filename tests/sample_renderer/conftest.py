"""A renderer's own test suite, in miniature: how a project hands its renderer to fredholm's pytest plugin.

`pytest --fredholm-renderer biased --fredholm-cases convex_furnace` runs fredholm's convex-furnace checks on
the adapter this hook returns; `--fredholm-renderer my_renderer:ScaledReference` names a class directly.
"""

import my_renderer


def pytest_fredholm_adapter(config, spec):
    if spec == "biased":
        # the planted bug: 1 % too much light, only where the renderer samples the BSDF alone (NEE off)
        return my_renderer.ScaledReference(scale=1.01, only_bsdf_sampling=True)
    return None
