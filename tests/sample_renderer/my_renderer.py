"""A user-defined fredholm adapter: the reference tracer behind an optional planted bias.

A real renderer's adapter renders the case's scene (analytic_cases.get(case).scene(**params)) with its own
code and returns its per-pixel sample count, mean and M2 as reference_renderer.moments.Moments.
"""

from dataclasses import replace

from fredholm.adapters import Adapter, ReferenceAdapter


class ScaledReference(Adapter):
    name = "scaled-reference"

    def __init__(self, scale=1.0, only_bsdf_sampling=False):
        self.scale, self.only_bsdf_sampling = scale, only_bsdf_sampling
        self.inner = ReferenceAdapter()

    def render(self, case, params, spp, seed, precision="f32"):
        r = self.inner.render(case, params, spp, seed, precision)
        if self.only_bsdf_sampling and params.get("nee", True):
            return r
        m = r.moments
        # every sample times s: the mean scales by s and M2 = Σ(x − mean)² by s²
        r.moments = replace(m, mean=m.mean * self.scale, m2=m.m2 * self.scale ** 2)
        return r
