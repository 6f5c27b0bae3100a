"""The patient's side-by-side (`iriscompile present PHOTO RECIPE -o DIR`).

Two parts, one page (DIR/index.html):
- the photo of the fellow eye, the living-eye render and the prosthesis render of the recipe, each
  cut to the same square round its iris at the photo's iris size (the renders mirrored when the
  prosthesis is for the other eye, so that all three show one orientation), with each zone's
  colour and its CIEDE2000 from the photo's under it (the photo read as `match` reads it);
- the prototype moving: frames pre-rendered by povray, the living eye at PUPILS x GAZES and the
  prosthesis at GAZES (its pupil is painted), chosen by a pupil and a gaze slider. No WebGL: the
  sliders swap images. The slider values are also read from the URL's hash (#pupil=MM&gaze=DEG),
  so a link (or a test) opens the page at a given frame, and moving a slider writes them there.

DIR gets index.html, photo.png, eye.png, prosthesis.png and frames/; nothing else in DIR is touched.
"""
from __future__ import annotations

import html
import json
import math
import os
import shutil
from dataclasses import dataclass, replace
from typing import Callable, Dict, List, Optional, Sequence, Tuple

import numpy as np

from iriscompile import pipeline
from iriscompile.colour import mixing
from iriscompile.colour import srgb as srgblib
from iriscompile.diagnostics import UserError
from iriscompile.files import images, store
from iriscompile.match import detect, measure, photograph
from iriscompile.match.fit import zone_errors
from iriscompile.model import FRAME_MM, Options, Recipe

# The slider's steps: the living pupil from constricted to dilated, and the gaze from the viewer's
# left to right (degrees, as seen on the page). 4 x 5 living-eye frames and 5 prosthesis frames.
PUPILS = (2.5, 4.0, 5.5, 7.0)
GAZES = (-20.0, -10.0, 0.0, 10.0, 20.0)
# What each picture of the side-by-side shows: this many iris radii either side of the iris centre.
HALF_IRIS = 1.3
# The side-by-side's pictures are the photo's pixels, at most this many across (a larger photo is
# cut to the same square and resampled, all three alike).
MAX_SIDE = 640
# A render is made this much finer than the picture it is cut to, so that cutting only shrinks it.
RENDER_MARGIN = 1.15


@dataclass(frozen=True)
class Column:
    """One picture of the side-by-side and what is written under it."""
    title: str
    image: str                                   # file name under DIR
    zones: Dict[str, Tuple[float, float, float]] # linear colour per zone (photograph.ZONES)
    delta_e: Optional[Dict[str, float]]          # CIEDE2000 from the photo's, None for the photo


def mirrored(recipe: Recipe, photo_eye: Optional[str], mirror: bool) -> bool:
    """The renders are flipped left-right when asked (--mirror), or when the photo is of the other
    eye than the recipe's geometry.eye: the prosthesis goes in the other socket."""
    return mirror or (photo_eye is not None and photo_eye != recipe.geometry.eye)


def frame_name(subject: str, pupil: Optional[float], gaze: float) -> str:
    p = "" if pupil is None else f"-pupil{int(round(pupil * 10)):03d}"
    return f"frames/{subject}{p}-gaze{int(round(gaze)):+03d}.png"


def crop(image_linear: np.ndarray, iris: photograph.Circle, size: int, flip: bool = False) -> np.ndarray:
    """A square HALF_IRIS iris radii either side of the iris centre, sampled to size px (linear;
    black outside the image), flipped left-right about the iris centre when asked."""
    half = HALF_IRIS * iris.r
    t = (np.arange(size) + 0.5) / size * 2 * half - half
    x = np.broadcast_to(iris.x + (-t if flip else t)[None, :], (size, size))
    y = np.broadcast_to(iris.y + t[:, None], (size, size))
    px, inside = detect.sample(image_linear, x, y)
    return np.where(inside[..., None], px, 0.0).astype(np.float32)


