"""Resolve (lower) a validated Recipe into a Scene: paints mixed to linear colours, components to
texture files, the profile to cones, layers to stacked cones, limbus and pupil-margin cones, cornea,
lights and camera.  After this point nothing refers to YAML any more.
"""
from __future__ import annotations

import hashlib
import json
import math
import os
import random
from dataclasses import fields, is_dataclass, replace
from typing import List, Optional, Tuple

from iriscompile.eye import dilation, geometry
from iriscompile.colour import kubelka_munk, paint
from iriscompile.files import places
from iriscompile.diagnostics import Diagnostic, RecipeError, UserError
from iriscompile.textures.identity import eye_seed, layer_pattern_seed
from iriscompile.model import FRAME_MM, LID_WIDTH_MM, LOWER_LID_RANGE_MM, MAX_GAZE_DEG, UPPER_LID_RANGE_MM, Lids, LidsSpec, PMMA_IOR, RGB, SUBJECTS, BaseLayer, Camera, ColourSpec, GeometrySpec, Light, Mask, Options, PaintedLayer, PupilShape, Recipe, Scene

CAMERA_DISTANCE_MM = 70.0
OBLIQUE_DEGREES = 40.0
SCLERA_VESSELS = "sclera-vessels.png"     # the library texture of the sclera's blood vessels
LIVING_SCLERA_SRGB = (0.90, 0.88, 0.85)   # a living sclera, when the recipe names no colour
PMMA_SCLERA_SRGB = (0.93, 0.92, 0.89)     # a prosthesis's white PMMA shell, when the recipe names none


def mix(recipe: Recipe, spec: ColourSpec) -> RGB:
    """The layer colour in sRGB: one paint, or two mixed by the recipe's `mixing:` rule: in HSL
    (paper 3.2, the default) or by Kubelka-Munk (what the paint gives)."""
    a = recipe.paint(spec.paints[0]).srgb
    if len(spec.paints) == 1:
        return a
    return kubelka_munk.mix(a, recipe.paint(spec.paints[1]).srgb, spec.ratio, recipe.mixing)


def mix_nir(recipe: Recipe, spec: ColourSpec) -> float:
    a = recipe.paint(spec.paints[0]).nir
    if len(spec.paints) == 1:
        return a
    return a + spec.ratio * (recipe.paint(spec.paints[1]).nir - a)


def plain(o):
    """What dataclasses.asdict gives for recipe_hash's JSON, without its deep copy of every leaf
    (a data-set item's three scenes spent ~0.02 CPU-s in asdict): a dataclass as a dict of its
    fields, tuples and lists as lists (JSON writes them alike), dicts by their items, the rest as
    it is. tests/test_sdl.py checks the JSON against asdict's."""
    if is_dataclass(o) and not isinstance(o, type):
        return {f.name: plain(getattr(o, f.name)) for f in fields(o)}
    if isinstance(o, (list, tuple)):
        return [plain(v) for v in o]
    if isinstance(o, dict):
        return {plain(k): plain(v) for k, v in o.items()}
    return o


# The last recipe hashed and its hash: a catalog item's three scenes (image, NIR, label) each hash
# the one Recipe they are resolved from (frozen, all the way down: tuples, not lists).
# One tuple, replaced whole, so that a thread reads a recipe with its own hash.
_last_hash: tuple = (None, "")


def recipe_hash(recipe: Recipe) -> str:
    """A hash of the resolved recipe (its meaning, not its formatting or file location)."""
    global _last_hash
    last = _last_hash
    if last[0] is recipe:
        return last[1]
    h = _recipe_hash(recipe)
    _last_hash = (recipe, h)
    return h


def _recipe_hash(recipe: Recipe) -> str:
    data = plain(recipe)
    data["path"] = ""
    if data["mixing"] == "hsl":
        # the default, left out so that every recipe written before `mixing:` existed keeps its
        # hash (it is in each scene's header and the catalog's records)
        del data["mixing"]
    # likewise the later render keys and `sensor:` at their defaults (no gaze, the standard frame, none)
    if tuple(data["render"]["gaze"]) == (0.0, 0.0):
        del data["render"]["gaze"]
    for key in ("frame", "lids"):
        if data["render"][key] is None:
            del data["render"][key]
    if data["sensor"] is None:
        del data["sensor"]

    def strip(o):
        if isinstance(o, dict):
            return {k: strip(v) for k, v in o.items() if k != "pos"}
        if isinstance(o, (list, tuple)):
            return [strip(v) for v in o]
        return o

    text = json.dumps(strip(data), sort_keys=True, separators=(",", ":"))
    return hashlib.sha256(text.encode()).hexdigest()[:16]


