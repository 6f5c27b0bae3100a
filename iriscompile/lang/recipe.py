"""Load and validate a recipe: YAML text -> `model.Recipe`, or every problem as a Diagnostic.

The schema is strict in the strictyaml sense: a key it does not know is an error, said where it is,
with the nearest known key as a hint. Limits are documented in the README ("Recipe limits").
The JSON Schema in `recipe.schema.json` describes the same language for editors; a test keeps the
two in step.
"""
from __future__ import annotations

import math
import os
import re
from pathlib import Path
from typing import Callable, Dict, List, Optional, Sequence, Tuple

from iriscompile.colour import paint as paintlib
from iriscompile.diagnostics import Diagnostic, RecipeError, did_you_mean
from iriscompile.model import BASE_FAMILIES, COMPONENT_KINDS, LIGHTINGS, QUALITIES, STYLES, SUBJECTS, VIEWS, BaseSpec, ColourSpec, ComponentSpec, GeometrySpec, LayerSpec, LidsSpec, Paint, Pos, Profile, Recipe, RenderSpec, SensorSpec
from iriscompile.model import FRAME_RANGE_MM, LASH_RANGES, LOWER_LID_RANGE_MM, MAX_GAZE_DEG, UPPER_LID_RANGE_MM, SENSOR_RANGES
from iriscompile.model import PUPIL_ELLIPTICITY_RANGE, PUPIL_OFFSET_RANGE_MM
from iriscompile.lang.yamlnodes import BigInt, Node, load_file, load_text

LANGUAGE_VERSION = 1
MAX_LAYERS = 200
MAX_REPEAT = 50
MAX_PIXELS = 8192
MAX_TEXT = 500
PAINT_NAME = re.compile(r"^[a-z][a-z0-9_]{0,39}$")
TEXTURE_NAME = re.compile(r"^[a-z0-9][a-z0-9._-]{0,79}$")
IDENTITY_NAME = re.compile(r"^[^\x00-\x1f\x7f]{1,200}$")   # any one line: a catalog writes its base recipe's file name
FILE_NAME = re.compile(r"^[A-Za-z0-9._-]+(/[A-Za-z0-9._-]+)*$")

TOP_KEYS = ("iriscompile", "name", "description", "seed", "identity", "style", "patterns", "mixing", "palette", "base",
            "sclera", "layers", "geometry", "render", "sensor")
PATTERNS = ("library", "seeded")
BASE_KEYS = ("family", "texture", "colour", "under")
LAYER_KEYS = ("name", "component", "components", "colour", "opacity", "enabled", "note", "style",
              "repeat", "seed")
COMPONENT_KEYS = ("component", "texture", "file", "rotate")
COLOUR_KEYS = ("mix", "ratio")
PAINT_KEYS = ("srgb", "nir", "description")
SCLERA_KEYS = ("colour",)
GEOMETRY_KEYS = ("iris_diameter", "pupil_diameter", "reference_pupil_diameter", "pupil_offset",
                 "pupil_ellipticity", "eye", "layer_spacing", "cornea_ior", "aqueous_ior", "limbus_width",
                 "limbus_softness", "segment_length", "profile")
EYES = ("right", "left")
PUPIL_RANGE_MM = (1.5, 8.0)      # a living pupil, from bright light to the dark (dilation.py)
PROFILE_KEYS = ("sclera", "cornea_front", "cornea_back", "iris")
RENDER_KEYS = ("width", "height", "quality", "view", "lighting", "cornea", "as", "gaze", "frame", "lids")
LIDS_KEYS = ("upper", "lower")     # required; the lashes (LASH_RANGES) are optional


