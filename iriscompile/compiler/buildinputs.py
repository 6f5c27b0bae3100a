"""The record of what a build read: every input of one scene, for make's dependency files,
`watch` and the bundle.
"""
from __future__ import annotations

import os
from pathlib import Path
from functools import lru_cache
from typing import Dict, List, Optional, Sequence, Tuple, Union

from iriscompile.diagnostics import UserError
from iriscompile.files.deps import write_dep_file
from iriscompile.files.places import cache_root, manifest_path, template_files

PathLike = Union[str, os.PathLike]


# ---------------------------------------------------------------------------------------------
# The record of what a build read


class Record:
    """Every input of one build, for deps, watch and the bundle.

    files: (name in the SDL, absolute path) of every image povray reads, as povray finds it (the
    first folder of the scene's search path that has it); templates: the include files;
    sources: every file the build read to make the scene, the originals rather than their derived
    copies in the cache (the recipe, the manifest, templates, library textures and user files, and
    the compiler's own code), so a change to any of them means a new build."""

    def __init__(self, files, templates, sources):
        self.files = tuple(files)
        self.templates = tuple(templates)
        self.sources = tuple(sources)


def _find(name: str, search_path: Sequence[str]) -> Optional[Path]:
    if os.path.isabs(name):
        return Path(name) if os.path.isfile(name) else None
    from iriscompile.eye import held

    return held.find(name, search_path)       # a seeded map held in memory is where it would be


def _derived(path: Path, root: Optional[str] = None) -> bool:
    """A file the build made itself (in the cache's seeded/masks/composites), not an input.
    `root`: the cache's real path, when the caller has it."""
    root = os.path.realpath(cache_root()) if root is None else root
    real = os.path.realpath(path)
    return any(real.startswith(os.path.join(root, kind) + os.sep) for kind in ("seeded", "masks", "composites"))


def record(recipe, scene) -> Record:
    """What the build of `scene` from `recipe` read (see Record). A pure look at the scene and the
    files it names: nothing is written."""
    from iriscompile.compiler.scene import SCLERA_VESSELS

    search = scene.search_path
    masks = [scene.base.mask] + [m for layer in scene.layers for m in layer.masks]
    used = [m.file for m in masks] + [n for c in scene.composites for n in (c.image, c.shadow)]
    if scene.sclera_vessels:
        used.append(scene.sclera_vessels)
    used += [m for m in (getattr(scene, "pupil_margin_mask", None), getattr(scene, "pupil_hole_mask", None)) if m]
    files = []
    for name in dict.fromkeys(used):
        p = _find(name, search)
        if p is None:
            raise UserError(f"the scene names {name}, which is in none of {', '.join(search)}")
        files.append((name, str(p.resolve())))
    templates = [str(p) for p in template_files()]

    originals = [m.source or m.file for m in masks]
    originals += [n for c in scene.composites for n in getattr(c, "sources", ())]
    if scene.sclera_vessels:
        originals.append(SCLERA_VESSELS)
    sources = {os.path.abspath(recipe.path), str(manifest_path())} | set(templates)
    root = os.path.realpath(cache_root())
    for name in dict.fromkeys(originals):
        p = _find(name, search)
        if p is not None and not _derived(p, root):
            sources.add(str(p.resolve()))
    sources |= set(code_sources())
    return Record(files, templates, sorted(sources))


def code_sources() -> List[str]:
    """The package's own files a build's output can depend on, so that editing a module
    re-renders exactly the images whose build uses it (the matcher is not among a render's).

    Which modules: those of the package in sys.modules when the dependencies are written (after
    the build), and everything they import, followed through the source (ast) including imports
    inside functions. The second half matters to make: a module imported lazily, on a path this
    run did not take (a composite or a seeded texture found in the cache, so its generator never
    ran), made the cached file this output used and runs again when the cache misses, so it must
    count; and a module the process imports later, after this file is written, is in that closure
    too. What is in neither (other commands, match/, catalog/ for a plain render) cannot run in
    this command's build. Dynamic imports by name (cli's command table) are not followed: the
    command that ran is in sys.modules itself. kernel.c counts with eye.kernel, which loads it."""
    import sys

    graph = _import_graph()
    todo = [name for name in sys.modules if name in graph]
    seen = set()
    while todo:
        name = todo.pop()
        if name not in seen:
            seen.add(name)
            todo.extend(graph[name][1])
    files = {str(graph[name][0]) for name in seen}
    kernel_source = Path(__file__).resolve().parents[1] / "eye" / "kernel.c"
    if "iriscompile.eye.kernel" in seen and kernel_source.exists():
        files.add(str(kernel_source))
    return sorted(files)