class TexturePicker:
    """Chooses library textures: a component named by kind gets a variant of the layer's style,
    picked by the layer's seed, so the same recipe always gets the same textures."""

    def __init__(self, specs):
        self.specs = list(specs)
        self.by_name = {s.name: s for s in self.specs}

    def variants(self, component: str, style: Optional[str], family: Optional[str] = None,
                 named: bool = False):
        """The library's maps of a component (and style, family), sorted by name; with named, also
        those only a layer naming them paints (`pick: named`), which the seed never picks."""
        out = [s for s in self.specs if s.component == component
               and (style is None or s.style in (style, "any"))
               and (family is None or s.family == family)
               and (named or s.pick == "seed")]
        return sorted(out, key=lambda s: s.name)

    def pick(self, component: str, style: Optional[str], seed: int, family: Optional[str] = None) -> str:
        choices = self.variants(component, style, family) or self.variants(component, None, family)
        if not choices:
            raise RecipeError([Diagnostic(None, f"the texture library has no '{component}' texture",
                                          "check textures/manifest.yaml")])
        return choices[random.Random(seed).randrange(len(choices))].name


def _rotation(seed: int, given: Optional[float]) -> float:
    if given is not None:
        return float(given)
    return round(random.Random(seed * 31 + 7).uniform(0.0, 360.0), 3)


def pattern_seed(recipe: Recipe, picker: "TexturePicker", file: str, seed: int) -> Optional[int]:
    """With `patterns: seeded`, a generated library texture is painted afresh from this seed
    (pipeline.ensure_textures makes it); scans and user files stay as they are."""
    spec = picker.by_name.get(file[:-4]) if file.endswith(".png") else None
    if recipe.patterns != "seeded" or spec is None or spec.is_scan:
        return None
    return layer_pattern_seed(seed, recipe.identity, recipe.seed)


def _mask(recipe: Recipe, picker: "TexturePicker", file: str, rotate: float, seed: int) -> Mask:
    """A layer's map; a seeded one also carries the eye (textures/identity.eye_seed: the recipe's
    seed, with its `identity:` when it names one) whose traits it takes."""
    ps = pattern_seed(recipe, picker, file, seed)
    return Mask(file, rotate, pattern_seed=ps, eye_seed=None if ps is None else eye_seed(recipe.identity, recipe.seed))


