"""The whole way through, named in a few lines each:

    recipe = load(path)                      # YAML -> validated Recipe (or RecipeError)
    scene  = resolve(recipe, options)        # Recipe -> Scene (textures ensured)
    text   = emit(scene)                     # Scene -> SDL
    render_scene(scene, text, "eye.png")     # SDL -> povray -> PNG, atomically

Commands are thin paths through these functions.
"""
from __future__ import annotations

import os
import shutil
import tempfile
from pathlib import Path
from typing import Callable, Optional, Sequence, Tuple

from .diagnostics import UserError
from .model import Options, Recipe, Scene


def load(path: str, allow_paths: Sequence[str] = ()) -> Recipe:
    from .recipe import load_recipe
    from .textures import texture_names

    return load_recipe(path, texture_names=texture_names(), allow_paths=allow_paths)


def resolve(recipe: Recipe, options: Options = Options()) -> Scene:
    from . import scene as scenelib
    from .textures import load_manifest

    specs = load_manifest()
    scene = scenelib.resolve(recipe, options, specs)
    scene = ensure_textures(scene, specs, options)
    if options.match_textures:
        from .resolution import match_resolution
        scene = match_resolution(scene)
    if not options.exact and scene.layers:
        from . import optimise
        scene = optimise.optimise(scene)
    return scene


def emit(scene: Scene) -> str:
    from .sdl import emit as emit_sdl

    return emit_sdl(scene)


def compile_recipe(path: str, options: Options = Options(), allow_paths: Sequence[str] = ()) -> Tuple[Recipe, Scene, str]:
    recipe = load(path, allow_paths)
    scene = resolve(recipe, options)
    return recipe, scene, emit(scene)


def ensure_textures(scene: Scene, specs, options: Options = Options()) -> Scene:
    """Generate the library textures a scene uses if they are missing or stale, and the freshly
    seeded ones of `patterns: seeded` (in the cache, at the size the output needs)."""
    from .scene import texture_dir
    from .textures import generate_library

    masks = [scene.base.mask] + [m for layer in scene.layers for m in layer.masks]
    wanted = {m.file for m in masks if m.pattern_seed is None}
    if scene.sclera_vessels:
        wanted.add(scene.sclera_vessels)
    names = {s.name for s in specs}
    library = sorted(f[:-4] for f in wanted if f.endswith(".png") and f[:-4] in names)
    if library:
        generate_library(texture_dir(), names=library)
    if not any(m.pattern_seed is not None for m in masks):
        return scene
    from dataclasses import replace

    by_name = {s.name: s for s in specs}
    folder = _seeded_dir()
    made = {}

    def seeded(m):
        if m.pattern_seed is None:
            return m
        key = (m.file, m.pattern_seed)
        if key not in made:
            made[key] = _seeded_texture(by_name[m.file[:-4]], m.pattern_seed, scene, options, folder)
        return replace(m, file=made[key], source=m.file)

    base = replace(scene.base, mask=seeded(scene.base.mask))
    layers = tuple(replace(layer, masks=tuple(seeded(m) for m in layer.masks)) for layer in scene.layers)
    return replace(scene, base=base, layers=layers, search_path=tuple(scene.search_path) + (str(folder),))


def _seeded_dir() -> Path:
    from .optimise import cache_dir

    folder = cache_dir() / "seeded"
    folder.mkdir(parents=True, exist_ok=True)
    return folder


def _seeded_texture(spec, seed: int, scene: Scene, options: Options, folder: Path) -> str:
    """The library entry's generator and parameters with another seed: a new painting of the same
    kind. Made at the resolution the output needs (at most the library's), so a catalog stays cheap."""
    from dataclasses import replace
    from .resolution import needed_size
    from .textures import generate_texture, write_opacity_png

    size = spec.size if not options.match_textures else min(spec.size, needed_size(scene.iris_radius, scene))
    name = f"{spec.name}-seed{seed}-{size}px.png"
    out = folder / name
    if not out.exists():
        image = generate_texture(replace(spec, seed=seed), size)
        write_opacity_png(out, image)      # written beside the target, then renamed
    return name