def write_presentation(photo_path: str, recipe: Recipe, options: Options, folder: str, *,
                       inputs: Sequence[str] = (), pupil: Optional[photograph.Circle] = None,
                       iris: Optional[photograph.Circle] = None, white: Optional[Tuple[float, float]] = None,
                       flip: bool = False, frame_size: int = 192, quality: str = "final",
                       frame_quality: str = "preview", jobs: Optional[int] = None, timeout: float = 3600,
                       progress: Optional[Callable[[int, int], None]] = None,
                       report: Callable[[str], None] = lambda text: None) -> List[str]:
    """Write the presentation into `folder`; returns the files written (relative to it). `inputs`
    are the command's input files besides the photo: no output may be one of them (store.claim)."""
    if os.path.exists(folder) and not os.path.isdir(folder):
        raise UserError(f"{folder} is a file: the presentation is a folder", "name a new or existing folder")
    frames = {(p, g): frame_name("eye", p, g) for p in PUPILS for g in GAZES}
    still = {g: frame_name("prosthesis", None, g) for g in GAZES}
    outputs = ["index.html", "photo.png", "eye.png", "prosthesis.png"] + list(frames.values()) + list(still.values())
    store.claim([photo_path] + list(inputs), [os.path.join(folder, o) for o in outputs])

    # The photo, read as match reads it (white-balanced on a named grey or white pixel).
    image = photograph.read_photo(photo_path)
    if white is not None:
        image = image * photograph.white_gains(photograph.patch_colour(image, *white))
    reading = measure.read_iris(image, pupil, iris)
    d = reading.detection
    report(f"photo: pupil {d.pupil.text()} ({d.source('pupil')}), iris {d.iris.text()} ({d.source('iris')}) "
           f"(x,y,radius px); {reading.mask.share:.0%} of the iris usable")
    side = int(min(MAX_SIDE, max(64, round(2 * HALF_IRIS * d.iris.r))))

    os.makedirs(os.path.join(folder, "frames"), exist_ok=True)
    columns = [Column("the fellow eye (photo)", "photo.png", reading.measurement.zones, None)]
    store.write_png(os.path.join(folder, "photo.png"), srgblib.linear_to_srgb(crop(image, d.iris, side)), bits=8)

    # Everything povray makes, in one parallel batch in a private folder beside the outputs: the two
    # renders of the side-by-side (front view, at the photo's iris size: the render's iris, about
    # iris_radius of FRAME_MM across, a little finer than the cut), then the frames (a gaze on the
    # page is the render's yaw, mirrored with the picture).
    iris_mm = recipe.geometry.iris_diameter / 2
    width = int(math.ceil(side / (2 * HALF_IRIS) * FRAME_MM / iris_mm * RENDER_MARGIN))
    still_options = replace(options, width=width, height=width, quality=quality, view="front", gaze=(0.0, 0.0))
    jobs_options = [replace(still_options, as_="eye"), replace(still_options, as_="prosthesis")]
    sign = -1.0 if flip else 1.0
    moving = replace(options, width=frame_size, height=frame_size, quality=frame_quality, view="front")
    jobs_options += [replace(moving, as_="eye", pupil_diameter=p, gaze=(sign * g, 0.0)) for p, g in frames]
    jobs_options += [replace(moving, as_="prosthesis", gaze=(sign * g, 0.0)) for g in still]
    names = list(frames.values()) + list(still.values())
    work = store.work_folder(os.path.join(folder, "index.html"))
    try:
        made = [os.path.join(work, f"{i:03d}.png") for i in range(len(jobs_options))]
        pipeline.render_many(recipe, jobs_options, made, jobs=jobs, timeout=timeout, progress=progress)
        for path, title, name in zip(made[:2], ("the living eye (render)", "the prosthesis (render)"),
                                     ("eye.png", "prosthesis.png")):
            try:
                pixels = photograph.read_photo(path)
                seen = measure.read_render(pixels)
            except UserError as e:      # its hint would name the photo's --pupil/--iris, which do not apply
                raise UserError(f"cannot find the iris in {title.split(' (')[0]}'s render of {recipe.name}: {e.message}",
                                "the side-by-side needs the iris's circles in the render") from None
            store.write_png(os.path.join(folder, name),
                            srgblib.linear_to_srgb(crop(pixels, seen.detection.iris, side, flip)), bits=8)
            errors = zone_errors(reading.measurement, seen.measurement)
            columns.append(Column(title, name, seen.measurement.zones,
                                  {z: errors[z] for z, _, _ in photograph.ZONES}))
            report(f"{title}: dE00 from the photo " +
                   ", ".join(f"{z} {errors[z]:.1f}" for z, _, _ in photograph.ZONES))
        for path, name in zip(made[2:], names):
            pixels = images.read_image(path)[0][..., :3]
            store.write_png(os.path.join(folder, name), pixels[:, ::-1] if flip else pixels, bits=8)
    finally:
        shutil.rmtree(work, ignore_errors=True)

    painted = recipe.geometry.pupil_diameter
    store.write_text(os.path.join(folder, "index.html"),
                     _page(recipe, os.path.basename(photo_path), columns, side, frame_size, flip, painted))
    return outputs