def resolve(recipe: Recipe, options: Options = Options(), texture_specs=None) -> Scene:
    if texture_specs is None:
        from iriscompile.textures import load_manifest
        texture_specs = load_manifest()
    picker = TexturePicker(texture_specs)
    g = recipe.geometry
    r = recipe.render
    quality = options.quality or r.quality
    view = options.view or r.view
    lighting = options.lighting or r.lighting
    cornea = r.cornea if options.cornea is None else options.cornea
    width = options.width or r.width
    height = options.height or r.height

    subject = options.as_ or r.as_
    if subject not in SUBJECTS:
        raise UserError(f"--as {subject}: not one of {', '.join(SUBJECTS)}")
    # The prosthesis (what an ocularist makes) differs from the living eye in three ways, and only
    # those: its pupil is painted (the recipe's, fixed: --pupil cannot dilate paint); the cornea and
    # the aqueous are one clear PMMA cap (ior 1.49) sealed over the paint, so there is no aqueous
    # humour; the sclera is a white PMMA shell, its veins under a clear layer (IC_ProsthesisSclera).
    # Cameras, lights, the paint and its depths are the living eye's.
    prosthesis = subject == "prosthesis"
    painted = geometry.resolve_profile(g)
    pupil = pupil_shape(g, replace(options, pupil_diameter=None) if prosthesis else options, painted)
    inner, outer = dilation.edge_extent(pupil)
    eye = geometry.with_pupil(painted, inner, outer)
    kept = [layer for layer in recipe.layers if layer.enabled and options.selection.keeps(layer.number)]
    clearance = geometry.stack_clearance(eye, len(recipe.layers), g.layer_spacing)
    if clearance < 0.02:
        raise RecipeError([Diagnostic(recipe.layers[-1].pos if recipe.layers else None,
                                      f"{len(recipe.layers)} layers {g.layer_spacing} mm apart reach the back "
                                      "of the cornea", "use a smaller layer_spacing")])

    def colour_of(spec: ColourSpec) -> Tuple[RGB, float]:
        nir = mix_nir(recipe, spec)
        if options.nir:
            return (nir, nir, nir), nir      # a reflectance is already linear
        return paint.to_linear(mix(recipe, spec)), nir

    # The base layer (number 0): opaque.
    b = recipe.base
    base_tex = b.texture or picker.pick("base", None, recipe.seed, family=b.family)
    base_colour, base_nir = colour_of(b.colour)
    under_spec = b.under or ColourSpec(("ivory_black",), 0.0, b.pos)
    under_colour, under_nir = colour_of(under_spec)
    base = BaseLayer(geometry.cones_from_profile(geometry.iris_layer_points(eye, 0, g.layer_spacing)),
                     _mask(recipe, picker, base_tex + ".png", _rotation(recipe.seed, None), recipe.seed),
                     base_colour, under_colour,
                     base_nir, under_nir)

    layers: List[PaintedLayer] = []
    # Kept layers keep their depth: removing layer 7 leaves a gap rather than moving 8..N.
    for layer in kept:
        masks = []
        for k, comp in enumerate(layer.components):
            seed = layer.seed * 4 + k
            if comp.file is not None:
                name = comp.file
            elif comp.texture is not None:
                name = comp.texture + ".png"
            else:
                name = picker.pick(comp.kind, layer.style or recipe.style, seed) + ".png"
            masks.append(_mask(recipe, picker, name, _rotation(seed, comp.rotate), seed))
        colour, nir = colour_of(layer.colour)
        pts = geometry.iris_layer_points(eye, layer.number, g.layer_spacing)
        layers.append(PaintedLayer(layer.number, layer.name,
                                   geometry.cones_from_profile(pts), tuple(masks), colour, nir,
                                   layer.opacity))

    top_number = (recipe.layers[-1].number if recipe.layers else 0) + 1
    top_pts = geometry.iris_layer_points(eye, top_number, g.layer_spacing)
    limbus = geometry.limbus_cones(eye, top_pts, g.limbus_width, g.layer_spacing)
    pupil_margin = geometry.pupil_margin_cone(eye, top_pts, g.layer_spacing)
    # Cornea and aqueous humour fill the anterior chamber down to just above the paint (the paper
    # leaves the aqueous out because its index is nearly the cornea's: one dielectric, not a shell).
    gap = g.layer_spacing
    back_pts = geometry.chamber_back(eye, top_pts, limbus, g.layer_spacing, gap)
    chamber_rim = (eye.profile.cornea_front[-1], back_pts[-1])
    aqueous = None
    cornea_ior = PMMA_IOR if prosthesis else g.cornea_ior
    aqueous_ior = cornea_ior if g.aqueous_ior is None or prosthesis else g.aqueous_ior
    if aqueous_ior != cornea_ior:
        aqueous = _aqueous(eye, back_pts, gap)

    default_sclera = PMMA_SCLERA_SRGB if prosthesis else LIVING_SCLERA_SRGB
    sclera_srgb = mix(recipe, recipe.sclera_colour) if recipe.sclera_colour else default_sclera
    sclera_colour = paint.to_linear(sclera_srgb) if not options.nir else (0.85, 0.85, 0.85)

    iris_centre_z = geometry.iris_z_at(eye.profile.iris, eye.pupil_radius)
    camera = _camera(view, width, height, iris_centre_z, r.frame or FRAME_MM)
    lights = _lights(quality, lighting, camera)
    # --gaze turns the eye; without it, the recipe's `render: gaze:` (a catalog item's axis)
    gaze = _gaze(options.gaze if tuple(options.gaze) != (0.0, 0.0) else r.gaze)
    if gaze != (0.0, 0.0):
        camera, lights = _gazed(camera, lights, gaze, geometry.rotation_centre_z(g))
    lids = _lids(recipe, r.lids, gaze, geometry.rotation_centre_z(g), iris_centre_z, options.nir) if r.lids else None
    # Final: adaptive antialiasing at 0.6, so that it follows edges (the cornea's rim and
    # catch-lights, vessels, the strongest paint) rather than every step of the filtered paint
    # (at 512 px, 0.3 traced 1.5 extra samples per pixel, 0.6 traces 0.25).
    antialias = {"draft": 0.0, "preview": 0.0, "final": 0.6}[quality]
    if options.antialias is not None:
        antialias = options.antialias
    cones_crossed = sum(len(x.cones) for x in layers) + len(base.cones) + 2
    search = [str(places.templates_dir()), str(places.library_dir())]
    if recipe.path and recipe.path != "<text>":
        search.append(os.path.dirname(os.path.abspath(recipe.path)))

    cf = geometry.cones_from_profile
    return Scene(
        name=recipe.name,
        source_hash=recipe_hash(recipe),
        camera=camera,
        lights=lights,
        sclera=cf(eye.profile.sclera),
        sclera_sphere=geometry.sphere_zone(eye.sclera_sphere, eye.profile.sclera),
        cornea_sphere=geometry.sphere_zone(eye.cornea_sphere, eye.profile.cornea_front),
        sclera_colour=sclera_colour,
        sclera_vessels=None if options.nir else SCLERA_VESSELS,
        cornea_front=cf(eye.profile.cornea_front),
        chamber_back=cf(back_pts),
        chamber_rim=cf(chamber_rim),
        cornea_ior=cornea_ior,
        aqueous=aqueous,
        aqueous_ior=aqueous_ior,
        pupil_backstop=cf(geometry.pupil_backstop(eye, gap)),
        show_cornea=cornea,
        base=base,
        layers=tuple(layers),
        composites=(),
        limbus=limbus,
        limbus_colour=sclera_colour,
        limbus_inner=limbus[0].r0,
        limbus_outer=limbus[-1].r1,
        limbus_softness=g.limbus_softness,
        pupil_margin=pupil_margin,
        pupil_margin_mask=None,
        pupil=pupil,
        iris_radius=eye.iris_radius,
        quality=quality,
        lighting=lighting,
        view=view,
        antialias=antialias,
        max_trace_level=min(MAX_TRACE_LEVEL, 16 + 2 * cones_crossed),
        nir=options.nir,
        label_render=options.label,
        search_path=tuple(search),
        prosthesis=prosthesis,
        gaze=gaze,
        lids=lids,
    )


