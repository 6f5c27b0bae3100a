"""Procedural generators for the standard texture library (paper section 3.2, Figures 3 and 5).

Every generator has the signature ``generator(rng, size, **params) -> float32 array (size, size)``
with values in [0, 1]: an *opacity map*, i.e. paint density (0 = no paint, 1 = full paint).

Geometry convention (the compiler relies on it):
  * the square image spans the iris disc exactly: image centre = eye axis, half-width = iris root
    radius, so the normalised radius rho = r / R_iris is 1 at the middle of each image edge;
  * theta = atan2(y, x) with +y up (image row 0 is the top);
  * pixels with rho > 1 are 0, except for base layers, which fill to the image edge so that texture
    filtering never pulls black in at the iris root;
  * the nominal pupil edge is at rho = 1/3 (a 4 mm pupil in a 12 mm iris).
The sclera texture uses the same convention over the sclera's front disc (radius 11.5 mm), which
puts the limbus at rho ~ 0.52.

All lengths in ``params`` are in rho units (fractions of the iris radius), never pixels, so a
texture generated at 256 px for a test is a down-scaled version of the 1024 px library image.

Iris structure is radial: fibres run from the pupil to the root and crypts are elongated radially.
So the noise used here is value noise defined on the (theta, rho) plane -- many cells around the
circle, few along the radius -- rather than isotropic noise on the image plane.
"""

from __future__ import annotations

import math
from functools import lru_cache

import numpy as np

from iriscompile.eye import kernel

PUPIL_RHO = 1.0 / 3.0  # 4 mm pupil in a 12 mm iris
SCLERA_LIMBUS_RHO = 6.0 / 11.5  # iris radius / sclera radius


# ----------------------------------------------------------------------------------------------
# Shared building blocks
# ----------------------------------------------------------------------------------------------


@lru_cache(maxsize=4)
def polar_grid(size: int) -> tuple[np.ndarray, np.ndarray]:
    """(rho, u) for every pixel centre of the square image; u = theta / 2pi in [0, 1). Cached."""
    coords = (np.arange(size, dtype=np.float32) + 0.5 - size / 2) / (size / 2)
    x = coords[np.newaxis, :]
    y = -coords[:, np.newaxis]  # row 0 is the top, i.e. +y
    rho = np.sqrt(x * x + y * y).astype(np.float32)
    u = ((np.arctan2(y, x) / (2 * np.pi)) % 1.0).astype(np.float32)
    rho.setflags(write=False)
    u.setflags(write=False)
    return rho, u


# Iris patterns are built on a *polar canvas*: rows = angle (u), columns = rho in [0, 1].
# On it, radial structure is natural, anything that depends on rho alone is a cheap row vector
# (broadcast), and value noise is separable. One bilinear remap then turns the canvas into the
# square image. The canvas has about 2 samples per image pixel of circumference at the root.


def canvas_shape(size: int) -> tuple[int, int]:
    return 2 * size, size // 2


@lru_cache(maxsize=4)
def canvas_coords(size: int) -> tuple[np.ndarray, np.ndarray]:
    """(rho row vector (1, n_rho), u column vector (n_theta, 1)) of canvas sample centres."""
    n_theta, n_rho = canvas_shape(size)
    rho = ((np.arange(n_rho, dtype=np.float32) + 0.5) / n_rho)[np.newaxis, :]
    u = ((np.arange(n_theta, dtype=np.float32) + 0.5) / n_theta)[:, np.newaxis]
    rho.setflags(write=False)
    u.setflags(write=False)
    return rho, u


@lru_cache(maxsize=2)
def _remap_tables(size: int):
    """Gather indices and weights for polar canvas -> square image (bilinear, wraps in theta).

    Beyond rho = 1 the outermost canvas column is repeated, which is how base layers fill to
    the image edge.
    """
    n_theta, n_rho = canvas_shape(size)
    rho, u = polar_grid(size)
    ft = u * n_theta - 0.5
    fr = np.clip(rho * n_rho - 0.5, 0.0, n_rho - 1.0)
    i0 = np.floor(ft).astype(np.int64)
    wt = (ft - i0).astype(np.float32)
    i0 %= n_theta
    i1 = (i0 + 1) % n_theta
    j0 = np.minimum(fr.astype(np.int64), n_rho - 2)
    wr = (fr - j0).astype(np.float32)
    return (i0 * n_rho + j0, i1 * n_rho + j0, wt, wr)


