r"""A command-line renderer described once: the `Description` of a `cmd:NAME` renderer and its TOML form.

A renderer file is a TOML document of tables, one per renderer, keyed by its NAME (``--renderers FILE``, the
``renderers`` key of a ``--plan`` file: a file name or the tables inline, or ``cmd:FILE.toml`` itself):

    [standin]
    command = "{python} {here}/standin.py {scene} --out {out} --spp {spp} --seed {seed}"
    format = "fredholm"            # the scene it reads: fredholm (JSON + OBJ), pbrt (pbrt-v4), mitsuba (Mitsuba 3 XML)
    timeout = 600                  # seconds one run may take; past it the process group is killed, the row failed
    threads = 4                    # the value of {threads} (default: this machine's cores)
    replicas = 16                  # independent runs per render when the image has no variance channels (>= 2)
    env = { OMP_NUM_THREADS = "4" }    # added to the command's environment
    variant = "scalar_rgb"         # format mitsuba only: the Mitsuba variant whose model definitions are judged

    [standin.image]
    file = "image.exr"             # where the image is, relative to the scratch directory ({out} is its path)
    mean = ["R", "G", "B"]         # the EXR channels of the pixel means (or ["Y"]: a grey image)
    variance = ["var.R", "var.G", "var.B"]   # optional: the per-sample variance s² of each pixel
    count = ["n.R", "n.G", "n.B"]            # optional: the samples of each pixel

The command is a string (split as a POSIX shell would, `shlex.split`, with no shell run) or a list of arguments;
its placeholders are

| placeholder | its value |
|---|---|
| `{scene}` | the scene file fredholm exported, in `format` (a path in the scratch directory) |
| `{out}` | the image file the renderer writes (`image.file` in the scratch directory) |
| `{spp}` | samples per pixel |
| `{seed}` | the run's seed, an integer in [0, 2^31) |
| `{threads}` | `threads` |
| `{workdir}` | the scratch directory the command runs in (its working directory) |
| `{here}` | the directory of the TOML file that describes the renderer |
| `{python}` | the Python interpreter running fredholm |

Whether the renderer takes a seed and a sample count is read from the template and the format, not declared:
it does where the command has ``{seed}`` (``{spp}``) or the format writes it into the scene file (pbrt-v4's
sampler, Mitsuba's). A renderer must take the count; one without a seed must write variance channels (its
replicas would all be the same render). Count per pixel: the ``count`` channels, else the header attribute
``spp`` (or pbrt-v4's ``samplesPerPixel``), else the count asked.

Each bad field is one InputError naming it (``--renderers FILE: standin.timeout``) and the fix: exit 2.
`load(path)` reads a file, `parse(tables, where, here)` a document already read; `describe(...)` adds them to
the renderers this process knows (`known`), which `cmd:NAME` looks up (fredholm/adapters/cmd.py).
"""

from __future__ import annotations

import math
import os
import shlex
import string
from dataclasses import dataclass, field
from pathlib import Path

from reference_renderer.errors import InputError

from .cmd_formats import FORMATS
PLACEHOLDERS = ("scene", "out", "spp", "seed", "threads", "workdir", "here", "python")
KEYS = ("command", "format", "timeout", "threads", "replicas", "env", "variant", "image")
IMAGE_KEYS = ("file", "mean", "variance", "count")
DEFAULT_TIMEOUT = 3600.0
DEFAULT_REPLICAS = 16
DEFAULT_IMAGE = "image.exr"
MITSUBA_VARIANTS = ("scalar_rgb", "scalar_spectral", "llvm_ad_rgb")
FILE_FIX = "write a TOML table per renderer: [NAME] with command = \"...\" and format = \"fredholm\" (docs/cmd.md)"


@dataclass(frozen=True)
class Image:
    """The image a renderer writes: its file (relative to the scratch directory) and EXR channels."""

    file: str = DEFAULT_IMAGE
    mean: tuple[str, ...] = ("R", "G", "B")
    variance: tuple[str, ...] | None = None
    count: tuple[str, ...] | None = None


