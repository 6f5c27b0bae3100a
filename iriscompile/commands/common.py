"""Options shared by the commands that compile a recipe, and their conversion to `Options`."""
from __future__ import annotations

import argparse
import re
from typing import Tuple

from iriscompile import numbers
from iriscompile.model import LIGHTINGS, MAX_GAZE_DEG, QUALITIES, SUBJECTS, VIEWS, Options, Selection
# the library's checks, named here for the commands that import them with the options
from iriscompile.pipeline import check_selection, recipe_inputs  # noqa: F401


_LAYER_PART = re.compile(r"^(\d{1,6})(?:-(\d{1,6}))?$")


def layer_list(text: str) -> Tuple[int, ...]:
    """'1-20' / '7,9' / '3,5-8' -> layer numbers. An empty list ('', ',') is an error, not "no layers"."""
    out = []
    for part in text.split(","):
        part = part.strip()
        if re.match(r"^-\d", part) or part in ("0",) or re.match(r"^0+(-|$)", part):
            raise argparse.ArgumentTypeError("layer numbers start at 1 (the base layer is always kept)")
        m = _LAYER_PART.match(part)
        lo = int(m.group(1)) if m else 0
        hi = int(m.group(2)) if m and m.group(2) else lo
        if not m or hi < lo or hi - lo > 10000 or len(out) > 10000:
            raise argparse.ArgumentTypeError(
                f"'{text[:40]}' is not a list of layer numbers like 1-20 or 7,9") from None
        out.extend(range(lo, hi + 1))
    return tuple(out)


def _fmt(x) -> str:
    return f"{x:g}" if isinstance(x, float) else str(x)


def ranged(lo, hi, *, integer: bool = True, unit: str = ""):
    """An argparse type: a whole number (or a finite number) from lo to hi, with a clear message
    (numbers.py parses it). A value out of range is a usage error (exit 2), like an unknown option."""
    def parse(text: str):
        try:
            v = numbers.number(text, integer=integer)
        except numbers.NumberError:
            raise argparse.ArgumentTypeError(
                f"{numbers.quote(text)} is not a {'whole number' if integer else 'number'}") from None
        if not lo <= v <= hi:
            raise argparse.ArgumentTypeError(f"{_fmt(v)}{unit} is out of range ({_fmt(lo)} to {_fmt(hi)})")
        return v
    return parse


def _argparse_type(parse):
    """A numbers.py parser as an argparse type: its message, exit 2."""
    def convert(text: str):
        try:
            return parse(text)
        except numbers.NumberError as e:
            raise argparse.ArgumentTypeError(str(e)) from None
    convert.__name__ = parse.__name__
    return convert


point = _argparse_type(numbers.pixel)      # X,Y in pixels (--white)
circle = _argparse_type(numbers.circle)    # X,Y,R in pixels (--pupil, --iris)
limbus = _argparse_type(numbers.circle_through)   # X1,Y1,X2,Y2,X3,Y3: points on the limbus -> X,Y,R (--limbus)


MIN_PX, MAX_PX = 16, 8192           # image sizes in pixels, for every command
positive_int = ranged(MIN_PX, MAX_PX)


def _gaze(text: str) -> Tuple[float, float]:
    """YAW or YAW,PITCH in degrees (pitch 0 when left out), each within MAX_GAZE_DEG either way."""
    count = 1 if "," not in text else 2
    angles = numbers.numbers(text, count, "YAW or YAW,PITCH in degrees", -MAX_GAZE_DEG, MAX_GAZE_DEG)
    return angles[0], (angles[1] if count == 2 else 0.0)


gaze = _argparse_type(_gaze)             # --gaze


def add_recipe_options(p: argparse.ArgumentParser, *, size: bool = True, layers: bool = True,
                       subject: bool = True, pupil: bool = True) -> None:
    if size:
        p.add_argument("--width", type=positive_int, help="image width in pixels (default: the recipe's)")
        p.add_argument("--height", type=positive_int, help="image height in pixels (default: the recipe's)")
        p.add_argument("--quality", choices=QUALITIES, help="draft/preview: point light, no antialiasing")
        p.add_argument("--view", choices=VIEWS, help="front, or oblique to show the cornea's depth")
        p.add_argument("--lighting", choices=LIGHTINGS, help="studio lights, flat light from the camera, or camera: an iris camera's two LEDs beside the lens")
        p.add_argument("--no-cornea", action="store_true", help="leave the cornea out")
        p.add_argument("--exact", action="store_true",
                       help="every layer its own cone (the reference scene), no 2D pre-compositing")
        p.add_argument("--nir", action="store_true", help="near-infrared-like grey render (paint NIR reflectance)")
        p.add_argument("--gaze", type=gaze, metavar="YAW[,PITCH]",
                       help=f"turn the eye about its centre, in degrees (up to {MAX_GAZE_DEG:g}): yaw + towards the "
                            "image's right, pitch + up; the camera and lights stay")
    if layers:
        g = p.add_mutually_exclusive_group()
        g.add_argument("--only", type=layer_list, metavar="LIST", help="keep only these layers, e.g. 1-20")
        g.add_argument("--solo", type=ranged(1, 10000), metavar="N", help="the base plus layer N alone")
        p.add_argument("--without", type=layer_list, default=(), metavar="LIST", help="drop these layers, e.g. 7,9")
    if pupil:
        p.add_argument("--pupil", type=ranged(1.5, 8.0, integer=False, unit=" mm"), metavar="MM",
                       help="render the pupil this wide (1.5 to 8 mm); the painting moves with it, the limbus stays "
                            "(no effect with --as prosthesis: its pupil is painted)")
    if subject:
        p.add_argument("--as", dest="as_", choices=SUBJECTS,
                       help="eye: the living eye (default: the recipe's render.as, else eye); prosthesis: what the ocularist "
                            "makes, the painted iris under a clear PMMA cap, a painted pupil, a PMMA sclera")
    p.add_argument("--allow-path", action="append", default=[], metavar="DIR",
                   help="let texture files come from DIR too (they must stay in the recipe's folder otherwise)")


def options_from(args: argparse.Namespace, **overrides) -> Options:
    sel = Selection(only=getattr(args, "only", None), without=tuple(getattr(args, "without", ()) or ()),
                    solo=getattr(args, "solo", None))
    kw = dict(width=getattr(args, "width", None), height=getattr(args, "height", None),
              quality=getattr(args, "quality", None), view=getattr(args, "view", None),
              lighting=getattr(args, "lighting", None),
              cornea=False if getattr(args, "no_cornea", False) else None,
              exact=getattr(args, "exact", False), nir=getattr(args, "nir", False), selection=sel,
              pupil_diameter=getattr(args, "pupil", None), as_=getattr(args, "as_", None),
              gaze=getattr(args, "gaze", None) or (0.0, 0.0))
    kw.update(overrides)
    return Options(**kw)


def claim_outputs(args: argparse.Namespace, recipe, *names: str) -> None:
    """Refuse, before anything is written, an output option (args.NAME) that names an input."""
    from iriscompile.files.store import claim

    claim(recipe_inputs(recipe), [getattr(args, n, None) for n in names])


def load_for_png(args: argparse.Namespace, **overrides):
    """What render, progression and flatten start with: a .png output, the recipe, the options
    (with the command's own overrides), and a selection that names existing layers."""
    from iriscompile.diagnostics import UserError
    from iriscompile.pipeline import load

    if not args.output.lower().endswith(".png"):
        raise UserError(f"{args.output}: the output must be a .png file")
    recipe = load(args.recipe, args.allow_path)
    options = options_from(args, **overrides)
    check_selection(recipe, options)
    return recipe, options
