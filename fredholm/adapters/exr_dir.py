"""`exr:DIR` — a directory of EXR images rendered by any renderer, one per case.

File names: ``DIR/<label>.exr`` where ``<label>`` is the label of the plan row (`fredholm export` writes the
scene of each label as ``<label>.json`` / ``<label>.xml``), or else ``DIR/<case>.exr``.

Channels accepted (float32 or float16; half is read as float64 too):

- ``R G B`` — the per-pixel mean radiance (linear sRGB). A grey renderer may write a single ``Y`` channel instead.
- optional ``var.R var.G var.B`` (or ``var.Y``) — the unbiased per-sample variance s² of each pixel;
  it needs the sample count: ``n.R n.G n.B`` channels, or an ``spp`` header attribute (an integer, or a string
  holding one).
- optional header attribute ``render_seconds`` (float or string): the render time, for the efficiency figures.
- pbrt-v4's own attributes are read too (src/pbrt/util/image.cpp, Image::WriteEXR): ``samplesPerPixel`` (int)
  as ``spp`` and ``renderTimeSeconds`` (float) as ``render_seconds``. Its `rgb` film writes R G B (half floats
  unless the film says ``"bool savefp16" false``, as `fredholm export --format pbrt` does) and no variance.
- the tracer's own layout (reference_renderer/exr.py: the ``fredholm.*`` hi + lo channels and the ``fredholm``
  header attribute) is read exactly through reference_renderer.exr.read.

Where DIR holds the ``manifest.json`` of `fredholm export` and its entry for the row's label gives
``rgb_to_xyz`` (a 3×3 matrix: a pbrt-v4 film's sRGB of a spectral case, whose expected image is CIE XYZ), the
means are turned into XYZ = M·RGB before they are judged; a per-channel variance cannot follow a matrix (it
needs the covariances), so such a row is judged without one. A row without an image whose manifest entry says
it does not translate (``--format pbrt``: ``"pbrt": null`` and its ``reason``) is not translatable with that
reason; a row the manifest does not name is reported as missing from it.

A probe row of ``fredholm export --format pbrt`` (its manifest entry lists ``probe_images``, one per probe
camera) is read as the mean of each image over its pixels, one value per probe, and judged against the
entry's ``expected`` values (the footprints' coverage mix the export computed: fredholm/adapters/pbrt.py).

With ``--detect`` an image is judged as it is (its count cannot be raised here): the comparison says the count
the row would need for the target, from the image's own detectable bias (fredholm/runner.py), and flags the row
as short of it.

Without a variance the moments carry m2 = NaN (``Rendered.has_variance`` is False) and the comparison falls back
on the between-pixel spread of the residuals (valid for the whole-image test; the per-pixel tests are skipped).
NaN and Inf pixel means are counted as NaN and Inf samples (one per pixel and channel, the rest finite:
Moments.from_pixel_means), never replaced.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from reference_renderer.errors import InputError
from reference_renderer.moments import Moments

from .base import Adapter, NotTranslatable, Rendered, Request

FIX = ("write one EXR per case named <label>.exr or <case>.exr with channels R G B "
       "(optional var.R var.G var.B and n.* or an spp header attribute)")


def _attr(header: dict, *keys: str):
    """The first of the header attributes `keys` that is present (fredholm's name first, then pbrt-v4's)."""
    for key in keys:
        v = header.get(key)
        if v is not None:
            return v.decode() if isinstance(v, bytes) else v
    return None


def read_image(path: Path) -> tuple[Moments, dict]:
    """Moments of one EXR in any of the layouts above; meta holds spp and render_seconds when known."""
    import OpenEXR

    from reference_renderer import exr

    try:
        f = OpenEXR.File(str(path), separate_channels=True)
    except Exception as exc:
        raise InputError(str(path), f"not a readable EXR ({exc})", FIX)
    ch, h = f.channels(), f.header()
    if "fredholm.mean_lo.R" in ch:
        m, meta = exr.read(path)
        return m, {"spp": int(np.max(m.n + m.nan + m.inf)), "render_seconds": meta.get("render_seconds"),
                   "layout": "fredholm", "meta": meta}
    px = lambda k: np.asarray(ch[k].pixels, np.float64)  # noqa: E731
    if all(c in ch for c in "RGB"):
        names = ["R", "G", "B"]
    elif "Y" in ch:
        names = ["Y", "Y", "Y"]
    else:
        raise InputError(str(path), "no R G B (or Y) channels", FIX)
    mean = np.stack([px(c) for c in names], -1)
    spp = _attr(h, "spp", "samplesPerPixel")
    try:
        spp = int(spp) if spp is not None else None
    except (TypeError, ValueError):
        raise InputError(f"{path}: spp", f"header attribute spp = {spp!r} is not an integer", "write spp as an integer")
    if all(f"n.{c}" in ch for c in names):
        n = np.stack([px(f"n.{c}") for c in names], -1).astype(np.uint64)
    elif spp is not None:
        if spp < 1:
            raise InputError(f"{path}: spp", f"{spp} is not positive", "write the samples per pixel, >= 1")
        n = np.full(mean.shape, spp, np.uint64)
    else:
        n = None
    var = None
    if all(f"var.{c}" in ch for c in names):
        if n is None:
            raise InputError(str(path), "var.* channels but no sample count",
                             "add n.R n.G n.B channels or an spp header attribute")
        var = np.stack([px(f"var.{c}") for c in names], -1)
    elif n is None:
        n = np.ones(mean.shape, np.uint64)
    rs = _attr(h, "render_seconds", "renderTimeSeconds")
    try:
        rs = float(rs) if rs is not None else None
    except (TypeError, ValueError):
        rs = None
    return Moments.from_pixel_means(mean, n, var), {"spp": spp, "render_seconds": rs, "layout": "generic"}


class ExrDirAdapter(Adapter):
    """Reads DIR/<label>.exr (or DIR/<case>.exr); spp and seed are those of the files, not the request
    (fixed_output: compare asks once per row and takes the count from the moments)."""

    fixed_output = True

    def __init__(self, directory: str | None):
        if not directory:
            raise InputError("--renderer", "exr needs a directory", "write exr:DIR")
        self.dir = Path(directory)
        self.name = f"exr:{directory}"

    def available(self) -> tuple[bool, str]:
        if not self.dir.is_dir():
            return False, f"{self.dir} is not a directory"
        return True, ""

    def path_for(self, case: str, label: str | None = None) -> Path | None:
        for stem in ([label] if label else []) + [case]:
            p = self.dir / f"{stem}.exr"
            if p.is_file():
                return p
        return None

    def manifest(self) -> dict | None:
        """DIR/manifest.json (label -> entry), None where DIR has none."""
        f = self.dir / "manifest.json"
        if not f.is_file():
            return None
        try:
            man = json.loads(f.read_text())
        except (ValueError, UnicodeDecodeError):
            man = None
        if not isinstance(man, dict) or not all(isinstance(e, dict) for e in man.values()):
            raise InputError(str(f), "not a manifest of `fredholm export` (JSON object by label)",
                             "remove it or write it again with fredholm export")
        return man

    def manifest_matrix(self, label: str) -> np.ndarray | None:
        """The ``rgb_to_xyz`` matrix that DIR/manifest.json gives `label`, if any."""
        f = self.dir / "manifest.json"
        entry = (self.manifest() or {}).get(label) or {}
        if "rgb_to_xyz" not in entry:
            return None
        M = np.asarray(entry["rgb_to_xyz"], np.float64)
        if M.shape != (3, 3) or not np.isfinite(M).all():
            raise InputError(f"{f}: {label}.rgb_to_xyz", "is not a finite 3x3 matrix", "export the scenes again")
        return M

    def render_request(self, req: Request) -> Rendered:
        import analytic_cases

        case, label = req.case, req.label or None
        if not self.dir.is_dir():
            raise InputError("--renderer", f"exr:{self.dir}: not a directory", "give exr:DIR with one EXR per case")
        entry = (self.manifest() or {}).get(label or case) or {}
        if entry.get("probe_images"):
            return self._probes(req, entry)
        p = self.path_for(case, label)
        if p is None:
            self._missing(case, label)
        m, meta = read_image(p)
        to_xyz = self.manifest_matrix(label or case)
        if to_xyz is not None:
            m = _transformed(m, to_xyz)
            meta["layout"] += " (rgb_to_xyz of manifest.json)"
        exp = analytic_cases.get(case).expected(**req.params)
        if m.mean.shape != exp.shape:
            raise InputError(str(p), f"image is {m.mean.shape[1]}x{m.mean.shape[0]}, the case expects "
                             f"{exp.shape[1]}x{exp.shape[0]}", "render the exported scene at its resolution")
        return Rendered(m, float(meta.get("render_seconds") or float("nan")), 0.0,
                        {"renderer": "exr", "file": str(p), "layout": meta["layout"], "spp": meta.get("spp"),
                         "precision": "unknown"})


    def _entry(self, case: str, params: dict) -> dict | None:
        """The manifest's entry of the row with this case and parameters (as the case resolves them)."""
        import analytic_cases

        want = json.loads(json.dumps(analytic_cases.get(case).params(**params), default=list))
        for e in (self.manifest() or {}).values():
            if e.get("case") == case and e.get("parameters") == want:
                return e
        return None

    def expected(self, case: str, params: dict) -> np.ndarray | None:
        """A probe row's expected values as its export computed them for the footprints sent (the manifest's
        ``expected``); None (the case's closed form) for every other row."""
        e = self._entry(case, params)
        return None if not e or "expected" not in e else np.asarray(e["expected"], np.float64)

    def model_definition(self, case: str, params: dict) -> str | None:
        e = self._entry(case, params)
        return None if not e or "expected" not in e else e.get("model_definition")

    def _probes(self, req: Request, entry: dict) -> Rendered:
        """A probe row exported as one image per probe camera (``probe_images``): each probe's value is its
        image's mean over its pixels (one finished image each: no variance, judged on the spread between
        probes)."""
        values, seconds, counts = [], 0.0, []
        for name in entry["probe_images"]:
            p = self.dir / name
            if not p.is_file():
                raise InputError(f"exr:{self.dir}", f"no {name} (one of the {len(entry['probe_images'])} probe "
                                 f"cameras of {req.label or req.case})", "render every <label>_probe_NNN.pbrt")
            m, meta = read_image(p)
            values.append(m.mean.mean(axis=(0, 1)))
            seconds += meta.get("render_seconds") or 0.0
            counts.append(meta.get("spp") or 1)
        mean = np.asarray(values, np.float64)[None]
        n = np.asarray(counts, np.uint64)[None, :, None].repeat(3, -1)
        return Rendered(Moments.from_pixel_means(mean, n), seconds or float("nan"), 0.0,
                        {"renderer": "exr", "file": str(self.dir / entry["probe_images"][0]),
                         "layout": f"{len(values)} probe camera images", "spp": min(counts), "precision": "unknown"})

    def _missing(self, case: str, label: str | None) -> None:
        """No image for the row: the manifest's reason where it says the row does not translate (raised as
        NotTranslatable, so that the row reads "not translatable: …"), else InputError naming what is missing."""
        man = self.manifest()
        names = " or ".join(dict.fromkeys(f"{s}.exr" for s in ([label] if label else []) + [case]))
        entry = (man or {}).get(label or case)
        if entry is not None and entry.get("format") == "pbrt" and not entry.get("pbrt") and entry.get("reason"):
            raise NotTranslatable(f"{entry['reason']} (manifest.json of exr:{self.dir})")
        if man is not None and entry is None:
            raise InputError(f"exr:{self.dir}", f"no {names}, and its manifest.json has no row {label or case}",
                             f"export the row into {self.dir} with fredholm export, render it, then compare again")
        raise InputError(f"exr:{self.dir}", f"no {names}", FIX)


