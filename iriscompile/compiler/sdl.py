"""Emit a Scene as POV-Ray SDL: data in, text out.

The scene file only *calls* the macros of `templates/iriscompile.inc` with numbers and file names;
how a layer is shaded lives there. Output is deterministic: fixed number formats, stable order, no
dates or absolute paths (the library folders are passed to povray with +L).

No text from a recipe reaches the SDL except through `string` (file names from a closed alphabet)
and `comment` (labels reduced to a harmless alphabet): a recipe cannot inject SDL. Those and the
other pieces (`preamble`, `camera`, `cone_array`, `eye_arrays`) are public: the label scene of
groundtruth.py is built from them, and the caller (pipeline.emit) picks which emitter runs.
"""
from __future__ import annotations

import re
from typing import Iterable, List, Optional, Sequence

from iriscompile import __version__
from iriscompile.eye.composite import PAINT_THRESHOLD, limbus_ramp_start
from iriscompile.eye.geometry import PUPIL_MARGIN_MM
from iriscompile.model import RGB, SCLERA_SPAN_MM, TEAR_IOR, Cone, Scene, SphereZone

VESSEL_COLOUR = (0.35, 0.03, 0.025)    # linear rgb of the sclera's blood vessels

# a leading '/' only for texture files the user allowed with --allow-path
SAFE_FILE = re.compile(r"^/?[A-Za-z0-9._-]+(/[A-Za-z0-9._-]+)*$")


def num(v: float) -> str:
    s = f"{v:.6f}"
    return "0.000000" if s == "-0.000000" else s


def vec(v: Sequence[float]) -> str:
    return "<" + ", ".join(num(x) for x in v) + ">"


def rgb(c: RGB) -> str:
    return "rgb " + vec(c)


def string(s: str) -> str:
    if not SAFE_FILE.match(s) or ".." in s.split("/"):
        raise ValueError(f"unsafe file name for SDL: {s!r}")
    return '"' + s + '"'


def comment(s: str) -> str:
    return re.sub(r"[^A-Za-z0-9 ._#+()-]", "_", s)[:80]


def cone_array(name: str, cones: Iterable[Cone]) -> str:
    cones = list(cones)
    rows = ",\n  ".join("{" + ", ".join(num(x) for x in (c.z0, c.r0, c.z1, c.r1)) + "}" for c in cones)
    return f"#declare {name} = array[{len(cones)}][4] {{\n  {rows}\n}};\n"


def preamble(scene: Scene) -> str:
    """#version, global settings and the iris radius the macros need, before any #include."""
    return ("#version 3.7;\n"
            "global_settings {\n  assumed_gamma 1.0\n"
            f"  max_trace_level {scene.max_trace_level}\n"
            "  adc_bailout 0   // the default 1/255 returns black behind many transparent layers\n}\n\n"
            f"#declare IC_IrisRadius = {num(scene.iris_radius)};\n"
            f"#declare IC_PaintThreshold = {num(PAINT_THRESHOLD)};   // composite.PAINT_THRESHOLD: equation (2)'s knee\n")


def camera(c) -> str:
    # `sky` only for a turned eye (a gaze): the front and oblique views keep their SDL unchanged
    sky = "" if tuple(c.sky) == (0.0, 1.0, 0.0) else f"  sky {vec(c.sky)}\n"
    return ("camera {\n  perspective\n"
            f"  location {vec(c.location)} * IC_Unit\n"
            f"  right x * {num(c.width / c.height)}\n  up y\n{sky}"
            f"  angle {num(c.angle)}\n"
            f"  look_at {vec(c.look_at)} * IC_Unit\n}}\n\n")


def surface(name: str, sphere: Optional[SphereZone], cones: Iterable[Cone]) -> str:
    """`#declare name` as the smooth sphere zone when there is one, else as the chain of cones."""
    if sphere is not None:
        return (f"#declare {name} = IC_SphereZone({num(sphere.centre_z)}, {num(sphere.radius)}, "
                f"{num(sphere.z0)}, {num(sphere.z1)});\n")
    # no semicolon: after this macro (its body ends in #end) povray 3.7 takes one for a syntax error
    return cone_array(name + "_Cones", cones) + f"#declare {name} = IC_Revolution({name}_Cones)\n"


def eye_arrays(scene: Scene) -> str:
    """The surfaces of the parts every scene of an eye shares: sclera and corneal front (smooth
    spheres, or a custom profile's cones), the anterior chamber's cones (and the aqueous's, when its
    index differs), the black behind the pupil."""
    out = [surface("IC_Sclera_Surface", scene.sclera_sphere, scene.sclera),
           surface("IC_Cornea_Surface", scene.cornea_sphere, scene.cornea_front),
           cone_array("IC_Chamber_Back", scene.chamber_back),
           cone_array("IC_Chamber_Rim", scene.chamber_rim),
           cone_array("IC_Pupil_Backstop", scene.pupil_backstop)]
    if scene.aqueous is not None:
        front, back, rim = scene.aqueous
        out += [cone_array("IC_Aqueous_Front", front), cone_array("IC_Aqueous_Back", back),
                cone_array("IC_Aqueous_Rim", rim)]
    return "".join(out)