class Checker:
    """Collects diagnostics while reading nodes; every reader returns a safe default on error
    so that validation can carry on and report everything at once."""

    def __init__(self, path: str):
        self.path = path
        self.diagnostics: List[Diagnostic] = []

    def error(self, pos: Optional[Pos], message: str, hint: str = "") -> None:
        self.diagnostics.append(Diagnostic(pos, message, hint))

    # -- shapes --------------------------------------------------------------------------------
    def mapping(self, node: Node, what: str, allowed: Sequence[str], required: Sequence[str] = ()) -> Dict[str, Node]:
        if node.kind != "mapping":
            self.error(node.pos, f"{what} must be a mapping of keys to values",
                       f"known keys: {', '.join(allowed)}")
            return {}
        for key in node.value:
            if key not in allowed:
                self.error(node.key_pos[key], f"unknown key '{key}' in {what}",
                           did_you_mean(key, allowed) or f"known keys: {', '.join(allowed)}")
        for key in required:
            if key not in node.value:
                self.error(node.pos, f"{what} needs '{key}'")
        return {k: v for k, v in node.value.items() if k in allowed}

    def number(self, node: Optional[Node], what: str, default: float, lo: float, hi: float,
               integer: bool = False) -> float:
        if node is None:
            return default
        v = node.value
        if isinstance(v, bool) or not isinstance(v, (int, float)):
            self.error(node.pos, f"{what} must be a {'whole number' if integer else 'number'}, not {_show(v)}")
            return default
        if integer and not isinstance(v, int):
            self.error(node.pos, f"{what} must be a whole number, not {_show(v, exact=True)}",
                       f"write {int(v)}" if math.isfinite(v) and v.is_integer() and abs(v) < 1e15 else "")
            return default
        if isinstance(v, float) and not math.isfinite(v):
            self.error(node.pos, f"{what} must be finite, not {_show(v)}")
            return default
        if not lo <= v <= hi:
            self.error(node.pos, f"{what} {_show(v)} is out of range", f"allowed: {_num(lo)} to {_num(hi)}")
            return default
        return v

    def text(self, node: Optional[Node], what: str, default: str = "", pattern: Optional[re.Pattern] = None,
             pattern_hint: str = "") -> str:
        if node is None:
            return default
        v = node.value
        if not isinstance(v, str):
            self.error(node.pos, f"{what} must be text, not {_show(v)}")
            return default
        if len(v) > MAX_TEXT:
            self.error(node.pos, f"{what} is longer than {MAX_TEXT} characters")
            return default
        if pattern is not None and not pattern.match(v):
            self.error(node.pos, f"{what} '{_clip(v)}' is not a valid name", pattern_hint)
            return default
        return v

    def choice(self, node: Optional[Node], what: str, default: str, choices: Sequence[str]) -> str:
        if node is None:
            return default
        v = node.value
        if not isinstance(v, str) or v not in choices:
            self.error(node.pos, f"{what} must be one of {', '.join(choices)}, not {_show(v)}",
                       did_you_mean(str(v), choices))
            return default
        return v

    def boolean(self, node: Optional[Node], what: str, default: bool) -> bool:
        if node is None:
            return default
        if not isinstance(node.value, bool):
            self.error(node.pos, f"{what} must be true or false, not {_show(node.value)}")
            return default
        return node.value


def _show(v, exact: bool = False) -> str:
    """A value as a message shows it; `exact`: a float as written (256.0, not 256)."""
    if exact and isinstance(v, float):
        return repr(v)
    if v is None:
        return "nothing"
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, list):
        return "a list"
    if isinstance(v, dict):
        return "a mapping"
    if isinstance(v, str):
        return f"'{_clip(v)}'"
    return _num(v)


def _clip(s: str, n: int = 40) -> str:
    s = s.replace("\n", "\\n")
    return s if len(s) <= n else s[: n - 1] + "…"


def _num(v) -> str:
    if isinstance(v, float) and v.is_integer() and abs(v) < 1e15:
        return str(int(v))
    if isinstance(v, BigInt):
        return f"({v})"
    return str(v)


# ---------------------------------------------------------------------------------------------


def load_recipe(path: str, *, texture_names: Optional[Sequence[str]] = None,
                allow_paths: Sequence[str] = ()) -> Recipe:
    """Read and validate a recipe file; raises RecipeError with every problem found."""
    return validate(load_file(path), path, texture_names=texture_names, allow_paths=allow_paths)


def load_recipe_text(text: str, path: str = "<text>", **kw) -> Recipe:
    return validate(load_text(text, path), path, **kw)