def pupil_shape(g: GeometrySpec, options: Options, painted: geometry.EyeProfile) -> PupilShape:
    """The rendered pupil (the recipe's, or --pupil) against the pupil the painting is laid at.
    A recipe's own profile paints its margin where its iris points begin."""
    if g.profile is None:
        reference = g.reference_pupil_diameter / 2
        radius = (options.pupil_diameter or g.pupil_diameter) / 2
    else:
        reference = painted.pupil_radius
        radius = options.pupil_diameter / 2 if options.pupil_diameter else reference
    problem = dilation.shape_problem(2 * radius, g.pupil_offset, g.pupil_ellipticity, 2 * painted.iris_radius)
    if problem:
        raise UserError(problem, "use a smaller --pupil")
    nasal = 1.0 if g.eye == "right" else -1.0     # seen from the front, a right eye's nose is to the right
    dx, dy = g.pupil_offset
    return PupilShape(radius=round(radius, 6), reference_radius=round(reference, 6),
                      iris_radius=painted.iris_radius, centre=(round(nasal * dx, 6) + 0.0, round(dy, 6) + 0.0),
                      ellipticity=g.pupil_ellipticity)


def _aqueous(eye: geometry.EyeProfile, chamber_back, gap: float):
    """A second dielectric, the aqueous humour, inside the first: from the cornea's back face down
    to a little in front of the chamber's back face (surfaces that coincide would be skipped)."""
    cf = geometry.cones_from_profile
    front = eye.profile.cornea_back
    zb, rb = front[-1]
    back = geometry.aqueous_back(chamber_back, min(0.001, gap / 4))
    inner = [p for p in back if p[1] < rb - 1e-6]
    z_rb = geometry.iris_z_at(back, rb)
    back = tuple(inner) + ((round(z_rb, 6), rb),)
    return cf(front), cf(back), cf(((zb, rb), back[-1]))


