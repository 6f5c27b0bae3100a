"""Catalogs: many distinct irises from a few base recipes, reproducibly, with ground truth.

    catalog = load_catalog("recipes/catalogs/example.yaml")   # validated, every node positioned
    items   = expand_items(catalog)                            # Item per picture: base + axis values
    jobs    = plan(items, nir=False)                           # a list of independent Jobs
    ex      = expand("recipes/catalogs/example.yaml", "out/")  # all three, and writes out/items/*.yaml,
                                                               # catalog.json, build.mk
    runner.run_jobs(ex.jobs, "out/", workers=2)                # or: make -C out -f build.mk -j2
                                                               # or on Dask: cluster.DaskRunner

The build is a plain list of independent `Job`s: each names its recipe, its outputs and the command
lines (`Step.argv`, paths relative to the catalog folder, `iriscompile` meaning this package's CLI)
that make them, in order. Nothing in a job refers to another job or to this process, so a cluster
engine (Slurm array, Kubernetes Job, a queue of workers on a shared filesystem) can take the list
as it is: run job k's steps in the catalog folder, then gather. `build.mk` is the same list written
as make rules, so `make -jN` and `catalog build --jobs N` run exactly the same commands.

Expansion does not resolve scenes (no textures, no geometry): it reads each base recipe once and
writes YAML, so a thousand items take a second or two.
"""
from __future__ import annotations

import copy
import json
import math
import os
import random
import re
import shlex
import sys
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable, Dict, List, Optional, Sequence, Tuple

import yaml

from .diagnostics import Diagnostic, RecipeError, UserError
from .model import LIGHTINGS, QUALITIES, STYLES, VIEWS, Pos
from .yamlnodes import Node, load_file, plain

CATALOG_VERSION = 1
MAX_ITEMS = 100_000
DEFAULT_COUNT_LIMIT = 1_000      # more combinations than this, and `count` must say how many
MAX_RECIPES = 64
NAME = re.compile(r"^[a-z0-9][a-z0-9._-]{0,59}$")
HEX = re.compile(r"^#[0-9a-fA-F]{6}$")

TOP_KEYS = ("catalog", "name", "description", "recipes", "count", "order", "seed", "axes", "render", "nir")
AXIS_KEYS = ("seed", "paints", "style", "pupil_diameter", "layers", "view", "lighting")
RANGE_KEYS = ("from", "to", "step")
RENDER_KEYS = ("width", "height", "quality")
ORDERS = ("grid", "random")


# ---------------------------------------------------------------------------------------------
# The catalog language


@dataclass(frozen=True)
class Axis:
    """One axis of variation: explicit `values`, or an inclusive range lo..hi by step (never
    listed out, so `seed: {from: 1, to: 2000000000}` costs nothing)."""
    name: str
    values: Tuple[Any, ...] = ()
    lo: float = 0
    step: float = 1
    count: int = 0                 # for ranges
    integer: bool = True
    pos: Optional[Pos] = None

    def __len__(self) -> int:
        return len(self.values) if self.values else self.count

    def __getitem__(self, k: int):
        if self.values:
            return self.values[k]
        v = self.lo + k * self.step
        return int(round(v)) if self.integer else round(v, 6)


@dataclass(frozen=True)
class Catalog:
    path: str
    name: str
    description: str
    recipes: Tuple[str, ...]       # as written, relative to the catalog file
    axes: Tuple[Axis, ...]         # recipes first, then in the order written
    count: int
    order: str
    seed: int
    render: Tuple[Tuple[str, Any], ...]
    nir: bool

    @property
    def folder(self) -> str:
        return os.path.dirname(os.path.abspath(self.path))

    def recipe_path(self, rel: str) -> str:
        return os.path.normpath(os.path.join(self.folder, rel))


@dataclass(frozen=True)
class Item:
    index: int                     # 1-based
    name: str
    recipe: str                    # the base recipe, as the catalog names it
    axes: Tuple[Tuple[str, Any], ...]

    def axes_text(self) -> str:
        return ", ".join(f"{k}={_axis_label(v)}" for k, v in self.axes)


