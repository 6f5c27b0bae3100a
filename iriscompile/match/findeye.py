"""The pupil and the iris (limbus) of one human eye in a real photograph, verified or refused. numpy only.

    found = find_eye(image_linear)      # HxWx3 (or HxW, NIR) float linear light in [0, 1]

Coordinates are pixels of the given image, origin its top-left corner, x right, y down, pixel
centres at +0.5. Angles are radians in image axes (x right, y down), so `angle` turns from +x
towards +y.

The steps:

1. Candidates (`_candidates`), on a copy about COARSE_SIZE px across: at many scales, a dark disc
   flanked left and right by something brighter (box means on an integral image of sRGB-encoded
   luma). A brow has more brow at its sides, the skin has no dark disc: both score low.
2. Limbus (`_fit_limbus`), per candidate on a crop reduced so that the iris is ~FINE_RADIUS px:
   rays from the candidate's centre sample luma and saturation. A sample is "sclera-like" when it
   is nearly as bright as the brightest neutral stuff at the sides of that candidate and no more
   saturated than it. The limbus edge on a ray is an outward brightening *into* sclera-like
   samples, so a ring inside the iris (a collarette of another colour, a grey iris's inner ring, a
   dark limbal ring) does not score: both its sides are iris. A circle search (centre x radius) on
   that edge map, then an ellipse fitted to the per-ray edge points near the circle.
3. Pupil (`_fit_pupil`): inside the limbus, on the log of the max of R, G, B (a dark brown iris
   still differs from a black pupil in log light), with catch-lights opened away; the innermost
   strong dark-to-bright ring, dark inside. Radius 0.12 to 0.8 of the iris.
4. Checks (`_verify`): sclera brighter than the iris left and right (and, in colour, neutral on at
   least one side: skin or the caruncle can be at the other side of an off-axis eye), the pupil
   darker than the iris, the limbus found all round where visible (and on both sides), pupil/iris
   ratio, iris size in the frame, concentricity, edge contrasts. They make a confidence; the best
   candidate below MIN_CONFIDENCE is refused with NoEye, carrying what was found.

In a single-channel (NIR) image there is no colour: the sclera is only checked to be brighter
than the iris on both sides, and a sample is sclera-like by brightness alone.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Dict, List, Optional, Tuple

import numpy as np

from iriscompile import numbers

COARSE_SIZE = 400       # candidates are searched on a copy at most this many px across
FINE_RADIUS = 130       # the limbus and pupil are fitted where the iris is about this many px
PER_BAND = 3            # candidates kept per band of three scales
AS_IRIS = (0.6, 1.55)          # a candidate's disc tried as the iris (radii as shares of its own)...
AS_PUPIL = (1.5, 3.2)          # ...and as the pupil of a larger iris
FINE_TRIES = 3          # distinct rough answers refined at full size
MIN_CONFIDENCE = 0.5
MIN_IRIS_FRACTION = 0.06   # iris radius at least this share of the frame's shorter side
IRIS_ALONE_MIN_RADIUS = 50.0   # px: an iris found without its pupil is taken from this radius...
IRIS_ALONE_FRAME = 0.1         # ...and only whole, within this share of its radius of the frame...
IRIS_ALONE_CONFIDENCE = 0.95   # ...with its limbus this sure of itself (no pupil confirms it)
IRIS_CONFIDENCE = "iris confidence, the pupil left out"   # the check that carries what the limbus alone says
PUPIL_RATIO = (0.15, 0.75)
PUPIL_PRIOR = 3.0         # score lost per iris radius of offset from the pupil centre (final limbus fit)
SCLERA_SHADED = (0.2, 0.43)        # final gate, colour: (sclera - iris) / (brightest neutral - iris)
SCLERA_SHADED_GREY = (0.1, 0.15)   # on each side at least, and on the brighter side (NIR)
HUE_SPREAD = 2.5         # the iris's hue spread at most this times that of the ring outside it
SCLERA_MAX_SAT = 0.55     # (max - min) / max of sRGB-encoded RGB (real sclera in warm light: 0.35-0.47)


# ---------------------------------------------------------------------------------------------
# Results


@dataclass(frozen=True)
class Ellipse:
    x: float
    y: float
    a: float        # semi-axis along `angle`
    b: float        # the other semi-axis
    angle: float    # radians, from +x towards +y (image axes)

    @property
    def radius(self) -> float:
        """The radius of the circle of the same area."""
        return math.sqrt(self.a * self.b)

    @property
    def ratio(self) -> float:
        return min(self.a, self.b) / max(self.a, self.b)

    def scaled(self, f: float, dx: float = 0.0, dy: float = 0.0) -> "Ellipse":
        return Ellipse(self.x * f + dx, self.y * f + dy, self.a * f, self.b * f, self.angle)

    def radius_at(self, theta: np.ndarray) -> np.ndarray:
        """Distance from the centre to the ellipse along directions theta."""
        t = np.asarray(theta) - self.angle
        return self.a * self.b / np.sqrt((self.b * np.cos(t)) ** 2 + (self.a * np.sin(t)) ** 2)


@dataclass(frozen=True)
class Found:
    pupil: Ellipse
    iris: Ellipse
    confidence: float
    checks: Dict[str, Tuple[float, bool]] = field(default_factory=dict)
    off_axis: bool = False
    # photo px the maps' cleaning moved the iris and the pupil up and left, not yet moved back
    # (an answer of the search stages; the final gate's answers are moved back already)
    moved: Tuple[float, float] = (0.0, 0.0)

    def placed(self) -> "Found":
        """The same answer where the photo shows it."""
        (si, sp), e = self.moved, self
        if si == 0.0 and sp == 0.0:
            return self
        return Found(e.pupil.scaled(1.0, sp, sp) if e.pupil.a > 0 else e.pupil.scaled(1.0, si, si),
                     e.iris.scaled(1.0, si, si), e.confidence, e.checks, e.off_axis)


class NoEye(Exception):
    def __init__(self, reason: str, found: Optional[Found] = None):
        super().__init__(reason)
        self.reason = reason
        self.found = found


# ---------------------------------------------------------------------------------------------
# Small image operations


def _srgb_encode(v: np.ndarray) -> np.ndarray:
    v = np.clip(v, 0.0, 1.0)
    return np.where(v <= 0.0031308, v * 12.92, 1.055 * np.power(v, 1 / 2.4) - 0.055).astype(np.float32)


def _reduce(a: np.ndarray, f: int) -> np.ndarray:
    """Block mean by an integer factor (the ragged edge is dropped); pixel centres stay at
    (i + 0.5) * f in the original's coordinates."""
    if f <= 1:
        return a
    h, w = a.shape[0] // f * f, a.shape[1] // f * f
    a = a[:h, :w]
    rest = a.shape[2:]
    # rows first, then columns: each sum runs over contiguous memory (seven times faster on a
    # 4000 px photo than one mean over the two strided axes)
    rows = a.reshape(h // f, f, w, *rest).sum(axis=1, dtype=np.float32)
    return (rows.reshape(h // f, w // f, f, *rest).sum(axis=2, dtype=np.float32) / np.float32(f * f))


RANK_DIRECT_K = 8   # up to this window a running min / max is k - 1 passes over shifted copies


def _rank1d(a: np.ndarray, k: int, axis: int, fn) -> np.ndarray:
    """Running min or max (fn = np.minimum or np.maximum) over k samples along an axis, centred,
    edges replicated: for the small windows that clean lashes and glints (most calls) k - 1
    passes over shifted copies, otherwise van Herk / Gil-Werman, a few passes whatever k is.
    Both give the same values (a min or max is exact). OpenImageIO's erode / dilate were not
    taken: they cost k x k per pixel (28 times slower than this at k 15 on 2000 x 1400 px)."""
    a = np.moveaxis(a, axis, -1)
    n = a.shape[-1]
    p0 = (k - 1) // 2
    if k <= RANK_DIRECT_K:
        pad = np.concatenate([np.repeat(a[..., :1], p0, -1), a, np.repeat(a[..., -1:], k - 1 - p0, -1)], -1)
        out = pad[..., :n].copy()
        for j in range(1, k):
            fn(out, pad[..., j:j + n], out=out)
        return np.moveaxis(out, -1, axis)
    nb = -(-(n + k - 1) // k)
    total = nb * k
    pad = np.concatenate([np.repeat(a[..., :1], p0, -1), a,
                          np.repeat(a[..., -1:], total - n - p0, -1)], -1)
    blocks = pad.reshape(*pad.shape[:-1], nb, k)
    pre = fn.accumulate(blocks, axis=-1).reshape(pad.shape)
    suf = np.flip(fn.accumulate(np.flip(blocks, -1), axis=-1), -1).reshape(pad.shape)
    out = fn(suf[..., :n], pre[..., k - 1:k - 1 + n])
    return np.moveaxis(out, -1, axis)


def _rank(a: np.ndarray, k: int, fn) -> np.ndarray:
    """k x k min or max filter (fn = np.min or np.max), separably."""
    if k < 2:
        return a
    u = np.minimum if fn is np.min else np.maximum
    return _rank1d(_rank1d(a, k, 0, u), k, 1, u)


def _pair_shift(*windows: int) -> float:
    """How far (px, towards the top left) a chain of openings and closings with these windows
    moves a map: _rank1d takes an even window one sample short of centred, and a min and a max
    with the same even window move what survives them by one pixel up and one left."""
    return float(sum(1 for k in windows if k >= 2 and k % 2 == 0))


def _opening(a, k):   # removes bright things narrower than k
    return _rank(_rank(a, k, np.min), k, np.max)


def _closing(a, k):   # removes dark things narrower than k
    return _rank(_rank(a, k, np.max), k, np.min)


def _integral(a: np.ndarray) -> np.ndarray:
    c = np.zeros((a.shape[0] + 1, a.shape[1] + 1), np.float64)
    c[1:, 1:] = np.cumsum(np.cumsum(a, axis=0), axis=1)
    return c


def _box_mean(ii: np.ndarray, x0, x1, y0, y1) -> np.ndarray:
    """Mean over pixel boxes [x0, x1) x [y0, y1) (integer arrays, clamped to the image)."""
    h, w = ii.shape[0] - 1, ii.shape[1] - 1
    x0 = np.clip(x0, 0, w - 1)
    x1 = np.clip(x1, x0 + 1, w)
    y0 = np.clip(y0, 0, h - 1)
    y1 = np.clip(y1, y0 + 1, h)
    s = ii[y1, x1] - ii[y0, x1] - ii[y1, x0] + ii[y0, x0]
    return s / ((x1 - x0) * (y1 - y0))


def _sample(img: np.ndarray, x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """Bilinear samples at pixel coordinates (centres at +0.5), clamped at the border."""
    h, w = img.shape[:2]
    fx = np.clip(x - 0.5, 0, w - 1.001)
    fy = np.clip(y - 0.5, 0, h - 1.001)
    x0 = fx.astype(np.intp)
    y0 = fy.astype(np.intp)
    tx, ty = fx - x0, fy - y0
    if img.ndim == 3:
        tx, ty = tx[..., None], ty[..., None]
    top = img[y0, x0] * (1 - tx) + img[y0, x0 + 1] * tx
    bot = img[y0 + 1, x0] * (1 - tx) + img[y0 + 1, x0 + 1] * tx
    return top * (1 - ty) + bot * ty


def _inside(img_shape, x, y) -> np.ndarray:
    h, w = img_shape[:2]
    return (x >= 0) & (x <= w) & (y >= 0) & (y <= h)


def _smooth1d(a: np.ndarray, n: int, axis: int = -1) -> np.ndarray:
    """Moving average of n samples along an axis (same length, edges replicated)."""
    if n <= 1:
        return a
    a = np.moveaxis(a, axis, -1)
    p0, p1 = (n - 1) // 2, n // 2
    pad = np.concatenate([np.repeat(a[..., :1], p0, -1), a, np.repeat(a[..., -1:], p1, -1)], -1)
    c = np.cumsum(pad, axis=-1)
    c = np.concatenate([np.zeros_like(c[..., :1]), c], -1)
    out = (c[..., n:] - c[..., :-n]) / n
    return np.moveaxis(out, -1, axis)


# ---------------------------------------------------------------------------------------------
# Maps


@dataclass
class _Maps:
    """Per-pixel maps of one (reduced, cropped) copy. luma and sat are sRGB-encoded-ish in [0, 1]."""
    luma: np.ndarray        # sRGB-encoded luminance, lashes and small glints cleaned
    sat: np.ndarray         # (max - min) / max of sRGB-encoded RGB (0 in grey images)
    logv: np.ndarray        # log of linear max(R, G, B), catch-lights opened away
    grey: bool


def _as_rgb(image: np.ndarray) -> Tuple[np.ndarray, bool]:
    a = np.asarray(image)
    if a.ndim == 3 and a.shape[2] == 1:
        a = a[..., 0]
    if a.ndim == 2:
        return a.astype(np.float32, copy=False), True
    if a.ndim != 3 or a.shape[2] < 3:
        raise ValueError(f"expected an HxW or HxWx3 image, got shape {a.shape}")
    a = a[..., :3].astype(np.float32, copy=False)
    step = max(1, int(math.sqrt(a.shape[0] * a.shape[1] / 40000)))
    sub = a[::step, ::step]
    grey = float(np.abs(sub[..., 0] - sub[..., 1]).max()) < 2e-3 and float(np.abs(sub[..., 1] - sub[..., 2]).max()) < 2e-3
    if not grey:
        # near-grey RGB (a NIR image stored as colour, chroma noise from compression): treat as grey
        e = _srgb_encode(sub)
        mx = e.max(axis=2)
        sat = (mx - e.min(axis=2)) / np.maximum(mx, 0.02)
        grey = float(np.quantile(sat, 0.9)) < 0.1
    if grey:
        return (a.mean(axis=2) if a.ndim == 3 else a).astype(np.float32), True
    return a, grey


def _channel_max(rgb: np.ndarray) -> np.ndarray:
    # channel by channel: the same values as .max(axis=2), without a reduction over an axis of 3
    return np.maximum(np.maximum(rgb[..., 0], rgb[..., 1]), rgb[..., 2])


def _channel_min(rgb: np.ndarray) -> np.ndarray:
    return np.minimum(np.minimum(rgb[..., 0], rgb[..., 1]), rgb[..., 2])


def _maps(img: np.ndarray, grey: bool, clean_px: int, glint_px: int) -> _Maps:
    img = np.clip(np.nan_to_num(img, nan=0.0), 0.0, 1.0)
    if grey:
        lum = img
        mx = img
        sat = np.zeros_like(img)
    else:
        lum = img[..., 0] * 0.2126 + img[..., 1] * 0.7152 + img[..., 2] * 0.0722
        enc = _srgb_encode(img)
        mx_e = _channel_max(enc)
        sat = (mx_e - _channel_min(enc)) / np.maximum(mx_e, 0.02)
        mx = _channel_max(img)
    luma = _srgb_encode(lum)
    if clean_px >= 2:
        luma = _opening(_closing(luma, clean_px), clean_px)
        sat = _closing(_opening(sat, clean_px), clean_px) if not grey else sat
    logv = np.log(mx.astype(np.float32) + 0.004)
    if glint_px >= 2:
        logv = _closing(_opening(logv, glint_px), max(2, clean_px))
    return _Maps(luma.astype(np.float32), sat.astype(np.float32), logv.astype(np.float32), grey)


# ---------------------------------------------------------------------------------------------
# 1. Candidates


def _candidates(luma: np.ndarray, min_r: float, max_r: float) -> List[Tuple[float, float, float, float]]:
    """(x, y, r, response) of dark discs flanked left and right by brighter stuff."""
    h, w = luma.shape
    ii = _integral(luma)
    ys, xs = np.mgrid[0:h, 0:w]
    out = []
    radii = []
    r = min_r
    while r <= max_r:
        radii.append(r)
        r *= 1.18
    for r in radii:
        s = max(1, int(round(0.7 * r)))
        inner = _box_mean(ii, xs - s, xs + s + 1, ys - s, ys + s + 1)
        v = max(1, int(round(0.45 * r)))
        o0, o1 = int(round(1.15 * r)), max(int(round(1.15 * r)) + 1, int(round(1.75 * r)))
        left = _box_mean(ii, xs - o1, xs - o0, ys - v, ys + v + 1)
        right = _box_mean(ii, xs + o0, xs + o1, ys - v, ys + v + 1)
        # a disc darker than above-and-below too would be a blob; a brow is not darker than its sides
        resp = np.minimum(left, right) - inner
        # the centre must lie in the frame with most of the disc
        m = int(0.6 * r)
        resp[:m, :] = -1
        resp[h - m:, :] = -1
        resp[:, :m] = -1
        resp[:, w - m:] = -1
        out.append(resp.astype(np.float32))
    stack = np.stack(out)                       # scales x h x w
    flat = stack.ravel()
    n = min(3000, flat.size)
    idx = np.argpartition(-flat, n - 1)[:n]
    idx = idx[np.argsort(-flat[idx])]
    si, yi, xi = np.unravel_index(idx, stack.shape)
    rr = np.asarray(radii)[si]
    val = flat[idx]
    # greedy suppression; each band of scales keeps its own best few, so that small dark things
    # (lash gaps, a pupil inside its glints) do not crowd out a large iris
    keep: List[Tuple[float, float, float, float]] = []
    per_band: Dict[int, int] = {}
    for k in range(n):
        if val[k] <= 0.01:
            break
        x, y, r = xi[k] + 0.5, yi[k] + 0.5, rr[k]
        band = int(si[k] // 3)
        if per_band.get(band, 0) >= PER_BAND:
            continue
        clash = False
        for (kx, ky, kr, _) in keep:
            if math.hypot(x - kx, y - ky) < 0.6 * max(r, kr) and 0.7 < r / kr < 1.43:
                clash = True
                break
        if not clash:
            keep.append((x, y, r, float(val[k])))
            per_band[band] = per_band.get(band, 0) + 1
    keep.sort(key=lambda c: -c[3])
    return keep


def _box(a: np.ndarray, k: int) -> np.ndarray:
    """k x k box mean, edges replicated."""
    if k <= 1:
        return a
    pad = k // 2
    p = np.pad(a, pad, mode="edge")
    c = np.pad(np.cumsum(np.cumsum(p, 0, dtype=np.float64), 1), ((1, 0), (1, 0)))
    h, w = a.shape
    return ((c[k:k + h, k:k + w] - c[:h, k:k + w] - c[k:k + h, :w] + c[:h, :w]) / (k * k)).astype(np.float32)


HOUGH_N = 5


def _hough_candidates(luma: np.ndarray, min_r: float, max_r: float, n: int = HOUGH_N):
    """(x, y, r, votes) of circles whose left and right arcs are seen: near-vertical edges (the
    lids and the brows are mostly horizontal) vote towards their darker side at each radius."""
    h, w = luma.shape
    s = _box(luma, 3)
    gx = np.zeros_like(s)
    gy = np.zeros_like(s)
    gx[:, 1:-1] = (s[:, 2:] - s[:, :-2]) / 2
    gy[1:-1, :] = (s[2:, :] - s[:-2, :]) / 2
    mag = np.hypot(gx, gy)
    thr = np.percentile(mag, 88)
    ys, xs = np.nonzero((mag > thr) & (np.abs(gx) > 1.2 * np.abs(gy)))
    if len(xs) == 0:
        return []
    m = mag[ys, xs]
    ux, uy = -gx[ys, xs] / m, -gy[ys, xs] / m
    radii = np.geomspace(min_r, max_r, 28)
    acc = np.zeros((len(radii), h, w), np.float32)
    for i, r in enumerate(radii):
        cx = np.rint(xs + 0.5 + r * ux - 0.5).astype(np.int64)
        cy = np.rint(ys + 0.5 + r * uy - 0.5).astype(np.int64)
        ok = (cx >= 0) & (cx < w) & (cy >= 0) & (cy < h)
        acc[i] = np.bincount(cy[ok] * w + cx[ok], weights=m[ok], minlength=h * w).reshape(h, w)
        k = max(3, int(r * 0.12) | 1)
        acc[i] = _box(acc[i], k) * (k * k / r)
    flat = acc.max(axis=0)
    best_r = acc.argmax(axis=0)
    taken = np.zeros_like(flat, bool)
    out = []
    for idx in np.argsort(flat.ravel())[::-1][:5000]:
        y, x = divmod(int(idx), w)
        if taken[y, x]:
            continue
        r = float(radii[best_r[y, x]])
        out.append((x + 0.5, y + 0.5, r, float(flat[y, x])))
        rr = max(3, int(r * 0.5))
        taken[max(0, y - rr):y + rr + 1, max(0, x - rr):x + rr + 1] = True
        if len(out) >= n:
            break
    return out


# ---------------------------------------------------------------------------------------------
# Polar sampling and circle search


def _polar(img: np.ndarray, cx: float, cy: float, thetas: np.ndarray, rhos: np.ndarray):
    x = cx + rhos[None, :] * np.cos(thetas)[:, None]
    y = cy + rhos[None, :] * np.sin(thetas)[:, None]
    return _sample(img, x, y), _inside(img.shape, x, y)


def _circle_rho(thetas, dx, dy, r):
    """Distance from the origin along thetas to the circle centred (dx, dy) of radius r (arrays
    broadcast: dx, dy shape (k,), r shape (m,), thetas (n,) -> (k, m, n))."""
    ct, st = np.cos(thetas), np.sin(thetas)
    du = dx[:, None] * ct[None, :] + dy[:, None] * st[None, :]          # k x n
    cross = dx[:, None] * st[None, :] - dy[:, None] * ct[None, :]
    disc = r[None, :, None] ** 2 - (cross ** 2)[:, None, :]
    return du[:, None, :] + np.sqrt(np.maximum(disc, 0.0))


def _circle_search(edge: np.ndarray, thetas, rho0: float, drho: float, shifts: np.ndarray,
                   radii: np.ndarray, weights: np.ndarray, keep: float, inner=None, inner_w=0.0):
    """Scores (k x m) of circles on a polar edge map edge[theta, i] (rho = rho0 + i * drho) about
    the polar origin, centre offsets shifts (k x 2), radii (m,): per hypothesis the weighted mean
    of its best `keep` share of rays (the lids hide the rest)."""
    n_t, n_r = edge.shape
    rho = _circle_rho(thetas, shifts[:, 0].astype(np.float32), shifts[:, 1].astype(np.float32),
                      radii.astype(np.float32))                             # k x m x n
    fi = np.rint((rho - rho0) / drho).astype(np.intp)
    np.clip(fi, 0, n_r - 1, out=fi)
    flat = (np.arange(n_t) * n_r)[None, None, :] + fi
    e = edge.astype(np.float32).ravel()[flat]
    if inner is not None:
        e -= inner_w * inner.astype(np.float32).ravel()[flat]
    e *= weights.astype(np.float32)[None, None, :]
    if keep < 1:
        kk = max(1, int(round(keep * n_t)))
        e = np.partition(e, n_t - kk, axis=2)[..., n_t - kk:]
        return e.sum(axis=2) / (np.sort(weights)[::-1][:kk].sum())
    return e.sum(axis=2) / weights.sum()


def _span(lo: float, hi: float, step: float) -> np.ndarray:
    """lo..hi by about step, at least 3 values."""
    n = max(3, int(round((hi - lo) / max(step, 1e-9))) + 1)
    return np.linspace(lo, hi, n)


def _shift_grid(half: float, step: float) -> np.ndarray:
    o = _span(-half, half, step) if half > 0 else np.zeros(1)
    gx, gy = np.meshgrid(o, o)
    m = gx ** 2 + gy ** 2 <= half ** 2 + 1e-9
    return np.stack([gx[m], gy[m]], axis=1)


def _peak_sub(v: np.ndarray, i: int) -> float:
    if 0 < i < len(v) - 1:
        a, b, c = v[i - 1], v[i], v[i + 1]
        den = a - 2 * b + c
        if den < 0:
            return i + float(np.clip(0.5 * (a - c) / den, -0.5, 0.5))
    return float(i)


# ---------------------------------------------------------------------------------------------
# Ellipse fitting


def _fit_ellipse(x: np.ndarray, y: np.ndarray) -> Optional[Ellipse]:
    """Direct least-squares ellipse (Fitzgibbon, Halir & Flusser's stable form)."""
    if len(x) < 6:
        return None
    mx, my = x.mean(), y.mean()
    s = max(x.std(), y.std(), 1e-9)
    u, v = (x - mx) / s, (y - my) / s
    d1 = np.stack([u * u, u * v, v * v], axis=1)
    d2 = np.stack([u, v, np.ones_like(u)], axis=1)
    s1, s2, s3 = d1.T @ d1, d1.T @ d2, d2.T @ d2
    try:
        t = -np.linalg.solve(s3, s2.T)
    except np.linalg.LinAlgError:
        return None
    m = s1 + s2 @ t
    m = np.array([m[2] / 2, -m[1], m[0] / 2])
    try:
        w, vecs = np.linalg.eig(m)
    except np.linalg.LinAlgError:
        return None
    vecs = np.real(vecs)
    cond = 4 * vecs[0] * vecs[2] - vecs[1] ** 2
    ok = np.where(cond > 0)[0]
    if len(ok) == 0:
        return None
    a1 = vecs[:, ok[0]]
    A, B, C = a1
    D, E, F = t @ a1
    return _conic_to_ellipse(A, B, C, D, E, F, mx, my, s)


def _conic_to_ellipse(A, B, C, D, E, F, mx, my, s) -> Optional[Ellipse]:
    den = B * B - 4 * A * C
    if den >= 0:
        return None
    x0 = (2 * C * D - B * E) / den
    y0 = (2 * A * E - B * D) / den
    num = 2 * (A * E * E + C * D * D - B * D * E + den * F)
    root = math.sqrt((A - C) ** 2 + B * B)
    try:
        a = -math.sqrt(num * (A + C + root)) / den
        b = -math.sqrt(num * (A + C - root)) / den
    except ValueError:
        return None
    if not (np.isfinite(a) and np.isfinite(b)) or a <= 0 or b <= 0:
        return None
    # the angle of the axis a
    if B == 0:
        ang = 0.0 if A < C else math.pi / 2
    else:
        ang = math.atan2(C - A - root, B)
    # a goes with (A + C + root): the longer semi-axis is along ang
    return Ellipse(x0 * s + mx, y0 * s + my, a * s, b * s, float(ang))


def _ellipse_residual(e: Ellipse, x, y) -> np.ndarray:
    th = np.arctan2(y - e.y, x - e.x)
    return np.hypot(x - e.x, y - e.y) - e.radius_at(th)


def _robust_shape(x, y, w, thetas_of_points, allow_ellipse: bool, tol: float) -> Tuple[Ellipse, np.ndarray]:
    """A circle, or an ellipse where the points go round enough, fitted with outliers dropped."""
    keep = np.ones(len(x), bool)
    cx, cy, r = numbers.circle_fit(x, y, w)
    for _ in range(3):
        res = np.hypot(x - cx, y - cy) - r
        keep = np.abs(res) < tol * r
        if keep.sum() < 5:
            break
        cx, cy, r = numbers.circle_fit(x[keep], y[keep], w[keep])
    circle = Ellipse(cx, cy, r, r, 0.0)
    if not allow_ellipse or keep.sum() < 12:
        return circle, keep
    th = thetas_of_points[keep]
    # quadrants right, down, left, up: an ellipse needs both sides and the top or the bottom
    q = np.floor(((th + math.pi / 4) % (2 * math.pi)) / (math.pi / 2)).astype(int)
    cover = np.bincount(q, minlength=4) / max(1, len(th))
    if not (cover[0] > 0.08 and cover[2] > 0.08 and max(cover[1], cover[3]) > 0.08):
        return circle, keep
    e = _fit_ellipse(x[keep], y[keep])
    if e is None or e.ratio < 0.55 or abs(e.radius - r) > 0.15 * r or math.hypot(e.x - cx, e.y - cy) > 0.15 * r:
        return circle, keep
    for _ in range(2):
        res = _ellipse_residual(e, x, y)
        k2 = np.abs(res) < tol * r
        if k2.sum() < 12:
            break
        e2 = _fit_ellipse(x[k2], y[k2])
        if e2 is None or e2.ratio < 0.55:
            break
        e, keep = e2, k2
    # prefer the circle unless the ellipse fits clearly better
    rc = np.abs(np.hypot(x[keep] - cx, y[keep] - cy) - r)
    re = np.abs(_ellipse_residual(e, x[keep], y[keep]))
    if e.ratio > 0.97 or np.median(re) > 0.8 * np.median(rc):
        return circle, keep
    if e.a < e.b:
        e = Ellipse(e.x, e.y, e.b, e.a, e.angle + math.pi / 2)
    ang = (e.angle + math.pi / 2) % math.pi - math.pi / 2
    return Ellipse(e.x, e.y, e.a, e.b, ang), keep


# ---------------------------------------------------------------------------------------------
# 2. Limbus


def _side_weights(thetas: np.ndarray) -> np.ndarray:
    """Rays near the horizontal count fully; the lids often cover the top (lashes, and in NIR a
    skin as bright as the sclera) and the bottom."""
    c = np.abs(np.cos(thetas)) ** 1.5
    return np.where(np.sin(thetas) < 0, 0.15 + 0.85 * c, 0.3 + 0.7 * c)


def _otsu(values: np.ndarray, classes: int) -> List[float]:
    """Otsu's thresholds (2 or 3 classes) on a 64-bin histogram."""
    lo, hi = float(values.min()), float(values.max())
    if hi - lo < 1e-6:
        return [lo] * (classes - 1)
    hist, edges = np.histogram(values, 64, (lo, hi))
    p = hist / hist.sum()
    c = (edges[:-1] + edges[1:]) / 2
    w = np.concatenate([[0], np.cumsum(p)])
    mu = np.concatenate([[0], np.cumsum(p * c)])
    # between-class share of bins [i, j), vectorised over i and j
    part = lambda i, j: np.where(w[j] - w[i] > 0, (mu[j] - mu[i]) ** 2 / np.maximum(w[j] - w[i], 1e-12), 0.0)
    if classes == 2:
        i = np.arange(1, 64)
        arg = (int(i[np.argmax(part(0, i) + part(i, 64))]),)
    else:
        i, j = np.meshgrid(np.arange(1, 64), np.arange(1, 64), indexing="ij")
        v = np.where(j > i, part(0, i) + part(i, j) + part(j, 64), -1.0)
        a, b = np.unravel_index(int(np.argmax(v)), v.shape)
        arg = (int(i[a, b]), int(j[a, b]))
    return [float(edges[k]) for k in arg]


def _sclera_likeness(luma, sat, grey, thetas, rhos, r0):
    """Per polar sample, how much like the sclera beside this candidate it is (0..1), and the
    reference (sclera luma, sclera saturation, threshold). The sclera's brightness is the upper of
    Otsu's thresholds on the side rays' samples (pupil | iris | sclera); a dilated pupil or a dark
    iris does not drag it down."""
    side = np.abs(np.cos(thetas)) > 0.75
    band = (rhos >= 0.3 * r0) & (rhos <= 1.9 * r0)
    vals = luma[np.ix_(side, band)].ravel()
    sats = sat[np.ix_(side, band)].ravel()
    if vals.size < 20:
        return np.zeros_like(luma), (0.0, 0.0, 0.0)
    t3 = _otsu(vals, 3)[1]
    t = t3 if (vals >= t3).mean() >= 0.2 else _otsu(vals, 2)[0]
    up = vals >= t
    y_scl = float(np.median(vals[up]))
    if grey:
        s_scl = 0.0
    else:
        su = sats[up]
        s_scl = float(np.median(su[su <= np.median(su)]))      # the neutral half of the bright
    span = max(y_scl - t, 0.02)
    bright = np.clip((luma - t) / span * 0.5 + 0.5, 0, 1)
    if grey:
        like = bright
    else:
        neutral = np.clip(1 - (sat - (s_scl + 0.08)) / 0.15, 0, 1)
        like = bright * neutral
    return like.astype(np.float32), (y_scl, s_scl, t)


def _limbus_edge(luma, like, drho, rfine):
    """Edge strength of the limbus on polar maps: outward brightening of luma, times how much more
    sclera-like the outside is than the inside."""
    g = max(1, int(round(0.035 * rfine / drho)))
    n = max(2, int(round(0.12 * rfine / drho)))
    sm = _smooth1d(luma, g, axis=1)
    grad = np.zeros_like(luma)
    grad[:, g:-g] = sm[:, 2 * g:] - sm[:, :-2 * g]
    cs = np.cumsum(np.pad(like, ((0, 0), (1, 0))), axis=1)
    nr = like.shape[1]
    i = np.arange(nr)
    a0, a1 = np.clip(i + g, 0, nr), np.clip(i + g + n, 0, nr)
    b0, b1 = np.clip(i - g - n, 0, nr), np.clip(i - g, 0, nr)
    out = (cs[:, a1] - cs[:, a0]) / np.maximum(a1 - a0, 1)
    inn = (cs[:, b1] - cs[:, b0]) / np.maximum(b1 - b0, 1)
    # the sclera term says which edge; the gradient says where: the term is widened so that it does
    # not pull the peak outwards (the sclera next to the limbus is often shaded)
    d = _rank1d(np.clip(out - inn, 0, 1), 2 * n + 1, 1, np.maximum)
    return np.maximum(grad, 0) * d, grad


GENERIC_WEIGHT = 0.3


def _generic_edge(luma, sat, drho, r0):
    g = max(1, int(round(0.03 * r0 / drho)))
    out = np.zeros_like(luma)
    sl, ss = _smooth1d(luma, g, axis=1), _smooth1d(sat, g, axis=1)
    out[:, g:-g] = np.abs(sl[:, 2 * g:] - sl[:, :-2 * g]) + 0.5 * np.abs(ss[:, 2 * g:] - ss[:, :-2 * g])
    return out


@dataclass
class _Limbus:
    ell: Ellipse
    score: float
    support: float          # share of side rays whose edge lies on the ellipse
    support_all: float      # share of all rays
    left: float
    right: float
    ref: Tuple[float, float, float]


def _edge_points(edge, thetas, rhos, drho, rho_c, cx0, cy0, band):
    xs, ys, ws, ts, idx = [], [], [], [], []
    for t in range(len(thetas)):
        lo = int(max(0, (rho_c[t] * (1 - band) - rhos[0]) / drho))
        hi = int(min(len(rhos) - 1, (rho_c[t] * (1 + band) - rhos[0]) / drho))
        if hi - lo < 3:
            continue
        seg = edge[t, lo:hi + 1]
        i = int(np.argmax(seg))
        if seg[i] <= 0:
            continue
        rr = rhos[0] + (lo + _peak_sub(seg, i)) * drho
        xs.append(cx0 + rr * math.cos(thetas[t]))
        ys.append(cy0 + rr * math.sin(thetas[t]))
        ws.append(seg[i])
        ts.append(t)
        idx.append(lo + i)
    return tuple(np.asarray(v) for v in (xs, ys, ws, ts, idx))


def _fit_limbus(m: _Maps, cx0: float, cy0: float, r0: float, rlo: float, rhi: float, shift: float,
                fine: bool, prior: float = 0.0) -> Optional[_Limbus]:
    """The limbus about (cx0, cy0): radius rlo..rhi times r0, centre within shift times r0; with
    `prior`, a circle's score is cut by prior times its centre's offset (over r0): the limbus is
    near-concentric with the pupil, and the side arcs alone hardly fix the height."""
    n_rays = 90 if fine else 60
    thetas = (np.arange(n_rays) + 0.5) * 2 * math.pi / n_rays
    drho = max(0.5, r0 / (110 if fine else 60))
    rhos = np.arange(0.2 * r0, 1.95 * r0 * max(1.0, rhi), drho)
    luma, ins = _polar(m.luma, cx0, cy0, thetas, rhos)
    sat, _ = _polar(m.sat, cx0, cy0, thetas, rhos)
    like, ref = _sclera_likeness(luma, sat, m.grey, thetas, rhos, r0 * (rlo + rhi) / 2)
    like = np.where(ins, like, 0)
    edge, _ = _limbus_edge(luma, like, drho, r0)
    # where no sclera borders the iris (skin or the caruncle beside an off-axis eye, a shadow),
    # the iris's own edge counts a little: the change of luma or colour
    gen = _generic_edge(luma, sat, drho, r0) * (np.abs(np.cos(thetas)) > 0.7)[:, None]
    edge = np.where(ins, np.maximum(edge, GENERIC_WEIGHT * gen), 0)
    w = _side_weights(thetas)
    st = 0.05 if not fine else 0.025
    shifts = _shift_grid(shift * r0, max(drho, st * r0))
    radii = _span(rlo * r0, rhi * r0, max(drho, 0.02 * r0))
    pen = lambda sh: (1 - prior * np.hypot(sh[:, 0], sh[:, 1]) / r0)[:, None]
    sc = _circle_search(edge, thetas, rhos[0], drho, shifts, radii, w, keep=0.6) * pen(shifts)
    k, j = np.unravel_index(int(np.argmax(sc)), sc.shape)
    dx, dy, r = shifts[k, 0], shifts[k, 1], radii[j]
    shifts = _shift_grid(st * r0, max(drho / 2, 0.01 * r0)) + np.array([dx, dy])
    radii = _span(r - 0.03 * r0, r + 0.03 * r0, max(drho / 2, 0.005 * r0))
    sc = _circle_search(edge, thetas, rhos[0], drho, shifts, radii, w, keep=0.6) * pen(shifts)
    k, j = np.unravel_index(int(np.argmax(sc)), sc.shape)
    dx, dy, r = shifts[k, 0], shifts[k, 1], radii[j]
    best = float(sc[k, j])
    if best <= 0:
        return None
    rho_c = _circle_rho(thetas, np.array([dx]), np.array([dy]), np.array([r]))[0, 0]
    x, y, pw, pt, _ = _edge_points(edge, thetas, rhos, drho, rho_c, cx0, cy0, 0.12)
    if len(x) < 8:
        return None
    strength = np.zeros(n_rays)
    strength[pt] = pw
    med_side = np.median(strength[np.abs(np.cos(thetas)) > 0.7])
    good = pw >= 0.3 * max(med_side, 1e-6)
    x, y, pw, pt = x[good], y[good], pw[good], pt[good]
    if len(x) < 8:
        return None
    # the shape from the sides and the bottom: at the top the upper lid's edge (lashes, and in NIR
    # a skin as bright as the sclera) would pass for the limbus
    tt = thetas[pt]
    use = ~((np.sin(tt) < 0) & (np.abs(np.cos(tt)) < 0.6))
    if use.sum() < 8:
        return None
    x, y, pw, pt = x[use], y[use], pw[use], pt[use]
    ell, keep = _robust_shape(x, y, np.sqrt(pw) * _side_weights(thetas[pt]), thetas[pt], fine, 0.05)
    on = np.zeros(n_rays, bool)
    on[pt[keep]] = True
    c = np.cos(thetas)
    return _Limbus(ell, best, float(on[np.abs(c) > 0.7].mean()), float(on.mean()),
                   float(on[c < -0.7].mean()), float(on[c > 0.7].mean()), ref)


def _ray_to_ellipse(e: Ellipse, cx: float, cy: float, thetas: np.ndarray) -> np.ndarray:
    """Distance from (cx, cy), inside the ellipse, along thetas to the ellipse."""
    ct, st = np.cos(thetas), np.sin(thetas)
    ca, sa = math.cos(e.angle), math.sin(e.angle)
    # point p + t d in the ellipse's frame
    px, py = (cx - e.x) * ca + (cy - e.y) * sa, -(cx - e.x) * sa + (cy - e.y) * ca
    dx, dy = ct * ca + st * sa, -ct * sa + st * ca
    A = (dx / e.a) ** 2 + (dy / e.b) ** 2
    B = 2 * (px * dx / e.a ** 2 + py * dy / e.b ** 2)
    C = (px / e.a) ** 2 + (py / e.b) ** 2 - 1
    return (-B + np.sqrt(np.maximum(B * B - 4 * A * C, 0))) / (2 * A)


# ---------------------------------------------------------------------------------------------
# 3. Pupil


@dataclass
class _Pupil:
    ell: Ellipse
    jump: float         # log contrast across its edge (median over the rays on it)
    support: float      # share of rays with an edge on it


def _fit_pupil(m: _Maps, iris: Ellipse, fine: bool, near: Optional[Ellipse] = None) -> Optional[_Pupil]:
    """The innermost strong dark-to-bright ring inside the iris, dark inside. With `near`, only
    radii within 25% of it."""
    R = iris.radius
    n_rays = 90 if fine else 60
    thetas = (np.arange(n_rays) + 0.5) * 2 * math.pi / n_rays
    drho = max(0.5, R / (200 if fine else 80))
    rhos = np.arange(0.0, 0.92 * R, drho)
    lv, ins = _polar(m.logv, iris.x, iris.y, thetas, rhos)
    g = max(1, int(round(0.03 * R / drho)))
    sm = _smooth1d(lv, g, axis=1)
    jump = np.zeros_like(lv)
    jump[:, g:-g] = sm[:, 2 * g:] - sm[:, :-2 * g]
    edge = np.maximum(jump, 0)
    cs = np.cumsum(lv, axis=1) / np.arange(1, lv.shape[1] + 1)
    band = (rhos > 0.8 * R) & (rhos < 0.9 * R)
    if not band.any():      # an iris of a few pixels: its outermost sample
        band[-1] = True
    ref = float(np.median(lv[:, band]))
    inner = np.clip(cs - ref, -3, 3)            # < 0 where darker than the outer iris
    w = np.ones(n_rays)
    if near is None:
        shifts = _shift_grid(0.22 * R, max(drho, (0.02 if fine else 0.04) * R))
        radii = _span(0.12 * R, 0.8 * R, max(drho, 0.01 * R))
    else:
        shifts = _shift_grid(0.06 * R, max(drho, 0.015 * R)) + np.array([near.x - iris.x, near.y - iris.y])
        radii = _span(near.radius * 0.8, near.radius * 1.2, max(drho, 0.01 * R))
    sc = _circle_search(edge, thetas, rhos[0], drho, shifts, radii, w, keep=0.7, inner=inner, inner_w=0.25)
    best_r = sc.max(axis=0)
    top = best_r.max()
    if top <= 0:
        return None
    # the innermost strong ring: a dark ring round the pupil (the sphincter, a collarette) lies
    # further out and must not win
    pk = [j for j in range(len(radii)) if best_r[j] >= 0.6 * top and
          (j == 0 or best_r[j] >= best_r[j - 1]) and (j == len(radii) - 1 or best_r[j] >= best_r[j + 1])]
    if not pk:
        pk = [int(np.argmax(best_r))]
    # the innermost ring that is dark inside (a glint's rim or a crypt is not); else the darkest
    best = None
    for j in pk[:4]:
        k = int(np.argmax(sc[:, j]))
        dx, dy, r = shifts[k, 0], shifts[k, 1], radii[j]
        shifts2 = _shift_grid(0.03 * R, max(drho / 2, 0.005 * R)) + np.array([dx, dy])
        radii2 = _span(r - 0.03 * R, r + 0.03 * R, max(drho / 2, 0.0025 * R))
        sc2 = _circle_search(edge, thetas, rhos[0], drho, shifts2, radii2, w, keep=0.7, inner=inner, inner_w=0.25)
        k, j2 = np.unravel_index(int(np.argmax(sc2)), sc2.shape)
        dx, dy, r = shifts2[k, 0], shifts2[k, 1], radii2[j2]
        pe = Ellipse(iris.x + dx, iris.y + dy, r, r, 0.0)
        lp, okp = _ellipse_samples(m.logv, pe, 0.0, 0.7, thetas[::3], 6)
        lo_, ok_ = _ellipse_samples(m.logv, pe, 1.2, min(1.6, 0.9 * R / r), thetas[::3], 4)
        dark = float(np.quantile(lo_[ok_], 0.3) - np.quantile(lp[okp], 0.6)) if okp.any() and ok_.any() else -9.0
        if best is None or dark > best[0] + (0.0 if best[0] < 0.25 else 9.0):
            best = (dark, dx, dy, r)
        if dark >= 0.25:
            break
    _, dx, dy, r = best
    rho_c = _circle_rho(thetas, np.array([dx]), np.array([dy]), np.array([r]))[0, 0]
    xs, ys, ws, ts, ix = _edge_points(edge, thetas, rhos, drho, rho_c, iris.x, iris.y, 0.1)
    if len(xs) < 8:
        return None
    js = jump[ts, ix]
    good = ws >= 0.3 * np.median(ws)
    ell, keep = _robust_shape(xs[good], ys[good], np.sqrt(ws[good]), thetas[ts[good]], fine, 0.06)
    jj = js[good][keep]
    return _Pupil(ell, float(np.median(jj)) if len(jj) else 0.0, float(keep.sum()) / n_rays)


# ---------------------------------------------------------------------------------------------
# 4. Checks


def _ellipse_samples(m_img, e: Ellipse, scale_lo: float, scale_hi: float, thetas: np.ndarray, n: int = 8):
    s = np.linspace(scale_lo, scale_hi, n)
    rr = e.radius_at(thetas)[:, None] * s[None, :]
    x = e.x + rr * np.cos(thetas)[:, None]
    y = e.y + rr * np.sin(thetas)[:, None]
    return _sample(m_img, x, y), _inside(m_img.shape, x, y)


def _outside_level(m: _Maps, e: Ellipse) -> float:
    """How white it is just outside a ring at the sides: luma minus saturation."""
    th = (np.arange(36) + 0.5) * 2 * math.pi / 36
    th = th[np.abs(np.cos(th)) > 0.8]
    ls, ok = _ellipse_samples(m.luma, e, 1.08, 1.3, th)
    ss, _ = _ellipse_samples(m.sat, e, 1.08, 1.3, th)
    if not ok.any():
        return -1.0
    return float(np.median(ls[ok] - 0.5 * ss[ok]))


def _soft(v, lo, hi):
    """0 at lo, 1 at hi (either order)."""
    return float(np.clip((v - lo) / (hi - lo), 0, 1))


def _pupil_checks(m: _Maps, iris: Ellipse, pup: _Pupil, checks: Dict[str, Tuple[float, bool]],
                  soft: Dict[str, float]) -> bool:
    """The pupil's checks inside a limbus, added to `checks` and `soft`; True when one fails so
    badly that the answer is no eye."""
    th = (np.arange(72) + 0.5) * 2 * math.pi / 72
    side_r = np.abs(np.cos(th)) > 0.8
    hard_fail = False
    p = pup.ell
    ratio = p.radius / iris.radius
    ok_ratio = PUPIL_RATIO[0] <= ratio <= PUPIL_RATIO[1]
    checks["pupil/iris ratio"] = (round(ratio, 3), ok_ratio)
    if not ok_ratio:
        hard_fail = True
    off = math.hypot(p.x - iris.x, p.y - iris.y) / iris.radius
    checks["pupil offset / iris radius"] = (round(off, 3), off <= 0.2)
    soft["concentric"] = _soft(off, 0.25, 0.1)
    if off > 0.25 or off + ratio > 0.98:
        hard_fail = True
    # the pupil darker than the iris (log of max RGB, trimmed of catch-lights by the opening)
    lp, _ = _ellipse_samples(m.logv, p, 0.0, 0.7, th)
    lir, _ = _ellipse_samples(m.logv, iris, min(0.9, ratio + 0.1), 0.85, th[side_r])
    dark = float(np.median(lir) - np.quantile(lp, 0.6))
    checks["pupil darker than iris (log)"] = (round(dark, 3), dark >= 0.25)
    soft["pupil darkness"] = _soft(dark, 0.1, 0.6)
    if dark < 0.12:
        hard_fail = True
    checks["pupil edge jump (log)"] = (round(pup.jump, 3), pup.jump >= 0.1)
    checks["pupil ring support"] = (round(pup.support, 2), pup.support >= 0.5)
    soft["pupil support"] = _soft(pup.support, 0.3, 0.7)
    return hard_fail


def _confidence(terms: np.ndarray) -> float:
    """Soft check terms (each 0..1) as one confidence: their geometric mean, held within 0.35
    of the weakest."""
    conf = float(np.exp(np.mean(np.log(np.maximum(terms, 0.02)))))
    return min(conf, float(terms.min()) + 0.35)


def _other_side_white(sides: Dict[str, tuple], name: str) -> bool:
    """The sclera on the other side of the iris passes the strict test (near white, or no more
    saturated than the iris). One side may then be warmer: light from one side (a window, a
    warm lamp) tints the sclera that faces it like skin, and a dark iris is little saturated."""
    other = sides.get("right" if name == "left" else "left")
    return other is not None and other[-1]


def _verify(m: _Maps, lim: _Limbus, pup: Optional[_Pupil], frame_min: float, frame_scale: float) -> Tuple[float, Dict[str, Tuple[float, bool]]]:
    iris = lim.ell
    checks: Dict[str, Tuple[float, bool]] = {}
    soft: Dict[str, float] = {}
    hard_fail = False
    # iris level: between the pupil and the limbus, away from both edges
    th = (np.arange(72) + 0.5) * 2 * math.pi / 72
    side_r = np.abs(np.cos(th)) > 0.8
    lo = 0.5 if pup is None else min(0.9, pup.ell.radius / iris.radius + 0.12)
    li, _ = _ellipse_samples(m.luma, iris, lo, 0.88, th[side_r])
    si, _ = _ellipse_samples(m.sat, iris, lo, 0.88, th[side_r])
    y_iris, s_iris = float(np.median(li)), float(np.median(si))
    verdicts = []
    sides = {}
    for name, sel in (("left", np.cos(th) < -0.8), ("right", np.cos(th) > 0.8)):
        ls, ok_in = _ellipse_samples(m.luma, iris, 1.12, 1.45, th[sel])
        ss, _ = _ellipse_samples(m.sat, iris, 1.12, 1.45, th[sel])
        if ok_in.mean() >= 0.5:
            sb = float(np.median(ss[ok_in]))
            # the sclera is near white: low saturation, and no more saturated than the iris
            sides[name] = (float(np.quantile(ls[ok_in], 0.6)), sb, m.grey or sb <= 0.2 or sb <= s_iris + 0.05)
    for name in ("left", "right"):
        if name not in sides:
            checks[f"sclera {name}"] = (float("nan"), False)
            verdicts.append("outside")
            continue
        yb, sb, white = sides[name]
        contrast = yb - y_iris
        bright = contrast >= 0.05
        neutral = sb <= SCLERA_MAX_SAT and (white or _other_side_white(sides, name))
        checks[f"sclera {name} contrast"] = (round(contrast, 3), bright)
        if not m.grey:
            checks[f"sclera {name} saturation"] = (round(sb, 3), neutral)
        verdicts.append("sclera" if (bright and neutral and contrast >= 0.1) else ("bright" if bright else "dark"))
        soft[f"sclera {name}"] = _soft(contrast, 0.02, 0.12)
    n_scl = verdicts.count("sclera")
    both = "dark" not in verdicts and n_scl >= (1 if not m.grey else 2) - (1 if "outside" in verdicts else 0)
    checks["sclera beside the iris"] = (float(n_scl), both and n_scl >= 1)
    if not (both and n_scl >= 1):
        hard_fail = True
    # the limbus all round where visible
    checks["limbus support, sides"] = (round(lim.support, 2), lim.support >= 0.5)
    checks["limbus support, left/right"] = (round(min(lim.left, lim.right), 2), min(lim.left, lim.right) >= 0.3)
    checks["limbus support, all rays"] = (round(lim.support_all, 2), lim.support_all >= 0.3)
    soft["limbus support"] = _soft(lim.support, 0.3, 0.75)
    soft["limbus both sides"] = _soft(min(lim.left, lim.right), 0.1, 0.5)
    if min(lim.left, lim.right) < 0.25 or lim.support < 0.5:
        hard_fail = True
    # iris size in the frame
    frac = iris.radius * frame_scale / frame_min
    checks["iris radius / frame"] = (round(frac, 3), frac >= MIN_IRIS_FRACTION)
    if frac < MIN_IRIS_FRACTION:
        hard_fail = True
    checks["iris axis ratio"] = (round(iris.ratio, 3), iris.ratio >= 0.6)
    if iris.ratio < 0.6:
        hard_fail = True
    # what the limbus alone says, before the pupil's terms join: an eye whose pupil cannot be
    # seen (a window's reflection over it, a dark iris in visible light) is judged on this
    iris_terms = np.array(list(soft.values()) + [_soft(lim.score, 0.003, 0.02)])
    checks[IRIS_CONFIDENCE] = (round(_confidence(iris_terms), 3), True)
    if pup is None:
        checks["pupil found"] = (0.0, False)
        return 0.0, checks
    if _pupil_checks(m, iris, pup, checks, soft):
        hard_fail = True
    checks["limbus edge score"] = (round(lim.score, 4), lim.score >= 0.01)
    soft["limbus edge"] = _soft(lim.score, 0.003, 0.02)
    conf = _confidence(np.array(list(soft.values())))
    if hard_fail:
        conf = min(conf, 0.3)
    return conf, checks


# ---------------------------------------------------------------------------------------------
# The whole


def find_eye(image_linear: np.ndarray, hints: Tuple[Tuple[float, float, float], ...] = (),
             only_hints: bool = False) -> Found:
    """The pupil and the iris of the eye in a photo (see the module's doc). Raises NoEye when no
    eye is found with enough confidence; its `found` is the best attempt, if any. `hints` are iris
    circles (x, y, r in the photo's pixels) from elsewhere, tried first and held to the same checks;
    with `only_hints`, nothing else is tried (the answer, or NoEye's attempt, is about them)."""
    img, grey = _as_rgb(image_linear)
    h, w = img.shape[:2]
    if min(h, w) < 32:
        raise NoEye(f"the image is only {w}x{h} px")
    frame_min = float(min(h, w))
    # 1. candidates on a coarse copy
    fc = max(1, int(math.ceil(max(h, w) / COARSE_SIZE)))
    small = _reduce(img, fc)
    lum = small if grey else small[..., 0] * 0.2126 + small[..., 1] * 0.7152 + small[..., 2] * 0.0722
    luma = _srgb_encode(lum)
    sm = min(luma.shape)
    # lashes closed, glints (a ring light's LEDs, a window) opened away
    luma = _opening(_closing(luma, max(2, int(sm * 0.01))), max(2, int(sm * 0.025)))
    min_r = max(3.0, MIN_IRIS_FRACTION * 0.8 * sm)
    cands = [(x / fc, y / fc, r / fc, float("inf")) for x, y, r in hints]
    if not only_hints:
        cands += _candidates(luma, min_r, 0.48 * sm)
    # and circles voted for by near-vertical edges (left and right arcs)
    for (x, y, r, v) in ([] if only_hints else _hough_candidates(luma, min_r, 0.48 * sm)):
        if not any(math.hypot(x - kx, y - ky) < 0.3 * max(r, kr) and 0.75 < r / kr < 1.33 for (kx, ky, kr, _) in cands):
            cands.append((x, y, r, 0.0))
    if not cands:
        raise NoEye("nothing in the photo looks like a dark iris between brighter sides")
    # 2. each candidate fitted roughly on the coarse copy, as the iris and as the pupil of a
    #    larger iris
    rough: List[Tuple[float, Found]] = []
    for (x, y, r, resp) in cands:
        for lo, hi in (AS_IRIS, AS_PUPIL):
            if lo * r > 0.55 * sm:
                continue
            res = _try(small, grey, x, y, r, frame_min / fc, lo, hi, 0.35, fine=False)
            if res is not None:
                rough.append(res)
    if not rough:
        raise NoEye("no candidate had a limbus and a pupil")
    rough.sort(key=lambda t: -t[0])
    # 3. the best few refined at (nearly) full size
    fines: List[Tuple[float, Found]] = []
    seen: List[Ellipse] = []
    maps: dict = {}
    for conf0, f0 in rough:
        e = f0.iris
        if any(math.hypot(e.x - s.x, e.y - s.y) < 0.25 * s.radius and abs(e.radius / s.radius - 1) < 0.2 for s in seen):
            continue
        seen.append(e)
        if len(seen) > FINE_TRIES:
            break
        near = f0.pupil.scaled(fc) if f0.pupil.a > 0 else None
        res = _try(img, grey, e.x * fc, e.y * fc, e.radius * fc, frame_min, 0.88, 1.12, 0.08, fine=True,
                   near=near, maps=maps)
        if res is not None:
            fines.append(res)
            if "outer ring took over" in res[1].checks:
                # in NIR the skin can be brighter than the sclera: the ring it took over from is
                # held to the same checks
                inner = _try(img, grey, e.x * fc, e.y * fc, e.radius * fc, frame_min, 0.88, 1.12, 0.08,
                             fine=True, near=near, allow_outer=False, maps=maps)
                if inner is not None:
                    fines.append(inner)
    if not fines:
        r0 = rough[0][1].placed()     # on the coarse copy
        raise NoEye("no candidate kept a limbus and a pupil at full size",
                    Found(r0.pupil.scaled(fc), r0.iris.scaled(fc), r0.confidence, r0.checks, r0.off_axis))
    fines.sort(key=lambda t: -t[0])
    # 4. refinement (Daugman's operator at full resolution) and the final gate
    tried = []
    for conf, f in fines:
        if conf < MIN_CONFIDENCE:
            continue
        f2, gate = _final(img, grey, f)
        if f2 is None:
            continue
        failed = [k for k, (v, ok) in gate.items() if not ok]
        if not failed:
            return f2
        tried.append((conf, f2, failed))
    alone = _iris_alone(img, grey, fines)
    if alone is not None:
        return alone
    if tried:
        conf, f2, failed = tried[0]
        raise NoEye(_reason(f2, conf, failed), f2)
    conf, found = fines[0]
    failed = [k for k, (v, ok) in found.checks.items() if not ok]
    raise NoEye(_reason(found.placed(), conf, failed), found.placed())


def _iris_alone(img, grey, fines: List[Tuple[float, Found]]) -> Optional[Found]:
    """An eye whose pupil cannot be seen: a window's reflection over it, or a dark iris in visible
    light. Of the candidates that failed the pupil's checks and nothing else, the one whose limbus
    alone is most confident, refined without a pupil and held to every check of the final gate.
    Without a pupil to hold the centre, only a whole iris of some size is taken (IRIS_ALONE_*:
    the centre is good to a pixel or two once the maps' shift is moved back, which is within 5%
    of the radius from about 50 px; before it, 3-4 px and 80 px). The answer's
    pupil has no size (a = b = 0): it was not seen, and the caller assumes one."""
    h, w = img.shape[:2]
    eligible = []
    for _, f in fines:
        failed = [k for k, (v, ok) in f.checks.items() if not ok]
        e = f.iris
        reach = e.radius * (1 - IRIS_ALONE_FRAME)      # how far the centre must be from every edge
        inside = reach <= e.x <= w - reach and reach <= e.y <= h - reach
        if (failed and all("pupil" in k for k in failed) and inside and e.radius >= IRIS_ALONE_MIN_RADIUS
                and f.checks.get(IRIS_CONFIDENCE, (0.0, True))[0] >= IRIS_ALONE_CONFIDENCE):
            eligible.append(f)
    for f in sorted(eligible, key=lambda f: -f.checks[IRIS_CONFIDENCE][0]):
        unseen = Ellipse(f.iris.x, f.iris.y, 0.0, 0.0, 0.0)
        confidence = f.checks[IRIS_CONFIDENCE][0]
        f2, gate = _final(img, grey, Found(unseen, f.iris, confidence, f.checks, False))
        if f2 is not None and all(ok for _, ok in gate.values()):
            checks = {**f2.checks, "pupil seen": (0.0, False)}
            return Found(unseen, f2.iris, confidence, checks, f2.off_axis)
    return None


def _reason(f: Found, conf: float, failed: List[str]) -> str:
    e = f.iris
    pr = f"pupil r {f.pupil.radius:.0f}" if f.pupil.a > 0 else "no pupil"
    fl = "; ".join(f"{k} {f.checks.get(k, f.checks.get('final: ' + k, ('?',)))[0]}" for k in failed[:4])
    return (f"best guess iris at ({e.x:.0f}, {e.y:.0f}) r {e.radius:.0f}, {pr}, confidence {conf:.2f}; "
            f"refused: {fl or 'low confidence'}")


def _try(img, grey, X, Y, R, frame_min, rlo, rhi, shift, fine: bool, near: Optional[Ellipse] = None,
         allow_outer: bool = True, maps: Optional[dict] = None) -> Optional[Tuple[float, Found]]:
    """Fit limbus and pupil about (X, Y) with a radius about R (pixels of img) on a crop of img
    reduced so that the iris is about FINE_RADIUS px (fine) or as it is (coarse). With
    allow_outer, a larger concentric ring may take over from the limbus found (its checks then
    say "outer ring took over"). `maps`: the crops' maps already made from this img, by crop."""
    h, w = img.shape[:2]
    f = max(1, int(R / FINE_RADIUS)) if fine else 1
    half = 2.1 * R * max(1.0, rhi)
    x0 = int(max(0, math.floor((X - half) / f) * f))
    y0 = int(max(0, math.floor((Y - half) / f) * f))
    x1 = int(min(w, math.ceil((X + half) / f) * f))
    y1 = int(min(h, math.ceil((Y + half) / f) * f))
    if x1 - x0 < 4 * f or y1 - y0 < 4 * f:
        return None
    rf = R / f
    r_iris = rf * (rlo + rhi) / 2
    clean, glint = max(2, int(round(0.02 * r_iris))), max(2, int(round(0.08 * r_iris)))
    key = (x0, y0, x1, y1, f, clean, glint)
    mp = maps.get(key) if maps is not None else None
    if mp is None:
        if maps is not None and f > 1:
            # the whole picture reduced once per factor: crops start on whole blocks (x0, y0 are
            # multiples of f), so a crop of it is the crop reduced, value for value
            whole = maps.get(("reduced", f))
            if whole is None:
                whole = maps[("reduced", f)] = _reduce(img, f)
            crop = whole[y0 // f:y1 // f, x0 // f:x1 // f]
        else:
            crop = _reduce(img[y0:y1, x0:x1], f)
        mp = _maps(crop, grey, clean, glint)
        if maps is not None:
            maps[key] = mp
    cx, cy = (X - x0) / f, (Y - y0) / f
    lim = _fit_limbus(mp, cx, cy, rf, rlo, rhi, shift, fine)
    if lim is None:
        return None
    if fine:    # once more about the found centre, for a sharper edge map
        lim2 = _fit_limbus(mp, lim.ell.x, lim.ell.y, lim.ell.radius, 0.95, 1.05, 0.03, True)
        if lim2 is not None and lim2.score >= 0.9 * lim.score:
            lim = lim2
    took_outer = False
    if fine and allow_outer:
        # the limbus opens onto the sclera: a ring inside the iris (a collarette of another
        # colour, a grey iris's inner ring) has more iris outside it. A concentric larger ring
        # whose outside is clearly brighter and more neutral takes over.
        outer = _fit_limbus(mp, lim.ell.x, lim.ell.y, lim.ell.radius, 1.15, 1.9, 0.08, True, prior=1.0)
        if outer is not None and outer.support >= 0.6 and min(outer.left, outer.right) >= 0.35:
            if _outside_level(mp, outer.ell) > _outside_level(mp, lim.ell) + 0.04:
                lim, took_outer = outer, True
    nr = near.scaled(1 / f, -x0 / f, -y0 / f) if near is not None else None
    pup = _fit_pupil(mp, lim.ell, fine)
    if fine and nr is not None:
        # the coarse pass saw the whole pupil range at a lower resolution: keep its answer in
        # mind, and take whichever scores the better checks
        alt = _fit_pupil(mp, lim.ell, fine, near=nr)
        if alt is not None and (pup is None or abs(alt.ell.radius / pup.ell.radius - 1) > 0.1):
            c1, _ = _verify(mp, lim, pup, frame_min, f)
            c2, _ = _verify(mp, lim, alt, frame_min, f)
            if c2 > c1:
                pup = alt
    if fine and pup is not None:
        lim3 = _fit_limbus(mp, pup.ell.x, pup.ell.y, lim.ell.radius, 0.92, 1.08, 0.15, True, prior=PUPIL_PRIOR)
        if lim3 is not None and lim3.score >= 0.85 * lim.score:
            lim = lim3
    conf, checks = _verify(mp, lim, pup, frame_min, f)
    if took_outer:
        checks["outer ring took over"] = (1.0, True)
    iris = lim.ell.scaled(f, x0, y0)
    pupil = pup.ell.scaled(f, x0, y0) if pup is not None else Ellipse(iris.x, iris.y, 0.0, 0.0, 0.0)
    moved = (_pair_shift(clean, clean) * f, _pair_shift(glint, clean) * f)   # as _maps cleans
    return conf, Found(pupil, iris, round(conf, 3), checks, iris.ratio < 0.9, moved)


# ---------------------------------------------------------------------------------------------
# 5. Refinement at full resolution and the final gate


REFINE_UP, REFINE_DOWN = 45, 45
REFINE_PRIOR = 2.0       # score lost per iris radius of limbus-centre offset from the pupil's (or, no pupil seen, the rough limbus's)
LIMBUS_SPREAD = 0.06     # the limbus found on different side arcs agrees within this share of R
OFF_AXIS_RATIO = 0.92    # a pupil outline narrower than this (minor / major) is an eye turned away
OFF_AXIS_GAIN = 1.1      # ...when the limbus ellipse of its shape has this much more edge than the circle
BOTTOM_N, BOTTOM_HALF, BOTTOM_KEEP, BOTTOM_W = 0, 35, 0.6, 0.75   # the lower arc in the refinement
REFINE_RADIUS = 150      # the refinement works on a crop reduced so that the iris is about this


@dataclass
class _Crop:
    m: _Maps
    f: int
    x0: int
    y0: int
    rgb: Optional[np.ndarray]   # sRGB-encoded colour of the crop (None in grey images)
    # how far the maps' morphology moved the limbus (luma) and the pupil (logv) up and left, in
    # crop px: the fits and checks work where the maps show them, the answers are moved back
    luma_shift: float = 0.0
    logv_shift: float = 0.0

    def limbus_back(self, e: "Ellipse") -> "Ellipse":
        return e.scaled(self.f, self.x0 + self.luma_shift * self.f, self.y0 + self.luma_shift * self.f)

    def pupil_back(self, e: "Ellipse") -> "Ellipse":
        return e.scaled(self.f, self.x0 + self.logv_shift * self.f, self.y0 + self.logv_shift * self.f)


def _crop_maps(img, grey, X, Y, R, span=2.4) -> Optional[_Crop]:
    h, w = img.shape[:2]
    f = max(1, int(R / REFINE_RADIUS))
    half = span * R
    x0 = int(max(0, math.floor((X - half) / f) * f))
    y0 = int(max(0, math.floor((Y - half) / f) * f))
    x1 = int(min(w, math.ceil((X + half) / f) * f))
    y1 = int(min(h, math.ceil((Y + half) / f) * f))
    if x1 - x0 < 8 * f or y1 - y0 < 8 * f:
        return None
    crop = _reduce(img[y0:y1, x0:x1], f)
    rf = R / f
    clean, glint = max(2, int(round(0.015 * rf))), max(2, int(round(0.06 * rf)))
    m = _maps(crop, grey, clean, glint)
    rgb = None if grey else _srgb_encode(np.clip(crop, 0, 1))
    # _maps: luma closed then opened with `clean`; logv opened with `glint`, closed with `clean`
    return _Crop(m, f, x0, y0, rgb, _pair_shift(clean, clean), _pair_shift(glint, clean))


def _lateral_thetas(half_deg: float, n: int, up: Optional[float] = None) -> np.ndarray:
    """Rays about the horizontal on both sides: up to `up` degrees upwards (the upper lid and its
    lashes often cover the limbus there) and half_deg downwards (y down: positive angles)."""
    up = half_deg if up is None else up
    a = np.radians(np.linspace(-up, half_deg, n))
    return np.concatenate([a, math.pi - a])


def _daugman(img2d, cx, cy, r, win_c, rlo, rhi, thetas, sign, keep, prior_xy=None, prior=0.0,
             blur=0.02, bottom=0):
    """Integro-differential search: circles centred within win_c (px) of (cx, cy), radius rlo..rhi
    (px), on rays `thetas`, maximising the mean (over the best `keep` share of rays on each half:
    left and right, scored as the lesser of the two plus the mean) of the blurred radial derivative
    sign * d(img)/d(rho). With prior_xy, the score is cut by prior x the offset from it (over r).
    Returns (x, y, r, score, left, right)."""
    n_side = len(thetas)
    if bottom > 0:      # the lower arc (the lower lid covers it less than the upper one the top)
        thetas = np.concatenate([thetas, np.radians(np.linspace(90 - BOTTOM_HALF, 90 + BOTTOM_HALF, bottom))])
    drho = max(0.35, r / 300)
    rhos = np.arange(max(0.0, rlo - win_c - 6 * drho), rhi + win_c + 6 * drho, drho)
    vals, ins = _polar(img2d, cx, cy, thetas, rhos)
    g = max(1, int(round(blur * r / drho)))
    sm = _smooth1d(_smooth1d(vals, g, axis=1), g, axis=1)
    d = np.zeros_like(sm)
    d[:, g:-g] = (sm[:, 2 * g:] - sm[:, :-2 * g]) * sign
    d = np.where(ins, d, 0)
    n_t = len(thetas)
    grp = np.where(np.cos(thetas) < 0, 0, 1)
    grp[n_side:] = 2

    def search(shifts, radii):
        rho = _circle_rho(thetas, shifts[:, 0].astype(np.float32), shifts[:, 1].astype(np.float32),
                          radii.astype(np.float32))
        fi = np.clip(np.rint((rho - rhos[0]) / drho).astype(np.intp), 0, len(rhos) - 1)
        e = d.ravel()[(np.arange(n_t) * len(rhos))[None, None, :] + fi]
        out = []
        for gi in range(3 if bottom > 0 else 2):
            es = e[..., grp == gi]
            kk = max(1, int(round((keep if gi < 2 else BOTTOM_KEEP) * es.shape[2])))
            es = np.partition(es, es.shape[2] - kk, axis=2)[..., es.shape[2] - kk:]
            out.append(es.mean(axis=2))
        sl, sr = out[0], out[1]
        s = np.minimum(sl, sr) + 0.5 * (sl + sr)
        if bottom > 0:
            s = s + BOTTOM_W * np.maximum(out[2], 0)
        if prior_xy is not None and prior > 0:
            off = np.hypot(shifts[:, 0] + cx - prior_xy[0], shifts[:, 1] + cy - prior_xy[1]) / r
            s = s * np.clip(1 - prior * off, 0, 1)[:, None]
        return s, sl, sr

    st = max(drho, 0.015 * r)
    shifts = _shift_grid(win_c, st)
    radii = np.arange(rlo, max(rhi, rlo + drho) + 1e-9, max(drho, 0.005 * r))
    s, _, _ = search(shifts, radii)
    k, j = np.unravel_index(int(np.argmax(s)), s.shape)
    shifts2 = _shift_grid(st, drho) + shifts[k]
    radii2 = np.arange(radii[j] - 2 * drho, radii[j] + 2 * drho + 1e-9, drho / 2)
    s, sl, sr = search(shifts2, radii2)
    k, j = np.unravel_index(int(np.argmax(s)), s.shape)
    return (cx + shifts2[k, 0], cy + shifts2[k, 1], radii2[j], float(s[k, j]), float(sl[k, j]),
            float(sr[k, j]))


def _refine(c: _Crop, iris: Ellipse, pupil: Optional[Ellipse]):
    """Daugman's operator on the crop about a rough iris (and pupil), in crop pixels. Returns
    (iris circle, pupil circle or None, side steps)."""
    m = c.m
    ix, iy, R = iris.x, iris.y, iris.radius
    th_l = _lateral_thetas(REFINE_DOWN, 21, REFINE_UP)
    pxy = (pupil.x, pupil.y) if pupil is not None and pupil.a > 0 else None
    # with no pupil seen, the limbus is held near where it was found instead
    prior_xy = pxy if pxy is not None else (ix, iy)
    x, y, r, s, sl, sr = _daugman(m.luma, ix, iy, R, 0.1 * R, 0.85 * R, 1.15 * R, th_l, +1, 0.75,
                                  prior_xy=prior_xy, prior=REFINE_PRIOR, bottom=int(BOTTOM_N))
    irc = Ellipse(x, y, r, r, 0.0)
    # the same search on other arcs: where they disagree, the limbus is not well seen
    spread = 0.0
    for up, dn in ((20, 45), (45, 20), (15, 15)):
        ax, ay, ar, _, _, _ = _daugman(m.luma, x, y, r, 0.08 * r, 0.9 * r, 1.1 * r,
                                       _lateral_thetas(dn, 15, up), +1, 0.75, prior_xy=prior_xy, prior=REFINE_PRIOR)
        spread = max(spread, math.hypot(ax - x, ay - y) / r, abs(ar - r) / r)
    pc = _refine_pupil(m, pupil, r) if pxy is not None else None
    return irc, pc, spread


def _refine_pupil(m: _Maps, pupil: Ellipse, iris_r: float) -> Ellipse:
    """Daugman's operator on the log of max(R, G, B) about a rough pupil inside an iris of radius
    iris_r (crop pixels): the pupil's circle."""
    th = (np.arange(72) + 0.5) * 2 * math.pi / 72
    pr = pupil.radius
    px, py, prr, _, _, _ = _daugman(m.logv, pupil.x, pupil.y, pr, 0.12 * pr,
                                    max(0.8 * pr, 0.1 * iris_r), min(1.25 * pr, 0.85 * iris_r), th, +1, 0.6,
                                    blur=0.03)
    return Ellipse(px, py, prr, prr, 0.0)


def _ring(img2d, e: Ellipse, s0, s1, thetas, n=6):
    v, ok = _ellipse_samples(img2d, e, s0, s1, thetas, n)
    return v[ok] if ok.any() else np.zeros(0, np.float32)


def _chroma(rgb):
    lum = rgb[..., 0] * 0.2126 + rgb[..., 1] * 0.7152 + rgb[..., 2] * 0.0722
    d = np.maximum(lum, 0.05)[..., None]
    return np.stack([(rgb[..., 0] - rgb[..., 1]), (rgb[..., 0] + rgb[..., 1]) / 2 - rgb[..., 2]], -1) / d


def _gate(c: _Crop, iris: Ellipse, pupil: Optional[Ellipse]) -> Dict[str, Tuple[float, bool]]:
    """Independent checks of a final answer (crop pixels). Every one must pass."""
    m = c.m
    R = iris.radius
    ch: Dict[str, Tuple[float, bool]] = {}
    lat = _lateral_thetas(30, 13)
    nl = len(lat) // 2
    th_all = (np.arange(72) + 0.5) * 2 * math.pi / 72
    # the brightest neutral level about the eye: the sclera is near it
    yy, xx = np.mgrid[0:m.luma.shape[0], 0:m.luma.shape[1]]
    dist = np.hypot(xx + 0.5 - iris.x, yy + 0.5 - iris.y)
    around = (dist > 1.05 * R) & (dist < 2.2 * R)
    lum_a = m.luma[around]
    if not m.grey:
        sat_a = m.sat[around]
        sref = float(np.quantile(sat_a, 0.25)) if sat_a.size else 0.0
        cand = lum_a[sat_a <= sref + 0.1]
    else:
        cand = lum_a
    y_ref = float(np.quantile(cand, 0.95)) if cand.size else 1.0
    pr = pupil.radius if pupil is not None else 0.0
    lo = max(0.35, pr / R + 0.15) if pupil is not None else 0.4
    y_iris = float(np.median(_ring(m.luma, iris, lo, 0.85, lat)))
    ch["brightest neutral"] = (round(y_ref, 3), True)
    ch["iris level"] = (round(y_iris, 3), True)
    steps, rels = [], []
    sat_sides: Dict[str, Tuple[float, float, bool]] = {}
    for name, sel in (("left", slice(nl, None)), ("right", slice(0, nl))):
        t = lat[sel]
        vin = _ring(m.luma, iris, 0.84, 0.95, t)
        vout = _ring(m.luma, iris, 1.06, 1.2, t)
        vscl = _ring(m.luma, iris, 1.06, 1.45, t)
        if vout.size < 10 or vscl.size < 10:
            ch[f"limbus step {name}"] = (float("nan"), False)
            continue
        step = float(np.median(vout) - np.median(vin))
        steps.append(step)
        ch[f"limbus step {name}"] = (round(step, 3), step >= 0.04)
        ys = float(np.quantile(vscl, 0.7))
        rels.append((name, (ys - y_iris) / max(y_ref - y_iris, 0.02)))
        if not m.grey:
            ss = float(np.median(_ring(m.sat, iris, 1.06, 1.45, t)))
            si = float(np.median(_ring(m.sat, iris, lo, 0.85, t)))
            sat_sides[name] = (ss - si, ss, ss - si <= 0.05 or ss <= 0.2)
    for name, (excess, ss, white) in sat_sides.items():
        ch[f"sclera {name} sat - iris sat"] = (round(excess, 3),
                                               ss <= SCLERA_MAX_SAT and (white or _other_side_white(sat_sides, name)))
    # the sclera near the brightest neutral level on one side at least; the other side may be
    # shaded (a lid's shadow, the nose's side, light from one side), but not dark
    best = max((r for _, r in rels), default=0.0)
    lo_side, hi_side = SCLERA_SHADED_GREY if m.grey else SCLERA_SHADED
    for name, rel in rels:
        ch[f"sclera {name} vs brightest"] = (round(rel, 2), rel >= lo_side and best >= hi_side)
    # no larger concentric ring with a stronger iris->sclera step
    base = min(steps) if steps else 0.0
    worst = 0.0
    for s in np.arange(1.15, 2.01, 0.05):
        e2 = Ellipse(iris.x, iris.y, iris.a * s, iris.b * s, iris.angle)
        st = []
        for sel in (slice(nl, None), slice(0, nl)):
            vin = _ring(m.luma, e2, 0.9, 0.97, lat[sel], 4)
            vout = _ring(m.luma, e2, 1.03, 1.12, lat[sel], 4)
            st.append(float(np.median(vout) - np.median(vin)) if vin.size > 5 and vout.size > 5 else 0.0)
        worst = max(worst, min(st))
    ch["larger ring step / limbus step"] = (round(worst / max(base, 1e-3), 2), worst < max(base, 1e-3) * 0.8)
    # the pupil clearly darker than the iris next to it
    if pupil is not None:
        lp = _ring(m.logv, pupil, 0.0, 0.6, th_all)
        lr = _ring(m.logv, pupil, 1.25, min(1.7, 0.9 * R / pr), th_all)
        # the lower third of the ring: a catch-light beside a small dark patch does not make it a pupil
        dark = float(np.quantile(lr, 0.3) - np.quantile(lp, 0.6)) if lp.size and lr.size else 0.0
        ch["pupil darker than iris next to it (log)"] = (round(dark, 3), dark >= 0.2)
        off = math.hypot(pupil.x - iris.x, pupil.y - iris.y) / R
        ch["pupil offset / R"] = (round(off, 3), off <= 0.2)
        ch["pupil / iris"] = (round(pr / R, 3), PUPIL_RATIO[0] <= pr / R <= PUPIL_RATIO[1])
    # no sclera inside the iris (a circle that takes in sclera beside a dark iris)
    vin = _ring(m.luma, iris, max(lo, 0.5), 0.9, lat)
    if len(steps) and vin.size:
        y_scl = y_iris + max(0.05, min(steps))
        share = float(np.mean(vin > y_iris + 0.6 * (y_scl - y_iris)))
        ch["sclera-bright share inside"] = (round(share, 2), share <= 0.25)
    # the iris more uniform in hue than the ring outside it
    if c.rgb is not None:
        cr = _chroma(c.rgb)
        ci = _ring(cr, iris, lo, 0.85, th_all)
        co = _ring(cr, iris, 1.1, 1.5, th_all)
        if len(ci) > 10 and len(co) > 10:
            spread = lambda v: float(np.median(np.hypot(*(v - np.median(v, axis=0)).T)))
            # a floor: a sclera of one flat colour is not a reason to refuse the iris inside it
            si, so = spread(ci), max(spread(co), 0.01)
            ch["hue spread in / out"] = (round(si / so, 2), si < HUE_SPREAD * so)
    return ch


def _pupil_outline(m: _Maps, pc: Ellipse) -> Optional[Ellipse]:
    """The pupil's outline as an ellipse (crop pixels): on 72 rays from the refined pupil circle's
    centre, the strongest dark-to-bright step between 0.55 and 1.7 of its radius, an ellipse
    fitted with outliers dropped. None when the steps do not go round."""
    th = (np.arange(72) + 0.5) * 2 * math.pi / 72
    pr = pc.radius
    drho = max(0.3, pr / 120)
    rhos = np.arange(0.55 * pr, 1.7 * pr, drho)
    vals, ins = _polar(m.logv, pc.x, pc.y, th, rhos)
    g = max(1, int(round(0.04 * pr / drho)))
    sm = _smooth1d(vals, g, axis=1)
    d = np.zeros_like(sm)
    d[:, g:-g] = sm[:, 2 * g:] - sm[:, :-2 * g]
    d = np.where(ins, d, -np.inf)
    j = np.argmax(d, axis=1)
    ok = np.isfinite(d[np.arange(len(th)), j]) & (d[np.arange(len(th)), j] > 0)
    if ok.sum() < 36:
        return None
    rho = rhos[j[ok]]
    x, y = pc.x + rho * np.cos(th[ok]), pc.y + rho * np.sin(th[ok])
    e, keep = _robust_shape(x, y, np.ones_like(x), th[ok], True, 0.08)
    return e if keep.sum() >= 36 else None


def _major_axis(shape: Ellipse) -> Tuple[float, float]:
    """The angle of an ellipse's major axis and its ratio (minor / major)."""
    return (shape.angle if shape.a >= shape.b else shape.angle + math.pi / 2), shape.ratio


def _unsquash(img2d: np.ndarray, shape: Ellipse, half: float):
    """img2d resampled so that ellipses of `shape`'s ratio and angle about its centre become
    circles (the minor axis stretched to the major's length), on a canvas `half` px each side of
    the centre; and the maps from canvas pixels back to img2d's and from img2d's to the canvas."""
    ang, q = _major_axis(shape)
    ca, sa = math.cos(ang), math.sin(ang)
    side = int(math.ceil(2 * half))
    ox = oy = side / 2.0

    def back(u, v):
        # canvas -> ellipse frame (major along u'), minor squeezed back by q -> image
        du, dv = u - ox, v - oy
        pu, pv = du * ca + dv * sa, (-du * sa + dv * ca) * q
        return shape.x + pu * ca - pv * sa, shape.y + pu * sa + pv * ca

    def forward(x, y):
        # image -> ellipse frame, minor stretched by 1 / q -> canvas
        dx, dy = x - shape.x, y - shape.y
        pu, pv = dx * ca + dy * sa, (-dx * sa + dy * ca) / q
        return ox + pu * ca - pv * sa, oy + pu * sa + pv * ca

    vv, uu = np.mgrid[0:side, 0:side].astype(np.float32) + 0.5
    x, y = back(uu, vv)
    canvas = np.where(_inside(img2d.shape, x, y), _sample(img2d, x, y), np.nan).astype(np.float32)
    # outside the photo: the nearest value along the stretch is unknown; the median keeps the
    # derivative there near zero
    canvas = np.where(np.isnan(canvas), np.float32(np.nanmedian(canvas)), canvas)
    return canvas, back, forward


def _off_axis_iris(c: _Crop, irc: Ellipse, pe: Ellipse) -> Tuple[Ellipse, float]:
    """The limbus as an ellipse of pe's ratio and angle about pe's centre (an eye turned away from
    the camera foreshortens pupil and limbus alike), by the circle search on a copy unsquashed to
    that shape.
    Returns the ellipse (crop pixels) and the arcs' disagreement, as _refine's."""
    ang, q = _major_axis(pe)
    major = pe.a if pe.a >= pe.b else pe.b
    unit = Ellipse(0, 0, pe.a / major, pe.b / major, pe.angle)
    # the circle search saw the limbus along the horizontal: the major axis is that over unit's
    # radius there
    r0 = irc.radius / float(np.mean(unit.radius_at(np.array([0.0, math.pi]))))
    # the searches below reach 1.15 + 0.1 radii out, and their blur and derivative a little more
    canvas, back, forward = _unsquash(c.m.luma, pe, 1.5 * r0)
    centre = (canvas.shape[0] / 2.0, canvas.shape[0] / 2.0)      # the pupil's centre there
    ux, uy = forward(irc.x, irc.y)
    th_l = _lateral_thetas(REFINE_DOWN, 21, REFINE_UP)
    x, y, r, _, _, _ = _daugman(canvas, ux, uy, r0, 0.1 * r0, 0.85 * r0, 1.15 * r0, th_l, +1, 0.75,
                                prior_xy=centre, prior=REFINE_PRIOR)
    spread = 0.0
    for up, dn in ((20, 45), (45, 20), (15, 15)):
        ax, ay, ar, _, _, _ = _daugman(canvas, x, y, r, 0.08 * r, 0.9 * r, 1.1 * r,
                                       _lateral_thetas(dn, 15, up), +1, 0.75, prior_xy=centre,
                                       prior=REFINE_PRIOR)
        spread = max(spread, math.hypot(ax - x, ay - y) / r, abs(ar - r) / r)
    ex, ey = back(np.float64(x), np.float64(y))
    return Ellipse(float(ex), float(ey), r, r * q, ang), spread


def _edge_score(luma: np.ndarray, e: Ellipse, thetas: np.ndarray) -> float:
    """How well an outline sits on an outward dark-to-bright step: per ray from its centre, the
    step across it (luma 4% of its radius outside less 4% inside, each the mean of three samples),
    the mean of the better 70% of the rays on each of its left, right and lower arcs (lids and
    lashes spoil the rest), and the least of those three."""
    rho = e.radius_at(thetas)
    d = 0.04 * e.radius
    ct, st = np.cos(thetas), np.sin(thetas)
    step = 0.0
    for k in (0.6, 1.0, 1.4):
        out = _sample(luma, e.x + (rho + k * d) * ct, e.y + (rho + k * d) * st)
        inn = _sample(luma, e.x + (rho - k * d) * ct, e.y + (rho - k * d) * st)
        step = step + (out - inn) / 3
    ok = _inside(luma.shape, e.x + (rho + 1.4 * d) * ct, e.y + (rho + 1.4 * d) * st)
    arcs = [(ct < -0.5) & (st < 0.7), (ct > 0.5) & (st < 0.7), st > 0.7]
    scores = []
    for a in arcs:
        v = np.sort(step[a & ok])[::-1]
        if v.size < 4:
            return 0.0
        scores.append(float(v[:max(1, int(0.7 * v.size))].mean()))
    return min(scores)


def _final(img, grey, found: Found) -> Tuple[Optional[Found], Dict[str, Tuple[float, bool]]]:
    """Refine a found eye at full resolution and gate it. When the pupil's outline is an ellipse
    narrower than OFF_AXIS_RATIO, the eye is turned: the limbus is fitted as an ellipse of the
    same shape and the answer says off_axis."""
    iris = found.iris
    c = _crop_maps(img, grey, iris.x, iris.y, iris.radius)
    if c is None:
        return None, {}
    t = lambda e: e.scaled(1 / c.f, -c.x0 / c.f, -c.y0 / c.f)
    pup = found.pupil if found.pupil.a > 0 else None
    irc, pc, spread = _refine(c, t(iris), t(pup) if pup is not None else None)
    ir, off_axis = irc, False
    pe = _pupil_outline(c.m, pc) if pc is not None else None
    if pe is not None and pe.ratio < OFF_AXIS_RATIO:
        # the limbus's ratio between the pupil outline's and 1 (the cornea shows the pupil a
        # little narrower than the limbus); the pupil's outline can also be bent by a catch-light
        # on its rim, so the ellipse must sit on the limbus better than the circle, on the side
        # and lower arcs
        th = (np.arange(120) + 0.5) * 2 * math.pi / 120
        sc = _edge_score(c.m.luma, irc, th)
        best = None
        for share in (1.0, 0.75, 0.5):
            q = 1 - (1 - pe.ratio) * share
            shape = Ellipse(pe.x, pe.y, 1.0, q, pe.angle) if pe.a >= pe.b else Ellipse(pe.x, pe.y, q, 1.0, pe.angle)
            ie, e_spread = _off_axis_iris(c, irc, shape)
            se = _edge_score(c.m.luma, ie, th)
            if best is None or se > best[0]:
                best = (se, ie, e_spread)
        se, ie, e_spread = best
        checks_off = (round(se / max(sc, 1e-6), 3), se > OFF_AXIS_GAIN * sc)
        if checks_off[1]:
            ir, spread, pc, off_axis = ie, e_spread, pe, True
    checks = _gate(c, ir, pc)
    checks["limbus agreement across arcs (share of R)"] = (round(spread, 3), spread <= LIMBUS_SPREAD)
    if pe is not None:
        checks["pupil outline ratio"] = (round(pe.ratio, 3), True)
        if pe.ratio < OFF_AXIS_RATIO:
            # a measure, not a gate: below OFF_AXIS_GAIN the circle is kept
            checks["limbus ellipse / circle edge"] = (checks_off[0], True)
    f2 = Found(c.pupil_back(pc) if pc is not None else found.pupil, c.limbus_back(ir), found.confidence,
               {**found.checks, **{"final: " + k: v for k, v in checks.items()}}, off_axis)
    return f2, checks


def pupil_in(image_linear: np.ndarray, iris: Tuple[float, float, float]) -> Tuple[Optional[Ellipse], Dict[str, Tuple[float, bool]]]:
    """The pupil inside an iris circle given from elsewhere (x, y, r in the photo's pixels: the
    command line's --iris): the finder's pupil search inside that limbus, refined by Daugman's
    operator, and held to every pupil check of the search and of the final gate. Returns the
    pupil, or None when no ring passes them all (a dark iris in visible light shows no pupil
    edge), with the checks either way."""
    img, grey = _as_rgb(image_linear)
    x, y, r = iris
    c = _crop_maps(img, grey, x, y, r)
    if c is None:
        return None, {"pupil found": (0.0, False)}
    t = Ellipse(x, y, r, r, 0.0).scaled(1 / c.f, -c.x0 / c.f, -c.y0 / c.f)
    pup = _fit_pupil(c.m, t, True)
    if pup is None:
        return None, {"pupil found": (0.0, False)}
    checks: Dict[str, Tuple[float, bool]] = {}
    _pupil_checks(c.m, t, pup, checks, {})
    pc = _refine_pupil(c.m, pup.ell, t.radius)
    checks.update({"final: " + k: v for k, v in _gate(c, t, pc).items() if "pupil" in k})
    if not all(ok for _, ok in checks.values()):
        return None, checks
    return c.pupil_back(pc), checks