def _transformed(m: Moments, M: np.ndarray) -> Moments:
    """The means turned by M (per pixel, mean' = M·mean); NaN and Inf recounted on the result (a non-finite
    channel spreads to all three), the variance dropped (a matrix mixes channels whose covariance is unknown)."""
    return Moments.from_pixel_means(m.mean @ M.T, m.n + m.nan + m.inf)


def write_image(path: Path, mean: np.ndarray, var: np.ndarray | None = None, spp: int | None = None,
                render_seconds: float | None = None) -> None:
    """Write an EXR in the generic layout above (used by tests and by users who script other renderers)."""
    import OpenEXR

    from reference_renderer.files import write_with

    chans = {c: np.ascontiguousarray(mean[..., i].astype(np.float32)) for i, c in enumerate("RGB")}
    if var is not None:
        chans.update({f"var.{c}": np.ascontiguousarray(var[..., i].astype(np.float32)) for i, c in enumerate("RGB")})
    header = {"compression": OpenEXR.ZIP_COMPRESSION, "type": OpenEXR.scanlineimage}
    if spp is not None:
        header["spp"] = str(int(spp))
    if render_seconds is not None:
        header["render_seconds"] = repr(float(render_seconds))
    write_with(path, lambda tmp: OpenEXR.File(header, chans).write(tmp))

