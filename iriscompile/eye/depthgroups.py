"""The optimised scene: groups of layers pre-composited in 2D into one cone each.

Each painted layer in the exact scene is two cones (a visible copy and a shadow copy), and every
camera, transmitted and shadow ray crosses all of them: 50 layers cost ~30x one layer (paper 3.1:
wide flat cones are awkward for spatial subdivision). Layers closer together than the parallax the
current view can show are composited here with the same equations (1) and (2) (composite.py), so the
ray tracer sees a few depth groups instead of 50 layers.

Within a group, light is assumed to arrive along the axis (in an oblique view, with the camera's
parallax baked in, along the brightest light's way: parallax.py) and at one strength for all its layers;
what reaches the group's top (through higher groups, the cornea, from each light) is still traced
by POV-Ray. The error is the parallax between layers of one group, kept under about a pixel.
"""
from __future__ import annotations

import hashlib
import json
import math
from collections import OrderedDict
from dataclasses import asdict, replace
from pathlib import Path
from typing import List, Sequence, Tuple

import numpy as np

from iriscompile.eye import composite, dilation, held, parallax
from iriscompile.model import CompositeLayer, Cone, PaintedLayer, Scene
from iriscompile.eye.geometry import AXIS_EPSILON
from iriscompile.files.store import content_digest

# The steepest a camera ray meets the iris (after refraction by the cornea): about 10 degrees in
# the front view, far more in the oblique one.
MAX_INCIDENCE_DEG = {"front": 12.0, "oblique": 50.0}
PARALLAX_BUDGET_PX = 1.0
# With the camera's parallax baked into each composite (parallax.py), what is left within a group
# is the light's direction, as in the front view: an oblique group spans what a front one does.
BAKED_INCIDENCE_DEG = MAX_INCIDENCE_DEG["front"]


def texture_size(scene: Scene) -> int:
    """Match the composite's resolution to what the render can show of the iris."""
    from iriscompile.model import FRAME_MM

    iris_px = 2 * scene.iris_radius / FRAME_MM * max(scene.camera.width, scene.camera.height)
    size = int(math.ceil(iris_px * 2.0 / 64.0)) * 64
    return max(128, min(1024, size))


def group_layers(scene: Scene, spacing: float, view: str, baked: bool = False) -> List[Tuple[PaintedLayer, ...]]:
    """Consecutive layers whose depth span stays within the parallax budget of this view (`baked`:
    with the camera's parallax baked into the composites, BAKED_INCIDENCE_DEG)."""
    from iriscompile.model import FRAME_MM

    pixel_mm = FRAME_MM / max(scene.camera.width, scene.camera.height)
    # a turned eye (a gaze) is seen that much more steeply
    turned = math.degrees(math.acos(math.cos(math.radians(scene.gaze[0])) * math.cos(math.radians(scene.gaze[1]))))
    incidence = BAKED_INCIDENCE_DEG if baked else min(80.0, MAX_INCIDENCE_DEG[view] + turned)
    max_depth = PARALLAX_BUDGET_PX * pixel_mm / math.tan(math.radians(incidence))
    per_group = max(1, int(max_depth / spacing))
    layers = list(scene.layers)
    # The base layer (number 0) joins the bottom group; group from the bottom up.
    groups, current = [], []
    first = 0
    for layer in layers:
        if layer.number - first >= per_group and current:
            groups.append(tuple(current))
            current, first = [], layer.number
        current.append(layer)
    if current:
        groups.append(tuple(current))
    return groups


def _group_key(scene: Scene, layers: Sequence[PaintedLayer], with_base: bool, size: int, seen: str = "") -> str:
    """Name of the cached composite: a hash of everything that goes into it."""
    def stamp(name: str) -> str:
        p = composite.find_file(name, scene.search_path)
        kept = held.held(p)         # a seeded map held in memory: its samples' digest
        return kept.digest if kept is not None else content_digest(p)

    data = {
        "v": 6, **({"seen": seen} if seen else {}), "paint_threshold": composite.PAINT_THRESHOLD, "size": size, "radius": scene.iris_radius,
        "pupil": asdict(scene.pupil),
        "layers": [(l.number, [(m.file, m.rotate, stamp(m.file)) for m in l.masks], l.colour, l.opacity)
                   for l in layers],
    }
    tag = dilation.model_tag(scene.pupil)
    if tag:                 # an off-centre or elliptical pupil's tissue moves as dilation.py says now
        data["model"] = tag
    if with_base:
        b = scene.base
        data["base"] = (b.mask.file, b.mask.rotate, stamp(b.mask.file), b.colour, b.under)
    return hashlib.sha256(json.dumps(data, sort_keys=True).encode()).hexdigest()[:20]


