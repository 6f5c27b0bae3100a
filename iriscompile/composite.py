"""The paint model in 2D: the same equations (1) and (2) the ray tracer uses, evaluated on the iris
disc with numpy. Used by `flatten` (the iris as a printable texture) and by the optimised scene,
which pre-composites groups of layers into one texture each.

For light arriving straight along the axis with strength 1, from the top layer down:
    R  += T * a_i * C_i * S          (equation 1: layer i's paint, lit by what reached it)
    T  *= (1 - a_i)                  (what the camera still sees through)
    S  *= s(a_i, C_i)                (equation 2 for the light going on down)
and under the last layer the opaque base adds T * base * S.

s(a, C) mirrors the shadow copy's colour_map in templates/iriscompile.inc exactly: (1 - a) C where
there is paint (a >= PAINT_THRESHOLD), 1 for clear varnish (a = 0), and a linear ramp between them.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path
from typing import Optional, Sequence, Tuple

import numpy as np

PAINT_THRESHOLD = 0.1          # IC_PaintThreshold in templates/iriscompile.inc


def shadow_factor(alpha: np.ndarray, colour: Sequence[float]) -> np.ndarray:
    """HxWx3: the share of light a shadow ray keeps through one layer (see module docstring)."""
    a = alpha[..., None]
    c = np.asarray(colour, dtype=np.float32)
    ramp = np.minimum(1.0, a / PAINT_THRESHOLD)
    return (1.0 - a) * (1.0 - ramp * (1.0 - c))


@dataclass
class Stack:
    """Accumulated from the top down: colour (premultiplied, lit by light 1 at the top),
    transmittance to the camera (HxW), light left for what lies below (HxWx3)."""
    colour: np.ndarray
    transmit: np.ndarray
    light: np.ndarray

    @classmethod
    def empty(cls, size: int) -> "Stack":
        return cls(np.zeros((size, size, 3), np.float32), np.ones((size, size), np.float32),
                   np.ones((size, size, 3), np.float32))

    def paint(self, alpha: np.ndarray, colour: Sequence[float]) -> None:
        """Lay one layer *under* what is already stacked (we go from the top down)."""
        c = np.asarray(colour, dtype=np.float32)
        self.colour += (self.transmit * alpha)[..., None] * c * self.light
        self.light *= shadow_factor(alpha, colour)
        self.transmit *= (1.0 - alpha)

    def opaque(self, colour_map: np.ndarray, inside: np.ndarray) -> None:
        """The opaque base (HxWx3 colours), only inside the iris ring."""
        self.colour += (self.transmit * inside)[..., None] * colour_map * self.light
        self.transmit *= (1.0 - inside)


# --------------------------------------------------------------------------------------------
# Opacity maps on a working grid


def disc_coordinates(size: int, radius_mm: float) -> Tuple[np.ndarray, np.ndarray]:
    """x, y in mm of each pixel centre of a size x size grid spanning the iris disc (row 0 = top)."""
    step = 2.0 * radius_mm / size
    c = (np.arange(size, dtype=np.float32) + 0.5) * step - radius_mm
    x = np.broadcast_to(c[None, :], (size, size))
    y = np.broadcast_to(-c[:, None], (size, size))
    return x, y


@lru_cache(maxsize=64)
def _read_mask(path: str, mtime: float) -> np.ndarray:
    import OpenImageIO as oiio

    buf = oiio.ImageBuf(path)
    if buf.has_error:
        raise OSError(buf.geterror())
    px = buf.get_pixels(oiio.FLOAT)
    if px is None or px.size == 0:
        raise OSError(f"cannot read {path}")
    px = np.asarray(px, dtype=np.float32)
    if px.ndim == 3:
        px = px[..., 0] if px.shape[2] in (1, 2) else (0.2126 * px[..., 0] + 0.7152 * px[..., 1] + 0.0722 * px[..., 2])
    return np.ascontiguousarray(px)


def read_mask(path: str) -> np.ndarray:
    p = Path(path)
    return _read_mask(str(p), p.stat().st_mtime)


def sample_mask(mask: np.ndarray, x: np.ndarray, y: np.ndarray, radius_mm: float, rotate_deg: float) -> np.ndarray:
    """The opacity at (x, y) mm of a map spanning the iris disc, turned by rotate_deg about the axis
    (POV-Ray's `rotate z*deg`: the value at p is the map's at R(-deg) p), bilinear, 0 outside."""
    h, w = mask.shape
    t = math.radians(rotate_deg)
    ct, st = math.cos(t), math.sin(t)
    xr = ct * x + st * y
    yr = -st * x + ct * y
    # image_pattern: u = (x/(2R) + 0.5), v = (y/(2R) + 0.5) with v = 0 at the bottom row.
    fx = (xr / (2 * radius_mm) + 0.5) * w - 0.5
    fy = (0.5 - yr / (2 * radius_mm)) * h - 0.5
    x0 = np.floor(fx).astype(np.int32)
    y0 = np.floor(fy).astype(np.int32)
    ax = (fx - x0).astype(np.float32)
    ay = (fy - y0).astype(np.float32)
    padded = np.pad(mask, 1)
    x0 += 1
    y0 += 1
    np.clip(x0, 0, w, out=x0)
    np.clip(y0, 0, h, out=y0)
    x1 = np.minimum(x0 + 1, w + 1)
    y1 = np.minimum(y0 + 1, h + 1)
    top = padded[y0, x0] * (1 - ax) + padded[y0, x1] * ax
    bottom = padded[y1, x0] * (1 - ax) + padded[y1, x1] * ax
    return top * (1 - ay) + bottom * ay


def radial_ramp(x: np.ndarray, y: np.ndarray, r0: float, r1: float) -> np.ndarray:
    """0 at radius r0, 1 at r1 (IC_RadialRamp)."""
    r = np.sqrt(x * x + y * y)
    return np.clip((r - r0) / (r1 - r0), 0.0, 1.0).astype(np.float32)


# --------------------------------------------------------------------------------------------
# Scenes in 2D


def find_file(name: str, search_path: Sequence[str]) -> Path:
    """Where povray would find `name` on its +L library path."""
    for folder in search_path:
        p = Path(folder) / name
        if p.is_file():
            return p
    raise FileNotFoundError(f"{name} is not in any of {', '.join(search_path)}")


def layer_alpha(layer, x, y, radius_mm: float, search_path: Sequence[str]) -> np.ndarray:
    """A painted layer's opacity: its components combined as 1-(1-a)(1-b), times its opacity."""
    alpha = None
    for m in layer.masks:
        a = sample_mask(read_mask(str(find_file(m.file, search_path))), x, y, radius_mm, m.rotate)
        alpha = a if alpha is None else 1.0 - (1.0 - alpha) * (1.0 - a)
    return (alpha * np.float32(layer.opacity)).astype(np.float32)