def _axis_label(v) -> str:
    if isinstance(v, dict):
        return "+".join(f"{a}>{b}" for a, b in sorted(v.items())) or "none"
    return str(v)


def load_catalog(path: str) -> Catalog:
    """Read and validate CATALOG.yaml; raises RecipeError with every problem, positioned."""
    from .recipe import Checker

    root = load_file(path, "catalog")
    c = Checker(path)
    top = c.mapping(root, "the catalog", TOP_KEYS, required=("recipes",))
    if "catalog" in top:
        c.number(top["catalog"], "catalog (the catalog language version)", 1, 1, CATALOG_VERSION, integer=True)
    name = c.text(top.get("name"), "name", Path(path).stem.lower(), NAME,
                  "lower-case letters, digits, '-', '_' and '.', at most 60")
    if not NAME.match(name):
        c.error(root.pos, f"the catalog's file name gives the name '{name}', which is not valid",
                "add `name:` with lower-case letters, digits, '-', '_'")
        name = "catalog"
    description = c.text(top.get("description"), "description")
    order = c.choice(top.get("order"), "order", "grid", ORDERS)
    seed = int(c.number(top.get("seed"), "seed", 1, 0, 2**31 - 1, integer=True))
    nir = c.boolean(top.get("nir"), "nir", False)

    folder = os.path.dirname(os.path.abspath(path))
    recipes: List[str] = []
    rnode = top.get("recipes")
    if rnode is not None:
        items = rnode.value if rnode.kind == "list" else [rnode]
        if not items or len(items) > MAX_RECIPES:
            c.error(rnode.pos, f"recipes lists 1 to {MAX_RECIPES} base recipes", "e.g. `recipes: [../brown-12.yaml]`")
        for n in items:
            rel = c.text(n, "a base recipe path")
            if not rel:
                if isinstance(n.value, str):
                    c.error(n.pos, "a base recipe path is empty", "e.g. `recipes: [../brown-12.yaml]`")
                continue
            full = os.path.join(folder, rel)
            if not os.path.isfile(full):
                c.error(n.pos, f"base recipe '{rel}' does not exist", f"paths are relative to {folder}")
                continue
            if rel in recipes:
                c.error(n.pos, f"base recipe '{rel}' is listed twice")
                continue
            recipes.append(rel)

    axes: List[Axis] = [Axis("recipe", tuple(recipes) or ("",), pos=rnode.pos if rnode else root.pos)]
    anode = top.get("axes")
    if anode is not None:
        a = c.mapping(anode, "axes", AXIS_KEYS)
        for key, node in a.items():
            axis = _axis(c, key, node)
            if axis is not None:
                axes.append(axis)

    render: List[Tuple[str, Any]] = []
    if "render" in top:
        r = c.mapping(top["render"], "render", RENDER_KEYS)
        for key in RENDER_KEYS:
            if key in r:
                if key == "quality":
                    render.append((key, c.choice(r[key], "render quality", "preview", QUALITIES)))
                else:
                    render.append((key, int(c.number(r[key], f"render {key} (px)", 256, 16, 8192, integer=True))))

    size = math.prod(len(x) for x in axes)
    cnode = top.get("count")
    if cnode is None and order == "grid" and size > DEFAULT_COUNT_LIMIT:
        # every combination by default, but not 100,000 items (and 282 MB) from one seed range
        c.error(anode.pos if anode is not None else root.pos,
                f"the axes make {size:,} combinations: say how many items you want with `count:`",
                f"without `count`, a catalog has every combination, at most {DEFAULT_COUNT_LIMIT:,}")
    count = int(c.number(cnode, "count", min(size, MAX_ITEMS), 1, MAX_ITEMS, integer=True))
    if order == "grid" and cnode is not None and count > size:
        c.error(cnode.pos, f"count {count} is more than the {size} combinations of the axes",
                "add values to an axis, or use `order: random` with a seed range")
    if order == "random" and cnode is None:
        c.error(root.pos, "a random catalog needs `count`")
    if order == "random" and count > size:
        c.error(cnode.pos if cnode else root.pos,
                f"count {count} is more than the {size} distinct combinations of the axes")
    if c.diagnostics:
        raise RecipeError(c.diagnostics)
    return Catalog(path=path, name=name, description=description, recipes=tuple(recipes), axes=tuple(axes),
                   count=count, order=order, seed=seed, render=tuple(render), nir=nir)