def validate(root: Node, path: str, *, texture_names: Optional[Sequence[str]] = None,
             allow_paths: Sequence[str] = ()) -> Recipe:
    c = Checker(path)
    top = c.mapping(root, "the recipe", TOP_KEYS, required=("base", "layers"))
    if "iriscompile" in top:
        c.number(top["iriscompile"], "iriscompile (the recipe language version)", 1, 1, LANGUAGE_VERSION,
                 integer=True)
    name = c.text(top.get("name"), "name", Path(path).stem if path != "<text>" else "recipe",
                  TEXTURE_NAME, "use lower-case letters, digits, '-', '_' and '.'")
    if "name" not in top and not TEXTURE_NAME.match(name):
        c.error(Pos(path, 1, 1), f"the file name gives the recipe name '{_clip(name)}', which is not valid",
                "add `name:` with lower-case letters, digits, '-', '_' and '.', or rename the file")
        name = "recipe"
    description = c.text(top.get("description"), "description")
    seed = int(c.number(top.get("seed"), "seed", 1, 0, 2**31 - 1, integer=True))
    style = c.choice(top.get("style"), "style", "dit-dot", STYLES)
    patterns = c.choice(top.get("patterns"), "patterns", "library", PATTERNS)
    identity = c.text(top.get("identity"), "identity", None, IDENTITY_NAME, "one line of at most 200 characters, e.g. a recipe's file name") or None
    mixing = c.choice(top.get("mixing"), "mixing", "hsl", paintlib.MIXING_MODELS)
    palette = _palette(c, top.get("palette"))
    paint_names = [p.name for p in palette]

    def colour(node: Optional[Node], what: str, default: str) -> ColourSpec:
        return _colour(c, node, what, default, paint_names)

    base_node = top.get("base")
    base = BaseSpec(None, "blue", ColourSpec(("titanium_white",), 0.0, root.pos), None, root.pos)
    if base_node is not None:
        b = c.mapping(base_node, "base", BASE_KEYS, required=("colour",))
        family = c.choice(b.get("family"), "base family", "blue", BASE_FAMILIES)
        texture = c.text(b.get("texture"), "base texture", None, TEXTURE_NAME, "a texture name from the library")
        if texture and texture_names is not None and texture not in texture_names:
            c.error(b["texture"].pos, f"unknown texture '{texture}'",
                    did_you_mean(texture, texture_names) or "`iriscompile textures --list` lists them")
        base = BaseSpec(texture, family, colour(b.get("colour"), "base colour", "titanium_white"),
                        colour(b["under"], "base under-colour", "ivory_black") if "under" in b else None,
                        base_node.pos)

    sclera_colour = None
    if "sclera" in top:
        s = c.mapping(top["sclera"], "sclera", SCLERA_KEYS)
        if "colour" in s:
            sclera_colour = colour(s["colour"], "sclera colour", "titanium_white")

    layers = _layers(c, top.get("layers"), seed, style, colour, texture_names, path, allow_paths)
    geometry = _geometry(c, top.get("geometry"))
    render = _render(c, top.get("render"))
    sensor = _sensor(c, top["sensor"]) if "sensor" in top else None
    if not c.diagnostics:
        _check_eye(c, geometry, layers, top.get("geometry"), path)

    if c.diagnostics:
        raise RecipeError(c.diagnostics)
    return Recipe(path=path, name=name, description=description, seed=seed, style=style,
                  palette=palette, base=base, layers=layers, geometry=geometry, render=render,
                  sclera_colour=sclera_colour, patterns=patterns, mixing=mixing, sensor=sensor, identity=identity)


def _palette(c: Checker, node: Optional[Node]) -> Tuple[Paint, ...]:
    paints = {p.name: p for p in paintlib.DEFAULT_PALETTE}
    if node is None:
        return tuple(paints.values())
    if node.kind != "mapping":
        c.error(node.pos, "palette must map paint names to colours", "e.g. `my_ochre: '#c8a040'`")
        return tuple(paints.values())
    for name, value in node.value.items():
        kpos = node.key_pos[name]
        if not PAINT_NAME.match(name):
            c.error(kpos, f"paint name '{_clip(name)}' is not valid",
                    "use lower-case letters, digits and '_', starting with a letter")
            continue
        nir = paints[name].nir if name in paints else 0.5
        desc = ""
        if value.kind == "mapping":
            m = c.mapping(value, f"paint '{name}'", PAINT_KEYS, required=("srgb",))
            srgb_node = m.get("srgb")
            nir = c.number(m.get("nir"), f"nir of paint '{name}'", nir, 0.0, 1.0)
            desc = c.text(m.get("description"), f"description of paint '{name}'")
        else:
            srgb_node = value
        if srgb_node is None:
            continue
        try:
            if not isinstance(srgb_node.value, str):
                raise ValueError(f"{_show(srgb_node.value)} is not a #rrggbb colour")
            srgb = paintlib.hex_to_srgb(srgb_node.value)
        except ValueError as e:
            c.error(srgb_node.pos, f"paint '{name}': {e}", "write sRGB as a quoted '#rrggbb'")
            continue
        paints[name] = Paint(name, srgb, nir, desc, kpos)
    return tuple(paints.values())