def atomic_write_text(path: str, text: str) -> None:
    """Write beside the target, then rename: a reader never sees half a file."""
    folder = os.path.dirname(os.path.abspath(path))
    _check_writable(folder)
    try:
        fd, tmp = tempfile.mkstemp(prefix="." + os.path.basename(path) + ".", suffix=".tmp", dir=folder)
    except OSError as e:
        raise UserError(f"cannot write {path}: {e.strerror}", _disk_hint(folder)) from None
    try:
        with os.fdopen(fd, "w", encoding="utf-8") as f:
            f.write(text)
        publish(tmp, path)
    except OSError as e:
        _cleanup(tmp)
        raise UserError(f"cannot write {path}: {e.strerror}", _disk_hint(folder)) from None
    except BaseException:
        _cleanup(tmp)
        raise


def publish(tmp: str, path: str) -> None:
    """Rename a finished temporary file to its name, readable as a normal file would be
    (mkstemp creates 0600; renders and catalogs are meant to be shared and served)."""
    umask = os.umask(0)
    os.umask(umask)
    os.chmod(tmp, 0o666 & ~umask)
    os.replace(tmp, path)


def _check_writable(folder: str) -> None:
    if not os.path.isdir(folder):
        raise UserError(f"the output folder {folder} does not exist", "create it first")
    if not os.access(folder, os.W_OK):
        raise UserError(f"the output folder {folder} is not writable")


def _disk_full(folder: str, margin: int = 1 << 20) -> bool:
    try:
        st = os.statvfs(folder)
    except OSError:
        return False
    return st.f_bavail * st.f_frsize < margin or (st.f_files > 0 and st.f_favail == 0)


def _disk_hint(folder: str) -> str:
    return "the disk is full" if _disk_full(folder) else ""


def _cleanup(path: str) -> None:
    try:
        os.unlink(path)
    except OSError:
        pass


def render_scene(scene: Scene, sdl_text: str, output: str, *, width: Optional[int] = None,
                 height: Optional[int] = None, progress: Optional[Callable[[int, int], None]] = None,
                 threads: int = 0, timeout: float = 3600, keep_scene: Optional[str] = None) -> str:
    """Render SDL text to `output` (PNG). povray works in a private temporary folder (two renders
    in one folder never clash); the PNG appears under its name only when it is complete."""
    from . import povray

    povray.check_povray()
    folder = os.path.dirname(os.path.abspath(output))
    _check_writable(folder)
    try:
        work = tempfile.mkdtemp(prefix=".iriscompile-", dir=folder)
    except OSError as e:
        raise UserError(f"cannot make a work folder in {folder}: {e.strerror}", _disk_hint(folder)) from None
    try:
        scene_file = os.path.join(work, "scene.pov")
        try:
            with open(scene_file, "w", encoding="utf-8") as f:
                f.write(sdl_text)
        except OSError as e:
            raise UserError(f"cannot write the scene in {folder}: {e.strerror}", _disk_hint(folder)) from None
        tmp_png = os.path.join(work, "render.png")
        job = povray.RenderJob(scene_file, tmp_png, width or scene.camera.width, height or scene.camera.height,
                               scene.antialias, scene.search_path, threads=threads)
        try:
            log = povray.run(job, progress=progress, timeout=timeout, cwd=work)
        except UserError as e:
            if _disk_full(folder):  # povray only says "Cannot access data in file" or "Frontend halted"
                raise UserError(f"{e.message}\nthe disk holding {folder} is full", e.hint) from None
            raise
        if not os.path.isfile(tmp_png) or os.path.getsize(tmp_png) == 0:
            raise UserError("povray finished but wrote no image", povray.summarise_error(log))
        try:
            os.replace(tmp_png, output)
        except OSError as e:
            raise UserError(f"cannot write {output}: {e.strerror}") from None
        if keep_scene:
            atomic_write_text(keep_scene, sdl_text)
        return log
    finally:
        shutil.rmtree(work, ignore_errors=True)


def atomic_write_bytes_via(path: str, write: Callable[[str], bool]) -> None:
    """Let a writer (e.g. OpenImageIO's ImageBuf.write) write a temporary file, then rename it."""
    folder = os.path.dirname(os.path.abspath(path))
    _check_writable(folder)
    base, ext = os.path.splitext(os.path.basename(path))
    fd, tmp = tempfile.mkstemp(prefix=f".{base}.", suffix=ext, dir=folder)
    os.close(fd)
    try:
        ok = write(tmp)
        if ok is False:
            raise UserError(f"cannot write {path}")
        publish(tmp, path)
    except BaseException:
        _cleanup(tmp)
        raise