@lru_cache(maxsize=1)
def _import_graph() -> Dict[str, Tuple[Path, Tuple[str, ...]]]:
    """module -> (its file, the package modules it imports anywhere in its source, and the
    packages that hold it, whose __init__ runs first).

    Parsing and walking every module's syntax tree took 0.64 s of each catalog item's process, so
    the graph is kept in the cache under the digest of the package's sources (every file's path
    and bytes): any edit makes a new one; a cache that cannot be written only costs the parse."""
    import hashlib
    import json

    from iriscompile.files import store

    package = Path(__file__).resolve().parents[1]
    files = {}
    for path in sorted(package.rglob("*.py")):
        parts = path.relative_to(package.parent).with_suffix("").parts
        files[".".join(parts[:-1] if parts[-1] == "__init__" else parts)] = path
    sources = {}
    digest = hashlib.sha256(f"{IMPORT_GRAPH_FORMAT}|{package}".encode())
    for name, path in files.items():
        try:
            sources[name] = path.read_bytes()
        except OSError:
            sources[name] = None
        digest.update(f"\0{name}\0".encode() + (b"-" if sources[name] is None else sources[name]))
    kept = cache_root() / "code" / f"imports-{digest.hexdigest()[:24]}.json"
    try:
        saved = json.loads(kept.read_text(encoding="utf-8"))
        return {name: (files[name], tuple(saved[name])) for name in files}
    except (OSError, ValueError, KeyError, TypeError):
        pass
    graph = _parse_imports(files, sources)
    try:
        kept.parent.mkdir(parents=True, exist_ok=True)
        store.write_text(kept, json.dumps({name: list(t) for name, (_, t) in graph.items()}, sort_keys=True))
    except (OSError, UserError):
        pass
    return graph


IMPORT_GRAPH_FORMAT = 1      # the kept graph's layout; a new value makes every kept one stale


def _parse_imports(files: Dict[str, Path], sources: Dict[str, Optional[bytes]]) -> Dict[str, Tuple[Path, Tuple[str, ...]]]:
    """The import graph from the modules' syntax trees (see _import_graph)."""
    import ast

    graph = {}
    for name, path in files.items():
        is_package = path.name == "__init__.py"
        targets = {".".join(name.split(".")[:i]) for i in range(1, name.count(".") + 1)}
        try:
            if sources[name] is None:
                raise ValueError
            tree = ast.parse(sources[name], str(path))
        except (SyntaxError, ValueError):
            tree = ast.Module(body=[], type_ignores=[])
        for node in ast.walk(tree):
            if isinstance(node, ast.Import):
                found = [a.name for a in node.names]
            elif isinstance(node, ast.ImportFrom):
                if node.level:
                    base = name.split(".") if is_package else name.split(".")[:-1]
                    base = base[:len(base) - node.level + 1]
                    prefix = ".".join(base + ([node.module] if node.module else []))
                else:
                    prefix = node.module or ""
                found = [prefix] + [f"{prefix}.{a.name}" for a in node.names]
            else:
                continue
            for t in found:
                while t not in files and "." in t:
                    t = t.rsplit(".", 1)[0]
                if t in files:
                    targets.add(t)
                    targets |= {".".join(t.split(".")[:i]) for i in range(1, t.count(".") + 1)}
        targets.discard(name)
        graph[name] = (path, tuple(sorted(targets & set(files))))
    return graph


def dependencies(recipe, scene) -> List[str]:
    """What make must watch for the build of `scene`: the sources of its record."""
    return list(record(recipe, scene).sources)


def write_deps(deps_file: str, target: str, recipe, scene) -> None:
    """The make dependency file (`--deps FILE.d`) of one build."""
    write_dep_file(deps_file, target, dependencies(recipe, scene))