def _colour(c: Checker, node: Optional[Node], what: str, default: str, paint_names: Sequence[str]) -> ColourSpec:
    if node is None:
        return ColourSpec((default,), 0.0, Pos(c.path, 1, 1))

    def known(n: Node) -> str:
        v = n.value
        if not isinstance(v, str):
            c.error(n.pos, f"{what}: a paint is named by text, not {_show(v)}")
            return default
        if v not in paint_names:
            c.error(n.pos, f"{what}: unknown paint '{_clip(v)}'",
                    did_you_mean(v, paint_names) or "define it under `palette:`")
            return default
        return v

    if node.kind == "scalar":
        return ColourSpec((known(node),), 0.0, node.pos)
    m = c.mapping(node, what, COLOUR_KEYS, required=("mix",))
    mix = m.get("mix")
    paints: Tuple[str, ...] = (default,)
    if mix is not None:
        if mix.kind != "list" or not 1 <= len(mix.value) <= 2:
            c.error(mix.pos, f"{what}: mix names one or two paints", "e.g. `mix: [burnt_umber, yellow_ochre]`")
        else:
            paints = tuple(known(n) for n in mix.value)
    ratio = c.number(m.get("ratio"), f"{what} ratio", 0.5 if len(paints) == 2 else 0.0, 0.0, 1.0)
    return ColourSpec(paints, float(ratio), node.pos)


def _component(c: Checker, node: Node, where: str, texture_names, recipe_dir: str,
               allow_paths: Sequence[str]) -> Optional[ComponentSpec]:
    if node.kind == "scalar":
        v = node.value
        if not isinstance(v, str):
            c.error(node.pos, f"{where}: a component is a name, not {_show(v)}",
                    f"one of {', '.join(COMPONENT_KINDS)}, or a texture name")
            return None
        if v in COMPONENT_KINDS:
            return ComponentSpec(v, None, None, None, node.pos)
        return _texture_component(c, node, v, None, where, texture_names)
    m = c.mapping(node, where, COMPONENT_KEYS)
    given = [k for k in ("component", "texture", "file") if k in m]
    if len(given) != 1:
        c.error(node.pos, f"{where}: give exactly one of component, texture or file")
        return None
    rotate = c.number(m.get("rotate"), f"{where} rotate", None, -360.0, 360.0) if "rotate" in m else None
    key = given[0]
    if key == "component":
        kind = c.choice(m["component"], f"{where} component", "stroma", COMPONENT_KINDS)
        return ComponentSpec(kind, None, None, rotate, node.pos)
    if m[key].value == "":           # would leave the layer with nothing to paint (found by make fuzz)
        c.error(m[key].pos, f"{where} {key} is empty",
                "name one from `iriscompile textures --list`" if key == "texture"
                else "give the path of a grey PNG inside the recipe's folder")
        return None
    if key == "texture":
        name = c.text(m["texture"], f"{where} texture")
        return _texture_component(c, m["texture"], name, rotate, where, texture_names) if name else None
    rel = c.text(m["file"], f"{where} file")
    if not rel:
        return None
    fpos = m["file"].pos
    if not check_texture_file(c, fpos, rel, recipe_dir, allow_paths):
        return None
    return ComponentSpec(None, None, rel, rotate, node.pos)


