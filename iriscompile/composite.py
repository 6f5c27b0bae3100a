"""The paint model in 2D: the same equations (1) and (2) the ray tracer uses, evaluated on the iris
disc. Used by `flatten` (the iris as a printable texture) and by the optimised scene, which
pre-composites groups of layers into one texture each. `composite` is the plain numpy reference;
`composite_fast` computes the same on all cores (through kernel.c when it is built).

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
from typing import Iterator, Optional, Sequence, Tuple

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
    return _decode_mask(path)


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
    # In the map padded by one zero texel, texel x sits at x + 1; every index is clipped into the
    # padding, so that anything beyond the map reads 0.
    padded = np.pad(mask, 1)
    x1 = np.clip(x0 + 2, 0, w + 1)
    y1 = np.clip(y0 + 2, 0, h + 1)
    np.clip(x0 + 1, 0, w + 1, out=x0)
    np.clip(y0 + 1, 0, h + 1, out=y0)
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


def flatten_in_bands(scene, size: int) -> Iterator[Tuple[slice, np.ndarray]]:
    """flatten() a band of rows at a time, top to bottom: (rows, that band of the disc), each as
    soon as it is composited, so that the caller can write it while the rest is computed."""
    for stack, rows in composite_in_bands(scene, list(reversed(scene.layers)), size, with_base=True,
                                          with_top=True):
        yield rows, _straight(Stack(stack.colour[rows], stack.transmit[rows], stack.light[rows]))


# --------------------------------------------------------------------------------------------
# The same composite, fast, on all cores: flatten of 50 layers at 1024 px in well under a second.
#
# The grid is cut into bands of rows, and the bands run on a thread pool, top to bottom (so that
# flatten can write the first rows while the rest composite). A band is composited by one of two
# engines, with the same results as `composite(...)` to float32 rounding (tests/test_workflow.py):
#
# - the compiled kernel (kernel.c, through ctypes, which releases the GIL): tiles of 32 x 32 pixels,
#   layer by layer, the lookups as vector gathers. `make` builds it.
# - numpy, where the kernel is not built: each band goes through every layer with its whole state
#   (colour, transmittance, light) small enough to stay in the CPU cache (numpy releases the GIL
#   too). The sampling is `sample_mask`'s bilinear lookup with the rotation folded into one affine
#   map of pixel indices; the compositing is `Stack.paint` / `Stack.opaque` term for term. What
#   makes it as fast as it is: every numpy call writes into a buffer allocated once per band
#   (`out=`), since a fresh 256 KB temporary costs more in page faults than the arithmetic; the four
#   texels of a bilinear lookup are fetched by one `take(mode="clip")` of 16-byte quads (the default
#   mode checks every index and is 2.5x slower); a layer is applied only on the columns where its
#   map has paint.
#
# Both skip what is exactly unchanged: the columns (or tiles) beyond the iris, and a layer where its
# map has no paint (alpha 0 changes nothing). Masks are decoded on all cores (ImageInput releases
# the GIL; ImageBuf does not).

BAND_ROWS = 64


def _decode_mask(path: str) -> np.ndarray:
    """A map's values as float32 HxW (the luminance of an RGB map), through ImageInput, which
    releases the GIL while it decodes (so the fast path decodes maps in parallel)."""
    import OpenImageIO as oiio

    from .diagnostics import UserError
    from .imagefiles import MAX_TEXTURE_SIDE, ImageProblem, probe_png

    try:       # the declared size is bounded before anything is decoded
        probe_png(path, max_side=MAX_TEXTURE_SIDE, max_pixels=MAX_TEXTURE_SIDE ** 2)
    except ImageProblem as e:
        raise UserError(f"the texture {path} {e}") from None
    inp = oiio.ImageInput.open(path)
    if inp is None:
        raise UserError(f"cannot read the texture {path}: {oiio.geterror().strip() or 'unknown format'}")
    try:
        spec = inp.spec()
        px = inp.read_image(0, 0, 0, spec.nchannels, oiio.FLOAT)
        err = inp.geterror() if px is None else ""
    finally:
        inp.close()
    if px is None or px.size == 0:
        raise UserError(f"cannot read the texture {path}: {(err or 'no pixels').strip().splitlines()[0]}")
    px = np.asarray(px, dtype=np.float32).reshape(spec.height, spec.width, spec.nchannels)
    if px.shape[2] in (1, 2):
        return np.ascontiguousarray(px[..., 0])
    return (0.2126 * px[..., 0] + 0.7152 * px[..., 1] + 0.0722 * px[..., 2]).astype(np.float32)


@dataclass(frozen=True)
class _MaskData:
    """A decoded opacity map, ready for the fast paths.

    shape: the map's (h, w).
    r_min, r_max: the radii (in units of the disc's radius) between which the map has any paint,
      widened by the bilinear footprint; a sample outside them is exactly 0.
    framed: for the compiled kernel (None unless asked for): the map, float32, row 0 at the top,
      framed by 2 texels of 0 on every side; shape (h + 4) x (w + 4).
    quads: for the numpy path (None unless asked for): the texels of every bilinear lookup
      as quads q[y + 2, x + 2] = (m[y, x], m[y, x+1], m[y+1, x], m[y+1, x+1]) for x from -2 to w
      and y from -2 to h (m is 0 outside the map), one complex128 (16 bytes) per quad, so that one
      gather fetches all four; shape (h + 3) x (w + 3). Clipping a lookup's index into that range
      reads 0 beyond the map, as POV-Ray's `once` does.
    """
    shape: Tuple[int, int]
    r_min: float
    r_max: float
    framed: Optional[np.ndarray] = None
    quads: Optional[np.ndarray] = None


def _support(m: np.ndarray) -> Tuple[float, float]:
    painted = m != 0
    if not painted.any():
        return 1.0, 0.0
    h, w = m.shape
    # texel centres in units of the disc radius: u = (x + 0.5) / w * 2 - 1
    u = ((np.arange(w, dtype=np.float32) + 0.5) * (2.0 / w) - 1.0) ** 2
    v = ((np.arange(h, dtype=np.float32) + 0.5) * (2.0 / h) - 1.0) ** 2
    r2 = (v[:, None] + u[None, :])[painted]
    footprint = 1.5 * 2.0 / min(w, h)          # a bilinear lookup reaches ~sqrt(2) texels
    return max(0.0, math.sqrt(float(r2.min())) - footprint), math.sqrt(float(r2.max())) + footprint


@lru_cache(maxsize=32)
def _mask_data(path: str, mtime: float, engine: str) -> _MaskData:
    m = _decode_mask(path)
    r_min, r_max = _support(m)
    if engine == "kernel":
        return _MaskData(m.shape, r_min, r_max, framed=np.pad(m, 2))
    h, w = m.shape
    q = np.zeros((h + 3, w + 3, 4), np.float32)
    q[2:h + 2, 2:w + 2, 0] = m
    q[2:h + 2, 1:w + 1, 1] = m
    q[1:h + 1, 2:w + 2, 2] = m
    q[1:h + 1, 1:w + 1, 3] = m
    return _MaskData(m.shape, r_min, r_max, quads=q.view(np.complex128).reshape(h + 3, w + 3))


@dataclass(frozen=True)
class _Sampler:
    """One opacity map placed on the disc: its data and its turn about the axis."""
    mask: _MaskData
    rotate_deg: float


def _mask_path(scene, mask) -> Tuple[str, float]:
    p = find_file(mask.file, scene.search_path)
    return str(p), p.stat().st_mtime


THRESHOLD_GAIN = np.float32(1.0 / PAINT_THRESHOLD)
ONE = np.float32(1.0)


class _Band:
    """One band of rows of the disc grid, cut to the columns the iris touches: its state (colour,
    light: 3 x n x m; transmittance: n x m) and work buffers allocated once and reused by every
    layer. A layer is applied only on the column segments where its map can have paint
    (`segments`); elsewhere its alpha is exactly 0 and would change nothing."""

    def __init__(self, size: int, radius_mm: float, rows: slice, cols: slice, inside: Optional[np.ndarray]):
        self.size, self.radius, self.rows, self.cols = size, radius_mm, rows, cols
        n, m = rows.stop - rows.start, cols.stop - cols.start
        self.n, self.m = n, m
        self.step = 2.0 * radius_mm / size
        self.x_mm = (np.arange(cols.start, cols.stop, dtype=np.float64) + 0.5) * self.step - radius_mm
        self.y_mm = radius_mm - (np.arange(rows.start, rows.stop, dtype=np.float64) + 0.5) * self.step
        ys = np.abs(self.y_mm)
        self.y_near = 0.0 if self.y_mm[0] >= 0 >= self.y_mm[-1] else float(ys.min())
        self.y_far = float(ys.max())
        self.inside = inside
        self.colour = np.zeros((3, n, m), np.float32)
        self.light = np.ones((3, n, m), np.float32)
        self.transmit = np.ones((n, m), np.float32)
        cells = n * m
        self._f32 = [np.empty(cells, np.float32) for _ in range(6)]
        self._xy = np.empty(2 * cells, np.float32)
        self._xy0 = np.empty(2 * cells, np.float32)
        self._ixy = np.empty(2 * cells, np.intp)
        self._tmp3 = np.empty(3 * cells, np.float32)
        self._quads = np.empty(cells, np.complex128)

    def segments(self, r_lo: float, r_hi: float):
        """Column slices (of this band) holding every pixel whose centre lies between radii r_lo
        and r_hi (mm), with a column to spare on each side."""
        if self.y_near > r_hi:
            return []
        x_out = math.sqrt(r_hi * r_hi - self.y_near * self.y_near)
        to_col = lambda x: (x + self.radius) / self.step - 0.5 - self.cols.start  # noqa: E731
        c0 = max(0, int(math.floor(to_col(-x_out))) - 1)
        c1 = min(self.m, int(math.ceil(to_col(x_out))) + 2)
        if c1 <= c0:
            return []
        if self.y_far < r_lo:
            x_in = math.sqrt(r_lo * r_lo - self.y_far * self.y_far)
            # the hole: columns j with to_col(-x_in) < j < to_col(x_in), less one on each side
            h0 = int(math.ceil(to_col(-x_in))) + 1
            h1 = int(math.floor(to_col(x_in))) - 1
            if c0 < h0 and h1 < c1:
                return [slice(c0, h0), slice(h1, c1)]
        return [slice(c0, c1)]

    def scratch(self, k: int, width: int) -> np.ndarray:
        return self._f32[k][:self.n * width].reshape(self.n, width)

    def sample(self, s: _Sampler, seg: slice, out: np.ndarray) -> np.ndarray:
        """`sample_mask` on the columns `seg` of this band, as one affine map of (col, row) to texel
        coordinates, into `out` (n x width)."""
        quads = s.mask.quads
        h, w = quads.shape[0] - 3, quads.shape[1] - 3
        r = self.radius
        n, width = self.n, seg.stop - seg.start
        t = math.radians(s.rotate_deg)
        ct, st = math.cos(t), math.sin(t)
        # fx = (( ct x + st y) / 2R + 0.5) w - 0.5 ; fy = (0.5 - (-st x + ct y) / 2R) h - 0.5,
        # each + 2 for the quads' padding; x and y are stacked as one 2 x n x width array.
        kx, ky = w / (2 * r), h / (2 * r)
        x, y = self.x_mm[seg], self.y_mm
        by_col = np.stack([ct * kx * x + (0.5 * w + 1.5), st * ky * x + (0.5 * h + 1.5)]).astype(np.float32)
        by_row = np.stack([st * kx * y, -ct * ky * y]).astype(np.float32)
        cells = n * width
        xy = self._xy[:2 * cells].reshape(2, n, width)
        xy0 = self._xy0[:2 * cells].reshape(2, n, width)
        ixy = self._ixy[:2 * cells].reshape(2, n, width)
        np.add(by_col[:, None, :], by_row[:, :, None], out=xy)
        np.floor(xy, out=xy0)
        np.subtract(xy, xy0, out=xy)                     # the fractions ax, ay
        np.copyto(ixy, xy0, casting="unsafe")
        np.clip(ixy, 0, np.array([w + 2, h + 2], np.intp)[:, None, None], out=ixy)
        index = ixy[1]
        np.multiply(index, w + 3, out=index)
        np.add(index, ixy[0], out=index)
        got = self._quads[:cells].reshape(n, width)
        quads.reshape(-1).take(index, out=got, mode="clip")
        q = got.view(np.float32).reshape(n, width, 4)
        v00, v01, v10, v11 = q[..., 0], q[..., 1], q[..., 2], q[..., 3]
        top = self.scratch(2, width)
        np.subtract(v01, v00, out=top)
        np.multiply(top, xy[0], out=top)
        np.add(top, v00, out=top)
        np.subtract(v11, v10, out=out)
        np.multiply(out, xy[0], out=out)
        np.add(out, v10, out=out)
        np.subtract(out, top, out=out)
        np.multiply(out, xy[1], out=out)
        np.add(out, top, out=out)
        return out

    def paint(self, alpha: np.ndarray, colour: Sequence[float], seg: slice) -> None:
        """`Stack.paint` on the columns `seg`: one layer laid under what is stacked."""
        width = seg.stop - seg.start
        transmit, light, accumulated = self.transmit[:, seg], self.light[:, :, seg], self.colour[:, :, seg]
        ta, one_minus, ramp = self.scratch(3, width), self.scratch(4, width), self.scratch(5, width)
        tmp3 = self._tmp3[:3 * self.n * width].reshape(3, self.n, width)
        c = np.array(colour, np.float32)[:, None, None]
        np.multiply(transmit, alpha, out=ta)
        np.subtract(ONE, alpha, out=one_minus)
        np.multiply(alpha, THRESHOLD_GAIN, out=ramp)
        np.minimum(ramp, ONE, out=ramp)
        np.multiply(ramp, one_minus, out=ramp)             # (1 - a) ramp
        np.multiply(ta, c, out=tmp3)                       # equation (1): T a C S
        np.multiply(tmp3, light, out=tmp3)
        np.add(accumulated, tmp3, out=accumulated)
        # s = (1 - a) (1 - ramp (1 - c)) = (1 - a) - (1 - a) ramp (1 - c)
        np.multiply(ramp, ONE - c, out=tmp3)
        np.subtract(one_minus, tmp3, out=tmp3)
        np.multiply(light, tmp3, out=light)
        np.multiply(transmit, one_minus, out=transmit)

    def layer(self, layer, samplers: Sequence[_Sampler], r_floor: float) -> None:
        """Sample a painted layer's maps (combined as 1-(1-a)(1-b)), scale by its opacity and the
        ring, and paint it, segment by segment."""
        r = self.radius
        r_lo = max(r_floor, min(s.mask.r_min for s in samplers) * r)
        r_hi = max(s.mask.r_max for s in samplers) * r
        for seg in self.segments(r_lo, r_hi):
            width = seg.stop - seg.start
            alpha = self.sample(samplers[0], seg, self.scratch(0, width))
            for s in samplers[1:]:
                # 1 - (1 - a)(1 - b) = a + b (1 - a)
                other = self.sample(s, seg, self.scratch(1, width))
                tmp = self.scratch(2, width)
                np.subtract(ONE, alpha, out=tmp)
                np.multiply(tmp, other, out=tmp)
                np.add(alpha, tmp, out=alpha)
            np.multiply(alpha, np.float32(layer.opacity), out=alpha)
            if self.inside is not None:
                np.multiply(alpha, self.inside[:, seg], out=alpha)
            self.paint(alpha, layer.colour, seg)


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
                    samplers, base_sampler, clip_to_ring: bool, out: Stack) -> None:
    """Composite one band of rows and write it into `out` (H x W x 3 colour and light, H x W transmit)."""
    r = scene.iris_radius
    cols = _ring_columns(size, r, rows)
    if cols.stop <= cols.start:
        return
    x, y = _band_grid(size, r, rows, cols)
    inside = ring(x, y, scene.pupil_radius, r, 2 * r / size) if clip_to_ring else None
    band = _Band(size, r, rows, cols, inside)
    whole = slice(0, band.m)
    # With the ring cut, nothing shows inside the pupil (less half a pixel of its anti-aliased edge).
    r_floor = max(0.0, scene.pupil_radius - band.step) if clip_to_ring else 0.0
    if with_top:
        ones = inside if inside is not None else np.ones_like(x)
        start = scene.limbus_outer - max(0.05, scene.limbus_softness * (scene.limbus_outer - scene.limbus_inner))
        band.paint(radial_ramp(x, y, start, scene.limbus_outer) * ones, scene.limbus_colour, whole)
        pm = scene.pupil_margin
        band.paint(radial_ramp(x, y, pm.r1, pm.r0) * ones, (0.0, 0.0, 0.0), whole)
    for layer, masks in zip(layers_top_down, samplers):
        band.layer(layer, masks, r_floor)
    if with_base:
        d = band.sample(base_sampler, whole, band.scratch(0, band.m))
        b = scene.base
        ti = band.transmit * inside if inside is not None else band.transmit.copy()
        for k in range(3):
            under = np.float32(b.under[k])
            base_k = under + d * np.float32(b.colour[k] - b.under[k])
            band.colour[k] += ti * base_k * band.light[k]
        if inside is not None:
            band.transmit *= (1.0 - inside)
        else:
            band.transmit[...] = 0.0
    out.colour[rows, cols] = band.colour.transpose(1, 2, 0)
    out.light[rows, cols] = band.light.transpose(1, 2, 0)
    out.transmit[rows, cols] = band.transmit


def composite_fast(scene, layers_top_down, size: int, *, with_base: bool, with_top: bool = False,
                   clip_to_ring: bool = True, workers: Optional[int] = None,
                   engine: Optional[str] = None) -> Stack:
    """`composite(...)` on all cores, the same Stack (HxWx3 colour and light): through the compiled
    kernel (kernel.c) when it is built, else band by band in numpy. engine: "kernel" or "numpy"
    to choose (tests compare both with `composite`); by default whichever is there."""
    stack = None
    for stack, _ in composite_in_bands(scene, layers_top_down, size, with_base=with_base, with_top=with_top,
                                       clip_to_ring=clip_to_ring, workers=workers, engine=engine):
        pass
    return stack


def composite_in_bands(scene, layers_top_down, size: int, *, with_base: bool, with_top: bool = False,
                       clip_to_ring: bool = True, workers: Optional[int] = None,
                       engine: Optional[str] = None) -> Iterator[Tuple[Stack, slice]]:
    """composite_fast as it goes: yields (stack, rows) for each band of rows, top to bottom, as soon
    as that band is done, while the other cores go on with the bands below; `stack` is the whole
    result, complete in the rows yielded so far. flatten writes a band's PNG rows meanwhile."""
    import os
    from concurrent.futures import ThreadPoolExecutor

    from . import kernel

    engine = engine or kernel.engine_name()
    if engine not in ("kernel", "numpy"):
        raise ValueError(f"unknown engine {engine!r}")
    lib = kernel.load() if engine == "kernel" else None
    if engine == "kernel" and lib is None:
        raise RuntimeError(f"the compiled kernel is not available: {kernel.why_not()}")
    layers_top_down = list(layers_top_down)
    masks = [list(layer.masks) for layer in layers_top_down] + ([[scene.base.mask]] if with_base else [])
    paths = [[_mask_path(scene, m) for m in ms] for ms in masks]
    unique = sorted({p for ps in paths for p in ps})
    bands = [slice(s, min(size, s + BAND_ROWS)) for s in range(0, size, BAND_ROWS)]
    workers = max(1, min(workers or os.cpu_count() or 1, len(bands)))
    out = Stack(np.zeros((size, size, 3), np.float32), np.ones((size, size), np.float32),
                np.ones((size, size, 3), np.float32))

    with ThreadPoolExecutor(max_workers=workers) as pool:
        data = dict(zip(unique, pool.map(lambda p: _mask_data(*p, engine), unique)))
        samplers = [[_Sampler(data[p], float(m.rotate)) for p, m in zip(ps, ms)] for ps, ms in zip(paths, masks)]
        base_sampler = samplers.pop()[0] if with_base else None
        if lib is not None:
            work = _kernel_work(lib, scene, layers_top_down, samplers, base_sampler, size, with_top, clip_to_ring,
                                out)
        else:
            def work(rows: slice) -> None:
                _composite_band(scene, layers_top_down, size, rows, with_base, with_top, samplers, base_sampler,
                                clip_to_ring, out)
        futures = [(rows, pool.submit(work, rows)) for rows in bands]
        try:
            for rows, future in futures:
                future.result()
                yield out, rows
        finally:
            for _, future in futures:
                future.cancel()


def _kernel_work(lib, scene, layers_top_down, samplers, base_sampler, size: int, with_top: bool,
                 clip_to_ring: bool, out: Stack):
    """composite_fast through kernel.c: the scene, maps and layers as the C structs, and a function
    that composites one band of rows into `out` (one call, run on a pool thread)."""
    import ctypes

    from . import kernel as k

    r = scene.iris_radius
    flat = [s for ms in samplers for s in ms] + ([base_sampler] if base_sampler is not None else [])
    maps = (k.Map * max(1, len(flat)))()
    for i, s in enumerate(flat):
        framed = s.mask.framed
        assert framed.dtype == np.float32 and framed.flags.c_contiguous
        t = math.radians(s.rotate_deg)
        h, w = s.mask.shape
        maps[i] = k.Map(framed.ctypes.data_as(ctypes.POINTER(ctypes.c_float)), w, h, math.cos(t), math.sin(t))
    layers = (k.Layer * max(1, len(layers_top_down)))()
    first = 0
    for i, (layer, ms) in enumerate(zip(layers_top_down, samplers)):
        layers[i] = k.Layer(first, len(ms), float(layer.opacity), (ctypes.c_double * 3)(*layer.colour),
                            min(s.mask.r_min for s in ms) * r, max(s.mask.r_max for s in ms) * r)
        first += len(ms)
    limbus_start = scene.limbus_outer - max(0.05, scene.limbus_softness * (scene.limbus_outer - scene.limbus_inner))
    pm = scene.pupil_margin
    b = scene.base
    spec = k.Scene(size=size, radius=r, pupil_radius=scene.pupil_radius, clip_to_ring=int(clip_to_ring),
                   with_top=int(with_top), limbus_r0=limbus_start, limbus_r1=scene.limbus_outer,
                   limbus_colour=(ctypes.c_double * 3)(*scene.limbus_colour),
                   margin_r0=pm.r1, margin_r1=pm.r0,
                   with_base=int(base_sampler is not None), base_map=len(flat) - 1,
                   base_under=(ctypes.c_double * 3)(*b.under), base_colour=(ctypes.c_double * 3)(*b.colour),
                   paint_threshold=PAINT_THRESHOLD)
    pointers = [a.ctypes.data_as(ctypes.POINTER(ctypes.c_float)) for a in (out.colour, out.transmit, out.light)]

    def work(rows: slice) -> None:
        # `flat` keeps the maps' arrays alive for as long as this function is
        if lib.ic_composite_rows(ctypes.byref(spec), maps, len(flat), layers, len(layers_top_down),
                                 rows.start, rows.stop, *pointers) != 0:
            raise ValueError("kernel.c refused its arguments")

    return work


def flatten_reference(scene, size: int) -> np.ndarray:
    """flatten() through the plain `composite` (slow; the reference the fast path is tested against)."""
    return _straight(composite(scene, list(reversed(scene.layers)), size, with_base=True, with_top=True))


def _straight(stack: Stack) -> np.ndarray:
    alpha = 1.0 - stack.transmit
    rgb = np.where(alpha[..., None] > 1e-6, stack.colour / np.maximum(alpha, 1e-6)[..., None], 0.0)
    return np.concatenate([np.clip(rgb, 0, 1), alpha[..., None]], axis=2).astype(np.float32)