def _axis(c, key: str, node: Node) -> Optional[Axis]:
    what = f"axis '{key}'"
    if node.kind == "mapping" and key in ("seed", "pupil_diameter"):
        m = c.mapping(node, what, RANGE_KEYS, required=("from", "to"))
        integer = key == "seed"
        lo_, hi_ = (0, 2**31 - 1) if integer else (1.0, 9.0)
        lo = c.number(m.get("from"), f"{what} from", lo_, lo_, hi_, integer=integer)
        hi = c.number(m.get("to"), f"{what} to", lo, lo_, hi_, integer=integer)
        step = c.number(m.get("step"), f"{what} step", 1 if integer else 0.5, 1 if integer else 0.01, 1e9,
                        integer=integer)
        if hi < lo:
            c.error(node.pos, f"{what}: 'to' ({hi}) is below 'from' ({lo})")
            return None
        n = int(math.floor((hi - lo) / step + 1e-9)) + 1
        return Axis(key, (), lo, step, n, integer, node.pos)
    if node.kind != "list" or not node.value:
        hint = "a list, or {from: A, to: B, step: S}" if key in ("seed", "pupil_diameter") else "a list of values"
        c.error(node.pos, f"{what} must be {hint}")
        return None
    values: List[Any] = []
    for n in node.value:
        v = _axis_value(c, key, n, what)
        if v is None:
            continue
        if v in values:
            c.error(n.pos, f"{what}: {_axis_label(v)} is listed twice")
            continue
        values.append(v)
    return Axis(key, tuple(values), pos=node.pos) if values else None


def _axis_value(c, key: str, n: Node, what: str):

    if key == "seed":
        if not _ok_number(n):
            return c.error(n.pos, f"{what}: a seed is a whole number")
        v = c.number(n, f"{what} value", None, 0, 2**31 - 1, integer=True)
        return None if v is None else int(v)
    if key == "pupil_diameter":
        v = c.number(n, f"{what} value (mm)", None, 1.0, 9.0)
        return None if v is None else float(v)
    if key == "layers":
        if n.value == "all":
            return "all"
        v = c.number(n, f"{what} value", None, 0, 200, integer=True) if _ok_number(n) else \
            c.error(n.pos, f"{what}: a layer count is a whole number or 'all'")
        return None if v is None else int(v)
    if key in ("style", "view", "lighting"):
        choices = {"style": STYLES, "view": VIEWS, "lighting": LIGHTINGS}[key]
        return c.choice(n, f"{what} value", None, choices)
    if key == "paints":
        if n.kind != "mapping":
            c.error(n.pos, f"{what}: each value maps paints to substitutes",
                    "e.g. `{cobalt_blue: viridian}` or `{cobalt_blue: '#3a6ea5'}`; `{}` for none")
            return None
        out = {}
        for k, v in n.value.items():
            if not isinstance(v.value, str) or not (HEX.match(v.value) or re.match(r"^[a-z][a-z0-9_]{0,39}$", v.value)):
                c.error(v.pos, f"{what}: '{k}' must become another paint's name or a '#rrggbb' colour")
                continue
            out[k] = v.value
        return out
    return None  # pragma: no cover


def _ok_number(n: Node) -> bool:
    return isinstance(n.value, (int, float)) and not isinstance(n.value, bool)


# ---------------------------------------------------------------------------------------------
# Expansion: items and their standalone recipes