def _camera(view: str, width: int, height: int, iris_z: float, frame_mm: float = FRAME_MM) -> Camera:
    # Slightly off the axis: a ray exactly on it can hit a cone apex's undefined normal.
    d = CAMERA_DISTANCE_MM
    if view == "front":
        loc = (0.011, 0.007, -d)
    else:
        a = math.radians(OBLIQUE_DEGREES)
        loc = (round(d * math.sin(a), 6), 0.007, round(iris_z - (d + iris_z) * math.cos(a), 6))
    frame = frame_mm * max(1.0, width / height)
    dist = math.dist(loc, (0.0, 0.0, iris_z))
    angle = round(math.degrees(2 * math.atan(frame / 2 / dist)), 6)
    return Camera(loc, (0.0, 0.0, round(iris_z, 6)), angle, width, height)


SKIN_SRGB = (0.78, 0.60, 0.52)     # fair skin in daylight
SKIN_NIR = 0.6                     # skin reflects about 60% at 850 nm (melanin absorbs little there)
LID_CLEARANCE_MM = 0.15            # the lids' inner surface this far outside the corneal apex
LID_THICKNESS_MM = 1.0
FACE_CAP = 0.55                    # the lids' shell reaches back to (centre - 0.55 x its radius), the skin's plane
# How far the margins follow a vertical gaze, as a share of the iris centre's own rise: the upper lid
# rides on the cornea (it follows it almost fully), the lower lid much less.
LID_FOLLOW = (0.9, 0.3)


def _lids(recipe: Recipe, lids: LidsSpec, gaze: Tuple[float, float], centre_z: float,
          iris_z: float, nir: bool) -> Lids:
    """The eyelids of `render: lids: {upper, lower}` (model.Lids): each margin a circular arc through
    the fissure's corners (+-LID_WIDTH_MM / 2 at the centre's height) and its height at the middle,
    which follows the gaze's pitch (LID_FOLLOW) as lids do; the lashes on both margins (_lashes)."""
    rise = (centre_z - iris_z) * math.sin(math.radians(gaze[1]))
    upper = min(UPPER_LID_RANGE_MM[1], max(UPPER_LID_RANGE_MM[0], lids.upper + LID_FOLLOW[0] * rise))
    lower = min(LOWER_LID_RANGE_MM[1], max(LOWER_LID_RANGE_MM[0], lids.lower + LID_FOLLOW[1] * rise))
    half = LID_WIDTH_MM / 2

    def arc(h: float) -> Tuple[float, float]:          # (centre y, radius) of the circle through the corners
        radius = (h * h + half * half) / (2 * abs(h))
        return (round(h - math.copysign(radius, h), 6), round(radius, 6))

    (uc, ur), (lc, lr) = arc(upper), arc(lower)
    inner = centre_z + LID_CLEARANCE_MM        # the corneal apex is at z = 0, centre_z from the centre
    outer = inner + LID_THICKNESS_MM
    colour = (SKIN_NIR,) * 3 if nir else paint.to_linear(SKIN_SRGB)
    lash_colour = (LASH_NIR,) * 3 if nir else paint.to_linear(LASH_SRGB)
    seed = eye_seed(recipe.identity, recipe.seed) % 100_000     # the person's lashes and skin, as their iris
    lashes = (_lashes(lids, seed, centre_z, outer, (uc, ur), +1)
              + _lashes(lids, seed, centre_z, outer, (lc, lr), -1))
    nasal = 1.0 if recipe.geometry.eye == "right" else -1.0      # seen from the front (as pupil_offset)
    caruncle = _caruncle(nasal, centre_z, inner, recipe.geometry.sclera_radius)
    caruncle_colour = (CARUNCLE_NIR,) * 3 if nir else paint.to_linear(CARUNCLE_SRGB)
    meniscus = tuple(_meniscus(centre_z, inner, circle, side) for circle, side in (((uc, ur), +1), ((lc, lr), -1)))
    lin = lambda c: tuple(round(v, 6) for v in c)  # noqa: E731
    return Lids(round(centre_z, 6), round(inner, 6), round(outer, 6),
                round(centre_z - FACE_CAP * outer, 6), uc, ur, lc, lr,
                (gaze[0], gaze[1]), lin(colour), seed,
                round(upper, 6), round(lower, 6), lashes, LASH_RADII_MM, lin(lash_colour),
                caruncle, lin(caruncle_colour), meniscus, MENISCUS_RADIUS_MM, MENISCUS_SHELL_MM)