@dataclass(frozen=True)
class Description:
    """One command-line renderer (the module's docstring): `command` the argument template (list of strings),
    `here` the directory of its TOML file, `source` where it was described (for messages)."""

    name: str
    command: tuple[str, ...]
    format: str = "fredholm"
    timeout: float = DEFAULT_TIMEOUT
    threads: int = field(default_factory=lambda: os.cpu_count() or 1)
    replicas: int = DEFAULT_REPLICAS
    env: tuple[tuple[str, str], ...] = ()
    variant: str | None = None
    image: Image = Image()
    here: str = "."
    source: str = ""

    def uses(self, key: str) -> bool:
        """Does the command name the placeholder `key`?"""
        return any(key in _names(a) for a in self.command)

    @property
    def takes_seed(self) -> bool:
        return self.uses("seed") or "seed" in FORMATS[self.format].carries

    @property
    def takes_spp(self) -> bool:
        return self.uses("spp") or "spp" in FORMATS[self.format].carries

    @property
    def has_variance(self) -> bool:
        return self.image.variance is not None

    def argv(self, values: dict) -> list[str]:
        """The command with its placeholders filled from `values` (every name of PLACEHOLDERS)."""
        return [a.format(**values) for a in self.command]


def _names(template: str) -> set[str]:
    return {f for _, f, _, _ in string.Formatter().parse(template) if f is not None}


def _bad(where: str, key: str, problem: str, fix: str):
    return InputError(f"{where}.{key}", problem, fix)


def _channels(v, where: str, key: str) -> tuple[str, ...]:
    if isinstance(v, str):
        v = [v]
    if not (isinstance(v, list) and v and all(isinstance(x, str) and x for x in v)) or len(v) not in (1, 3):
        raise _bad(where, key, f"{v!r} is not a list of 1 or 3 channel names", f'write {key} = ["R", "G", "B"]')
    return tuple(v)


def parse_one(name: str, t, where: str, here: str) -> Description:
    """One renderer's table (the module's docstring); `where` names it in messages, `here` is {here}."""
    w = f"{where}: {name}"
    if not isinstance(t, dict):
        raise InputError(w, "not a table", FILE_FIX)
    if not name or any(not (c.isalnum() or c in "._-") for c in name):
        raise InputError(w, f"{name!r} is not a renderer name", "use letters, digits, '.', '_', '-'")
    bad = sorted(set(t) - set(KEYS))
    if bad:
        raise _bad(w, bad[0], "unknown key", "use " + ", ".join(KEYS))
    cmd = t.get("command")
    if isinstance(cmd, str):
        try:
            cmd = shlex.split(cmd)
        except ValueError as exc:
            raise _bad(w, "command", f"cannot be split into arguments ({exc})", "close the quotes") from None
    if not (isinstance(cmd, list) and cmd and all(isinstance(a, str) for a in cmd)):
        raise _bad(w, "command", "missing, or not a string or list of strings",
                   'write command = "myrenderer {scene} --spp {spp} --seed {seed} -o {out}"')
    for a in cmd:
        try:
            names = _names(a)
        except ValueError as exc:
            raise _bad(w, "command", f"{a!r}: {exc}", "write placeholders as {scene}; a literal brace as {{") from None
        unknown = sorted(n for n in names if n not in PLACEHOLDERS)
        if unknown:
            raise _bad(w, "command", f"unknown placeholder {{{unknown[0]}}}",
                       "use " + ", ".join("{" + p + "}" for p in PLACEHOLDERS))
    fmt = t.get("format", "fredholm")
    if fmt not in FORMATS:
        raise _bad(w, "format", f"{fmt!r} is not a scene format", "use " + ", ".join(FORMATS))
    timeout = t.get("timeout", DEFAULT_TIMEOUT)
    if isinstance(timeout, bool) or not isinstance(timeout, (int, float)) or not (timeout > 0) or \
            not math.isfinite(timeout):
        raise _bad(w, "timeout", f"{timeout!r} is not a positive number of seconds", "write timeout = 600")
    threads = t.get("threads", os.cpu_count() or 1)
    if isinstance(threads, bool) or not isinstance(threads, int) or threads < 1:
        raise _bad(w, "threads", f"{threads!r} is not a positive integer", "write threads = 4")
    replicas = t.get("replicas", DEFAULT_REPLICAS)
    if isinstance(replicas, bool) or not isinstance(replicas, int) or replicas < 2:
        raise _bad(w, "replicas", f"{replicas!r} is not an integer >= 2", "write replicas = 16")
    env = t.get("env", {})
    if not isinstance(env, dict) or not all(isinstance(v, (str, int, float)) and not isinstance(v, bool)
                                            for v in env.values()):
        raise _bad(w, "env", "not a table of strings", 'write env = { OMP_NUM_THREADS = "4" }')
    variant = t.get("variant")
    if variant is not None and (fmt != "mitsuba" or variant not in MITSUBA_VARIANTS):
        raise _bad(w, "variant", f"{variant!r} is not a Mitsuba variant of format mitsuba",
                   "give format = \"mitsuba\" and one of " + ", ".join(MITSUBA_VARIANTS))
    im = t.get("image", {})
    if not isinstance(im, dict):
        raise _bad(w, "image", "not a table", f'write [{name}.image] with file = "image.exr"')
    bad = sorted(set(im) - set(IMAGE_KEYS))
    if bad:
        raise _bad(w, f"image.{bad[0]}", "unknown key", "use " + ", ".join(IMAGE_KEYS))
    file = im.get("file", DEFAULT_IMAGE)
    if not isinstance(file, str) or not file or Path(file).is_absolute() or ".." in Path(file).parts:
        raise _bad(w, "image.file", f"{file!r} is not a file name inside the scratch directory",
                   'write file = "image.exr" (the command finds its path as {out})')
    mean = _channels(im.get("mean", ["R", "G", "B"]), w, "image.mean")
    var = _channels(im["variance"], w, "image.variance") if "variance" in im else None
    count = _channels(im["count"], w, "image.count") if "count" in im else None
    for key, ch in (("image.variance", var), ("image.count", count)):
        if ch is not None and len(ch) != len(mean):
            raise _bad(w, key, f"{len(ch)} channels for {len(mean)} mean channels", "give one per mean channel")
    d = Description(name, tuple(cmd), fmt, float(timeout), int(threads), int(replicas),
                    tuple(sorted((str(k), str(v)) for k, v in env.items())),
                    variant or ("scalar_rgb" if fmt == "mitsuba" else None), Image(file, mean, var, count),
                    str(here), where)
    if not d.takes_spp:
        raise _bad(w, "command", "has no {spp}, and the format does not carry the sample count",
                   "add {spp} where the renderer takes its samples per pixel")
    if not d.takes_seed and not d.has_variance:
        raise _bad(w, "command", "has no {seed} and the image no variance channels: its replicas would be one render",
                   "add {seed} where the renderer takes its seed, or name the image's variance channels")
    return d


