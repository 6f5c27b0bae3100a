"""One `match` from start to end: the photo read and white balanced, the eye found and measured,
the recipe fitted, the paint table, and the files written (the recipe with its commented header,
the optional contact sheet and JSON report). Each line of the report is handed to `say` as soon as
it is known (the fit takes a minute; the user sees the circles first)."""
from __future__ import annotations

import json
import os
import re
from dataclasses import dataclass
from typing import Callable, List, Optional, Sequence, Tuple

import numpy as np

from iriscompile.colour import kubelka_munk as km
from iriscompile.colour import mixing
from iriscompile.colour.mixing import delta_e, linear_to_lab
from iriscompile.colour.srgb import linear_to_srgb
from iriscompile.diagnostics import UserError
from iriscompile.files.store import claim, write_text
from iriscompile.match import fit, measure, photograph, sheet
from iriscompile.match.plan import palette_with, pupil_note, recipe_text, style_of
from iriscompile.pipeline import load_palette


@dataclass(frozen=True)
class MatchResult:
    """What a match made: the report's lines, the figures of the JSON report, and the fit."""
    lines: List[str]
    data: dict
    plan: object
    rounds: list
    kept: int           # index of the render kept (the lowest score)


def recipe_name(path: str) -> str:
    """The recipe's name from its file name: lower-case, the recipe language's characters only."""
    stem = os.path.splitext(os.path.basename(path))[0].lower()
    name = re.sub(r"[^a-z0-9._-]+", "-", stem).strip("-._") or "matched"
    return name[:80]