# The caruncle: the pink mound of tissue in the fissure's inner (nasal) corner, an ellipsoid in the
# gap between the eyeball and the lids' shell, CARUNCLE_INSET_MM in from the corner at its height.
CARUNCLE_SRGB = (0.80, 0.46, 0.45)
CARUNCLE_NIR = 0.5                  # moist pink tissue: a little darker than skin at 850 nm
CARUNCLE_RADII_MM = (1.8, 1.5, 1.2)
CARUNCLE_INSET_MM = 1.4
CARUNCLE_DROP_MM = 0.2              # it sits a little below the corner
# The tear meniscus: a thin wet strip of tear film where each margin meets the eye, a tube of this
# radius along the lid's inner edge, from corner to corner: its centre one radius outside the lids'
# inner sphere, so half of it stands out of the margin's face into the fissure and none of it
# reaches the cornea (a tube through the cornea, two dielectrics overlapping, took a 96 x 72 final
# render of a nearly closed eye past a minute, against a second and a half).
MENISCUS_RADIUS_MM = 0.2
# It is a shell of tears this thick, not a solid rod (IC_TearMeniscus says why: a rod of water is a
# lens that images the lids' unlit inside as a black band along each margin).
MENISCUS_SHELL_MM = 0.03
MENISCUS_POINTS = 17
MENISCUS_SPAN = 0.96                # of the half width: the corners themselves are a point


def _caruncle(nasal: float, centre_z: float, inner: float, sclera_radius: float):
    """(centre, semi-axes) of the caruncle: in the corner, halfway between the lids' inner sphere and
    the sclera's (about the same centre, the eye's)."""
    x = nasal * (LID_WIDTH_MM / 2 - CARUNCLE_INSET_MM)
    y = -CARUNCLE_DROP_MM
    lid = math.sqrt(max(0.0, inner * inner - x * x - y * y))
    ball = math.sqrt(max(0.0, sclera_radius ** 2 - x * x - y * y))
    centre = (round(x, 6), round(y, 6), round(centre_z - (lid + ball) / 2, 6))
    return centre, CARUNCLE_RADII_MM


def _meniscus(centre_z: float, inner: float, circle: Tuple[float, float], side: int):
    """The points of one margin's meniscus: along the margin's arc, one tube radius outside the
    lids' inner sphere."""
    yc, radius = circle
    inner = inner + MENISCUS_RADIUS_MM
    half = MENISCUS_SPAN * LID_WIDTH_MM / 2
    out = []
    for k in range(MENISCUS_POINTS):
        x = -half + 2 * half * k / (MENISCUS_POINTS - 1)
        y = yc + side * math.sqrt(radius * radius - x * x)
        out.append((round(x, 4) + 0.0, round(y, 4) + 0.0,
                    round(centre_z - math.sqrt(max(0.0, inner * inner - x * x - y * y)), 4)))
    return tuple(out)


# Lashes (IC_Lashes): seeded strands on both margins. Each grows from the lid's front edge (within
# LASH_ROOT_DEPTH_MM of the outer surface: the 2-3 rows of the anterior lamella), first LASH_TILT
# degrees from the lid's outward normal towards "away from the fissure" (up for the upper lid),
# then turning further that way by its curl, root to tip, and leaning out towards the nearer corner
# (LASH_FAN at the tip of a corner's lash), more towards the tip.
LASH_SRGB = (0.09, 0.07, 0.06)     # dark brown hair
LASH_NIR = 0.1                     # lashes stay dark at 850 nm (real NIR iris images: near black)
LASH_RADII_MM = (0.05, 0.015)      # root and tip (a lash is 0.06-0.12 mm thick)
LASH_SEGMENTS = 4                  # cones per lash
LASH_SPAN = 0.9                    # lashes along the middle 0.9 of the margin (none in the corners)
LASH_ROOT_DEPTH_MM = (0.1, 0.45)
# upper, lower lid: degrees from the outward normal at the root (each lash +-LASH_TILT_SPREAD): an
# upper lash near 0 points at the camera and some droop over the iris's top before they curl up
LASH_TILT = {+1: 5.0, -1: 55.0}
LASH_TILT_SPREAD = 15.0
LASH_FAN = 0.35                    # the sideways lean towards the corner, at the corner (a share)
LASH_MAX_TURN = 100.0              # degrees from the normal: a lash never curls back into the lid
# the lower lid against the upper: lashes per mm, length and curl as shares of the upper lid's
LOWER_LASHES = (0.4, 0.45, 0.4)


