"""`iriscompile match PHOTO -o RECIPE.yaml [--pupil X,Y,R] [--iris X,Y,R | --limbus X1,Y1,X2,Y2,X3,Y3]
[--white X,Y] [--sheet SHEET.png]`:
a commented recipe that renders like the photographed eye (the fellow eye of a prosthesis).

It says what it found (circles, the share of the iris it could use), what it measured (zone and
dominant colours, each with the paints to mix as real paint mixes (Kubelka-Munk) and its CIEDE2000
error in daylight, tungsten and fluorescent light), and how close the recipe's render came. Without
--white the photo's own white balance is trusted (a camera set to daylight or to a grey card); with
it, the named pixel is taken as neutral grey or white.
"""
from __future__ import annotations

import argparse
import os
import sys

from iriscompile.commands.common import limbus, point
from iriscompile.diagnostics import UserError
from iriscompile.match import photograph
from iriscompile.match.session import match_photo
from iriscompile.model import GeometrySpec


def _circle(text: str):
    try:
        return photograph.parse_circle(text)
    except ValueError as e:
        raise argparse.ArgumentTypeError(str(e)) from None


def configure(p) -> None:
    p.add_argument("photo", metavar="PHOTO", help="a photograph of the eye (JPEG, PNG, TIFF, 8 or 16 bit)")
    p.add_argument("-o", "--output", metavar="RECIPE.yaml", required=True)
    p.add_argument("--pupil", type=_circle, metavar="X,Y,R", help="the pupil's circle in pixels (default: found)")
    circles = p.add_mutually_exclusive_group()
    circles.add_argument("--iris", type=_circle, metavar="X,Y,R",
                        help="the limbus circle in pixels (default: found); alone, the pupil is looked for inside it, "
                             f"or assumed (concentric, {GeometrySpec().pupil_diameter:g} mm) where none can be seen, "
                             "and the report says so")
    circles.add_argument("--limbus", type=limbus, metavar="X1,Y1,X2,Y2,X3,Y3",
                        help="instead of --iris: three or more points on the limbus (the iris's edge against the "
                             "white, where no lid covers it), in pixels as an image viewer shows them; the circle "
                             "through them is the iris")
    p.add_argument("--white", type=point, metavar="X,Y",
                   help="a pixel of a white or grey card to balance by (default: trust the photo's balance)")
    p.add_argument("--sheet", metavar="SHEET.png", help="photo, render, unwrapped annuli and zone colours side by side")
    p.add_argument("--palette", metavar="RECIPE", help="mix from this recipe's palette (default: the standard paints)")
    p.add_argument("--json", metavar="REPORT.json", help="the figures of the report, machine-readable")
    p.add_argument("--rounds", type=int, default=None, choices=range(1, 9), metavar="N",
                   help="povray renders in the refinement (1-8, default 6)")
    p.add_argument("--force", action="store_true", help="overwrite an existing recipe")


def run(args) -> int:
    if not args.output.lower().endswith((".yaml", ".yml")):
        raise UserError(f"{args.output}: a recipe file ends in .yaml")
    if args.sheet and not args.sheet.lower().endswith(".png"):
        raise UserError(f"{args.sheet}: the sheet must be a .png file")
    if os.path.exists(args.output) and not args.force:
        raise UserError(f"{args.output} already exists", "pass --force to overwrite it, or choose another -o")
    progress = (lambda text: print(text, file=sys.stderr)) if sys.stderr.isatty() else None
    # the report goes to stdout as it is made
    iris = args.iris or (args.limbus and photograph.Circle(*args.limbus))
    match_photo(args.photo, args.output, sheet_path=args.sheet, json_path=args.json, palette_path=args.palette,
                pupil=args.pupil, iris=iris, white=args.white, rounds=args.rounds,
                say=lambda text: print(text, flush=True), progress=progress)
    return 0