def expand_items(cat: Catalog) -> List[Item]:
    """The catalog's items, deterministically. grid: the cartesian product of the axes (recipes
    outermost), `count` of them spread evenly over it; random: each axis drawn per item from a
    generator seeded by the catalog seed and the item number, no combination twice."""
    sizes = [len(a) for a in cat.axes]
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
        values = [a[i] for a, i in zip(cat.axes, combo)]
        axes = tuple((a.name, v) for a, v in zip(cat.axes[1:], values[1:]))
        items.append(Item(k, f"{cat.name}-{k:0{width}d}", values[0], axes))
    return items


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
        from .pipeline import load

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
    if "pupil_diameter" in axes:
        geo = dict(data.get("geometry") or {})
        geo["pupil_diameter"] = float(axes["pupil_diameter"])
        data["geometry"] = geo
    if "layers" in axes and axes["layers"] != "all":
        data["layers"] = _truncate(data.get("layers") or [], int(axes["layers"]))
    render = dict(data.get("render") or {})
    for key in ("view", "lighting"):
        if key in axes:
            render[key] = axes[key]
    render.update(dict(cat.render))
    data["render"] = render
    return data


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


@dataclass(frozen=True)
class Step:
    """One command of a job. argv[0] is 'iriscompile'; paths are relative to the catalog folder."""
    argv: Tuple[str, ...]
    inputs: Tuple[str, ...]
    outputs: Tuple[str, ...]
    deps: str                       # the make dependency file the command writes


@dataclass(frozen=True)
class Job:
    """One item, independent of every other: run `steps` in order in the catalog folder. Its paths
    and commands follow from its name, so they are computed when asked for: 100,000 jobs held by a
    build cost a few MB, not hundreds."""
    name: str
    with_nir: bool = False
    threads: int = 1
    prefix: str = ""                # "" (paths relative to the catalog folder) or build.mk's $(HERE)

    @property
    def recipe(self) -> str:        # items/NAME.yaml
        return f"{self.prefix}items/{self.name}.yaml"

    @property
    def image(self) -> str:         # images/NAME.png (RGB)
        return f"{self.prefix}images/{self.name}.png"

    @property
    def nir(self) -> Optional[str]:     # nir/NAME.png
        return f"{self.prefix}nir/{self.name}.png" if self.with_nir else None

    @property
    def sidecar(self) -> str:       # truth/NAME.json, written last
        return f"{self.prefix}truth/{self.name}.json"

    @property
    def mask(self) -> str:          # truth/NAME-mask.png
        return f"{self.prefix}truth/{self.name}-mask.png"

    @property
    def label(self) -> str:         # truth/NAME-label.png (the label render itself)
        return f"{self.prefix}truth/{self.name}-label.png"

    @property
    def highlight(self) -> str:     # truth/NAME-highlight.png (the cornea's reflection dominates: 255)
        return f"{self.prefix}truth/{self.name}-highlight.png"

    @property
    def steps(self) -> Tuple[Step, ...]:
        p, name, recipe = self.prefix, self.name, self.recipe
        t = ("--threads", str(self.threads))
        steps = [Step(("iriscompile", "render", recipe, "-o", self.image, "--deps", f"{p}deps/{name}.d") + t,
                      (recipe,), (self.image,), f"{p}deps/{name}.d")]
        if self.with_nir:
            steps.append(Step(("iriscompile", "render", recipe, "--nir", "-o", self.nir,
                               "--deps", f"{p}deps/{name}.nir.d") + t, (recipe,), (self.nir,), f"{p}deps/{name}.nir.d"))
        # the highlight mask is measured against the RGB render, made by the first step
        steps.append(Step(("iriscompile", "catalog", "truth", recipe, "-o", self.sidecar, "--mask", self.mask,
                           "--label", self.label, "--highlight", self.highlight, "--image", self.image,
                           "--deps", f"{p}deps/{name}.truth.d") + t, (recipe, self.image),
                          (self.mask, self.highlight, self.label, self.sidecar), f"{p}deps/{name}.truth.d"))
        return tuple(steps)

    @property
    def outputs(self) -> Tuple[str, ...]:
        return tuple(o for s in self.steps for o in s.outputs)


def make_job(name: str, nir: bool, threads: int = 1, prefix: str = "") -> Job:
    return Job(name, bool(nir), threads, prefix)


def plan(items: Sequence[Item], nir: bool, threads: int = 1) -> List[Job]:
    return [make_job(it.name, nir, threads) for it in items]


# ---------------------------------------------------------------------------------------------
# Writing the expansion