def ring(x, y, r_inner: float, r_outer: float, pixel_mm: float) -> np.ndarray:
    """1 on the iris ring between the pupil and the root, with anti-aliased edges."""
    r = np.sqrt(x * x + y * y)
    inner = np.clip((r - r_inner) / pixel_mm + 0.5, 0.0, 1.0)
    outer = np.clip((r_outer - r) / pixel_mm + 0.5, 0.0, 1.0)
    return (inner * outer).astype(np.float32)


def base_colours(scene, x, y) -> np.ndarray:
    b = scene.base
    d = sample_mask(read_mask(str(find_file(b.mask.file, scene.search_path))), x, y, scene.iris_radius,
                    b.mask.rotate)[..., None]
    under = np.asarray(b.under, np.float32)
    colour = np.asarray(b.colour, np.float32)
    return under + d * (colour - under)


def composite(scene, layers_top_down, size: int, *, with_base: bool, with_top: bool = False,
              clip_to_ring: bool = True) -> Stack:
    """Composite the given painted layers (top first) of a scene on a size x size grid spanning the
    iris disc. with_top adds the limbus and pupil-margin cones above them (flatten); with_base puts
    the opaque base below them. clip_to_ring cuts the result to the iris ring (for a 2D image);
    a texture for a cone leaves it whole, since the cone's own edges cut it and a soft cut in the
    texture would darken them."""
    r = scene.iris_radius
    x, y = disc_coordinates(size, r)
    inside = ring(x, y, scene.pupil_radius, r, 2 * r / size) if clip_to_ring else np.ones_like(x)
    stack = Stack.empty(size)
    if with_top:
        start = scene.limbus_outer - max(0.05, scene.limbus_softness * (scene.limbus_outer - scene.limbus_inner))
        stack.paint(radial_ramp(x, y, start, scene.limbus_outer) * inside, scene.limbus_colour)
        pm = scene.pupil_margin
        stack.paint(radial_ramp(x, y, pm.r1, pm.r0) * inside, (0.0, 0.0, 0.0))
    for layer in layers_top_down:
        stack.paint(layer_alpha(layer, x, y, r, scene.search_path) * inside, layer.colour)
    if with_base:
        stack.opaque(base_colours(scene, x, y), inside)
    return stack


