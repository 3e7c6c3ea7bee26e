r"""`pbrt[:PATH]` — pbrt-v4 through the `cmd:` adapter (fredholm/adapters/cmd.py), with the user's own binary.

pbrt-v4 has no Python package: its users build a binary (docs/pbrt.md). This adapter is a `cmd:` renderer
described here once, so that `fredholm compare --renderer reference,pbrt` needs no renderer file:

| what | pbrt-v4 |
|---|---|
| the binary | `pbrt:PATH`, else the environment variable FREDHOLM_PBRT, else `pbrt` on PATH (`binary`) |
| the scene | `scene.pbrt`, the cmd: format `pbrt` (fredholm/adapters/pbrt.py: the mapping of camera, film, depth, materials and lights; what it refuses is not translatable with its reason) |
| the command | `pbrt --spp N --seed S --nthreads T --quiet scene.pbrt` in the run's scratch directory (`COMMAND`); the file carries the same count and seed (its sampler's `pixelsamples` and `seed`, which pbrt-v4 takes over the command line's seed) |
| the image | `image.exr`, float R G B (the film's `savefp16` false), no variance |
| read back | the EXR header's `samplesPerPixel` must be the count asked (else the render failed), and `renderTimeSeconds`; the settings written (`pbrt.settings`: maxdepth, film, sampler, filter) are recorded in the render's info |
| variance | none in the image: each request is R = `REPLICAS` independent runs of ⌈n/R⌉ samples with distinct seeds, whose spread gives the variance (fredholm/replicas.py) |

Threads: `--nthreads` is this machine's cores; the render seconds are the command's wall time (pbrt's start-up
included). The model judged is pbrt.model_definition's: the case's closed form (a spectral case's sRGB turned
back into CIE XYZ by pbrt's matrix).
"""

from __future__ import annotations

import os
import shutil

from .cmd import CmdAdapter, CommandFailed
from .cmd_renderers import Description, Image

ENV = "FREDHOLM_PBRT"
REPLICAS = 16
TIMEOUT = 3600.0
IMAGE = "image.exr"
COMMAND = ("--spp", "{spp}", "--seed", "{seed}", "--nthreads", "{threads}", "--quiet", "{scene}")
HOW = f"give --renderer pbrt:PATH, set {ENV}=PATH, or put pbrt on PATH (building it: docs/pbrt.md)"


def binary(arg: str | None) -> tuple[str, str]:
    """(the pbrt binary, where it was found): `arg` (pbrt:PATH), else $FREDHOLM_PBRT, else `pbrt` on PATH
    (its full path where found, else the bare name, which `available` reports as missing)."""
    if arg:
        return os.path.expanduser(arg), "pbrt:PATH"
    env = os.environ.get(ENV)
    if env:
        return os.path.expanduser(env), ENV
    return shutil.which("pbrt") or "pbrt", "PATH"


class PbrtAdapter(CmdAdapter):
    """pbrt-v4 as a cmd: renderer (the module's docstring)."""

    def __init__(self, arg: str | None = None):
        prog, self.found_by = binary(arg)
        super().__init__(Description("pbrt", (prog, *COMMAND), "pbrt", TIMEOUT, os.cpu_count() or 1, REPLICAS,
                                     (), None, Image(IMAGE, ("R", "G", "B")), ".", f"pbrt ({self.found_by})"))
        self.name = "pbrt"
        self.binary = prog

    def available(self) -> tuple[bool, str]:
        ok, _ = super().available()
        if ok:
            return True, ""
        return False, f"pbrt-v4 not found ({self.binary!r} from {self.found_by} is not an executable): {HOW}"

    def _rendered(self, job, r, scene, spp, build):
        from . import pbrt

        out = super()._rendered(job, r, scene, spp, build)
        got = out.info.get("spp_in_image")
        if got is None or int(got) != int(spp):
            raise CommandFailed(f"pbrt: the image's samplesPerPixel is {got!r}, {spp} were asked (the command's "
                                "--spp and the file's pixelsamples)")
        out.info.update(renderer="pbrt", binary_found_by=self.found_by,
                        settings={**pbrt.settings(scene, spp, job.values["seed"]),
                                  "read back: samplesPerPixel": int(got),
                                  "read back: renderTimeSeconds": out.info.get("renderer_seconds")})
        return out