def chamber_calls(scene: Scene, cornea: str = "IC_Cornea", aqueous: str = "IC_Aqueous") -> str:
    """The calls that place the anterior chamber (and the aqueous inside it)."""
    if not scene.show_cornea:
        return ""
    out = f"  {cornea}(IC_Cornea_Surface, IC_Chamber_Back, IC_Chamber_Rim, {num(scene.cornea_ior)})\n"
    if scene.aqueous is not None:
        out += f"  {aqueous}(IC_Aqueous_Front, IC_Aqueous_Back, IC_Aqueous_Rim, {num(scene.aqueous_ior)})\n"
    return out


def light_calls(scene: Scene) -> str:
    """The scene's lights (and their emissive panels), as IC_Light places them."""
    return "".join(f"IC_Light({vec(light.location)}, {rgb(light.colour)}, {num(light.size)}, {light.samples}, "
                   f"{'true' if light.panel else 'false'})\n" for light in scene.lights)


def lids_args(scene: Scene) -> str:
    """The numbers of IC_LidsShape for the scene's lids (model.Lids)."""
    d = scene.lids
    return ", ".join(num(v) for v in (d.centre_z, d.inner, d.outer, d.face_z, d.upper_centre, d.upper_radius,
                                     d.lower_centre, d.lower_radius, d.turn[0], d.turn[1]))


def meniscus_args(scene: Scene) -> str:
    """IC_TearMeniscus's arguments: its points, radius and shell, the lids' turn and the tears' ior
    (the same in the picture and in the highlight pass)."""
    lids = scene.lids
    return (f"IC_Meniscus_Points, {num(lids.meniscus_radius)}, {num(lids.meniscus_shell)}, {turn_args(scene)}, "
            f"{num(TEAR_IOR)}")


def lash_array(scene: Scene) -> str:
    """`#declare IC_Lash_Points`, the lashes' polylines (model.Lids.lashes) as a two-dimensional
    array, lash by point; empty without lashes (IC_LashesShape cannot be an empty union)."""
    lashes = scene.lids.lashes if scene.lids is not None else ()
    if not lashes:
        return ""
    rows = ",\n  ".join("{" + ", ".join("<" + ", ".join(f"{v:.4f}" for v in p) + ">" for p in lash) + "}"
                        for lash in lashes)
    return f"#declare IC_Lash_Points = array[{len(lashes)}][{len(lashes[0])}] {{\n  {rows}\n}};\n"


def meniscus_array(scene: Scene) -> str:
    """`#declare IC_Meniscus_Points`, the tear meniscus's two polylines (model.Lids.meniscus)."""
    rows = ",\n  ".join("{" + ", ".join("<" + ", ".join(f"{v:.4f}" for v in p) + ">" for p in line) + "}"
                        for line in scene.lids.meniscus)
    return (f"#declare IC_Meniscus_Points = array[{len(scene.lids.meniscus)}][{len(scene.lids.meniscus[0])}] "
            f"{{\n  {rows}\n}};\n")


def turn_args(scene: Scene) -> str:
    """The lids' frame, as every macro that draws a part of them takes it: C, Yaw, Pitch."""
    d = scene.lids
    return ", ".join(num(v) for v in (d.centre_z, d.turn[0], d.turn[1]))


def caruncle_args(scene: Scene) -> str:
    """The numbers of IC_CaruncleShape: centre, semi-axes, the lids' frame."""
    centre, radii = scene.lids.caruncle
    return f"{vec(centre)}, {vec(radii)}, {turn_args(scene)}"


def lashes_args(scene: Scene) -> str:
    """The numbers of IC_LashesShape after its points: radii, and the lids' turn (as lids_args)."""
    d = scene.lids
    return ", ".join(num(v) for v in (d.lash_radii[0], d.lash_radii[1], d.centre_z, d.turn[0], d.turn[1]))