@dataclass
class Expansion:
    catalog: Catalog
    items: List[Item]
    jobs: List[Job]
    folder: str
    written: int = 0                # files whose bytes changed


def expand(catalog_path: str, out_dir: str, *, width: Optional[int] = None, height: Optional[int] = None,
           quality: Optional[str] = None, nir: Optional[bool] = None, threads: int = 1) -> Expansion:
    """Write one standalone recipe per item, catalog.json and build.mk into out_dir. Files whose
    bytes would not change are left alone (their times too), so make rebuilds only what changed."""
    cat = load_catalog(catalog_path)
    overrides = dict(cat.render)
    for key, v in (("width", width), ("height", height), ("quality", quality)):
        if v is not None:
            overrides[key] = v
    from dataclasses import replace
    cat = replace(cat, render=tuple(sorted(overrides.items())), nir=cat.nir if nir is None else nir)
    items = expand_items(cat)
    bases = BaseRecipes(cat)
    check_out_dir(out_dir, cat, items)
    os.makedirs(os.path.join(out_dir, "items"), exist_ok=True)
    for sub in ("images", "truth", "deps") + (("nir",) if cat.nir else ()):
        os.makedirs(os.path.join(out_dir, sub), exist_ok=True)
    ex = Expansion(cat, items, plan(items, cat.nir, threads), out_dir)
    catalog_name = os.path.basename(cat.path)

    def text_of(it: Item) -> str:      # made when needed: 100,000 item texts are not kept in memory
        header = (f"# {it.name}: item {it.index} of catalog '{cat.name}' ({catalog_name}), from {it.recipe}.\n"
                  f"# Axes: {it.axes_text() or 'none'}. Written by `iriscompile catalog expand`; standalone.\n")
        return dump_recipe(item_recipe(cat, it, bases), header)

    copies = {dst: src for files in bases.files.values() for src, dst in files.values()}
    if copies:
        os.makedirs(os.path.join(out_dir, "items", ITEM_FILES), exist_ok=True)
    for dst, src in sorted(copies.items()):
        ex.written += _copy_if_changed(src, os.path.join(out_dir, "items", dst))
    check_items(cat, items, text_of, out_dir)
    for it in items:
        ex.written += _write_if_changed(os.path.join(out_dir, "items", it.name + ".yaml"), text_of(it))
    ex.written += _write_if_changed(os.path.join(out_dir, "catalog.json"), manifest_json(cat, items, ex.jobs))
    ex.written += _write_if_changed(os.path.join(out_dir, "build.mk"), build_mk(cat, items, threads, out_dir))
    return ex


# The axes that can make a valid base recipe invalid (a pupil too wide for its iris, a paint
# renamed to one the recipe does not define); the others (seed, style, view, ...) cannot.
_RISKY_AXES = ("paints", "pupil_diameter")


def check_items(cat: Catalog, items: Sequence[Item], text_of: Callable[[Item], str], out_dir: str) -> None:
    """Every item is a recipe `check` accepts: one item of each distinct combination of the
    axes that could break it is validated, and a problem is reported at the catalog's axis."""
    from .recipe import load_recipe_text
    from .textures import texture_names

    names = texture_names()
    seen = set()
    for it in items:
        axes = dict(it.axes)
        key = (it.recipe,) + tuple(json.dumps(axes.get(a), sort_keys=True) for a in _RISKY_AXES)
        if key in seen:
            continue
        seen.add(key)
        text = text_of(it)
        path = os.path.join(out_dir, "items", it.name + ".yaml")
        try:
            load_recipe_text(text, path, texture_names=names)
        except RecipeError as e:
            where = next((a.pos for a in cat.axes if a.name in axes and a.name in _RISKY_AXES), cat.axes[0].pos)
            first = e.diagnostics[0]
            raise RecipeError([Diagnostic(where, f"item {it.name} ({it.axes_text() or it.recipe}) would not be a "
                                                 f"valid recipe: {first.message}", first.hint)]) from None


