"""The command line: `iriscompile COMMAND ...`. Argument parsing, exit codes, and the one place
where errors become messages.

Each command is a module in `iriscompile.commands` with `configure(parser)` and `run(args) -> int`;
a module is imported only when its command runs, so `iriscompile check` starts fast.
Exit codes: 0 success, 1 a problem with the input (recipe errors, failed comparison), 2 usage.
"""
from __future__ import annotations

import argparse
import importlib
import sys
from typing import List, Optional

from . import __version__

COMMANDS = {
    "check": ("check", "validate recipes; print every problem as path:line:col"),
    "compile": ("compile", "write the POV-Ray scene (.pov) of a recipe"),
    "render": ("render", "compile a recipe and render it with POV-Ray"),
    "compare": ("compare", "compare a render with a golden image (OpenImageIO)"),
    "progression": ("progression", "render the base, then every N layers, as one contact sheet"),
    "flatten": ("flatten", "composite the iris disc in 2D (equation 1), RGBA at a physical scale"),
    "watch": ("watch", "re-render the preview whenever the recipe or its textures change"),
    "new": ("new", "write a commented starting recipe"),
    "textures": ("textures", "generate the standard texture library"),
    "import-scan": ("import_scan", "turn a scanned painted layer into an opacity map"),
    "texture-sheet": ("texture_sheet", "a labelled contact sheet of the texture library"),
    "catalog": ("catalog", "expand or build a catalog of many distinct irises"),
    "schema": ("schema", "print the JSON Schema of the recipe language"),
    "match": ("match", "a recipe that renders like a photographed eye, with the paints to mix"),
    "mix": ("mix", "the paint pairs and ratios that mix one colour, with their CIEDE2000 error"),
    "palette": ("palette", "the paint chart: every paint and the pairwise mixes (paper Figure 4)"),
}


def _available() -> dict:
    import importlib.util

    return {name: v for name, v in COMMANDS.items()
            if importlib.util.find_spec(f"iriscompile.commands.{v[0]}") is not None}


class _Version(argparse.Action):
    """--version, and what composites in 2D here (the compiled kernel, or numpy and why)."""

    def __call__(self, parser, namespace, values, option_string=None):
        from . import kernel

        reason = kernel.why_not()
        engine = "compiled kernel" if reason is None else f"numpy ({reason})"
        print(f"iriscompile {__version__}\n2D compositing: {engine}")
        parser.exit()


def build_parser(only: Optional[str] = None) -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="iriscompile",
        description="Compile an ocularist's layered iris recipe (YAML) into a POV-Ray scene and render it.")
    parser.add_argument("--version", action=_Version, nargs=0,
                        help="show the version and the 2D compositing engine, and exit")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    for name, (module, help_text) in _available().items():
        p = sub.add_parser(name, help=help_text, description=help_text)
        if only is None or only == name:
            importlib.import_module(f"iriscompile.commands.{module}").configure(p)
    return parser


def main(argv: Optional[List[str]] = None) -> int:
    from .diagnostics import RecipeError, UserError, format_diagnostic

    argv = list(sys.argv[1:] if argv is None else argv)
    first = next((a for a in argv if not a.startswith("-")), None)
    parser = build_parser(only=first if first in COMMANDS else None)
    args = parser.parse_args(argv)
    if not args.command:
        parser.print_help()
        return 2
    module = importlib.import_module(f"iriscompile.commands.{COMMANDS[args.command][0]}")
    try:
        return int(module.run(args) or 0)
    except RecipeError as e:
        for d in e.diagnostics:
            print(format_diagnostic(d), file=sys.stderr)
        return 1
    except UserError as e:
        print(f"iriscompile: error: {e}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        print("iriscompile: interrupted; nothing half-written was kept", file=sys.stderr)
        return 130
    except BrokenPipeError:
        return 1


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