def match_photo(photo: str, output: str, *, sheet_path: Optional[str] = None, json_path: Optional[str] = None,
                palette_path: Optional[str] = None, pupil=None, iris=None,
                white: Optional[Tuple[float, float]] = None, rounds: Optional[int] = None,
                say: Callable[[str], None] = print,
                progress: Optional[Callable[[str], None]] = None) -> MatchResult:
    """Match `photo` and write the recipe to `output` (and the sheet, the JSON report when named)."""
    # every output is claimed before the fit: none may be an input or another output, and its
    # folder must exist (a missing --sheet folder is not found out after a minute of fitting)
    claim([photo] + ([palette_path] if palette_path else []), [output, sheet_path, json_path])
    for out_path in (output, sheet_path, json_path):
        if out_path and not os.path.isdir(os.path.dirname(os.path.abspath(out_path))):
            raise UserError(f"{out_path}: the folder {os.path.dirname(out_path) or '.'} does not exist")
    lines: List[str] = []

    def line(text: str) -> None:
        lines.append(text)
        say(text)

    palette = load_palette(palette_path)
    image = photograph.read_photo(photo)
    h, w = image.shape[:2]
    line(f"photo: {photo}, {w}x{h} px")
    gains = None
    if white:
        reference = photograph.patch_colour(image, *white)
        gains = photograph.white_gains(reference)
        image = image * gains
        line(f"white balance: the pixel {white[0]:g},{white[1]:g} made neutral "
             f"(gains R {gains[0]:.3f}, G {gains[1]:.3f}, B {gains[2]:.3f})")
    else:
        line("white balance: the photo's own (no --white reference given)")
    try:
        reading = measure.read_iris(image, pupil, iris)
    except UserError as e:
        if not sheet_path:
            raise
        # what the user needs next is the limbus's pixels: the sheet becomes the photo with a grid
        sheet.write_grid_sheet(sheet_path, image)
        raise UserError(e.message, (e.hint + "; " if e.hint else "") +
                        f"{sheet_path} shows the photo with a pixel grid to read them off") from None
    d, mask, m = reading.detection, reading.mask, reading.measurement
    for which, c in (("pupil", d.pupil), ("iris", d.iris)):
        how = d.source(which)
        if how == "assumed":
            where = "given" if "iris" in d.given else "found"
            mm = photograph.pupil_mm(c.r / d.iris.r)
            size = (f"{mm:.0f} mm, a pupil in visible light" if abs(mm - measure.DAYLIGHT_PUPIL_MM) < 0.05
                    else "the model's size")
            how = (f"assumed: no pupil edge shows inside the {where} iris (a dark iris in visible light, or a "
                   f"reflection over the pupil); a concentric pupil of {size}, which --pupil X,Y,R replaces")
        line(f"{which}: centre {c.x:.1f},{c.y:.1f} radius {c.r:.1f} px ({how})")
    if d.confidence is not None:
        shape = (f"; off-axis: the limbus is an ellipse {d.iris_axes[0]:.1f} x {d.iris_axes[1]:.1f} px at "
                 f"{d.iris_axes[2]:.0f} deg, read on that ellipse and painted as the circle of its area" if d.iris_axes else "")
        line(f"eye: confidence {d.confidence:.2f} ({d.how}){shape}")
    line(f"usable iris: {mask.share:.0%} (eyelids {mask.eyelid:.0%}, highlights {mask.highlight:.0%}, "
         f"unlike the iris {mask.outlier:.0%}, outside the photo {mask.outside:.0%}; "
         f"at least {photograph.MIN_USABLE:.0%} is needed)")
    chroma = np.hypot(*linear_to_lab(reading.annulus[mask.usable])[:, 1:].T)
    if chroma.size and float(np.median(chroma)) < GREY_CHROMA:
        line(f"note: the iris shows no colour (median chroma {float(np.median(chroma)):.1f}; a greyscale or "
             "NIR photo?): the recipe matches its greys, not the eye's colours")
    name = recipe_name(output)
    seed = sum((i + 1) * ord(ch) for i, ch in enumerate(name)) % 100000
    plan, fitted, kept = fit.fit(reading, palette, name, seed, rounds=rounds or fit.ROUNDS, progress=progress)
    best = fitted[kept]
    rm = best.reading.measurement
    line(f"pattern: radial energy share {m.radial_share:.2f} (render {rm.radial_share:.2f}), "
         f"frequency {m.frequency:.1f} cycles per iris radius (render {rm.frequency:.1f}), "
         f"aligned with the axes {m.alignment:.2f} (render {rm.alignment:.2f})")
    line(f"texture: contrast {m.contrast:.1f} L*, fibre ratio {m.fibre_ratio:.2f}, grain {m.grain_deg:.1f} deg "
         f"-> first {style_of(m)} style; {plan.style} style chosen by colour and pattern, {plan.family} base")
    line("")
    table = _paint_table(line, m, palette, plan)
    line("")
    scores = ", ".join(f"{r.score:.2f}" for r in fitted)
    distances = ", ".join(f"{r.pattern:.2f}" for r in fitted)
    line(f"refinement: {len(fitted)} renders, RMS dE00 over the zones and dominant colours {scores}; pattern "
         f"distance from the photo's {distances}; kept render {kept + 1} (colour + {fit.PATTERN_WEIGHT:g} x pattern)")
    line("render of the recipe vs photo, dE00: " + ", ".join(f"{z} {e:.1f}" for z, e in best.zone_de.items()))
    sclera = _sclera_report(reading, best.reading, plan)
    if sclera:
        how = (f"fitted: the recipe paints it {plan_sclera}" if (plan_sclera := sclera.get("paint"))
               else "measured; the recipe keeps the default sclera")
        line(f"sclera beside the limbus: photo {sclera['photo']}, render {sclera['render']}, dE00 "
             f"{sclera['delta_e']:.1f} ({how})")
    write_text(output, recipe_text(plan, _header(photo, reading, plan, best, gains)))
    line(f"wrote {output} ({len(plan.layers)} layers over the base)")
    if sheet_path:
        sheet.write_sheet(sheet_path, image, reading, best,
                          title=f"{os.path.basename(photo)} -> {os.path.basename(output)}")
        line(f"wrote {sheet_path}")
    data = {"circles": {"pupil": [d.pupil.x, d.pupil.y, d.pupil.r], "iris": [d.iris.x, d.iris.y, d.iris.r],
                        "given": list(d.given), "pupil_assumed": d.pupil_assumed},
            "detection": {"confidence": d.confidence, "how": d.how,
                          "iris_ellipse": list(d.iris_axes) if d.iris_axes else None,
                          "checks": [{"check": k, "value": v if v == v else None, "passed": ok}
                                     for k, v, ok in d.checks]},
            "mask": {"usable": mask.share, "eyelids": mask.eyelid, "highlights": mask.highlight,
                     "unlike": mask.outlier, "outside": mask.outside},
            "white_gains": None if gains is None else [float(g) for g in gains],
            "style": plan.style, "family": plan.family, "colours": table,
            "pattern": {"photo": {"radial_share": m.radial_share, "frequency": m.frequency,
                                  "alignment": m.alignment, "fibre_ratio": m.fibre_ratio},
                        "render": {"radial_share": rm.radial_share, "frequency": rm.frequency,
                                   "alignment": rm.alignment, "fibre_ratio": rm.fibre_ratio}},
            "rounds": [{"zone_delta_e": r.zone_de, "rms": r.score, "pattern_distance": r.pattern} for r in fitted],
            "kept": kept + 1, "sclera": sclera, "recipe": output}
    if json_path:
        write_text(json_path, json.dumps(data, indent=1) + "\n")
    return MatchResult(lines, data, plan, fitted, kept)


