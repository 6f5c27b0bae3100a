"""`iriscompile compile RECIPE -o SCENE.pov [--deps FILE.d]`: write the SDL (deterministic)."""
from __future__ import annotations

import sys

from .common import add_recipe_options, check_selection, options_from


def configure(p) -> None:
    p.add_argument("recipe", metavar="RECIPE")
    p.add_argument("-o", "--output", metavar="SCENE.pov", help="default: standard output")
    p.add_argument("--deps", metavar="FILE.d", help="also write a make dependency file")
    p.add_argument("--target", metavar="TARGET", help="the make target named in --deps (default: the output)")
    add_recipe_options(p)


def run(args) -> int:
    from ..pipeline import atomic_write_text, load, resolve, emit
    from ..deps import write_deps

    recipe = load(args.recipe, args.allow_path)
    options = options_from(args)
    check_selection(recipe, options)
    scene = resolve(recipe, options)
    text = emit(scene)
    if args.output:
        atomic_write_text(args.output, text)
    else:
        sys.stdout.write(text)
    if args.deps:
        write_deps(args.deps, args.target or args.output or "-", recipe, scene)
    return 0