def check_texture_file(c: Checker, pos: Pos, rel: str, recipe_dir: str, allow_paths: Sequence[str]) -> bool:
    """A user texture must stay inside the recipe's folder (or a folder passed with --allow-path):
    recipes are shared, and a recipe must not read files its author could not send along."""
    if os.path.isabs(rel) or ".." in rel.split("/") or not FILE_NAME.match(rel):
        # an absolute path is allowed inside a --allow-path folder, but still only in the safe
        # alphabet: the name is written into the SDL
        if not (os.path.isabs(rel) and FILE_NAME.match(rel[1:]) and ".." not in rel.split("/")
                and any(_inside(rel, a) for a in allow_paths)):
            c.error(pos, f"texture file '{_clip(rel)}' must be a relative path inside the recipe's folder",
                    "letters, digits, '.', '_', '-' and '/' only, no '..'; or pass --allow-path DIR")
            return False
    full = rel if os.path.isabs(rel) else os.path.join(recipe_dir, rel)
    real = os.path.realpath(full)
    if not (_inside(real, recipe_dir) or any(_inside(real, a) for a in allow_paths)):
        c.error(pos, f"texture file '{_clip(rel)}' points outside the recipe's folder",
                "a link leading out is refused; pass --allow-path DIR to allow it")
        return False
    if not os.path.exists(real):         # a folder or a FIFO exists: the probe says what it is
        c.error(pos, f"texture file '{_clip(rel)}' does not exist", f"looked in {recipe_dir or '.'}")
        return False
    from iriscompile.files.imagefiles import MAX_TEXTURE_SAMPLES, MAX_TEXTURE_SIDE, ImageProblem, probe_png

    try:   # povray reads it as a PNG: refuse here what it (or the 2D compositing) would fail on
        probe_png(real, max_side=MAX_TEXTURE_SIDE, max_pixels=MAX_TEXTURE_SIDE ** 2, verify=True,
                  max_samples=MAX_TEXTURE_SAMPLES)
    except ImageProblem as e:
        c.error(pos, f"texture file '{_clip(rel)}' {e}", "an opacity map is a grey PNG of at most "
                f"{MAX_TEXTURE_SIDE} px a side; `iriscompile import-scan` makes one from a scan")
        return False
    return True


def _inside(path: str, folder: str) -> bool:
    real, top = os.path.realpath(path), os.path.realpath(folder or ".")
    return real == top or real.startswith(top.rstrip(os.sep) + os.sep)


def _texture_component(c, node, name, rotate, where, texture_names) -> Optional[ComponentSpec]:
    if not TEXTURE_NAME.match(name):
        c.error(node.pos, f"{where}: '{_clip(name)}' is not a component or texture name",
                f"components: {', '.join(COMPONENT_KINDS)}")
        return None
    if texture_names is not None and name not in texture_names:
        c.error(node.pos, f"{where}: unknown component or texture '{_clip(name)}'",
                did_you_mean(name, list(COMPONENT_KINDS) + list(texture_names))
                or f"components: {', '.join(COMPONENT_KINDS)}")
        return None
    return ComponentSpec(None, name, None, rotate, node.pos)


def _layers(c: Checker, node: Optional[Node], seed: int, style: str, colour: Callable, texture_names,
            path: str, allow_paths) -> Tuple[LayerSpec, ...]:
    if node is None:
        return ()
    if node.kind != "list":
        c.error(node.pos, "layers must be a list, bottom layer first", "each item starts with '- '")
        return ()
    recipe_dir = os.path.dirname(os.path.abspath(path)) if path != "<text>" else os.getcwd()
    out: List[LayerSpec] = []
    for i, item in enumerate(node.value, start=1):
        where = f"layer {i}"
        m = c.mapping(item, where, LAYER_KEYS, required=("colour",))
        if not m and item.kind != "mapping":
            continue
        name = c.text(m.get("name"), f"{where} name", "")
        where = f"layer {i}" + (f" ('{_clip(name, 30)}')" if name else "")
        comps_nodes: List[Node] = []
        if "component" in m and "components" in m:
            c.error(m["components"].pos, f"{where}: give component or components, not both")
        elif "component" in m:
            comps_nodes = [m["component"]]
        elif "components" in m:
            cn = m["components"]
            if cn.kind != "list" or not 1 <= len(cn.value) <= 2:
                c.error(cn.pos, f"{where}: a layer holds one or two components (paper 2.2)",
                        "e.g. `components: [stroma, sphincter]`")
            else:
                comps_nodes = list(cn.value)
        else:
            c.error(item.pos, f"{where} needs a component",
                    f"e.g. `component: stroma`; components: {', '.join(COMPONENT_KINDS)}")
        comps = tuple(x for x in (_component(c, n, where, texture_names, recipe_dir, allow_paths)
                                  for n in comps_nodes) if x is not None)
        col = colour(m.get("colour"), f"{where} colour", "titanium_white")
        opacity = float(c.number(m.get("opacity"), f"{where} opacity", 1.0, 0.0, 1.0))
        enabled = c.boolean(m.get("enabled"), f"{where} enabled", True)
        note = c.text(m.get("note"), f"{where} note")
        lstyle = c.choice(m.get("style"), f"{where} style", None, STYLES) if "style" in m else None
        repeat = int(c.number(m.get("repeat"), f"{where} repeat", 1, 1, MAX_REPEAT, integer=True))
        lseed = int(c.number(m.get("seed"), f"{where} seed", seed * 1009 + i, 0, 2**31 - 1, integer=True))
        for copy in range(repeat):
            number = len(out) + 1
            if number > MAX_LAYERS:
                c.error(item.pos, f"more than {MAX_LAYERS} layers", "ocularists paint 30 to 70")
                return tuple(out)
            label = name or "+".join(x.kind or x.texture or os.path.basename(x.file or "") for x in comps)
            if repeat > 1:
                label += f" #{copy + 1}"
            out.append(LayerSpec(number, label, comps, col, opacity, enabled, note, lstyle,
                                 lseed + 7919 * copy, item.pos))
    if not out and node.kind == "list" and not node.value:
        pass  # a recipe with only its base layer is valid: the first step of a painting
    return tuple(out)