# What iriscompile writes into a catalog folder starts with these, so that expanding into a folder
# never replaces a file it did not write (someone's own build.mk, index.html, catalog.json).
_MARKERS = {"build.mk": "# build.mk for catalog '", "index.html": '<body data-items="'}
MAKE_SAFE_DIR = re.compile(r"^[\w./+,@~ :#-]+$")


def check_out_dir(out_dir: str, cat: Catalog, items: Sequence[Item]) -> None:
    """Refuse, before anything is written, a DIR that is not a folder, whose path make cannot
    name, or that holds files iriscompile did not write for this catalog."""
    if os.path.lexists(out_dir) and not os.path.isdir(out_dir):
        raise UserError(f"{out_dir} exists and is not a folder", "a catalog is expanded into a folder: choose another -o")
    full = os.path.abspath(out_dir)
    if not MAKE_SAFE_DIR.match(full):
        bad = sorted({ch for ch in full if not MAKE_SAFE_DIR.match(ch)})
        raise UserError(f"make cannot name files in {full!r}: its path has {' '.join(repr(b) for b in bad)}",
                        "choose a folder whose path has letters, digits, spaces and . _ - / : # , + @ ~ only")
    if not os.path.isdir(out_dir):
        return
    foreign = []
    for name, marker in _MARKERS.items():
        if not _starts_or_has(os.path.join(out_dir, name), marker, name == "index.html"):
            foreign.append(name)
    manifest = os.path.join(out_dir, "catalog.json")
    if os.path.lexists(manifest):
        try:
            with open(manifest, encoding="utf-8") as f:
                doc = json.load(f)
            other = doc.get("source") if isinstance(doc, dict) else None
        except (OSError, ValueError):
            other = None
        if other is None:
            foreign.append("catalog.json")
        elif other != os.path.basename(cat.path) or doc.get("catalog") != cat.name:
            raise UserError(f"{out_dir} holds catalog '{doc.get('catalog')}' (from {other}), not '{cat.name}'",
                            "expand each catalog into its own folder")
    for it in items:
        path = os.path.join(out_dir, "items", it.name + ".yaml")
        if not _starts_or_has(path, f"# {it.name}: item "):
            foreign.append(os.path.join("items", it.name + ".yaml"))
    if foreign:
        shown = ", ".join(foreign[:3]) + (f" and {len(foreign) - 3} more" if len(foreign) > 3 else "")
        raise UserError(f"{out_dir} already has {shown}, not written by `iriscompile catalog`",
                        "expand into an empty folder, or remove those files")


def _starts_or_has(path: str, marker: str, anywhere: bool = False) -> bool:
    """True if `path` does not exist, or is a regular file iriscompile wrote (it has the marker)."""
    if not os.path.lexists(path):
        return True
    if not os.path.isfile(path) or os.path.islink(path):
        return False
    try:
        with open(path, "rb") as f:
            head = f.read(4096 if anywhere else len(marker.encode()))
    except OSError:
        return False
    return marker.encode() in head if anywhere else head == marker.encode()


def _copy_if_changed(src: str, dst: str) -> int:
    from .store import write_bytes

    with open(src, "rb") as f:
        data = f.read()
    try:
        with open(dst, "rb") as f:
            if f.read() == data:
                return 0
    except OSError:
        pass
    write_bytes(dst, data)
    return 1


def _write_if_changed(path: str, text: str) -> int:
    from .store import write_text

    try:
        with open(path, encoding="utf-8") as f:
            if f.read() == text:
                return 0
    except OSError:
        pass
    write_text(path, text)      # readable by all, as a catalog is meant to be shared and served
    return 1