# zlib level 0 (stored, not compressed) for a composite of held maps, which one povray run reads
# and nothing keeps (held.transient_folder): deflating its 16-bit samples at level 1 was ~0.08
# CPU-s of a 256 px data-set item (bench/item_split.py), storing them ~0.01. povray decodes the
# same samples either way. A composite in the cache keeps level 1 (it stays on the disk). Nor is
# it flushed to the disk (fsync) before its rename: the folder goes when the batch ends, and a
# crash loses it anyway; a 256 px item wrote four, each an fsync on a shared disk.
TRANSIENT_COMPRESSION = 0


def _write_png(path: Path, pixels: np.ndarray, transient: bool = False) -> None:
    from iriscompile.files import store

    # 4 channels are written as given (straight_alpha), though they hold premultiplied colour.
    if transient:
        store.write_png(path, pixels, bits=16, colourspace=None, compression=TRANSIENT_COMPRESSION, durable=False)
    else:
        store.write_png(path, pixels, bits=16, colourspace=None, seal=True)


def _of_held_maps(scene: Scene, group: Sequence[PaintedLayer], with_base: bool) -> bool:
    """Whether a group's composite is made from a map held in memory (a catalog item's seeded
    maps, held.py): then it is this item's alone, and transient."""
    masks = [m for l in group for m in l.masks] + ([scene.base.mask] if with_base else [])
    return any(held.held(composite.find_file(m.file, scene.search_path)) is not None for m in masks)


def optimise(scene: Scene) -> Scene:
    if not scene.layers:
        return scene
    spacing = _spacing(scene)
    groups = group_layers(scene, spacing, scene.view, baked=parallax.applies(scene))
    size = texture_size(scene)
    from iriscompile.files import places

    folder = places.cache_dir("composites")

    made = [_group(scene, group, index == 0, size, folder, spacing) for index, group in enumerate(groups)]
    search = tuple(scene.search_path) + tuple(dict.fromkeys(str(where) for _, where in made))
    return replace(scene, layers=(), composites=tuple(c for c, _ in made), search_path=search, base=scene.base,
                   base_in_composite=True)


def _group(scene: Scene, group: Sequence[PaintedLayer], with_base: bool, size: int, folder: Path,
           spacing: float) -> Tuple[CompositeLayer, Path]:
    """One depth group composited in 2D (cached by content) and placed on its cone, and the folder
    its files are in: `folder` (the cache's), or for a group of held maps the transient folder. In
    an oblique view its composite shows each layer where the camera sees it (parallax.py); its
    shadow copy, what light lower groups get, stays axial."""
    # The group sits at the mean depth of its layers (the base counts as layer 0).
    numbers = [l.number for l in group] + ([0] if with_base else [])
    depth = sum(numbers) / len(numbers) * spacing
    seen = None
    f = parallax.field(scene, size, depth) if group else None
    if f is not None:
        lifts = parallax.lifts([l.number for l in reversed(group)], spacing, depth)
        lit = parallax.light_field(scene, size, depth)
        seen = composite.Parallax(lifts, -depth, *f, *(lit or (None, None, None)))
    key = _group_key(scene, group, with_base, size, _field_digest(seen))
    image = f"group-{key}.png"
    shadow = f"group-{key}-shadow.png"
    from iriscompile.files import store

    transient = _of_held_maps(scene, group, with_base)
    twin = None
    if transient:       # made in this process, whole or not at all (renamed into place)
        folder = held.transient_folder()
        ready = (folder / image).is_file() and (folder / shadow).is_file()
        if not ready and not scene.nir and held.nir_twins_wanted():
            twin = _nir_twin(scene, group, with_base, size, seen, folder)
    else:
        ready = store.cached(folder / image) and store.cached(folder / shadow)
    if not ready:
        layers = list(reversed(group))
        if twin is not None:
            grey, (twin_image, twin_shadow) = twin
            stack, stack_nir = composite.composite_pair(scene, layers, size, grey, with_base=with_base,
                                                        clip_to_ring=False)
            if seen is not None:
                camera, camera_nir = composite.composite_pair(scene, layers, size, grey, with_base=with_base,
                                                              clip_to_ring=False, parallax=seen)
            else:
                camera, camera_nir = stack, stack_nir
            _write_group(twin_image, twin_shadow, stack_nir, camera_nir, transient)
        else:
            stack = composite.composite_fast(scene, layers, size, with_base=with_base, clip_to_ring=False)
            if seen is not None:
                camera = composite.composite_fast(scene, layers, size, with_base=with_base,
                                                  clip_to_ring=False, parallax=seen)
            else:
                camera = stack
        _write_group(folder / image, folder / shadow, stack, camera, transient)
    cones = tuple(Cone(round(c.z0 - depth, 6), c.r0, round(c.z1 - depth, 6), c.r1) for c in scene.base.cones)
    if seen is not None:
        cones = _inward(cones, _reach(seen, size, scene.iris_radius))
    first, last = (group[0].number, group[-1].number) if group else (0, 0)
    return CompositeLayer(f"layers {first}-{last}" if group else "the base", cones, image, shadow, first, last,
                          tuple(m.source or m.file for l in group for m in l.masks),
                          tuple(l.number for l in group)), folder


