"""Expansion: a Catalog into its Items (one per picture: a base recipe and the axis values, in grid or
random order), and each Item into its standalone recipe (the base's YAML with the values applied,
its own texture files relinked). Pure but for reading the base recipes."""
from __future__ import annotations

import copy
import math
import os
import random
from pathlib import Path
from typing import Dict, List, Sequence, Tuple

import yaml

from iriscompile.lang.yamlnodes import load_file, plain
from iriscompile.model import LASH_RANGES
from iriscompile.lang.catalogspec import HEX, SENSOR_AXES, Catalog, Item


def expand_items(cat: Catalog) -> List[Item]:
    """The catalog's items, deterministically. grid: the cartesian product of the axes (recipes
    outermost), `count` of them spread evenly over it; random: each axis drawn per item from a
    generator seeded by the catalog seed and the item number, no combination twice. An axis drawn
    `per: eye` is not part of the combinations: each eye takes its value (eye_value)."""
    drawn = [a for a in cat.axes if a.per == "item"]
    sizes = [len(a) for a in drawn]
    total = math.prod(sizes)
    combos: List[Tuple[int, ...]] = []
    if cat.order == "grid":
        for k in range(cat.count):
            flat = k * total // cat.count
            combos.append(_unflatten(flat, sizes))
    else:
        seen = set()
        for k in range(cat.count):
            rng = random.Random(f"{cat.seed}:{k}")
            for _ in range(1000):
                combo = tuple(rng.randrange(s) for s in sizes)
                if combo not in seen:
                    break
            else:  # pragma: no cover - only when count is close to the product size
                combo = next(_unflatten(f, sizes) for f in range(total) if _unflatten(f, sizes) not in seen)
            seen.add(combo)
            combos.append(combo)
    width = max(4, len(str(cat.count)))
    items = []
    for k, combo in enumerate(combos, start=1):
        chosen = {a.name: a[i] for a, i in zip(drawn, combo)}
        recipe, seed = chosen["recipe"], chosen.get("seed")
        values = [chosen[a.name] if a.per == "item" else eye_value(a, recipe, seed) for a in cat.axes]
        axes = tuple((a.name, v) for a, v in zip(cat.axes[1:], values[1:]))
        items.append(Item(k, f"{cat.name}-{k:0{width}d}", values[0], axes))
    return items


def eye_value(axis, recipe: str, seed) -> object:
    """The value of a `per: eye` axis for one eye: the base recipe (its file name) and its seed (None
    without a seed axis: the recipe's own). Drawn from the eye and the axis alone, not the catalog's
    seed or the item, so every picture of the eye has it, and another catalog drawing the same axis
    gives that eye the same value, as a seed gives it the same traits (textures/identity.py)."""
    rng = random.Random(f"eye:{os.path.basename(recipe)}:{seed}:{axis.name}")
    return axis[rng.randrange(len(axis))]


def _unflatten(flat: int, sizes: Sequence[int]) -> Tuple[int, ...]:
    out = []
    for s in reversed(sizes):
        out.append(flat % s)
        flat //= s
    return tuple(reversed(out))


class BaseRecipes:
    """Each base recipe read once: validated with the recipe checker, its YAML kept as plain data
    exactly as the checker read it (the same safe composer: `name: 10:30` stays the text '10:30',
    where yaml.safe_load would make it the sexagesimal 630). `files` maps each base recipe's
    `file:` textures to their real paths and to the name they get beside the items."""

    def __init__(self, cat: Catalog):
        from iriscompile.pipeline import load

        self.data: Dict[str, dict] = {}
        self.palette: Dict[str, dict] = {}
        self.recipe = {}
        self.files: Dict[str, Dict[str, Tuple[str, str]]] = {}
        for rel in cat.recipes:
            full = cat.recipe_path(rel)
            recipe = load(full)
            self.recipe[rel] = recipe
            self.data[rel] = plain(load_file(full))     # already validated: mappings, lists, scalars
            self.palette[rel] = {p.name: _paint_yaml(p) for p in recipe.palette}
            self.files[rel] = _user_files(recipe, full)


ITEM_FILES = "files"            # items/files/: the base recipes' own `file:` textures, copied