def flatten(scene, size: int) -> np.ndarray:
    """The iris disc, every layer composited, lit flat (light 1 straight along the axis):
    HxWx4 linear RGB with straight alpha (alpha 0 in the pupil and outside the iris)."""
    return _straight(composite_fast(scene, list(reversed(scene.layers)), size, with_base=True, with_top=True))


# --------------------------------------------------------------------------------------------
# The same composite, fast: flatten at 1024 px for 50 layers in well under a second.
#
# The grid is cut into bands of rows; each band goes through every layer with its whole state
# (colour, transmittance, light) small enough to stay in the CPU cache, and the bands run on all
# cores (numpy releases the GIL). Colour and light are kept as planes (3 x H x W). The sampling is
# `sample_mask`'s bilinear lookup with the rotation folded into one affine map of pixel indices;
# the compositing is `Stack.paint` / `Stack.opaque` term for term. Results equal `composite(...)`
# to float32 rounding (tests/test_workflow.py checks it) inside the iris ring; outside the ring
# everything is multiplied by 0 in both.

BAND_ROWS = 64


@lru_cache(maxsize=64)
def _padded_mask(path: str, mtime: float) -> np.ndarray:
    """The zero-padded map as quads: q[y, x] = (p[y, x], p[y, x+1], p[y+1, x], p[y+1, x+1]), so one
    gather fetches the four texels of a bilinear lookup."""
    p = np.pad(_read_mask(path, mtime), 1)
    p = np.pad(p, ((0, 1), (0, 1)))
    q = np.stack([p[:-1, :-1], p[:-1, 1:], p[1:, :-1], p[1:, 1:]], axis=-1)
    return np.ascontiguousarray(q, dtype=np.float32)


def _mask_sampler(scene, mask):
    p = find_file(mask.file, scene.search_path)
    padded = _padded_mask(str(p), p.stat().st_mtime)
    return padded, float(mask.rotate)


