"""Make dependency files (`--deps FILE.d`): what a render depends on, so a changed texture or
template re-renders exactly the items that use it. The list is the build's record of its inputs
(store.record), the one `watch` and the bundle read too."""
from __future__ import annotations

from typing import List

from .model import Recipe, Scene


def dependencies(recipe: Recipe, scene: Scene) -> List[str]:
    from .store import record

    return list(record(recipe, scene).sources)


def _escape(path: str) -> str:
    return path.replace(" ", "\\ ").replace("$", "$$").replace("#", "\\#")


def write_deps(deps_file: str, target: str, recipe: Recipe, scene: Scene) -> None:
    from .store import write_text

    deps = dependencies(recipe, scene)
    lines = [f"{_escape(target)}: \\"] + [f"  {_escape(d)} \\" for d in deps[:-1]] + [f"  {_escape(deps[-1])}", ""]
    # Empty rules for each prerequisite: a deleted texture or recipe must not break make.
    lines += [f"{_escape(d)}:" for d in deps] + [""]
    write_text(deps_file, "\n".join(lines))