GREY_CHROMA = 3.0     # CIELAB C*: below it in most of the iris, the photo has no colour to match


def _sclera_report(photo: measure.Reading, render: measure.Reading, plan) -> Optional[dict]:
    """The sclera's colour beside the limbus in the photo and in the kept render (sRGB hex), their
    CIEDE2000, and the sclera paint the recipe was given (None: the default)."""
    if photo.sclera is None or render.sclera is None:
        return None
    a, b = np.asarray(photo.sclera), np.asarray(render.sclera)
    hexes = [mixing.srgb_hex(tuple(linear_to_srgb(np.clip(v, 0, 1)))) for v in (a, b)]
    return {"photo": hexes[0], "render": hexes[1],
            "delta_e": round(float(delta_e(linear_to_lab(a), linear_to_lab(b))), 2),
            "paint": mixing.srgb_hex(plan.sclera_srgb) if plan.sclera_srgb is not None else None}


def _paint_table(line, m, palette, plan) -> list:
    """Report what to mix for each measured colour (and the paints the recipe adds); the rows for JSON."""
    line("what to mix, as paint mixes (Kubelka-Munk), and its dE00 from the measured colour in daylight (D65), "
         "under tungsten (A) and fluorescent light (F11):")
    line(f"{'colour':<16} {'measured':<9} {'cover':>5}  {'what to mix':<44} {'D65':>5} {'A':>5} {'F11':>5}")
    covers = {f"dominant {i + 1}": d_.coverage for i, d_ in enumerate(m.dominant)}
    table = []
    for row in km.paint_table(fit.measured_colours(m), palette_with(palette, {})):
        cover = f"{covers[row.label]:.0%}" if row.label in covers else ""
        flag = "" if row.mix.reachable else "  out of reach: add a paint"
        if row.mix.reachable and row.flagged:
            flag = f"  past {km.METAMERISM_DE:g} under " + ", ".join(row.flagged)
        line(f"{row.label:<16} {row.measured:<9} {cover:>5}  {row.mix.describe():<44} {row.mix.delta_e:5.1f} "
             f"{row.by_light['A']:5.1f} {row.by_light['F11']:5.1f}{flag}")
        table.append({"colour": row.label, "measured": row.measured, "coverage": covers.get(row.label), **row.json()})
    for label, mix in plan.proposals:
        paint_name = "match_" + label.replace(" ", "_")
        line(f"no pair of paints reaches the {label} within dE00 {mixing.REACHABLE_DE:g} by the renderer's HSL rule "
             f"(best {mix.delta_e:.1f}): "
             f"add a paint {paint_name}: \"{mixing.srgb_hex(plan.extra_paints[paint_name])}\" to the palette "
             f"(the recipe does)")
    return table


def _hex(linear) -> str:
    return mixing.srgb_hex(mixing.lab_to_srgb(mixing.linear_to_lab(linear)))


def _header(photo: str, reading, plan, best, gains) -> Sequence[str]:
    """The recipe's comment header: how it was matched, what was measured, how close it came."""
    d, m = reading.detection, reading.measurement
    lines = [f"{plan.name}: matched by `iriscompile match {os.path.basename(photo)}` from the photograph.",
             f"Pupil {d.pupil.text()} and iris {d.iris.text()} (x,y,radius in px); "
             f"{reading.mask.share:.0%} of the iris was usable.",
             "White balance: " + ("a grey/white reference in the photo." if gains is not None
                                  else "the photo's own (no --white)."),
             "Measured in linear light on the unwrapped iris, pupil to limbus (as sRGB hex):"]
    for z, c in m.zones.items():
        lines.append(f"  {z:<15} {_hex(c)}")
    for i, dom in enumerate(m.dominant):
        lines.append(f"  dominant {i + 1}      {_hex(dom.linear)}  {dom.coverage:.0%} of the iris, {dom.grain}")
    if plan.photo_pupil_mm is not None:
        lines += pupil_note(plan, plan.photo_pupil_mm)
    lines += [f"Style {plan.style} (chosen by the render's colours and pattern: the photo's radial energy share "
              f"{m.radial_share:.2f}, frequency {m.frequency:.1f} cycles per iris radius), base family {plan.family}.",
              "Each layer's colour was solved so that the render matches those zones, then mixed from the",
              "palette; the render of this recipe differs from the photo by dE00 " +
              ", ".join(f"{z} {e:.1f}" for z, e in best.zone_de.items() if z in m.thirds) + ".",
              "Check it: iriscompile render THIS.yaml -o eye.png; adjust a layer's opacity or paints freely.", ""]
    return lines