def emit(scene: Scene) -> str:
    out: List[str] = []
    w = out.append
    w(f"// Generated by iriscompile {__version__} from recipe '{comment(scene.name)}' "
      f"(resolved recipe hash {scene.source_hash}). Do not edit: edit the recipe.\n")
    w("// Lengths are millimetres; the eye is scaled by IC_Unit. Macros: templates/iriscompile.inc\n")
    w(preamble(scene))
    w("#include \"iriscompile.inc\"\n\n")
    w(camera(scene.camera))
    w(light_calls(scene))
    w("IC_Environment()\n\n")

    w(eye_arrays(scene))
    w(lash_array(scene))
    if scene.lids is not None:
        w(meniscus_array(scene))
    w("\n")
    w("union {\n")
    vessels = string(scene.sclera_vessels) if scene.sclera_vessels else '""'
    b = scene.base
    root_z = max(c.z1 for c in b.cones)
    sclera = "IC_ProsthesisSclera" if scene.prosthesis else "IC_Sclera"   # PMMA under a clear coat
    w(f"  {sclera}(IC_Sclera_Surface, {rgb(scene.sclera_colour)}, {vessels}, {num(SCLERA_SPAN_MM)}, "
      f"{rgb(VESSEL_COLOUR)}, {num(root_z)})\n")
    w(chamber_calls(scene))
    w("  IC_PupilBackstop(IC_Pupil_Backstop)\n")
    if not scene.base_in_composite:
        w("\n  // Base layer (opaque)\n")
        w("  " + cone_array("IC_Base_Cones", b.cones).replace("\n  ", "\n    "))
        w(f"  IC_BaseLayer(IC_Base_Cones, {string(b.mask.file)}, {num(b.mask.rotate)}, {rgb(b.colour)}, "
          f"{rgb(b.under)})\n")
    for layer in scene.layers:
        name = f"IC_Layer_{layer.number:03d}"
        w(f"\n  // Layer {layer.number}: {comment(layer.label)}\n")
        w("  " + cone_array(name, layer.cones).replace("\n  ", "\n    "))
        m1 = layer.masks[0]
        m2 = layer.masks[1] if len(layer.masks) > 1 else None
        w(f"  IC_PaintedLayer({name}, {string(m1.file)}, {num(m1.rotate)}, "
          f"{string(m2.file) if m2 else chr(34) * 2}, {num(m2.rotate) if m2 else num(0)}, "
          f"{rgb(layer.colour)}, {num(layer.opacity)})\n")
    for comp in scene.composites:
        name = f"IC_Group_{comp.first:03d}_{comp.last:03d}"
        base = "the base and " if comp is scene.composites[0] and scene.base_in_composite else ""
        w(f"\n  // {base}layers {comp.first}-{comp.last}, pre-composited in 2D (equations 1 and 2)\n")
        w("  " + cone_array(name, comp.cones).replace("\n  ", "\n    "))
        w(f"  IC_CompositeLayer({name}, {string(comp.image)}, {string(comp.shadow)})\n")
    w("\n  // Limbus: blends the iris into the sclera\n")
    w("  " + cone_array("IC_Limbus_Cones", scene.limbus).replace("\n  ", "\n    "))
    w(f"  IC_Limbus(IC_Limbus_Cones, {num(limbus_ramp_start(scene))}, {num(scene.limbus_outer)}, "
      f"{rgb(scene.limbus_colour)})\n")
    pm = scene.pupil_margin
    w("  // Pupillary margin, softened\n")
    w("  " + cone_array("IC_Pupil_Cone", [pm]).replace("\n  ", "\n    "))
    if scene.pupil_margin_mask:
        w(f"  IC_PupilMarginMap(IC_Pupil_Cone, {string(scene.pupil_margin_mask)})\n")
    else:
        w(f"  IC_PupilMargin(IC_Pupil_Cone, {num(scene.pupil_radius)}, {num(PUPIL_MARGIN_MM)})\n")
    if scene.lids is not None:
        w("\n  // The eyelids and the skin round the eye\n")
        w(f"  IC_Lids({lids_args(scene)}, {rgb(scene.lids.colour)}, {scene.lids.seed})\n")
        if scene.lids.lashes:
            w(f"  IC_Lashes(IC_Lash_Points, {lashes_args(scene)}, {rgb(scene.lids.lash_colour)})\n")
        w(f"  IC_Caruncle({caruncle_args(scene)}, {rgb(scene.lids.caruncle_colour)}, {scene.lids.seed})\n")
        w(f"  IC_TearMeniscus({meniscus_args(scene)})\n")
    w("  scale IC_Unit\n}\n")
    return "".join(out)


def frame_switch(pass_files: Sequence[str]) -> str:
    """The scene of several passes rendered as one animation: frame k (POV-Ray's `frame_number`,
    1-based) includes the k-th pass's own scene file, unchanged. Every frame is parsed afresh, so
    nothing one pass declares reaches another, and a pass renders as it does alone."""
    out = [f"// {len(pass_files)} passes in one povray run, one frame each (iriscompile {__version__})\n",
           "#version 3.7;\n#switch (frame_number)\n"]
    for k, name in enumerate(pass_files, 1):
        out.append(f"  #case ({k})\n    #include {string(name)}\n  #break\n")
    out.append('  #else\n    #error "iriscompile: a frame with no pass"\n#end\n')
    return "".join(out)