def polar_to_square(canvas: np.ndarray, size: int) -> np.ndarray:
    """Resample a polar canvas (n_theta, n_rho) to the (size, size) image."""
    idx00, idx10, wt, wr = _remap_tables(size)
    # Canvases that depend on rho only are row vectors; expand before the flat gather.
    canvas = np.broadcast_to(np.asarray(canvas, dtype=np.float32), canvas_shape(size))
    flat = np.ascontiguousarray(canvas).ravel()
    fast = kernel.polar_gather(flat, idx00, idx10, wt, wr)     # the same bits, ~5x cheaper
    if fast is not None:
        return fast
    a = flat[idx00]
    b = flat[idx10]
    near = a + (b - a) * wt
    a = flat[idx00 + 1]
    b = flat[idx10 + 1]
    far = a + (b - a) * wt
    return near + (far - near) * wr


def smoothstep(edge0: float, edge1, x):
    t = np.clip((x - edge0) / (edge1 - edge0), 0.0, 1.0)
    return t * t * (3.0 - 2.0 * t)


def band(rho, inner: float, outer: float, soft: float):
    """1 inside [inner, outer], falling smoothly to 0 over ``soft`` on both sides."""
    return smoothstep(inner - soft, inner, rho) * (1.0 - smoothstep(outer, outer + soft, rho))


def _interpolation_matrix(samples: np.ndarray, cells: int, periodic: bool) -> np.ndarray:
    """(len(samples), nodes) matrix of smooth (C1) interpolation weights between lattice nodes."""
    nodes = cells if periodic else cells + 1
    f = samples * cells
    lower = np.minimum(np.floor(f).astype(np.int64), cells - 1 if not periodic else cells)
    t = f - lower
    t = t * t * (3 - 2 * t)  # smoothstep: no visible lattice creases
    upper = lower + 1
    if periodic:
        lower %= cells
        upper %= cells
    weights = np.zeros((len(samples), nodes), dtype=np.float32)
    rows = np.arange(len(samples))
    weights[rows, lower] += 1 - t
    weights[rows, upper] += t
    return weights


def polar_noise(rng: np.random.Generator, size: int, cells_around: int,
                cells_radial: int) -> np.ndarray:
    """Smooth value noise in [0, 1] on the polar canvas, periodic in theta.

    ``cells_around`` >> ``cells_radial`` gives radial streaks (fibres); similar counts give blobs
    that are still stretched radially near the root, as crypts are. Separable, so it is two
    small matrix products rather than per-pixel lattice lookups.
    """
    cells_around = max(int(cells_around), 1)
    cells_radial = max(int(cells_radial), 1)
    rho, u = canvas_coords(size)
    lattice = rng.random((cells_around, cells_radial + 1), dtype=np.float32)
    along_theta = _interpolation_matrix(u[:, 0], cells_around, periodic=True)
    along_rho = _interpolation_matrix(rho[0], cells_radial, periodic=False)
    return (along_theta @ lattice) @ along_rho.T


def warp_around(canvas: np.ndarray, shift_turns: np.ndarray) -> np.ndarray:
    """Sample the canvas at u + shift (in turns, broadcastable): bends radial fibres a little."""
    n_theta, n_rho = canvas.shape
    f = np.arange(n_theta, dtype=np.float32)[:, np.newaxis] + shift_turns * n_theta
    if f.dtype == np.float32:        # the kernel follows numpy's types for float32 rows (t, the blend: float64)
        fast = kernel.warp_gather(canvas, np.broadcast_to(f, canvas.shape))
        if fast is not None:
            return fast
    i0 = np.floor(f).astype(np.int32)
    t = f - i0
    i0 %= n_theta
    i1 = i0 + 1
    i1[i1 == n_theta] = 0
    cols = np.arange(n_rho, dtype=np.int32)[np.newaxis, :]
    flat = np.ascontiguousarray(canvas, dtype=np.float32).ravel()
    a = flat[i0 * n_rho + cols]
    return a + (flat[i1 * n_rho + cols] - a) * t