def _geometry(c: Checker, node: Optional[Node]) -> GeometrySpec:
    d = GeometrySpec()
    if node is None:
        return d
    m = c.mapping(node, "geometry", GEOMETRY_KEYS)
    iris = c.number(m.get("iris_diameter"), "iris_diameter (mm)", d.iris_diameter, 8.0, 14.0)
    pupil = c.number(m.get("pupil_diameter"), "pupil_diameter (mm)", d.pupil_diameter, *PUPIL_RANGE_MM)
    reference = c.number(m.get("reference_pupil_diameter"), "reference_pupil_diameter (mm)",
                         d.reference_pupil_diameter, *PUPIL_RANGE_MM)
    for key, value in (("pupil_diameter", pupil), ("reference_pupil_diameter", reference)):
        if value >= iris - 2.0:
            c.error(m.get(key, node).pos,
                    f"the pupil ({_num(value)} mm) must be at least 2 mm smaller than the iris ({_num(iris)} mm)",
                    "a typical pupil is 2 to 8 mm in a 12 mm iris")
    offset = _pupil_offset(c, m.get("pupil_offset"))
    ellipticity = c.number(m.get("pupil_ellipticity"), "pupil_ellipticity", d.pupil_ellipticity, *PUPIL_ELLIPTICITY_RANGE)
    eye = c.choice(m.get("eye"), "eye", d.eye, EYES)
    _check_pupil_shape(c, m.get("pupil_offset") or m.get("pupil_ellipticity") or node, pupil, offset,
                       ellipticity, iris)
    aqueous = c.number(m.get("aqueous_ior"), "aqueous_ior", 1.376, 1.0, 2.0) if "aqueous_ior" in m else None
    spacing = c.number(m.get("layer_spacing"), "layer_spacing (mm)", d.layer_spacing, 0.001, 0.05)
    ior = c.number(m.get("cornea_ior"), "cornea_ior", d.cornea_ior, 1.0, 2.0)
    lw = c.number(m.get("limbus_width"), "limbus_width (mm)", d.limbus_width, 0.1, 2.5)
    ls = c.number(m.get("limbus_softness"), "limbus_softness", d.limbus_softness, 0.0, 1.0)
    seg = c.number(m.get("segment_length"), "segment_length (mm)", d.segment_length, 0.02, 2.0)
    profile = _profile(c, m["profile"]) if "profile" in m else None
    return GeometrySpec(iris_diameter=float(iris), pupil_diameter=float(pupil), layer_spacing=float(spacing),
                        cornea_ior=float(ior), limbus_width=float(lw), limbus_softness=float(ls),
                        segment_length=float(seg), profile=profile,
                        aqueous_ior=None if aqueous is None else float(aqueous),
                        reference_pupil_diameter=float(reference), pupil_offset=offset,
                        pupil_ellipticity=float(ellipticity), eye=eye)


