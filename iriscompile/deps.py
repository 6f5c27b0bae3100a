"""Make dependency files (`--deps FILE.d`): what a render depends on, so a changed texture or
template re-renders exactly the items that use it."""
from __future__ import annotations

import os
from pathlib import Path
from typing import List

from .model import Recipe, Scene


def dependencies(recipe: Recipe, scene: Scene) -> List[str]:
    from .scene import SCLERA_VESSELS, TEMPLATES_DIR, texture_dir

    files = {os.path.abspath(recipe.path)}
    files |= {str(p) for p in sorted(TEMPLATES_DIR.glob("*.inc"))}
    # The compiler itself: a changed stage must re-render, not only a bumped version.
    files |= {str(p) for p in sorted(Path(__file__).resolve().parent.rglob("*.py"))}
    files.add(str(Path(__file__).resolve().parent / "kernel.c"))
    recipe_dir = os.path.dirname(os.path.abspath(recipe.path))
    masks = [scene.base.mask] + [m for layer in scene.layers for m in layer.masks]
    for m in masks:
        name = m.source or m.file          # the texture itself, not its filtered copy in the cache
        lib = texture_dir() / name
        user = os.path.join(recipe_dir, name)
        files.add(user if os.path.exists(user) and not lib.exists() else str(lib))
    if scene.sclera_vessels:
        files.add(str(texture_dir() / SCLERA_VESSELS))
    return sorted(files)


def _escape(path: str) -> str:
    return path.replace(" ", "\\ ").replace("$", "$$").replace("#", "\\#")


def write_deps(deps_file: str, target: str, recipe: Recipe, scene: Scene) -> None:
    from .pipeline import atomic_write_text

    deps = dependencies(recipe, scene)
    lines = [f"{_escape(target)}: \\"] + [f"  {_escape(d)} \\" for d in deps[:-1]] + [f"  {_escape(deps[-1])}", ""]
    # Empty rules for each prerequisite: a deleted texture or recipe must not break make.
    lines += [f"{_escape(d)}:" for d in deps] + [""]
    atomic_write_text(deps_file, "\n".join(lines))