def _user_files(recipe, recipe_path: str) -> Dict[str, Tuple[str, str]]:
    """`file:` as written -> (its real path, its name relative to items/): a copy named by its
    content, so that an item stays standalone and two base recipes' 'my.png' never collide."""
    import hashlib

    folder = os.path.dirname(os.path.abspath(recipe_path))
    out = {}
    for layer in recipe.layers:
        for comp in layer.components:
            if comp.file and comp.file not in out:
                real = os.path.realpath(os.path.join(folder, comp.file))
                with open(real, "rb") as f:
                    digest = hashlib.sha256(f.read()).hexdigest()[:16]
                out[comp.file] = (real, f"{ITEM_FILES}/{digest}-{os.path.basename(comp.file)}")
    return out


def _relink_files(data: dict, files: Dict[str, Tuple[str, str]]) -> None:
    """Point every `file:` component of an item's layers at its copy beside the items."""
    for layer in data.get("layers") or []:
        if not isinstance(layer, dict):
            continue
        comps = [layer.get("component")] + list(layer.get("components") or [])
        for comp in comps:
            if isinstance(comp, dict) and comp.get("file") in files:
                comp["file"] = files[comp["file"]][1]


def _paint_yaml(p) -> dict:
    d = {"srgb": "#" + "".join(f"{round(c * 255):02x}" for c in p.srgb), "nir": round(float(p.nir), 4)}
    if p.description:
        d["description"] = p.description
    return d


def item_recipe(cat: Catalog, item: Item, bases: BaseRecipes) -> dict:
    """The standalone recipe of one item, as plain data: the base recipe with the item's axis
    values applied and its palette written out in full (so it renders alone, anywhere)."""
    data = copy.deepcopy(bases.data[item.recipe])
    _relink_files(data, bases.files.get(item.recipe, {}))
    palette = copy.deepcopy(bases.palette[item.recipe])
    base_recipe = bases.recipe[item.recipe]
    axes = dict(item.axes)
    data["iriscompile"] = 1
    data["name"] = item.name
    desc = base_recipe.description or base_recipe.name
    data["description"] = (f"{cat.name} item {item.index}, from {Path(item.recipe).name} "
                           f"({item.axes_text() or 'as written'}). {desc}")[:480]
    if "seed" in axes:
        data["seed"] = int(axes["seed"])
        # A new seed paints every layer afresh (same generators and parameters, other seed), not
        # only turned: two items differ in the pattern itself, whatever textures the recipe names.
        data["patterns"] = "seeded"
        # ... and the eye is the base recipe and the seed (`identity:`), as for the per-eye axes (eye_value): two
        # base recipes drawing one seed are two people, who share no map (textures/identity.py)
        data["identity"] = Path(item.recipe).name
    else:
        data["seed"] = base_recipe.seed
    if "style" in axes:
        data["style"] = axes["style"]
    if "paints" in axes:
        renames = {}
        for old, new in axes["paints"].items():
            if HEX.match(new):
                if old in palette:
                    palette[old]["srgb"] = new.lower()
                else:
                    palette[old] = {"srgb": new.lower(), "nir": 0.5}
            else:
                renames[old] = new
        if renames:
            _rename_paints(data, renames)
    data["palette"] = palette
    geo = dict(data.get("geometry") or {})
    if "pupil_diameter" in axes:
        geo["pupil_diameter"] = float(axes["pupil_diameter"])
    if "pupil_offset_x" in axes or "pupil_offset_y" in axes:
        # from the axes, else the recipe's own
        own = base_recipe.geometry.pupil_offset
        geo["pupil_offset"] = [float(axes.get("pupil_offset_x", own[0])), float(axes.get("pupil_offset_y", own[1]))]
    if "pupil_ellipticity" in axes:
        geo["pupil_ellipticity"] = float(axes["pupil_ellipticity"])
    if geo:
        data["geometry"] = geo
    if "layers" in axes and axes["layers"] != "all":
        data["layers"] = _truncate(data.get("layers") or [], int(axes["layers"]))
    render = dict(data.get("render") or {})
    for key in ("view", "lighting", "as"):     # `as`: eye, or prosthesis (a presentation attack)
        if key in axes:
            render[key] = axes[key]
    if "gaze_yaw" in axes or "gaze_pitch" in axes:
        render["gaze"] = [float(axes.get("gaze_yaw", 0.0)), float(axes.get("gaze_pitch", 0.0))]
    if any(k in axes for k in LID_AXES):
        # lids: both margins, from the axes, else the recipe's own, else at a usual height
        lids = dict(render.get("lids") or {})
        for key, axis, usual in (("upper", "lid_upper", LIDS_USUAL[0]), ("lower", "lid_lower", LIDS_USUAL[1])):
            lids[key] = float(axes.get(axis, lids.get(key, usual)))
        for key in LASH_RANGES:                  # the lashes' axes are the recipe's own keys
            if key in axes:
                lids[key] = float(axes[key])
        render["lids"] = lids
    if cat.camera:
        camera = dict(cat.camera)
        render["width"], render["height"] = camera["width"], camera["height"]
        render["frame"] = camera_frame(base_recipe.geometry.iris_diameter, camera)
    render.update(dict(cat.render))       # the catalog's render: (or the command line's) sizes win
    data["render"] = render
    faults = {k: axes[k] for k in SENSOR_AXES if k in axes}
    if faults:
        sensor = dict(data.get("sensor") or {})
        sensor.update(faults)
        sensor["seed"] = sensor_seed(cat, item)
        data["sensor"] = sensor
    return data


