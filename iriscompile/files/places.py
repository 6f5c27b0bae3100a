"""Where files live.

- **package data**: the POV-Ray templates, the texture manifest (and committed scans) and the JSON
  Schema, found with `importlib.resources`. An installed package carries them in
  `iriscompile/data/` (put there by the build step in setup.py); a source checkout reads the
  top-level `templates/` and `textures/` directly, so an edit there is seen at once.
- **the cache**: `$IRISCOMPILE_CACHE`; else, run from a source checkout, the checkout's `build/`
  (where `make` puts it too, so `make` and a command typed by hand share one cache); else
  `$XDG_CACHE_HOME/iriscompile`, else `~/.cache/iriscompile`. Its folders: `textures/`
  (the generated library, each PNG with a stamp of what made it; `IRISCOMPILE_TEXTURES` overrides
  this one folder), `seeded/`, `masks/`, `composites/` and `decoded/` (maps as the 2D compositor
  reads them, float32 arrays; all named by a hash of what went into them, so a name never changes
  meaning). Several processes may fill it at once: every file appears by
  rename, whole and verified, and two writers of one name write the same bytes.
"""
from __future__ import annotations

import os
from pathlib import Path
from typing import Optional, Union

from iriscompile.diagnostics import UserError

PathLike = Union[str, os.PathLike]


CACHE_FOLDERS = ("textures", "seeded", "masks", "composites", "decoded")


# ---------------------------------------------------------------------------------------------
# Places


def checkout_root() -> Optional[Path]:
    """The source checkout this package runs from (an editable install or PYTHONPATH), or None for
    an installed package, which carries its data in iriscompile/data/."""
    from importlib import resources

    if resources.files("iriscompile").joinpath("data").is_dir():
        return None
    return Path(__file__).resolve().parents[2]      # templates/, textures/ and build/ at the top


def _data_root() -> Path:
    from importlib import resources

    root = checkout_root()
    return Path(str(resources.files("iriscompile").joinpath("data"))) if root is None else root


def templates_dir() -> Path:
    return _data_root() / "templates"


def template_files() -> list:
    """Every template a scene may include, sorted: what a bundle copies and a render depends on."""
    return sorted(templates_dir().glob("*.inc"))


def manifest_path() -> Path:
    return _data_root() / "textures" / "manifest.yaml"


def schema_path() -> Path:
    from importlib import resources

    return Path(str(resources.files("iriscompile.lang").joinpath("recipe.schema.json")))


def _absolute(variable: str) -> Path:
    """A folder named by an environment variable, made absolute here: the scenes name cache files
    by absolute paths (povray runs in a folder of its own, where a relative one means nothing)."""
    try:
        return Path(os.path.abspath(os.environ[variable]))
    except OSError as e:       # the working folder is gone, or deeper than the system can name
        raise UserError(f"{variable} is the relative path {os.environ[variable]!r}, and the working "
                        f"folder cannot be named ({e.strerror})", f"set {variable} to an absolute path") from None


def check_path_length(path: PathLike, what: str = "") -> None:
    """A path whose absolute form the system cannot name (a working folder deeper than PATH_MAX):
    one message saying so, not "no such file" or a cache file's "File name too long" later.
    povray, OpenImageIO and the scenes name files by absolute paths, so a shorter relative
    spelling does not help."""
    try:
        limit = os.pathconf("/", "PC_PATH_MAX")
    except (OSError, ValueError):
        limit = 4096
    try:
        full = os.path.abspath(os.fspath(path))
    except OSError as e:
        raise UserError(f"{what or os.fspath(path)}: the working folder cannot be named ({e.strerror})",
                        "work in a shallower folder") from None
    size = len(os.fsencode(full))
    if size >= limit:
        raise UserError(f"{what or os.fspath(path)}: its absolute path is {size} bytes, more than the system's "
                        f"limit of {limit - 1}", "work in a shallower folder, or move the files there")


def cache_root() -> Path:
    if os.environ.get("IRISCOMPILE_CACHE"):
        return _absolute("IRISCOMPILE_CACHE")
    checkout = checkout_root()
    if checkout is not None:
        # The Makefile exports IRISCOMPILE_CACHE=$(CURDIR)/build; the same place here means a
        # command typed by hand reuses what make generated, and writes the same scene bytes.
        return checkout / "build"
    if os.environ.get("XDG_CACHE_HOME"):
        return _absolute("XDG_CACHE_HOME") / "iriscompile"
    return Path.home() / ".cache" / "iriscompile"


def cache_dir(kind: str) -> Path:
    """One folder of the cache, made on first use; an unwritable cache is a clear error."""
    if kind not in CACHE_FOLDERS:
        raise ValueError(f"no cache folder {kind!r}")
    folder = library_dir() if kind == "textures" else cache_root() / kind
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except OSError as e:
        raise UserError(f"cannot use the cache folder {folder}: {e.strerror}",
                        "set IRISCOMPILE_CACHE to a writable folder") from None
    if not os.access(folder, os.W_OK | os.X_OK):
        raise UserError(f"the cache folder {folder} is not writable", "set IRISCOMPILE_CACHE to a writable folder")
    return folder


def library_dir() -> Path:
    """The generated texture library (not created here: `textures --out` and the cache do that)."""
    if os.environ.get("IRISCOMPILE_TEXTURES"):
        return _absolute("IRISCOMPILE_TEXTURES")
    return cache_root() / "textures"
