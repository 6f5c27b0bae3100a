"""`iriscompile present PHOTO RECIPE -o DIR`: the patient's page (iriscompile/ocularist/present.py)."""
from __future__ import annotations

import sys

from iriscompile.commands.common import (add_recipe_options, check_selection, circle, limbus, options_from, point,
                                         ranged, recipe_inputs)
from iriscompile.model import QUALITIES


def configure(p) -> None:
    p.add_argument("photo", metavar="PHOTO", help="a photograph of the fellow eye (JPEG, PNG, TIFF, 8 or 16 bit)")
    p.add_argument("recipe", metavar="RECIPE")
    p.add_argument("-o", "--output", metavar="DIR", required=True,
                   help="folder for index.html, photo.png, eye.png, prosthesis.png and frames/ (created if missing)")
    p.add_argument("--pupil", type=circle, metavar="X,Y,R", help="the photo's pupil in pixels (default: found)")
    circles = p.add_mutually_exclusive_group()
    circles.add_argument("--iris", type=circle, metavar="X,Y,R", help="the photo's limbus circle in pixels (default: found)")
    circles.add_argument("--limbus", type=limbus, metavar="X1,Y1,X2,Y2,X3,Y3",
                         help="instead of --iris: three or more points on the photo's limbus, in pixels; the circle "
                              "through them is the iris")
    p.add_argument("--white", type=point, metavar="X,Y",
                   help="a pixel of a white or grey card in the photo to balance by (default: trust its balance)")
    p.add_argument("--eye", choices=("left", "right"),
                   help="which eye the photo shows; the renders are mirrored when it is not the recipe's geometry.eye")
    p.add_argument("--mirror", action="store_true", help="mirror the renders left-right whatever the eyes")
    p.add_argument("--quality", choices=QUALITIES, default="final",
                   help="of the two renders beside the photo (default final; the frames are previews)")
    p.add_argument("--frame-size", type=ranged(32, 1024), default=192, metavar="PX",
                   help="the slider's povray frames, in pixels (default 192)")
    p.add_argument("--jobs", type=ranged(1, 256), metavar="J", help="renders at once (default: one per core)")
    p.add_argument("--timeout", type=ranged(0.1, 864000, integer=False, unit=" s"), default=3600,
                   help="stop a render's povray after this many seconds")
    add_recipe_options(p, size=False, subject=False, pupil=False)   # the sliders show the pupils


def run(args) -> int:
    from iriscompile.match.photograph import Circle
    from iriscompile.ocularist.present import mirrored, write_presentation
    from iriscompile.pipeline import load

    recipe = load(args.recipe, args.allow_path)
    options = options_from(args, pupil_diameter=None)     # --pupil is the photo's circle here
    check_selection(recipe, options)
    tty = sys.stderr.isatty()

    def show(done: int, total: int) -> None:
        if tty:
            sys.stderr.write(f"\rpresent: {done}/{total} rendered" + ("\n" if done >= total else ""))

    flip = mirrored(recipe, args.eye, args.mirror)
    files = write_presentation(args.photo, recipe, options, args.output, inputs=recipe_inputs(recipe),
                               pupil=args.pupil and Circle(*args.pupil), iris=(args.iris or args.limbus) and Circle(*(args.iris or args.limbus)), white=args.white, flip=flip,
                               frame_size=args.frame_size, quality=args.quality, jobs=args.jobs,
                               timeout=args.timeout, progress=show, report=print)
    print(f"wrote {args.output}/index.html ({len(files)} files{', renders mirrored' if flip else ''})",
          file=sys.stderr)
    return 0
