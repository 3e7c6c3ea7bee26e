"""A renderer's own test suite, in miniature: how a project hands its renderer to fredholm's pytest plugin.

`pytest --fredholm-renderer biased --fredholm-cases convex_furnace` runs fredholm's convex-furnace checks on
the adapter this hook returns; `--fredholm-renderer my_renderer:ScaledReference` names a class directly.
"""

import my_renderer

from fredholm.adapters import ReferenceAdapter


def pytest_fredholm_adapter(config, spec):
    if spec == "biased":
        # the planted bug: 1 % too much light, only where the renderer samples the BSDF alone (NEE off)
        return my_renderer.ScaledReference(scale=1.01, only_bsdf_sampling=True)
    # planted errors in the variances the renderer reports (its means are right)
    if spec == "variance_x2":
        return my_renderer.MiscalibratedReference(variance_scale=2.0)
    if spec == "variance_x0.5":
        return my_renderer.MiscalibratedReference(variance_scale=0.5)
    if spec == "m2_over_n":
        return my_renderer.MiscalibratedReference(m2_over_n=True)
    # unbiased but heavy-tailed: roulette survival capped at 0.95 (reference_renderer/mutants.py)
    if spec == "roulette_capped":
        return ReferenceAdapter(mutant="roulette_capped")
    return None


def pytest_configure(config):
    config.addinivalue_line("markers", "needs_tmp: a test that writes files")


def pytest_collection_modifyitems(config, items):
    # what real conftests and plugins do with every collected item, fredholm's included: read its fixtures,
    # markers, keywords, location and report info
    for item in items:
        if "tmp_path" in item.fixturenames:
            item.add_marker("needs_tmp")
        item.get_closest_marker("slow")
        assert isinstance(item.keywords, object) and item.location[2]
        item.reportinfo()
        item.user_properties.append(("seen_by_conftest", True))