CSS = """
:root { font-family: "DejaVu Sans", sans-serif; font-size: 11pt; color: #eee; background: #1d1f21; }
body { margin: 16px 20px; }
h1 { font-size: 16pt; margin: 0 0 4px; }
h2 { font-size: 13pt; margin: 18px 0 6px; }
.sub { color: #bbb; margin: 0 0 10px; max-width: 60em; }
.row { display: flex; gap: 18px; flex-wrap: wrap; align-items: flex-start; }
figure { margin: 0; }
figcaption { font-weight: bold; margin: 4px 0; }
.pic { display: block; background: #000; }
table.zones { border-collapse: collapse; font-size: 9.5pt; margin-top: 4px; }
table.zones td { padding: 1px 6px 1px 0; }
.swatch { display: inline-block; width: 14px; height: 14px; border: 1px solid #888; vertical-align: middle; }
.de { text-align: right; font-variant-numeric: tabular-nums; }
.frame { display: block; background: #000; }
.controls { margin-top: 12px; max-width: 600px; }
.controls label { display: grid; grid-template-columns: 5em 1fr 6em; align-items: center; gap: 10px; margin: 6px 0; }
input[type=range] { width: 100%; }
.value { font-variant-numeric: tabular-nums; }
.small { font-size: 9pt; color: #aaa; }
"""

SCRIPT = """
const P = %(data)s;
const pupil = document.getElementById("pupil"), gaze = document.getElementById("gaze");
function nearest(list, v) {
  let best = 0;
  list.forEach((x, i) => { if (Math.abs(x - v) < Math.abs(list[best] - v)) best = i; });
  return best;
}
function show() {
  const p = P.pupils[+pupil.value], g = P.gazes[+gaze.value];
  document.getElementById("eye").src = P.eye[pupil.value][gaze.value];
  document.getElementById("prosthesis").src = P.prosthesis[gaze.value];
  document.getElementById("pupil-value").textContent = p.toFixed(1) + " mm";
  document.getElementById("gaze-value").textContent = g === 0 ? "ahead" :
      Math.abs(g) + "\\u00b0 " + (g < 0 ? "left" : "right");
  return "pupil=" + p + "&gaze=" + g;
}
function fromHash() {
  const h = new URLSearchParams(location.hash.slice(1));
  if (h.has("pupil") && isFinite(parseFloat(h.get("pupil")))) pupil.value = nearest(P.pupils, parseFloat(h.get("pupil")));
  if (h.has("gaze") && isFinite(parseFloat(h.get("gaze")))) gaze.value = nearest(P.gazes, parseFloat(h.get("gaze")));
  show();
}
function moved() { history.replaceState(null, "", "#" + show()); }
pupil.addEventListener("input", moved);
gaze.addEventListener("input", moved);
window.addEventListener("hashchange", fromHash);
fromHash();
"""


def _hex(linear) -> str:
    return mixing.srgb_hex(srgblib.linear_to_srgb(np.clip(np.asarray(linear, np.float64), 0.0, 1.0)))