def fibre_field(rng, size, cells_around, cells_radial, octaves=2, warp=0.0):
    """Radial fibre noise in [0, 1] on the polar canvas: angular octaves, slightly curved."""
    total = 0.0
    weight_sum = 0.0
    weight = 1.0
    for octave in range(octaves):
        total = total + weight * polar_noise(rng, size, cells_around * 2 ** octave,
                                             cells_radial * 2 ** octave)
        weight_sum += weight
        weight *= 0.5
    total = total / weight_sum
    if warp:
        # Real fibres wander a little as they run outwards; warp=1 bends a fibre by at most
        # ~2 degrees of arc between pupil and root.
        total = warp_around(total, warp * 0.012 * (polar_noise(rng, size, 5, 3) - 0.5))
    return total


def periodic_curve(rng: np.random.Generator, u: np.ndarray, harmonics: int,
                   amplitude: float) -> np.ndarray:
    """A smooth random closed curve r(theta) - r0, peak |value| <= amplitude (the wavy collarette)."""
    table_u = np.arange(2048, dtype=np.float64) / 2048
    curve = np.zeros_like(table_u)
    for k in range(1, harmonics + 1):
        # 1/k fall-off keeps the curve smooth: a few big undulations with small ripples on them.
        curve += rng.normal() / k * np.cos(2 * np.pi * (k * table_u + rng.random()))
    curve *= amplitude / max(np.abs(curve).max(), 1e-9)
    return curve.astype(np.float32)[(u * 2048).astype(np.int32) % 2048]


def gaussian_blur(image: np.ndarray, sigma_px: float) -> np.ndarray:
    """Approximate Gaussian blur: three box passes per axis (cumsum, O(N), no pixel loops)."""
    if sigma_px < 0.3:
        return image
    radius = max(int(round(math.sqrt(sigma_px * sigma_px * 4.0 + 1.0) / 2.0)), 1)
    out = image.astype(np.float32, copy=True)
    for axis in (0, 1):
        for _ in range(3):
            out = _box_blur_axis(out, radius, axis)
    return out


def _box_blur_axis(image: np.ndarray, radius: int, axis: int) -> np.ndarray:
    fast = kernel.box_blur_axis(image, radius, axis) if image.ndim == 2 else None   # the same bits
    if fast is not None:
        return fast
    pad = [(0, 0), (0, 0)]
    pad[axis] = (radius + 1, radius)
    padded = np.pad(image, pad, mode="edge")
    summed = np.cumsum(padded, axis=axis, dtype=np.float64)
    width = 2 * radius + 1
    hi = [slice(None), slice(None)]
    lo = [slice(None), slice(None)]
    hi[axis] = slice(width, None)
    lo[axis] = slice(0, -width)
    return ((summed[tuple(hi)] - summed[tuple(lo)]) / width).astype(np.float32)


def random_annulus_points(rng, count, inner, outer):
    """Points uniformly distributed by area in the annulus inner <= rho <= outer."""
    rho = np.sqrt(rng.uniform(inner * inner, outer * outer, count))
    theta = rng.uniform(0.0, 2 * np.pi, count)
    return rho, theta