def _sample_band(quads: np.ndarray, rotate_deg: float, radius_mm: float, size: int, rows: slice,
                 cols: slice) -> np.ndarray:
    """sample_mask on rows x cols of the size x size disc grid, as one affine map of (col, row)."""
    h, w = quads.shape[0] - 2, quads.shape[1] - 2
    t = math.radians(rotate_deg)
    ct, st = math.cos(t), math.sin(t)
    step = 2.0 * radius_mm / size
    # x = (j + 0.5) step - R ; y = R - (i + 0.5) step
    # fx = (( ct x + st y) / 2R + 0.5) w - 0.5 ; fy = (0.5 - (-st x + ct y) / 2R) h - 0.5
    kx, ky = w / (2 * radius_mm), h / (2 * radius_mm)
    j = (np.arange(cols.start, cols.stop, dtype=np.float64) + 0.5) * step - radius_mm
    i = radius_mm - (np.arange(rows.start, rows.stop, dtype=np.float64) + 0.5) * step
    fx = (ct * kx * j + (0.5 * w - 0.5)).astype(np.float32)[None, :] + (st * kx * i).astype(np.float32)[:, None]
    fy = (st * ky * j + (0.5 * h - 0.5)).astype(np.float32)[None, :] + (-ct * ky * i).astype(np.float32)[:, None]
    x0 = np.floor(fx)
    y0 = np.floor(fy)
    fx -= x0                        # ax
    fy -= y0                        # ay
    xi = x0.astype(np.int32)
    yi = y0.astype(np.int32)
    xi += 1
    yi += 1
    np.clip(xi, 0, w, out=xi)
    np.clip(yi, 0, h, out=yi)
    yi *= (w + 2)
    yi += xi
    q = quads.reshape(-1, 4).take(yi, axis=0)
    v00, v01, v10, v11 = q[..., 0], q[..., 1], q[..., 2], q[..., 3]
    top = v01 - v00
    top *= fx
    top += v00
    bottom = v11 - v10
    bottom *= fx
    bottom += v10
    bottom -= top
    bottom *= fy
    bottom += top
    return bottom


def _ring_columns(size: int, radius_mm: float, rows: slice) -> slice:
    """The columns of a band of rows that the iris disc (plus a pixel) touches; outside them every
    layer's alpha is 0 and nothing changes."""
    step = 2.0 * radius_mm / size
    ys = [radius_mm - (i + 0.5) * step for i in (rows.start, rows.stop - 1)]
    ymin = 0.0 if ys[0] >= 0 >= ys[1] else min(abs(v) for v in ys)
    reach = radius_mm + 2 * step
    if ymin >= reach:
        return slice(0, 0)
    half = math.sqrt(reach * reach - ymin * ymin)
    c0 = max(0, int(math.floor((radius_mm - half) / step)) - 1)
    c1 = min(size, int(math.ceil((radius_mm + half) / step)) + 1)
    return slice(c0, c1)


def _band_grid(size: int, radius_mm: float, rows: slice, cols: slice):
    step = 2.0 * radius_mm / size
    c = (np.arange(size, dtype=np.float32) + 0.5) * step - radius_mm
    shape = (rows.stop - rows.start, cols.stop - cols.start)
    return np.broadcast_to(c[None, cols], shape), np.broadcast_to(-c[rows, None], shape)