def _pupil_offset(c: Checker, node: Optional[Node]) -> Tuple[float, float]:
    """[x, y] in mm: +x towards the nose, +y up. Real pupils sit 0.1 to 0.5 mm nasal."""
    if node is None:
        return (0.0, 0.0)
    if node.kind != "list" or len(node.value) != 2:
        c.error(node.pos, "pupil_offset is [x, y] in mm (x towards the nose, y up)", "for example [0.3, 0.1]")
        return (0.0, 0.0)
    x = c.number(node.value[0], "pupil_offset x (mm)", 0.0, *PUPIL_OFFSET_RANGE_MM)
    y = c.number(node.value[1], "pupil_offset y (mm)", 0.0, *PUPIL_OFFSET_RANGE_MM)
    return (float(x), float(y))


def _check_pupil_shape(c: Checker, node: Node, pupil: float, offset, ellipticity: float, iris: float) -> None:
    """An off-centre or elliptical pupil must still hold the eye's axis and leave 1 mm of iris."""
    from iriscompile.eye.dilation import shape_problem

    if offset == (0.0, 0.0) and ellipticity == 0.0:
        return
    problem = shape_problem(pupil, offset, ellipticity, iris)
    if problem:
        c.error(node.pos, problem, "use a smaller pupil, offset or ellipticity")


def _profile(c: Checker, node: Node) -> Optional[Profile]:
    m = c.mapping(node, "profile", PROFILE_KEYS, required=PROFILE_KEYS)
    parts = {}
    for key in PROFILE_KEYS:
        n = m.get(key)
        if n is None:
            return None
        pts = []
        if n.kind != "list" or len(n.value) < 2:
            c.error(n.pos, f"profile {key} must list at least two [z, radius] points (mm)")
            return None
        for p in n.value:
            if p.kind != "list" or len(p.value) != 2:
                c.error(p.pos, f"profile {key}: a point is [z, radius] in mm")
                return None
            z = c.number(p.value[0], f"profile {key} z", 0.0, -50.0, 50.0)
            r = c.number(p.value[1], f"profile {key} radius", 0.0, 0.0, 50.0)
            pts.append((float(z), float(r)))
        for (za, _), (zb, _), p in zip(pts, pts[1:], n.value[1:]):
            if abs(za - zb) < 1e-4:
                c.error(p.pos, f"profile {key}: two consecutive points at the same z make a flat, degenerate cone",
                        "move one by at least 0.001 mm along the axis")
        parts[key] = tuple(pts)
        if key == "iris" and not _iris_profile_ok(c, n, pts):
            return None
    return Profile(pos=node.pos, **parts)


def _iris_profile_ok(c: Checker, node: Node, pts: Sequence[Tuple[float, float]]) -> bool:
    """The iris points run from the pupillary margin out to the root, and set the pupil and the
    iris the way pupil_diameter and iris_diameter do, with the same limits: what is refused here is
    what would make a degenerate cone, a pupil as wide as the iris, or an iris turned inside out."""
    radii = [r for _z, r in pts]
    for (_, ra), (_, rb), p in zip(pts, pts[1:], node.value[1:]):
        if rb <= ra:
            c.error(p.pos, "profile iris: the radius must grow from the pupillary margin (the first point) "
                    "out to the root (the last point)", f"{_num(rb)} mm follows {_num(ra)} mm")
            return False
    pupil, iris = radii[0], radii[-1]
    if not 0.5 <= pupil <= 4.5:
        c.error(node.value[0].pos, f"profile iris: the pupillary margin's radius {_num(pupil)} mm is out of range",
                "allowed: 0.5 to 4.5 mm, as pupil_diameter is 1 to 9 mm")
        return False
    if not 4.0 <= iris <= 7.0:
        c.error(node.value[-1].pos, f"profile iris: the root's radius {_num(iris)} mm is out of range",
                "allowed: 4 to 7 mm, as iris_diameter is 8 to 14 mm")
        return False
    if iris - pupil < 1.0:
        c.error(node.pos, f"profile iris: the pupil (radius {_num(pupil)} mm) must be at least 1 mm narrower "
                f"than the iris (radius {_num(iris)} mm)", "as pupil_diameter is at least 2 mm below iris_diameter")
        return False
    return True