def manifest_json(cat: Catalog, items: Sequence[Item], jobs: Sequence[Job]) -> str:
    """catalog.json: json.dumps(doc, indent=1, sort_keys=True) of the catalog and its items,
    written an item at a time (the same bytes), so 100,000 items never exist as one document."""
    doc = {
        "catalog": cat.name,
        "description": cat.description,
        "source": os.path.basename(cat.path),
        "order": cat.order,
        "count": len(items),
        "axes": [a.name for a in cat.axes],
        "render": dict(cat.render),
        "nir": cat.nir,
        "items": [],
    }
    head, tail = json.dumps(doc, indent=1, sort_keys=True).split('"items": []', 1)
    if not items:
        return head + '"items": []' + tail + "\n"
    parts = [head, '"items": [\n']
    for k, (it, j) in enumerate(zip(items, jobs)):
        entry = {"name": it.name, "index": it.index, "recipe": j.recipe, "base": it.recipe,
                 "axes": {key: v for key, v in it.axes}, "image": j.image, "nir": j.nir, "sidecar": j.sidecar,
                 "mask": j.mask}
        text = json.dumps(entry, indent=1, sort_keys=True).replace("\n", "\n  ")   # two levels down
        parts.append(("  " if k == 0 else ",\n  ") + text)
    parts.append("\n ]" + tail + "\n")
    return "".join(parts)


def build_mk(cat: Catalog, items: Sequence[Item], threads: int = 1, folder: Optional[str] = None) -> str:
    """The job list as make rules: `make -C DIR -f build.mk -jN` or `make -f DIR/build.mk -jN`.
    HERE is found by make from build.mk's own place, so the folder can move; a folder whose path
    has a space, ':' or '#' (which make's functions would split or read as syntax) is written
    out, escaped for make in targets (HERE) and quoted for the shell in commands (HERE_SH)."""
    from .deps import make_escape

    full = os.path.abspath(folder) if folder else ""
    literal = bool(full) and re.search(r"[ :#]", full) is not None
    here = (f"HERE := {make_escape(full + '/')}\n" if literal
            else "HERE := $(abspath $(dir $(lastword $(MAKEFILE_LIST))))/\n")
    here_sh = (f"HERE_SH := \"{(full + '/').replace('#', chr(92) + '#')}\"\n" if literal else "HERE_SH := $(HERE)\n")
    iris = shlex.quote(sys.executable).replace("$", "$$").replace("#", "\\#")
    out = [f"# build.mk for catalog '{cat.name}' ({len(items)} items), written by `iriscompile catalog expand`.\n",
           "# make -C DIR -f build.mk -j2     (or make -f DIR/build.mk -j2 from anywhere)\n",
           "# Each render writes a dependency file (deps/*.d: recipe, textures, templates, package version),\n",
           "# so a changed texture or template re-renders exactly the items that use it.\n",
           ".DELETE_ON_ERROR:\n.SUFFIXES:\n",
           "# absolute, so the targets (and the .d files) are spelled the same however make is started\n",
           here, here_sh,
           f"IRIS ?= {iris} -m iriscompile\n\n",
           ".PHONY: all images nir truth\n"]
    jobs = [make_job(it.name, cat.nir, threads, prefix="$(HERE)") for it in items]
    shell_jobs = {j.name: make_job(j.name, cat.nir, threads, prefix="$(HERE_SH)") for j in jobs}
    out.append("all: images truth" + (" nir" if cat.nir else "") + "\n")
    out.append("images:" + "".join(f" \\\n  {j.image}" for j in jobs) + "\n")
    out.append("truth:" + "".join(f" \\\n  {j.sidecar}" for j in jobs) + "\n")
    if cat.nir:
        out.append("nir:" + "".join(f" \\\n  {j.nir}" for j in jobs) + "\n")
    out.append("\n")
    for j in jobs:
        for s, s_sh in zip(j.steps, shell_jobs[j.name].steps):
            target = s.outputs[-1] if len(s.outputs) > 1 else s.outputs[0]
            extra = " ".join(o for o in s.outputs if o != target)
            cmd = " ".join(("$(IRIS)",) + s_sh.argv[1:])
            out.append(f"{target}: {' '.join(s.inputs)}\n\t@mkdir -p \"$$(dirname \"$@\")\"\n\t{cmd}\n")
            if extra:
                out.append(f"{extra}: {target}\n")
    out.append("\n-include $(wildcard $(HERE)deps/*.d)\n")
    return "".join(out)


# ---------------------------------------------------------------------------------------------
# Running the jobs lives in runner.py (here, or on a Dask cluster through cluster.py); its names
# stay importable from here.

from .runner import (BuildResult, command, ensure_library, read_deps, run_job, run_jobs,  # noqa: E402,F401
                     up_to_date)
