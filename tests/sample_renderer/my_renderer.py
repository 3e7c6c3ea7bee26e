"""A user-defined fredholm adapter: the reference tracer behind an optional planted bias.

An adapter implements `render_request(request)`. A real renderer's adapter renders the case's scene
(analytic_cases.get(request.case).scene(**request.params)) with its own code at the request's sample count
(`request.spp`) and seed, and returns its per-pixel sample count, mean and M2 as
reference_renderer.moments.Moments in a fredholm.adapters.Rendered.
"""

from dataclasses import replace

from fredholm.adapters import Adapter, ReferenceAdapter


class ScaledReference(Adapter):
    name = "scaled-reference"

    def __init__(self, scale=1.0, only_bsdf_sampling=False):
        self.scale, self.only_bsdf_sampling = scale, only_bsdf_sampling
        self.inner = ReferenceAdapter()

    def render_request(self, request):
        r = self.inner.render_request(request)
        if self.only_bsdf_sampling and request.params.get("nee", True):
            return r
        m = r.moments
        # every sample times s: the mean scales by s and M2 = Σ(x − mean)² by s²
        r.moments = replace(m, mean=m.mean * self.scale, m2=m.m2 * self.scale ** 2)
        return r


class MiscalibratedReference(Adapter):
    """The reference tracer's images with a planted error in the per-pixel variance it reports (the means are
    untouched): ``variance_scale`` k writes k s² (k = 2: twice too large, ½: twice too small), ``m2_over_n``
    writes M2/n where the unbiased s² = M2/(n − 1) belongs, (n − 1)/n too small."""

    name = "miscalibrated-reference"

    def __init__(self, variance_scale=1.0, m2_over_n=False):
        self.variance_scale, self.m2_over_n = variance_scale, m2_over_n
        self.inner = ReferenceAdapter()

    def render_request(self, request):
        r = self.inner.render_request(request)
        m = r.moments
        k = self.variance_scale
        if self.m2_over_n:
            # the variance the renderer reports, s'² = M2/n, is what Moments reads from m2' = s'² (n − 1)
            n = m.n.astype(float)
            k = k * (n - 1) / n
        r.moments = replace(m, m2=m.m2 * k)
        return r