def _lashes(lids: LidsSpec, seed: int, centre_z: float, outer: float, circle: Tuple[float, float],
            side: int) -> Tuple[Tuple[Tuple[float, float, float], ...], ...]:
    """The lashes of one margin (side +1 the upper, -1 the lower): polylines of LASH_SEGMENTS + 1
    points (mm, the lids' frame), from a stream seeded by the recipe's seed and the side, so a
    recipe always gets the same lashes and the two lids different ones."""
    import numpy as np

    share = (1.0, 1.0, 1.0) if side > 0 else LOWER_LASHES
    half = LID_WIDTH_MM / 2
    span = LASH_SPAN * half
    count = int(round(lids.lashes * share[0] * 2 * span))
    if count == 0:
        return ()
    rng = random.Random(f"iriscompile lashes {seed} {side}")
    yc, radius = circle

    def on_lid(x: float, lift: float, r: float) -> np.ndarray:      # a point on the sphere of radius r
        y = yc + side * math.sqrt(radius * radius - x * x) + side * lift
        # (the margins stay well inside the sphere's outline: 8 mm high at most, 12.5 mm radius)
        return np.array([x, y, centre_z - math.sqrt(max(0.0, r * r - x * x - y * y))])

    out = []
    for _ in range(count):
        x = rng.uniform(-span, span)
        lift = rng.uniform(0.05, 0.3)                      # the root just inside the lid, off the cut
        r = outer - rng.uniform(*LASH_ROOT_DEPTH_MM)
        root = on_lid(x, lift, r)
        tangent = on_lid(x + 0.01, lift, r) - on_lid(x - 0.01, lift, r)
        tangent /= np.linalg.norm(tangent)
        normal = (root - (0.0, 0.0, centre_z)) / r
        away = np.cross(normal, tangent)
        away *= side * math.copysign(1.0, away[1])          # up the upper lid, down the lower
        # longest in the middle, shorter towards the corners; each a little different
        length = lids.lash_length * share[1] * (0.55 + 0.45 * (1 - (x / half) ** 2)) * rng.uniform(0.8, 1.1)
        curl = lids.lash_curl * share[2] * rng.uniform(0.7, 1.2)
        tilt = LASH_TILT[side] + rng.uniform(-LASH_TILT_SPREAD, LASH_TILT_SPREAD)
        fan = LASH_FAN * x / half + rng.gauss(0.0, 0.05)
        points, p = [root], root
        for k in range(LASH_SEGMENTS):
            s = (k + 0.5) / LASH_SEGMENTS
            a = math.radians(min(LASH_MAX_TURN, tilt + curl * s))
            d = normal * math.cos(a) + away * math.sin(a) + tangent * fan * 2 * s   # leaning more towards the tip
            p = p + d / np.linalg.norm(d) * length / LASH_SEGMENTS
            points.append(p)
        out.append(tuple(tuple(round(float(v), 4) + 0.0 for v in q) for q in points))
    return tuple(out)


def _gaze(gaze) -> Tuple[float, float]:
    yaw, pitch = (float(v) for v in gaze)
    if not (abs(yaw) <= MAX_GAZE_DEG and abs(pitch) <= MAX_GAZE_DEG):      # NaN is refused too
        raise UserError(f"gaze {yaw:g},{pitch:g} degrees: each angle must lie within {MAX_GAZE_DEG:g} degrees either way")
    return (yaw + 0.0, pitch + 0.0)        # -0.0 is 0