def parse(doc, where: str, here: str | os.PathLike = ".") -> dict[str, Description]:
    """The renderers of a TOML document (a table of tables by name)."""
    if not isinstance(doc, dict) or not doc:
        raise InputError(where, "no renderer tables", FILE_FIX)
    return {name: parse_one(name, t, where, str(Path(here).resolve())) for name, t in doc.items()}


def load(path: str | os.PathLike, where: str = "--renderers") -> dict[str, Description]:
    """The renderers of a TOML file; `where` names the option or key that gave it."""
    import tomllib

    p = Path(path)
    if not p.is_file():
        raise InputError(where, f"{path}: no such file", FILE_FIX)
    try:
        doc = tomllib.loads(p.read_text())
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as exc:
        raise InputError(where, f"{path}: not valid TOML ({exc})", "fix the TOML syntax") from None
    return parse(doc, f"{where} {path}", p.parent)


# the renderers this process has been told of (--renderers, a plan's renderers, the plugin's --fredholm-renderers)
_KNOWN: dict[str, Description] = {}


def describe(renderers: dict[str, Description]) -> None:
    """Add renderers to those `cmd:NAME` finds; a NAME described twice must be described alike."""
    for name, d in renderers.items():
        old = _KNOWN.get(name)
        if old is not None and (old.command, old.format, old.image, old.env) != (d.command, d.format, d.image, d.env):
            raise InputError(f"{d.source}: {name}", f"renderer {name!r} is described differently in {old.source}",
                             "describe each renderer once, or give it another name")
        _KNOWN[name] = d


def known() -> dict[str, Description]:
    return dict(_KNOWN)


def find(arg: str | None) -> Description:
    """The description of `cmd:ARG`: ARG a NAME described already, or a FILE.toml (its one renderer, or
    FILE.toml#NAME)."""
    fix = "write cmd:NAME with --renderers FILE.toml (or a plan's renderers), or cmd:FILE.toml"
    if not arg:
        raise InputError("--renderer", "cmd needs a renderer name or a TOML file", fix)
    path, _, name = arg.partition("#")
    if path.endswith(".toml"):
        found = load(path, f"cmd:{path}")
        if name:
            if name not in found:
                raise InputError(f"cmd:{arg}", f"{path} describes no renderer {name!r}",
                                 "use one of " + ", ".join(found))
            return found[name]
        if len(found) != 1:
            raise InputError(f"cmd:{arg}", f"{path} describes {len(found)} renderers",
                             "name one: " + ", ".join(f"cmd:{path}#{n}" for n in found))
        return next(iter(found.values()))
    if arg not in _KNOWN:
        raise InputError("--renderer", f"cmd:{arg}: no renderer {arg!r} is described" +
                         (f" (described: {', '.join(_KNOWN)})" if _KNOWN else ""), fix)
    return _KNOWN[arg]