def _write_group(image: Path, shadow: Path, stack, camera, transient: bool) -> None:
    """A group's two PNGs: its shadow copy (the axial stack's light) and what the camera sees of it."""
    # Premultiplied colour (read with `premultiplied on`): bilinear interpolation of straight
    # colour would bleed the undefined colour of clear texels into painted ones.
    alpha = 1.0 - camera.transmit
    _write_png(shadow, np.clip(stack.light, 0, 1), transient)
    _write_png(image, np.concatenate([np.clip(camera.colour, 0, 1), alpha[..., None]], axis=2), transient)


def _nir_twin(scene: Scene, group: Sequence[PaintedLayer], with_base: bool, size: int, seen, folder: Path):
    """The NIR scene's twin of this RGB group (held.making_nir_twins): its colours (each layer's
    and the base's NIR reflectance, as grey, as compiler.scene gives the NIR scene) and the files
    its composite goes to, named by the twin's own group key; None when they are already made.
    The NIR scene has the RGB scene's camera, lights and geometry, so the same parallax."""
    b = scene.base
    grey = composite.Colours(tuple((l.nir,) * 3 for l in reversed(group)), (b.nir,) * 3, (b.under_nir,) * 3)
    twin_scene = replace(scene, nir=True, base=replace(b, colour=grey.base, under=grey.under))
    twin_group = [replace(l, colour=(l.nir,) * 3) for l in group]
    key = _group_key(twin_scene, twin_group, with_base, size, _field_digest(seen))
    files = (folder / f"group-{key}.png", folder / f"group-{key}-shadow.png")
    if files[0].is_file() and files[1].is_file():
        return None
    return grey, files


def _reach(seen, size: int, radius: float) -> float:
    """How far inside its cone's inner edge (mm) a group seen obliquely shows paint: each layer's
    pupil edge lies lift x Fr from where the axis puts it (and a texel more)."""
    most = max(abs(v) for v in seen.lifts + (seen.base_lift,))
    return most * float(np.abs(seen.fr).max()) + 2.0 * radius / size


def _inward(cones: Tuple[Cone, ...], reach: float) -> Tuple[Cone, ...]:
    """The cones with the innermost one carried on inwards by `reach` mm, on its own slope: where
    the camera sees the pupil edges of the group's layers that lie off its depth (seen obliquely,
    the stack's inner wall, which the cone's edge would cut)."""
    c = cones[0]
    r0 = max(AXIS_EPSILON, c.r0 - reach)
    slope = (c.z1 - c.z0) / (c.r1 - c.r0)
    return (Cone(round(c.z0 - slope * (c.r0 - r0), 6), round(r0, 6), c.z0, c.r0),) + tuple(cones)


# The last few field digests, by the lifts and the very arrays (parallax.py keeps its fields,
# read-only): a group's digest is asked for by its RGB scene, its NIR twin and the NIR scene, and
# each was ~3 ms of rounding and hashing 384 px fields. The arrays are held here, so an id is
# never another array's while its entry lasts.
_FIELD_DIGESTS = 8
_field_digests: "OrderedDict[tuple, tuple]" = OrderedDict()


def _field_digest(seen) -> str:
    """What the cache key needs of a baked parallax: its lifts and its field (rounded to 1e-5)."""
    if seen is None:
        return ""
    arrays = (seen.fx, seen.fy, seen.fr, seen.gx, seen.gy, seen.gr)
    key = (repr(seen.lifts + (seen.base_lift,)), tuple(id(a) for a in arrays))
    kept = _field_digests.get(key)
    if kept is not None and all(a is b for a, b in zip(kept[0], arrays)) \
            and all(a is None or not a.flags.writeable for a in arrays):
        _field_digests.move_to_end(key)
        return kept[1]
    h = hashlib.sha256(json.dumps([round(v, 9) for v in seen.lifts + (seen.base_lift,)]).encode())
    for a in arrays:
        if a is None:
            continue
        h.update(np.round(a.astype(np.float64), 5).tobytes())
    digest = h.hexdigest()[:20]
    if all(a is None or not a.flags.writeable for a in arrays):     # a field that cannot change
        _field_digests[key] = (arrays, digest)
        while len(_field_digests) > _FIELD_DIGESTS:
            _field_digests.popitem(last=False)
    return digest


def base_group(scene: Scene) -> Scene:
    """The exact scene's base as a composite of its own, for a pupil that is not round and centred:
    the base cone's round hole is smaller than the pupil, and the composite cuts the pupil's shape."""
    from iriscompile.files import places

    folder = places.cache_dir("composites")
    size = texture_size(scene)
    group, where = _group(scene, (), True, size, folder, 0.0)
    return replace(scene, composites=(group,) + tuple(scene.composites), base_in_composite=True,
                   search_path=tuple(scene.search_path) + (str(where),))


def _spacing(scene: Scene) -> float:
    layer = scene.layers[0]
    return round((scene.base.cones[0].z0 - layer.cones[0].z0) / layer.number, 9)