def _gazed(camera: Camera, lights: Tuple[Light, ...], gaze: Tuple[float, float], centre_z: float):
    """The eye turned by the gaze about its centre (0, 0, centre_z), the camera and the lights
    staying in the room: in the eye's frame, which the scene is built in, the camera (its location,
    look_at and sky) and the lights turn the other way. The eye turns as Fick's gimbal has it: its
    pitch about its own horizontal axis, then its yaw about the head's vertical axis, so the eye's
    turn is Ry(yaw) Rx(pitch) and the room's, seen from the eye, Rx(-pitch) Ry(-yaw). A yaw of +a
    points the eye's axis at (sin a, 0, -cos a): the iris moves to the image's right."""
    yaw, pitch = (math.radians(v) for v in gaze)

    def turn(v, about_centre: bool = True):
        x, y, z = v
        z -= centre_z if about_centre else 0.0
        x, z = x * math.cos(-yaw) - z * math.sin(-yaw), x * math.sin(-yaw) + z * math.cos(-yaw)
        y, z = y * math.cos(-pitch) - z * math.sin(-pitch), y * math.sin(-pitch) + z * math.cos(-pitch)
        z += centre_z if about_centre else 0.0
        return (round(x, 6) + 0.0, round(y, 6) + 0.0, round(z, 6) + 0.0)

    camera = replace(camera, location=turn(camera.location), look_at=turn(camera.look_at),
                     sky=turn(camera.sky, about_centre=False))
    return camera, tuple(replace(light, location=turn(light.location)) for light in lights)


# POV-Ray 3.7 traces each level of a ray's recursion on its render thread's stack, which is 4 MB
# whatever `ulimit -s` says, about 19 KB a level: a ray that really goes ~219 levels deep overflows
# it and povray dies of SIGSEGV (gdb on iris-camera-0091: 1,537 frames, the stack pointer at the
# guard page; a ray caught in the tear meniscus's thin shell of water, with blue-50's 224 levels).
# That scene renders at 210 and crashes at 220, so 200. The paint needs far fewer: a ray crosses
# each layer's surface once or twice, and `16 + 2 * cones` counts every cone of every layer.
MAX_TRACE_LEVEL = 200
IRIS_LED_DEGREES = 12.0            # an iris camera's LEDs: 5-10 cm beside a lens 25-35 cm from the eye
IRIS_LED_COLOUR = (0.8, 0.8, 0.8)   # each; the two together about as bright as the studio's key light
IRIS_LED_MM = 5.0                   # the LED's size at final quality (an area light)


def _lights(quality: str, lighting: str, camera: Camera) -> Tuple[Light, ...]:
    area = quality == "final"
    if lighting == "flat":
        # Light from the camera: what flatten's "lit flat" means in the ray tracer.
        return (Light(camera.location, (1.0, 1.0, 1.0), 0.0, 1, panel=False),)
    if lighting == "camera":
        # An iris camera's illuminators: two LEDs level with the lens on either side, IRIS_LED_DEGREES
        # off its axis as the eye sees them, so their corneal reflections sit either side of the
        # pupil's centre and the lids' shadows fall behind the lids, not across the iris (the studio
        # key light, 39 degrees up and to the left, laid a band of shadow under the upper lid).
        x, y, z = camera.location
        off = (z - camera.look_at[2]) * math.tan(math.radians(IRIS_LED_DEGREES))
        return tuple(Light((round(x + side * abs(off), 6), y, z), IRIS_LED_COLOUR, IRIS_LED_MM if area else 0.0,
                           2, panel=True) for side in (-1, 1))
    # Final: the key light is a 2 x 2 area light (its four corners, IC_Light), the dim fill a point
    # light behind its 30 mm panel. Shadow rays are most of a final render's cost, and through the
    # paint of an upper depth group every sample differs, so an adaptive light subdivides all the
    # way: a 5 x 5 key light and a 3 x 3 fill traced all 34 for every point of a lower group, a
    # 3 x 3 key light 9 (all layers cost 2.3x the first at 512 px, 1.75x with 2 x 2).
    return (
        Light((-45.0, 40.0, -75.0), (1.35, 1.32, 1.28), 24.0 if area else 0.0, 2),
        Light((50.0, -10.0, -80.0), (0.30, 0.31, 0.33), 30.0 if area else 0.0, 1),
    )