# The iris a camera sees, as a share of the recipe's iris_diameter: the limbus's soft ring hides the
# iris's rim, and the label render's iris (what the sidecar's circle measures) ends there. Measured on
# brown-12 front at gaze 0: 37.83 px for a nominal 40 (0.946). A turned eye's iris is an ellipse whose
# major axis keeps that size while its area shrinks (by sqrt(cos yaw cos pitch)): at 0.935 the circle
# of the same area is still >= iris_px up to about 15 degrees of gaze (197.4 px of 200 at 14 with 0.94).
IRIS_SEEN_SHARE = 0.935


LID_AXES = ("lid_upper", "lid_lower") + tuple(LASH_RANGES)   # any of them gives the item lids
LIDS_USUAL = (4.5, -5.0)    # mm: an open eye's upper lid covers the iris's top, the lower sits at its rim


def camera_frame(iris_diameter_mm: float, camera: dict) -> float:
    """The frame (mm across the shorter side) in which the seen iris of an eye of that iris diameter
    spans the camera's iris_px: a little more, never less, looking into the camera (a turned eye's
    iris is an ellipse whose major axis keeps that size)."""
    seen = iris_diameter_mm * IRIS_SEEN_SHARE
    return round(seen * min(camera["width"], camera["height"]) / camera["iris_px"], 4)


def sensor_seed(cat: Catalog, item: Item) -> int:
    """The noise seed of an item: from the catalog's seed and the item's number, so that two images of
    one eye (one recipe seed) never share their noise, and a rebuild draws the same noise."""
    import hashlib

    return int(hashlib.sha256(f"{cat.seed}:{item.index}:sensor".encode()).hexdigest()[:8], 16) & 0x7FFFFFFF


def _rename_paints(data: dict, renames: Dict[str, str]) -> None:
    def colour(c):
        if isinstance(c, str):
            return renames.get(c, c)
        if isinstance(c, dict) and isinstance(c.get("mix"), list):
            c = dict(c)
            c["mix"] = [renames.get(p, p) for p in c["mix"]]
        return c

    base = data.get("base") or {}
    for key in ("colour", "under"):
        if key in base:
            base[key] = colour(base[key])
    if isinstance(data.get("sclera"), dict) and "colour" in data["sclera"]:
        data["sclera"]["colour"] = colour(data["sclera"]["colour"])
    for layer in data.get("layers") or []:
        if isinstance(layer, dict) and "colour" in layer:
            layer["colour"] = colour(layer["colour"])


def _truncate(layers: list, n: int) -> list:
    """The first n painted layers (counting `repeat` copies). A cut repeat keeps its first copies,
    so every kept layer keeps the seed it had: a truncated item is a step of the full painting."""
    out, total = [], 0
    for layer in layers:
        if total >= n:
            break
        r = int(layer.get("repeat", 1)) if isinstance(layer, dict) else 1
        if total + r > n:
            layer = dict(layer)
            k = n - total
            if k == 1:
                layer.pop("repeat", None)
            else:
                layer["repeat"] = k
            r = k
        out.append(layer)
        total += r
    return out


try:   # libyaml when present: ten times faster, same output for plain data
    _Dumper = yaml.CSafeDumper
except AttributeError:  # pragma: no cover
    _Dumper = yaml.SafeDumper


def dump_recipe(data: dict, header: str = "") -> str:
    text = yaml.dump(data, Dumper=_Dumper, sort_keys=True, default_flow_style=False, allow_unicode=False,
                     width=100)
    return header + text


# ---------------------------------------------------------------------------------------------
# Jobs