def _composite_band(scene, layers_top_down, size: int, rows: slice, with_base: bool, with_top: bool,
                    samplers, base_sampler, clip_to_ring: bool = True):
    r = scene.iris_radius
    n = rows.stop - rows.start
    colour_full = np.zeros((3, n, size), np.float32)
    light_full = np.ones((3, n, size), np.float32)
    transmit_full = np.ones((n, size), np.float32)
    cols = _ring_columns(size, r, rows)
    if cols.stop <= cols.start:
        return colour_full, transmit_full, light_full
    x, y = _band_grid(size, r, rows, cols)
    inside = ring(x, y, scene.pupil_radius, r, 2 * r / size) if clip_to_ring else np.ones_like(x)
    m = cols.stop - cols.start
    colour = np.zeros((3, n, m), np.float32)
    light = np.ones((3, n, m), np.float32)
    transmit = np.ones((n, m), np.float32)
    thr = np.float32(1.0 / PAINT_THRESHOLD)

    def paint(alpha, c):
        c = [float(v) for v in c]
        ta = transmit * alpha
        one_minus = 1.0 - alpha
        ramp = alpha * thr
        np.minimum(ramp, 1.0, out=ramp)
        ramp *= one_minus                           # (1 - a) ramp
        tmp = np.empty_like(alpha)
        for k in range(3):
            np.multiply(ta, np.float32(c[k]), out=tmp)
            tmp *= light[k]
            colour[k] += tmp
            # s = (1 - a) (1 - ramp (1 - c)) = (1 - a) - (1 - a) ramp (1 - c)
            np.multiply(ramp, np.float32(1.0 - c[k]), out=tmp)
            np.subtract(one_minus, tmp, out=tmp)
            light[k] *= tmp
        transmit[...] *= one_minus

    if with_top:
        start = scene.limbus_outer - max(0.05, scene.limbus_softness * (scene.limbus_outer - scene.limbus_inner))
        paint(radial_ramp(x, y, start, scene.limbus_outer) * inside, scene.limbus_colour)
        pm = scene.pupil_margin
        paint(radial_ramp(x, y, pm.r1, pm.r0) * inside, (0.0, 0.0, 0.0))
    for layer, masks in zip(layers_top_down, samplers):
        alpha = None
        for padded, rot in masks:
            a = _sample_band(padded, rot, r, size, rows, cols)
            if alpha is None:
                alpha = a
            else:
                alpha = 1.0 - (1.0 - alpha) * (1.0 - a)
        alpha *= np.float32(layer.opacity)
        alpha *= inside
        paint(alpha, layer.colour)
    if with_base:
        padded, rot = base_sampler
        d = _sample_band(padded, rot, r, size, rows, cols)
        b = scene.base
        ti = transmit * inside
        for k in range(3):
            under = np.float32(b.under[k])
            base_k = under + d * np.float32(b.colour[k] - b.under[k])
            colour[k] += ti * base_k * light[k]
        transmit *= (1.0 - inside)
    colour_full[:, :, cols] = colour
    light_full[:, :, cols] = light
    transmit_full[:, cols] = transmit
    return colour_full, transmit_full, light_full


def composite_fast(scene, layers_top_down, size: int, *, with_base: bool, with_top: bool = False,
                   clip_to_ring: bool = True, workers: Optional[int] = None) -> Stack:
    """`composite(...)` computed band by band on all cores; the same Stack (HxWx3 colour and light)."""
    import os
    from concurrent.futures import ThreadPoolExecutor

    layers_top_down = list(layers_top_down)
    samplers = [[_mask_sampler(scene, m) for m in layer.masks] for layer in layers_top_down]
    base_sampler = _mask_sampler(scene, scene.base.mask) if with_base else None
    bands = [slice(s, min(size, s + BAND_ROWS)) for s in range(0, size, BAND_ROWS)]
    workers = workers or os.cpu_count() or 1

    def one(rows):
        return _composite_band(scene, layers_top_down, size, rows, with_base, with_top, samplers, base_sampler,
                               clip_to_ring)

    if workers > 1 and len(bands) > 1:
        with ThreadPoolExecutor(max_workers=min(workers, len(bands))) as pool:
            parts = list(pool.map(one, bands))
    else:
        parts = [one(b) for b in bands]
    colour = np.concatenate([p[0] for p in parts], axis=1).transpose(1, 2, 0)
    transmit = np.concatenate([p[1] for p in parts], axis=0)
    light = np.concatenate([p[2] for p in parts], axis=1).transpose(1, 2, 0)
    return Stack(np.ascontiguousarray(colour), transmit, np.ascontiguousarray(light))


def flatten_reference(scene, size: int) -> np.ndarray:
    """flatten() through the plain `composite` (slow; the reference the fast path is tested against)."""
    return _straight(composite(scene, list(reversed(scene.layers)), size, with_base=True, with_top=True))


def _straight(stack: Stack) -> np.ndarray:
    alpha = 1.0 - stack.transmit
    rgb = np.where(alpha[..., None] > 1e-6, stack.colour / np.maximum(alpha, 1e-6)[..., None], 0.0)
    return np.concatenate([np.clip(rgb, 0, 1), alpha[..., None]], axis=2).astype(np.float32)