def _check_eye(c: Checker, g: GeometrySpec, layers: Sequence[LayerSpec], node: Optional[Node],
               path: str) -> None:
    """What resolving the scene would find wrong with the eye's shape, found here, so that what
    `check` accepts `compile` and povray accept: the same geometry functions, run now."""
    from iriscompile.eye import geometry as geo

    spacing = node.value.get("layer_spacing") if node is not None and node.kind == "mapping" else None
    where = (spacing or node or (layers[-1] if layers else None))
    pos = where.pos if where is not None else Pos(path, 1, 1)
    eye = geo.resolve_profile(g)        # a ValueError here is a bug the fuzzer is there to find
    clearance = geo.stack_clearance(eye, len(layers), g.layer_spacing)
    if clearance < 0.02:
        c.error(pos, f"{len(layers)} layers {_num(g.layer_spacing)} mm apart reach the back of the cornea",
                "use a smaller layer_spacing, or fewer layers")


def _render(c: Checker, node: Optional[Node]) -> RenderSpec:
    d = RenderSpec()
    if node is None:
        return d
    m = c.mapping(node, "render", RENDER_KEYS)
    return RenderSpec(
        width=int(c.number(m.get("width"), "render width (px)", d.width, 16, MAX_PIXELS, integer=True)),
        height=int(c.number(m.get("height"), "render height (px)", d.height, 16, MAX_PIXELS, integer=True)),
        quality=c.choice(m.get("quality"), "render quality", d.quality, QUALITIES),
        view=c.choice(m.get("view"), "render view", d.view, VIEWS),
        lighting=c.choice(m.get("lighting"), "render lighting", d.lighting, LIGHTINGS),
        cornea=c.boolean(m.get("cornea"), "render cornea", d.cornea),
        as_=c.choice(m.get("as"), "render as", d.as_, SUBJECTS),
        gaze=_gaze(c, m.get("gaze")),
        frame=None if m.get("frame") is None else
        float(c.number(m["frame"], "render frame (mm across the shorter side)", 16.0, *FRAME_RANGE_MM)),
        lids=_lids(c, m.get("lids")),
    )


def _lids(c: Checker, node: Optional[Node]) -> Optional[LidsSpec]:
    """{upper, lower}: the lid margins' heights at the middle, mm from the eye's centre as seen; and
    optionally the lashes: lashes (per mm of the upper margin), lash_length (mm), lash_curl (degrees)."""
    if node is None:
        return None
    m = c.mapping(node, "render lids", LIDS_KEYS + tuple(LASH_RANGES), required=LIDS_KEYS)
    upper = float(c.number(m.get("upper"), "render lids upper (mm)", 4.5, *UPPER_LID_RANGE_MM))
    lower = float(c.number(m.get("lower"), "render lids lower (mm)", -5.0, *LOWER_LID_RANGE_MM))
    units = {"lashes": "per mm of the upper margin", "lash_length": "mm", "lash_curl": "degrees"}
    lashes = {k: float(c.number(m.get(k), f"render lids {k} ({units[k]})", default, lo, hi)) + 0.0
              for k, (lo, hi, default) in LASH_RANGES.items()}
    return LidsSpec(upper + 0.0, lower + 0.0, **lashes)


def _gaze(c: Checker, node: Optional[Node]) -> Tuple[float, float]:
    """[yaw, pitch] degrees: yaw + turns the iris to the image's right, pitch + up."""
    if node is None:
        return (0.0, 0.0)
    if node.kind != "list" or len(node.value) != 2:
        c.error(node.pos, "render gaze is [yaw, pitch] in degrees", "for example [10, -5]")
        return (0.0, 0.0)
    yaw, pitch = (float(c.number(n, f"render gaze {k} (degrees)", 0.0, -MAX_GAZE_DEG, MAX_GAZE_DEG)) + 0.0
                  for n, k in zip(node.value, ("yaw", "pitch")))
    return (yaw, pitch)


def _sensor(c: Checker, node: Node) -> SensorSpec:
    """`sensor:` faults (model.SensorSpec); read noise is in electrons, so it needs a full well."""
    m = c.mapping(node, "sensor", tuple(SENSOR_RANGES))
    d = SensorSpec()
    values = {}
    for key, (lo, hi, integer, unit) in SENSOR_RANGES.items():
        v = c.number(m.get(key), f"sensor {key}" + (f" ({unit})" if unit else ""), getattr(d, key), lo, hi, integer)
        values[key] = int(v) if integer else float(v)
    if values["read_noise"] > 0 and values["photons"] <= 0:
        c.error(m["read_noise"].pos, "sensor read_noise is in electrons: give the full well too (sensor photons)",
                "e.g. `sensor: {photons: 2000, read_noise: 8}`")
    return SensorSpec(**values)