def splat_dots(image, rho, theta, radius, *, elongation=1.0, sharpness=2.0, amplitude=1.0):
    """Paint elliptical dots (in place, max-compositing) at polar positions.

    radius: rho units (scalar or per dot); elongation stretches each dot along its own radius
    (smeared dots are smudged outwards, as a brush drawn from pupil to root would);
    sharpness: exponent of exp(-(d/r)^p) -- 2 is a soft Gaussian smudge, 8+ a well-defined dot.
    Vectorised over all dots at once: one small window per dot.
    """
    size = image.shape[0]
    half = size / 2
    count = len(rho)
    if count == 0:
        return image
    radius_px = np.broadcast_to(np.asarray(radius, dtype=np.float32), (count,)) * half
    amplitude = np.broadcast_to(np.asarray(amplitude, dtype=np.float32), (count,))
    along_px = radius_px * elongation
    reach = 2.2 if sharpness <= 2 else 1.6  # where exp(-(d/r)^p) has become negligible
    window = int(math.ceil(float(np.max(np.maximum(along_px, radius_px))) * reach)) + 1
    offsets = np.arange(-window, window + 1, dtype=np.float32)
    cx = half + rho * np.cos(theta) * half
    cy = half - rho * np.sin(theta) * half
    col0 = np.floor(cx).astype(np.int32)
    row0 = np.floor(cy).astype(np.int32)
    cols = col0[:, None, None] + offsets.astype(np.int32)[None, None, :]
    rows = row0[:, None, None] + offsets.astype(np.int32)[None, :, None]
    dx = (cols + 0.5 - cx[:, None, None]).astype(np.float32)
    dy = -(rows + 0.5 - cy[:, None, None]).astype(np.float32)
    cos_t = np.cos(theta).astype(np.float32)[:, None, None]
    sin_t = np.sin(theta).astype(np.float32)[:, None, None]
    along = (dx * cos_t + dy * sin_t) / along_px[:, None, None]
    across = (-dx * sin_t + dy * cos_t) / radius_px[:, None, None]
    dist2 = along * along + across * across
    value = amplitude[:, None, None] * np.exp(-np.power(dist2, sharpness / 2.0))
    inside = (rows >= 0) & (rows < size) & (cols >= 0) & (cols < size)
    rows, cols = np.broadcast_arrays(rows, cols)
    if not (image.dtype == np.float32 and value.dtype == np.float32 and image.flags.c_contiguous
            and kernel.scatter_max(image, rows[inside].astype(np.int64) * image.shape[1] + cols[inside],
                                   value[inside])):
        np.maximum.at(image, (rows[inside], cols[inside]), value[inside])
    return image


# finish's two radial weights depend on the map's size and the band alone, not on the map: made
# once, not for each of a data-set item's ~16 maps (at 384 px they were ~2 ms of finish's 2.3).
# The same arrays, so the same products. Keyed by each limit's type too: a float64 limit would
# make the band float64 (numpy's promotion), a Python float leaves it float32.
@lru_cache(maxsize=64)
def _radial_band(size: int, limits: tuple) -> np.ndarray:
    rho, _ = polar_grid(size)
    out = band(rho, *(v for _, v in limits))
    out.setflags(write=False)
    return out


@lru_cache(maxsize=4)
def _disc_edge(size: int) -> np.ndarray:
    """One pixel's soft edge at rho = 1, so the disc boundary is anti-aliased, not stair-stepped."""
    rho, _ = polar_grid(size)
    pixel = 2.0 / size
    out = 1.0 - smoothstep(1.0 - pixel, 1.0, rho)
    out.setflags(write=False)
    return out


def finish(image, blur_rho=0.0, keep_outside=False, limits=None):
    """Blur (sigma in rho units), clamp to [0, 1], and clear everything outside the iris disc.

    limits=(inner, outer, soft): radial band the paint must stay in, applied *after* the blur so
    blurring never carries paint out of it (e.g. the collarette past rho = 0.5).
    """
    size = image.shape[0]
    if blur_rho:
        image = gaussian_blur(image, blur_rho * size / 2)
    if limits is not None:
        image = image * _radial_band(size, tuple((type(v), v) for v in limits))
    if not keep_outside:
        image = image * _disc_edge(size)
    return np.clip(image, 0.0, 1.0).astype(np.float32)


def contrast(field, threshold, width):
    """Turn a [0,1] noise field into paint: 0 below threshold, 1 above threshold + width."""
    return smoothstep(threshold, threshold + width, field)


# ----------------------------------------------------------------------------------------------
# Stroma: covers nearly all of the iris -- radial smears, well-defined dots, smeared dots
# ----------------------------------------------------------------------------------------------


