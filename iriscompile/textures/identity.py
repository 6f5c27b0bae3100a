"""What a seed varies in an eye painted with `patterns: seeded`: its traits, then every layer's noise.

Two people's irises differ not only in where each fibre, crypt and freckle lies (the generators'
noise, drawn from each layer's own seed) but in how the iris is laid out: how far out the collarette
runs and how wavy it is, how dense and how long the fibres are, how large the crypts, how many
freckles, how ragged the pupil's and the iris's margins. Those are traits of the eye, so they are
drawn once per eye (from the recipe's seed) and every seeded texture of that eye takes them: its
collarette layers share one radius, its stroma layers one fibre density. A recipe that is not
seeded never comes here (its library textures are the manifest's, unchanged).

Whose eye: a seed alone named the eye, so two recipes painted with one seed (a catalog's seed axis
gives brown-12, green-30 and blue-50 the same seeds 101-110) were two people with the same traits,
and every layer of theirs that paints the same library map at the same place in the recipe (brown-12's
and green-30's fifth layer, stroma-radial-detail-3) had the same fibres at the same angle: a shared
piece of iris between two identities. A recipe's `identity:` (a catalog writes its base recipe's file name)
makes the eye that name and the seed (eye_seed), from which its traits and every layer's pattern are
drawn; a recipe without one draws them from its seed as before.

Each trait scales (or, for the collarette's radius, shifts) the generator parameters it names,
starting from the manifest entry's value or the generator's default, within a range that keeps the
texture a texture of its kind (the collarette inside COLLARETTE_LIMIT, a few fibres more or fewer).
"""
from __future__ import annotations

import dataclasses
import functools
import hashlib
import inspect
import math
import random

from iriscompile.textures import generators

# trait: (low, high, how, {generator: (params, ...)}). "scale": the parameter times a factor drawn
# log-uniformly in [low, high] (as much above 1 as below); "inverse": divided by it (more cells
# along the radius make shorter streaks, fewer crypt cells larger crypts); "shift": plus an offset
# drawn uniformly in [low, high] (rho units, the iris radius 1).
TRAITS = {
    # the pupillary zone's share of the iris: the collarette 0.40-0.46 of the radius out (it is
    # 0.44-0.45 in the library; the generators stop its ink before COLLARETTE_LIMIT, 0.5)
    "collarette radius": (-0.04, 0.01, "shift", {"collarette_spokes": ("ring_radius",),
                                                 "collarette_dots": ("ring_radius",)}),
    "collarette waviness": (0.6, 1.6, "scale", {"collarette_spokes": ("ring_wave",),
                                                "collarette_dots": ("ring_wave",)}),
    "fibre density": (0.75, 1.33, "scale", {"stroma_fibres": ("fibres",), "collarette_spokes": ("spokes",),
                                            "base_layer": ("fibres",), "sphincter_ring": ("fibres",)}),
    "fibre length": (0.7, 1.4, "inverse", {"stroma_fibres": ("streak_cells",)}),
    "crypt size": (0.75, 1.33, "inverse", {"stroma_fibres": ("crypt_cells",)}),
    "freckles": (0.6, 1.6, "scale", {"stroma_dots": ("count",), "collarette_dots": ("count", "ring_dots"),
                                     "sphincter_ring": ("dots",), "limbus_ring": ("dots",),
                                     "pupil_disc": ("dots",)}),
    "margin raggedness": (0.6, 1.6, "scale", {"limbus_ring": ("raggedness",), "pupil_disc": ("raggedness",)}),
}
INTEGER_MINIMUM = 2     # a count or a number of cells never drops below this


def eye_seed(identity, seed: int) -> int:
    """The number an eye's traits and patterns are drawn from: the seed itself for a recipe that
    names no identity (its maps as before), else a digest of the eye's name and the seed, so that two
    eyes of one seed and two names share nothing, and one eye's pictures share everything."""
    if identity is None:
        return seed
    return int(hashlib.sha256(f"eye:{identity}#{seed}".encode()).hexdigest()[:8], 16) & 0x7FFFFFFF


def layer_pattern_seed(layer_seed: int, identity, recipe_seed: int) -> int:
    """The seed a layer's map is painted from (patterns: seeded): its layer seed, spread over 31
    bits, and for a recipe that names its identity mixed with that eye (eye_seed), so that two eyes'
    layers at the same place in their recipes never share a pattern."""
    spread = (layer_seed * 2654435761 + 97) % (2 ** 31)
    return spread if identity is None else spread ^ eye_seed(identity, recipe_seed)


def eye_traits(eye_seed: int) -> dict:
    """The eye's traits, {trait: factor or offset}: the same for one seed, drawn afresh for another."""
    return dict(_drawn_traits(eye_seed))


@functools.lru_cache(maxsize=64)
def _drawn_traits(eye_seed: int) -> dict:
    """eye_traits' draw, kept: an item's three scenes ask it for each of their ~16 seeded maps
    (a string-seeded random.Random each time). Callers get a copy."""
    rng = random.Random(f"eye-traits:{eye_seed}")
    traits = {}
    for name, (low, high, how, _) in TRAITS.items():
        if how == "shift":
            traits[name] = rng.uniform(low, high)
        else:
            traits[name] = math.exp(rng.uniform(math.log(low), math.log(high)))
    return traits


@functools.lru_cache(maxsize=None)
def _defaults(generator: str) -> dict:
    """A generator's keyword defaults (its signature: read once, not for each of the ~50 maps an
    item's three scenes look up). Read-only for the callers."""
    return {k: p.default for k, p in inspect.signature(generators.GENERATORS[generator]).parameters.items()
            if p.default is not inspect.Parameter.empty}


def eye_params(generator: str, params: dict, eye_seed: int) -> dict:
    """A manifest entry's params with the eye's traits applied (a parameter the entry leaves out
    starts from the generator's default; one that is 0, such as no dots, stays 0)."""
    defaults = _defaults(generator)
    out = dict(params)
    for name, value in eye_traits(eye_seed).items():
        low, high, how, targets = TRAITS[name]
        for key in targets.get(generator, ()):
            base = out.get(key, defaults[key])
            if isinstance(base, bool) or not base:
                continue
            new = base + value if how == "shift" else base * value if how == "scale" else base / value
            out[key] = max(INTEGER_MINIMUM, round(new)) if isinstance(base, int) else round(float(new), 6)
    return out


def seeded_spec(spec, pattern_seed: int, eye_seed: int):
    """The library entry as one eye paints it: its generator, its params with the eye's traits,
    the layer's pattern seed."""
    return dataclasses.replace(spec, seed=pattern_seed, params=eye_params(spec.generator, spec.params, eye_seed))