def _column(c: Column, side: int) -> str:
    e = html.escape
    rows = []
    for z, _, _ in photograph.ZONES:
        de = ("" if c.delta_e is None else f'<td class="de">&Delta;E00 {c.delta_e[z]:.1f}</td>')
        rows.append(f'<tr><td><span class="swatch" style="background:{_hex(c.zones[z])}"></span></td>'
                    f'<td>{e(z)}</td>{de}</tr>')
    shown = max(side, 200)
    return (f'<figure><figcaption>{e(c.title)}</figcaption>'
            f'<img class="pic" src="{e(c.image)}" width="{shown}" height="{shown}" alt="{e(c.title)}">'
            f'<table class="zones">{"".join(rows)}</table></figure>')


def _page(recipe: Recipe, photo: str, columns: List[Column], side: int, frame_size: int, flip: bool,
          painted_pupil: float) -> str:
    e = html.escape
    data = {"pupils": list(PUPILS), "gazes": list(GAZES),
            "eye": [[frame_name("eye", p, g) for g in GAZES] for p in PUPILS],
            "prosthesis": [frame_name("prosthesis", None, g) for g in GAZES]}
    start_p, start_g = min(range(len(PUPILS)), key=lambda i: abs(PUPILS[i] - painted_pupil)), GAZES.index(0.0)
    orientation = ("The renders are mirrored left-right: the prosthesis is for the other eye, and is shown "
                   "in the photographed eye's orientation." if flip else
                   "The renders are shown as the recipe's eye is seen, not mirrored.")
    shown = max(frame_size, 256)       # shown at least 256 px across: the 192 px previews enlarged by a third
    ticks = lambda values, fmt: "".join(f'<option value="{i}" label="{fmt(v)}"></option>' for i, v in enumerate(values))
    return f"""<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8">
<title>{e(recipe.name)}: the prototype beside the fellow eye</title>
<style>{CSS}</style></head>
<body>
<h1>{e(recipe.name)}: the prototype beside the fellow eye</h1>
<p class="sub">The photo {e(photo)}, and the recipe rendered as a living eye and as the prosthesis, each
cut round its iris at the photo's iris size ({side} px across). {orientation} Under each picture, the
colour of each zone (pupil to limbus, measured as <code>match</code> measures); under the renders, how far
each is from the photo's in CIEDE2000 (about 1 is just noticeable side by side).</p>
<div class="row">{"".join(_column(c, side) for c in columns)}</div>
<h2>The prototype moving</h2>
<p class="sub">Frames rendered by POV-Ray ({frame_size} px). The living eye's pupil narrows and widens
with the light; the prosthesis's pupil is painted ({painted_pupil:g} mm) and stays as it is.</p>
<div class="row">
<figure><figcaption>living eye</figcaption><img id="eye" class="frame" src="{e(data['eye'][start_p][start_g])}"
 width="{shown}" height="{shown}" alt="the living eye"></figure>
<figure><figcaption>prosthesis</figcaption><img id="prosthesis" class="frame" src="{e(data['prosthesis'][start_g])}"
 width="{shown}" height="{shown}" alt="the prosthesis"></figure>
</div>
<div class="controls">
<label>pupil <input id="pupil" type="range" min="0" max="{len(PUPILS) - 1}" step="1" value="{start_p}" list="pupil-ticks">
<span id="pupil-value" class="value">{PUPILS[start_p]:.1f} mm</span></label>
<label>gaze <input id="gaze" type="range" min="0" max="{len(GAZES) - 1}" step="1" value="{start_g}" list="gaze-ticks">
<span id="gaze-value" class="value">ahead</span></label>
<datalist id="pupil-ticks">{ticks(PUPILS, lambda v: f"{v:g} mm")}</datalist>
<datalist id="gaze-ticks">{ticks(GAZES, lambda v: f"{v:+g}")}</datalist>
<p class="small">Link to a frame: index.html#pupil=MM&amp;gaze=DEGREES (gaze &minus; is to the left as seen).</p>
</div>
<script>{SCRIPT % {"data": json.dumps(data)}}</script>
</body></html>
"""