def stroma_fibres(rng, size, *, fibres=220, streak_cells=6, threshold=0.55, width=0.12,
                  density=1.0, warp=1.0, crypts=0.0, crypt_cells=48, blur=0.0,
                  inner=0.35, outer=0.97, ridged=False):
    """Radial smears / fibres from pupil to root; optional crypts (radial holes in the paint).

    ridged=True paints the level crossings of the noise (1 - |2n - 1|): thin lines of nearly even
    width, i.e. fine fibres, instead of wedge-shaped smears that widen towards the root.
    """
    fibre = fibre_field(rng, size, fibres, 3, octaves=2, warp=warp)
    if ridged:
        fibre = 1.0 - np.abs(2.0 * fibre - 1.0)
    # Streaks do not all run the whole width: a coarser field switches them on and off along
    # the radius so smear lengths vary.
    streaks = smoothstep(0.25, 0.6, polar_noise(rng, size, max(fibres // 4, 8), streak_cells))
    paint = contrast(fibre, threshold, width) * streaks * density
    if crypts:
        crypt_field = polar_noise(rng, size, crypt_cells, 10)
        paint *= 1.0 - crypts * contrast(crypt_field, 0.68, 0.08)
    return finish(polar_to_square(paint, size), blur, limits=(inner, outer, 0.03))


def stroma_dots(rng, size, *, count=900, radius=0.012, radius_jitter=0.4, sharpness=8.0,
                elongation=1.0, amplitude=1.0, amplitude_jitter=0.2, blur=0.0,
                inner=0.36, outer=0.96, strings=0):
    """Dots over the stroma: well-defined (sharpness high) or smeared (low sharpness, elongated).

    ``strings`` > 0 lines dots up on that many radial strings, as pigment dots follow fibres.
    """
    image = np.zeros((size, size), dtype=np.float32)
    dot_rho, dot_theta = random_annulus_points(rng, count, inner, outer)
    if strings:
        string_angles = rng.uniform(0, 2 * np.pi, strings)
        dot_theta = string_angles[rng.integers(0, strings, count)] + rng.normal(0, 0.006, count)
    dot_radius = radius * (1 + radius_jitter * rng.uniform(-1, 1, count))
    dot_amp = amplitude * (1 - amplitude_jitter * rng.random(count))
    splat_dots(image, dot_rho, dot_theta, dot_radius, elongation=elongation,
               sharpness=sharpness, amplitude=dot_amp)
    return finish(image, blur, limits=(inner - 0.03, outer + 0.03, 0.01))


def stroma_furrows(rng, size, *, furrows=6, inner=0.5, outer=0.94, width=0.01, wave=0.008,
                   harmonics=8, arc_cells=6, arc_share=0.55, crypts=0.8, crypt_cells=36,
                   crypt_radial=8, crypt_threshold=0.66, blur=0.002):
    """Contraction furrows: thin concentric arcs across the ciliary zone, each wavy and broken
    into pieces, with coarse crypts between them. The paper's stroma is dots and smears; real
    irises also show these rings of folds (miche-001's brown iris has them), and unwrapped they
    run round the iris, which no dot or smear map does (README, Matching the fellow eye).

    furrows: arcs between inner and outer (rho); width: their half-width; wave: how far each
    wanders in rho; arc_share: the share of the turn each covers (broken by a coarse noise of
    arc_cells cells round the turn); crypts: the strength of blotches of crypt_cells x
    crypt_radial cells above crypt_threshold."""
    rho, u = canvas_coords(size)
    paint = np.zeros(canvas_shape(size), dtype=np.float32)
    spacing = (outer - inner) / furrows
    for k in range(furrows):
        centre = inner + spacing * (k + 0.5 + rng.uniform(-0.25, 0.25))
        curve = centre + periodic_curve(rng, u[:, 0], harmonics, wave)[:, np.newaxis]
        pieces = contrast(polar_noise(rng, size, arc_cells, 1)[:, :1], 1.0 - arc_share - 0.08, 0.16)
        profile = np.exp(-(((rho - curve) / width) ** 2))
        paint = np.maximum(paint, profile * pieces)
    if crypts:
        blotches = contrast(polar_noise(rng, size, crypt_cells, crypt_radial), crypt_threshold, 0.08)
        paint = np.maximum(paint, crypts * blotches)
    return finish(polar_to_square(paint, size), blur, limits=(inner - 0.04, outer + 0.03, 0.02))


# ----------------------------------------------------------------------------------------------
# Collarette: confined to the inner half -- radial spokes or dots, and the wavy collarette ring
# ----------------------------------------------------------------------------------------------

COLLARETTE_LIMIT = 0.5  # no ink at or beyond half the iris radius


def _collarette_ring(rng, size, ring_radius, ring_wave, ring_width, harmonics):
    """The wavy ring on the canvas, and its radius r_c(theta) per canvas row."""
    rho, u = canvas_coords(size)
    ring_r = ring_radius + periodic_curve(rng, u, harmonics, ring_wave)
    ring = np.exp(-0.5 * ((rho - ring_r) / ring_width) ** 2)
    return ring, ring_r


# Ink allowed only between the pupil and (strictly inside) rho = 0.5.
COLLARETTE_BAND = (PUPIL_RHO + 0.008, COLLARETTE_LIMIT - 0.012, 0.008)


def collarette_spokes(rng, size, *, spokes=120, threshold=0.5, width=0.15, ring_radius=0.45,
                      ring_wave=0.018, ring_width=0.010, ring_strength=1.0, harmonics=9,
                      blur=0.0, warp=0.6, ridged=True):
    """Radial spokes from the pupil margin out to a wavy collarette ring (ridged: thin spokes)."""
    rho, _ = canvas_coords(size)
    ring, ring_r = _collarette_ring(rng, size, ring_radius, ring_wave, ring_width, harmonics)
    spoke_field = fibre_field(rng, size, spokes, 2, octaves=2, warp=warp)
    if ridged:
        spoke_field = 1.0 - np.abs(2.0 * spoke_field - 1.0)
    spoke_paint = contrast(spoke_field, threshold, width)
    # Spokes fade in just outside the pupil and stop at the ring, which they feed into.
    spoke_paint *= smoothstep(PUPIL_RHO, PUPIL_RHO + 0.025, rho)
    spoke_paint *= 1.0 - smoothstep(ring_r - 0.01, ring_r + 0.005, rho)
    paint = np.maximum(spoke_paint, ring_strength * ring)
    return finish(polar_to_square(paint, size), blur, limits=COLLARETTE_BAND)


def collarette_dots(rng, size, *, count=260, radius=0.009, radius_jitter=0.4, sharpness=8.0,
                    elongation=1.0, ring_radius=0.45, ring_wave=0.015, ring_width=0.009,
                    ring_strength=0.9, ring_dots=140, harmonics=9, blur=0.0):
    """Dots (well-defined or smeared) in the pupillary zone, with dots strung along the ring."""
    ring, ring_r = _collarette_ring(rng, size, ring_radius, ring_wave, ring_width, harmonics)
    image = np.zeros((size, size), dtype=np.float32)
    dot_rho, dot_theta = random_annulus_points(rng, count, PUPIL_RHO + 0.03, ring_radius - 0.02)
    splat_dots(image, dot_rho, dot_theta, radius * (1 + radius_jitter * rng.uniform(-1, 1, count)),
               elongation=elongation, sharpness=sharpness,
               amplitude=1 - 0.25 * rng.random(count))
    if ring_dots:
        # Beads on the ring: at the ring's own radius for their angle (canvas row lookup).
        bead_theta = rng.uniform(0, 2 * np.pi, ring_dots)
        rows = (bead_theta / (2 * np.pi) * ring_r.shape[0]).astype(np.int64) % ring_r.shape[0]
        splat_dots(image, ring_r[rows, 0], bead_theta, radius * 0.9, elongation=elongation,
                   sharpness=sharpness, amplitude=0.9)
    ring_image = polar_to_square(ring_strength * ring, size)
    return finish(np.maximum(image, ring_image), blur, limits=COLLARETTE_BAND)


# ----------------------------------------------------------------------------------------------
# Sphincter, limbus, pupil
# ----------------------------------------------------------------------------------------------


def _dots_in_annulus(rng, size, count, inner, outer, dot_radius):
    image = np.zeros((size, size), dtype=np.float32)
    dot_rho, dot_theta = random_annulus_points(rng, count, inner, outer)
    splat_dots(image, dot_rho, dot_theta, dot_radius * (1 + 0.4 * rng.uniform(-1, 1, count)),
               sharpness=8.0, amplitude=1.0)
    return image


def sphincter_ring(rng, size, *, inner=0.345, outer=0.41, soft=0.012, texture="smooth",
                   fibres=300, dots=500, dot_radius=0.006, variation=0.25, blur=0.0):
    """A coloured ring close to the pupil. texture: smooth | fibres | dots."""
    if texture not in ("smooth", "fibres", "dots"):
        raise ValueError(f"sphincter texture must be smooth, fibres or dots, not {texture!r}")
    rho, _ = canvas_coords(size)
    ring = band(rho, inner, outer, soft)
    # A painted ring is never perfectly even: slow variation in density around the circle.
    ring = ring * (1.0 - variation * polar_noise(rng, size, 16, 2))
    if texture == "fibres":
        fibre = fibre_field(rng, size, fibres, 2, octaves=2, warp=0.5)
        ring = ring * (0.25 + 0.75 * contrast(fibre, 0.4, 0.2))
    image = polar_to_square(ring, size)
    if texture == "dots":
        square_rho, _ = polar_grid(size)
        dot_image = _dots_in_annulus(rng, size, dots, inner + 0.005, outer - 0.005, dot_radius)
        image = np.maximum(0.35 * image, dot_image * band(square_rho, inner, outer, soft))
    return finish(image, blur)


def limbus_ring(rng, size, *, inner=0.86, full=0.985, raggedness=0.0, fibres=160,
                dots=0, dot_radius=0.008, blur=0.0):
    """Dark fuzzy ring at the iris root: ramps from 0 at ``inner`` to full paint at ``full``.

    raggedness > 0 lets fibres of paint creep inwards, so the inner edge is irregular.
    """
    rho, _ = canvas_coords(size)
    reach = 0.0
    if raggedness:
        reach = raggedness * fibre_field(rng, size, fibres, 2, octaves=2, warp=0.5)
    image = polar_to_square(smoothstep(inner, full, rho + reach), size)
    if dots:
        image = np.maximum(image, _dots_in_annulus(rng, size, dots, inner - 0.05, full,
                                                   dot_radius))
    return finish(image, blur)


def pupil_disc(rng, size, *, radius=0.335, soft=0.02, raggedness=0.0, fibres=200, dots=0,
               dot_radius=0.006, blur=0.0):
    """The black pupil dot, painted soft: 1 inside, soft edge; optional ragged or dotted margin."""
    rho, _ = canvas_coords(size)
    edge = radius
    if raggedness:
        edge = radius + raggedness * (fibre_field(rng, size, fibres, 1, octaves=2) - 0.5)
    # (rho - edge) / soft in [-1, 1] is the soft margin; written this way it works per row.
    image = polar_to_square(1.0 - smoothstep(-1.0, 1.0, (rho - edge) / soft), size)
    if dots:
        image = np.maximum(image, _dots_in_annulus(rng, size, dots, radius, radius + 0.03,
                                                   dot_radius))
    return finish(image, blur)


# ----------------------------------------------------------------------------------------------
# Base layer (opaque, Figure 5) and sclera vessels
# ----------------------------------------------------------------------------------------------


def base_layer(rng, size, *, mean=0.8, fibre_amplitude=0.2, fibres=260, cloud_amplitude=0.1,
               clouds=24, root_darkening=0.1, blur=0.0):
    """Density of the base colour over the black button (compiler: mix(under, base, value)).

    Blue/grey: high, fairly even density with fine radial fibres (much white).
    Brown: denser and smoother (few fibres, soft clouds). Fills to the image edge (the canvas
    value at rho = 1 continues outwards).
    """
    rho, _ = canvas_coords(size)
    fibre = fibre_field(rng, size, fibres, 4, octaves=2, warp=1.0)
    cloud = polar_noise(rng, size, clouds, 5)
    density = (mean + fibre_amplitude * (fibre - 0.5) * 2 + cloud_amplitude * (cloud - 0.5) * 2
               - root_darkening * smoothstep(0.75, 1.0, rho))
    return finish(polar_to_square(density, size), blur, keep_outside=True)


def sclera_vessels(rng, size, *, vessels=26, branch_probability=0.012, width=0.0035,
                   wander=0.07, pull=0.05, step=0.0025, stop=0.56, amplitude=0.9):
    """Thin branching vessels running mostly radially from the sclera's edge towards the limbus.

    The square spans the sclera front disc (11.5 mm), so the limbus is at rho ~ 0.52; no vessel
    density inside it. Each vessel is a random walk inwards, heading pulled back to radial,
    tapering in width and strength; branches split off at small angles.
    """
    rho, _ = polar_grid(size)
    # All walkers advance in lock-step (vectorised over walkers); branches join as new walkers.
    theta0 = rng.uniform(0, 2 * np.pi, vessels)
    start = rng.uniform(0.97, 1.02, vessels)
    x, y = start * np.cos(theta0), start * np.sin(theta0)
    heading = theta0 + np.pi  # pointing inwards
    w = width * rng.uniform(0.7, 1.3, vessels)
    amp = amplitude * rng.uniform(0.6, 1.0, vessels)
    end = rng.uniform(stop, stop + 0.12, vessels)
    points = []  # per step: (rho, theta, width, amplitude) of every live walker
    for _ in range(int(1.5 / step)):
        r = np.hypot(x, y)
        alive = (r >= end) & (w >= width * 0.25)
        if not alive.any():
            break
        x, y, heading, w, amp, end, r = (v[alive] for v in (x, y, heading, w, amp, end, r))
        inward = np.arctan2(-y, -x)
        # Wander randomly, but keep being pulled back towards the radial direction.
        turn = (heading - inward + np.pi) % (2 * np.pi) - np.pi
        heading = heading - pull * turn + rng.normal(0, wander, len(x))
        x = x + step * np.cos(heading)
        y = y + step * np.sin(heading)
        points.append((np.hypot(x, y), np.arctan2(y, x), w.copy(),
                       amp * np.minimum(1.0, (r - end) / 0.05)))  # fade out at the tip
        w = w * 0.997
        branching = rng.random(len(x)) < branch_probability
        if branching.any():
            count = int(branching.sum())
            side = rng.choice((-1.0, 1.0), count)
            x = np.concatenate([x, x[branching]])
            y = np.concatenate([y, y[branching]])
            heading = np.concatenate([heading, heading[branching]
                                      + side * rng.uniform(0.4, 0.9, count)])
            w = np.concatenate([w, w[branching] * 0.7])
            amp = np.concatenate([amp, amp[branching] * 0.85])
            end = np.concatenate([end, np.maximum(end[branching], r[branching]
                                                  - rng.uniform(0.08, 0.25, count))])
    points_rho, points_theta, points_width, points_amp = (np.concatenate(column)
                                                          for column in zip(*points))
    image = np.zeros((size, size), dtype=np.float32)
    # Never thinner than ~0.7 px, or vessels break into beads at small sizes.
    min_width = 0.7 / (size / 2)
    splat_dots(image, points_rho, points_theta, np.maximum(points_width, min_width),
               sharpness=2.0, amplitude=points_amp)
    image *= smoothstep(SCLERA_LIMBUS_RHO, SCLERA_LIMBUS_RHO + 0.04, rho)
    return finish(image)


#: generator name (as written in the manifest) -> function
GENERATORS = {
    "stroma_fibres": stroma_fibres,
    "stroma_dots": stroma_dots,
    "stroma_furrows": stroma_furrows,
    "collarette_spokes": collarette_spokes,
    "collarette_dots": collarette_dots,
    "sphincter_ring": sphincter_ring,
    "limbus_ring": limbus_ring,
    "pupil_disc": pupil_disc,
    "base_layer": base_layer,
    "sclera_vessels": sclera_vessels,
}
