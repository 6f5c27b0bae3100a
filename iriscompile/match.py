"""Reading an eye photograph: where the pupil and the iris are, which pixels are iris, and what
colours the iris has from the pupil to the limbus. Pure numpy on arrays; no recipe, no files
(except `read_photo`).

Coordinates are pixels, origin the top-left corner, x right, y down, pixel centres at +0.5 (as in
groundtruth.py). Colours are linear-light sRGB (Rec. 709 primaries, D65) unless a name says `srgb`.

The steps, each a function:

1. `read_photo`: any image OpenImageIO reads, decoded to linear light.
2. `white_balance`: channel gains that make a named grey or white patch neutral.
3. `find_pupil`, `find_iris`: circles by Daugman's integro-differential operator (the circle along
   which the mean brightness jumps most), on an image cleaned of catch-lights (a grey opening) and
   lashes (a grey closing). The pupil also has to be dark inside. The limbus is searched on the
   left and right sectors only, where eyelids rarely reach.
4. `unwrap`: the annulus as a rubber sheet (Daugman): rows from the pupil (rho 0) to the limbus
   (rho 1), columns the angle, counter-clockwise from the right.
5. `iris_mask`: drops catch-lights (far brighter than the iris), eyelids (runs of pixels unlike the
   iris, reaching in from the limbus at the top and bottom) and lashes (pixels unlike the iris).
6. `measure`: the base colour, the zone colours, the radial profile and the dominant colours
   (k-means in CIELAB), with their coverage and texture.
"""
from __future__ import annotations

import math
import warnings
from dataclasses import dataclass
from typing import Dict, Optional, Tuple

import numpy as np

from .diagnostics import UserError
from .images import linear_to_srgb, srgb_to_linear
from .mixing import delta_e, linear_to_lab

# Zones of the iris along rho (0 at the pupillary margin, 1 at the limbus), after paper 2.2: the
# collarette divides the pupillary zone from the ciliary zone; the limbal ring is the painted dark
# border. The thirds are the coarse check the tests use.
ZONES = (("pupillary zone", 0.0, 0.22), ("collarette", 0.22, 0.40), ("ciliary zone", 0.40, 0.84),
         ("limbal ring", 0.84, 1.0))
THIRDS = (("inner third", 0.0, 1 / 3), ("middle third", 1 / 3, 2 / 3), ("outer third", 2 / 3, 1.0))

HIGHLIGHT_L = 90.0         # CIELAB lightness above which a bright spot can be a catch-light
MIN_USABLE = 0.30          # refuse a photo where less of the iris than this can be measured
WORK_SIZE = 320            # circles are searched on a copy at most this many pixels across
RHO_BINS = 40              # rows of the unwrapped annulus
ANGLE_BINS = 360           # columns: one a degree
RHO_RANGE = (0.03, 0.985)  # the unwrapped rows skip the very margins, where the circles blur


@dataclass(frozen=True)
class Circle:
    x: float
    y: float
    r: float

    def text(self) -> str:
        return f"{self.x:.1f},{self.y:.1f},{self.r:.1f}"

    def scaled(self, f: float) -> "Circle":
        return Circle(self.x * f, self.y * f, self.r * f)


def parse_circle(text: str) -> Circle:
    """'X,Y,R' in pixels (the command line's --pupil and --iris)."""
    try:
        x, y, r = (float(v) for v in text.split(","))
    except ValueError:
        raise ValueError(f"'{text}' is not X,Y,R (three numbers in pixels)") from None
    if not all(math.isfinite(v) for v in (x, y, r)) or r <= 0:
        raise ValueError(f"'{text}': the radius must be a positive number")
    return Circle(x, y, r)


# ---------------------------------------------------------------------------------------------
# 1-2. The photograph in linear light, white-balanced


def read_photo(path: str) -> np.ndarray:
    """HxWx3 float32 linear light from any image OpenImageIO reads (8/16-bit, float). The file's
    colour space is honoured when it says linear (EXR, a tagged TIFF); anything else is sRGB."""
    import OpenImageIO as oiio

    inp = oiio.ImageInput.open(str(path))
    if inp is None:
        raise UserError(f"cannot read {path} as an image", _short(oiio.geterror()))
    try:
        spec = inp.spec()
        if not 16 <= spec.width <= 8192 or not 16 <= spec.height <= 8192:
            raise UserError(f"{path} is {spec.width}x{spec.height} px; a photo must be 16 to 8192 px a side")
        px = inp.read_image(0, 0, 0, spec.nchannels, oiio.FLOAT)
        space = str(spec.getattribute("oiio:ColorSpace") or "").lower()
        err = inp.geterror() if px is None else ""
    finally:
        inp.close()
    if px is None:
        raise UserError(f"cannot read the pixels of {path}", _short(err))
    px = np.asarray(px, np.float32).reshape(spec.height, spec.width, spec.nchannels)
    alpha = spec.alpha_channel
    colour_channels = [c for c in range(spec.nchannels) if c != alpha]
    if len(colour_channels) >= 3:
        rgb = px[..., colour_channels[:3]]
    else:
        rgb = np.repeat(px[..., colour_channels[:1]], 3, axis=2)
    rgb = np.nan_to_num(rgb, nan=0.0, posinf=1.0, neginf=0.0)
    if "linear" in space or space in ("scene_linear", "lin_rec709", "lin_srgb"):
        return np.clip(rgb, 0.0, None).astype(np.float32)
    return srgb_to_linear(rgb).astype(np.float32)


def _short(message: str) -> str:
    return (message or "").strip().splitlines()[0][:200] if message else ""


def patch_colour(image: np.ndarray, x: float, y: float, radius: int = 3) -> np.ndarray:
    """The median linear colour of a small square around pixel (x, y)."""
    h, w = image.shape[:2]
    i, j = int(math.floor(x)), int(math.floor(y))
    if not (0 <= i < w and 0 <= j < h):
        raise UserError(f"the pixel {x:g},{y:g} is outside the {w}x{h} image")
    patch = image[max(0, j - radius):j + radius + 1, max(0, i - radius):i + radius + 1].reshape(-1, 3)
    return np.median(patch, axis=0)


def white_gains(reference: np.ndarray) -> np.ndarray:
    """Per-channel gains that make a grey or white reference neutral and keep its luminance:
    a grey card of unknown reflectance fixes the colour cast, not the exposure."""
    ref = np.asarray(reference, np.float64)
    if ref.min() <= 1e-4:
        raise UserError("the white reference is black in at least one channel", "name a pixel of a grey or white card")
    if ref.max() >= 0.995:
        raise UserError("the white reference is clipped", "name a grey card, or a white one that is not overexposed")
    luminance = float(np.dot([0.2126, 0.7152, 0.0722], ref))
    return (luminance / ref).astype(np.float32)


# ---------------------------------------------------------------------------------------------
# Small image operations (numpy only)


def _block_mean(a: np.ndarray, f: int) -> np.ndarray:
    if f == 1:
        return a
    h, w = a.shape[0] // f * f, a.shape[1] // f * f
    return a[:h, :w].reshape(h // f, f, w // f, f, *a.shape[2:]).mean(axis=(1, 3))


def _rank_filter(a: np.ndarray, k: int, fn) -> np.ndarray:
    """A k x k min or max filter, separably (a square's min is the min of row mins)."""
    from numpy.lib.stride_tricks import sliding_window_view

    p = k // 2
    out = np.pad(a, ((p, p), (0, 0)), mode="edge")
    out = fn(sliding_window_view(out, k, axis=0), axis=-1)
    out = np.pad(out, ((0, 0), (p, p)), mode="edge")
    return fn(sliding_window_view(out, k, axis=1), axis=-1)


def _box_blur(a: np.ndarray, k: int) -> np.ndarray:
    p = k // 2
    padded = np.pad(a, p, mode="edge")
    c = np.cumsum(np.cumsum(padded, axis=0), axis=1)
    c = np.pad(c, ((1, 0), (1, 0)))
    return (c[k:, k:] - c[:-k, k:] - c[k:, :-k] + c[:-k, :-k]) / (k * k)


def clean_grey(grey: np.ndarray, k: int) -> np.ndarray:
    """Catch-lights (small bright spots) removed by a grey opening, lashes (thin dark lines) by a
    closing, both with a k x k square; round shapes larger than k keep their edges."""
    opened = _rank_filter(_rank_filter(grey, k, np.min), k, np.max)
    return _rank_filter(_rank_filter(opened, k, np.max), k, np.min)


def sample(image: np.ndarray, x: np.ndarray, y: np.ndarray) -> Tuple[np.ndarray, np.ndarray]:
    """Bilinear samples at pixel coordinates (centres at +0.5), and whether each lies inside."""
    h, w = image.shape[:2]
    fx, fy = np.asarray(x) - 0.5, np.asarray(y) - 0.5
    inside = (fx >= -0.5) & (fx <= w - 0.5) & (fy >= -0.5) & (fy <= h - 0.5)
    fx = np.clip(fx, 0, w - 1.0001)
    fy = np.clip(fy, 0, h - 1.0001)
    x0, y0 = np.floor(fx).astype(np.intp), np.floor(fy).astype(np.intp)
    tx, ty = fx - x0, fy - y0
    if image.ndim == 3:
        tx, ty = tx[..., None], ty[..., None]
    top = image[y0, x0] * (1 - tx) + image[y0, x0 + 1] * tx
    bottom = image[y0 + 1, x0] * (1 - tx) + image[y0 + 1, x0 + 1] * tx
    return top * (1 - ty) + bottom * ty, inside


# ---------------------------------------------------------------------------------------------
# 3. Circles


@dataclass(frozen=True)
class Detection:
    pupil: Circle
    iris: Circle
    pupil_contrast: float       # the jump in sRGB grey across the pupil's edge
    iris_contrast: float        # ... and across the limbus
    given: Tuple[str, ...] = ()  # which circles the user gave


def grey_of(image_linear: np.ndarray) -> np.ndarray:
    """sRGB-encoded luminance: edges in a dark iris are as visible as in a light one."""
    y = image_linear[..., 0] * 0.2126 + image_linear[..., 1] * 0.7152 + image_linear[..., 2] * 0.0722
    return linear_to_srgb(y).astype(np.float64)


def value_of(image_linear: np.ndarray) -> np.ndarray:
    """sRGB-encoded max(R, G, B): the pupil is dark in every channel, a dark but coloured ring
    round it (a red-brown sphincter) is not, so its edge shows here better than in luminance."""
    return linear_to_srgb(image_linear.max(axis=2)).astype(np.float64)


def _profiles(grey, cx, cy, radii, angles, robust=False):
    """Grey on circles: (centres, radii), the mean over the angles (when `robust`, a mean without the
    darkest and brightest shares of the angles, by default 10% and 35%, which catch-lights, an
    eyelid over the top of the pupil or a lash do not move; a (dark, bright) pair sets them), and
    the share of each circle inside the image."""
    ca, sa = np.cos(angles), np.sin(angles)
    x = cx[:, None, None] + radii[None, :, None] * ca[None, None, :]
    y = cy[:, None, None] - radii[None, :, None] * sa[None, None, :]
    v, inside = sample(grey, x, y)
    inside_n = inside.sum(axis=2)
    if robust:
        n = len(angles)
        ordered = np.sort(np.where(inside, v, np.nan), axis=2)   # NaN (outside) sorts last
        dark, bright = robust if isinstance(robust, tuple) else (0.10, 0.35)
        lo = int(n * dark)
        with warnings.catch_warnings():      # a circle wholly outside the image is NaN, then 0
            warnings.simplefilter("ignore", RuntimeWarning)
            mean = np.nanmean(ordered[..., lo:max(lo + 1, int(n * (1 - bright)))], axis=2)
        mean = np.nan_to_num(mean, nan=0.0)
    else:
        mean = np.where(inside, v, 0).sum(axis=2) / np.maximum(inside_n, 1)
    return mean, inside_n / len(angles)


def _edge(mean: np.ndarray, step: float, gap_px: float) -> np.ndarray:
    """Outward jump of a radial profile: M(r + gap) - M(r - gap), smoothed over the gap."""
    g = max(1, int(round(gap_px / step)))
    kernel = np.ones(g) / g
    smooth = np.apply_along_axis(lambda m: np.convolve(m, kernel, mode="same"), 1, mean)
    d = np.full_like(mean, -np.inf)
    d[:, g:-g] = smooth[:, 2 * g:] - smooth[:, :-2 * g]
    return d


def _peak(values: np.ndarray, i: int) -> float:
    """Sub-step position of a maximum by a parabola through it and its neighbours."""
    if 0 < i < len(values) - 1 and np.isfinite(values[i - 1:i + 2]).all():
        a, b, c = values[i - 1:i + 2]
        den = a - 2 * b + c
        if den < 0:
            return i + 0.5 * (a - c) / den
    return float(i)


def _search(grey, centres, radii, angles, gap, darkness_weight, robust=False, innermost=False,
            outside_weight=0.0):
    """The best circle over centres x radii by the outward jump of the mean grey (minus
    darkness_weight times the mean inside: a pupil is dark). With `innermost`, each centre's radius
    is its innermost strong edge (at least half its strongest), so a dark ring round the pupil (a
    sphincter, a collarette) is not taken for its edge. Returns x, y, r, jump, score."""
    cx, cy = centres
    mean, share = _profiles(grey, cx, cy, radii, angles, robust)
    step = radii[1] - radii[0]
    jump = _edge(mean, step, gap)
    d = jump.copy()
    if outside_weight:            # the limbus opens onto the sclera, the brightest thing round an eye
        g = max(1, int(round(gap / step)))
        outside = np.full_like(mean, 0.0)
        outside[:, :-g] = mean[:, g:]
        d = d + outside_weight * outside
    if darkness_weight:
        inner = np.cumsum(mean, axis=1) / np.arange(1, len(radii) + 1)   # ~ the disc's mean inside r
        d = d - darkness_weight * inner
    d[share < 0.9] = -np.inf
    if innermost:
        best_r = np.max(d, axis=1, keepdims=True)
        padded = np.pad(d, ((0, 0), (1, 1)), constant_values=-np.inf)
        peak = (d >= padded[:, :-2]) & (d >= padded[:, 2:]) & (d >= 0.5 * best_r) & np.isfinite(d)
        first = np.where(peak.any(axis=1), np.argmax(peak, axis=1), np.argmax(d, axis=1))
        rows = np.arange(len(d))
        ci = int(np.argmax(d[rows, first]))
        ri = int(first[ci])
    else:
        ci, ri = divmod(int(np.argmax(d)), len(radii))
    r = radii[0] + _peak(d[ci], ri) * step
    return cx[ci], cy[ci], r, float(jump[ci, ri]), float(d[ci, ri])


def _grid(x, y, half, step):
    offs = np.arange(-half, half + step / 2, step)
    gx, gy = np.meshgrid(x + offs, y + offs)
    return gx.ravel(), gy.ravel()


def find_pupil(grey: np.ndarray) -> Tuple[Circle, float]:
    """The dark disc with the strongest round edge, near the darkest blob; (circle, edge jump).
    The pupil's radius is searched from 4% to 30% of the photo's shorter side: a photo of an eye,
    not of a face."""
    h, w = grey.shape
    m = min(h, w)
    clean = clean_grey(grey, max(3, int(m * 0.05) | 1))
    blur = _box_blur(clean, max(3, int(m * 0.06) | 1))
    margin = int(m * 0.1)
    inner = blur[margin:h - margin, margin:w - margin]
    sy, sx = np.unravel_index(int(np.argmin(inner)), inner.shape)
    sx, sy = sx + margin + 0.5, sy + margin + 0.5
    coarse = max(1.0, m * 0.01)
    radii = np.arange(m * 0.04, m * 0.3, coarse * 0.5)
    angles = np.linspace(0, 2 * np.pi, 48, endpoint=False)
    # 1. the strongest dark-inside circle gives the centre (a ring round the pupil shares it)
    x, y, r, _, _ = _search(clean, _grid(sx, sy, m * 0.12, coarse * 2), radii, angles, coarse, 1.0, True)
    # 2. at that centre, the innermost strong edge is the pupil's
    _, _, r, _, _ = _search(clean, (np.array([x]), np.array([y])), radii, angles, coarse, 1.0, True, True)
    # 3. centre and radius refined round it, the radius in a narrow window
    radii = np.arange(max(2.0, r - 1.5 * coarse), r + 1.5 * coarse, 0.25)
    angles = np.linspace(0, 2 * np.pi, 96, endpoint=False)
    x, y, r, jump, _ = _search(clean, _grid(x, y, 2 * coarse, 0.5), radii, angles, 1.0, 1.0, True)
    return Circle(float(x), float(y), float(r)), jump


def find_iris(grey: np.ndarray, pupil: Circle) -> Tuple[Circle, float]:
    """The limbus: the strongest outward brightening round the pupil, on the left and right
    sectors (25 degrees either side of the horizontal), with the pupil's height; (circle, jump)."""
    h, w = grey.shape
    m = min(h, w)
    k = max(3, int(m * 0.02) | 1)
    clean = clean_grey(grey, k)
    side = np.radians(np.arange(-25, 26, 2.5))
    angles = np.concatenate([side, np.pi + side])
    step = max(0.5, m * 0.0025)
    radii = np.arange(pupil.r * 1.3, max(pupil.r * 1.4, min(pupil.r * 5.0, m * 0.75)), step)
    cx = pupil.x + np.arange(-0.3, 0.31, 0.05) * pupil.r
    # lashes lie dark across the sclera at the sides: the darkest quarter of the angles is left out
    trim = (0.25, 0.10)
    x, _, r, _, _ = _search(clean, (cx, np.full_like(cx, pupil.y)), radii, angles, max(1.0, m * 0.006), 0, trim,
                            outside_weight=0.5)
    radii = np.arange(r - 3 * step, r + 3 * step, 0.25)
    cx = x + np.arange(-3 * step, 3 * step + 0.01, 0.5)
    x, _, r, jump, _ = _search(clean, (cx, np.full_like(cx, pupil.y)), radii, angles, max(1.0, m * 0.006), 0, trim)
    return Circle(float(x), pupil.y, float(r)), jump


def check_circles(pupil: Circle, iris: Circle, width: int, height: int) -> None:
    """Refuse circles that cannot be an eye in this image."""
    for name, c in (("pupil", pupil), ("iris", iris)):
        if not (0 <= c.x <= width and 0 <= c.y <= height):
            raise UserError(f"the {name} circle's centre {c.x:g},{c.y:g} is outside the {width}x{height} image")
    if (iris.x - iris.r < -0.1 * iris.r or iris.x + iris.r > width + 0.1 * iris.r
            or iris.y - iris.r < -0.5 * iris.r or iris.y + iris.r > height + 0.5 * iris.r):
        raise UserError(f"the iris circle {iris.text()} reaches far outside the {width}x{height} image",
                        "the whole width of the iris must be in the photo")
    if math.hypot(pupil.x - iris.x, pupil.y - iris.y) + pupil.r >= iris.r:
        raise UserError(f"the pupil {pupil.text()} is not inside the iris {iris.text()}")
    if not 0.1 <= pupil.r / iris.r <= 0.8:
        raise UserError(f"a pupil of {pupil.r:.1f} px in an iris of {iris.r:.1f} px is not an eye "
                        f"(their ratio {pupil.r / iris.r:.2f} is outside 0.1 to 0.8)")
    if iris.r < 12:
        raise UserError(f"the iris is only {iris.r:.1f} px across its radius", "a photo needs at least 12 px")


MIN_PUPIL_JUMP = 0.03      # sRGB grey: the pupil's edge must be at least this clear
MIN_IRIS_JUMP = 0.03


def detect(image_linear: np.ndarray, pupil: Optional[Circle] = None, iris: Optional[Circle] = None) -> Detection:
    """Find the circles that were not given, on a copy at most WORK_SIZE px across."""
    h, w = image_linear.shape[:2]
    f = max(1, int(math.ceil(max(h, w) / WORK_SIZE)))
    grey = _block_mean(grey_of(image_linear), f)
    value = _block_mean(value_of(image_linear), f)
    given = tuple(n for n, c in (("pupil", pupil), ("iris", iris)) if c is not None)
    pj = ij = float("nan")
    if pupil is None:
        p, pj = find_pupil(value)
        pupil = p.scaled(f)
        if pj < MIN_PUPIL_JUMP:
            raise UserError("found no eye: no dark round pupil with a clear edge",
                            "pass --pupil X,Y,R and --iris X,Y,R in pixels if the photo does show an eye")
    if iris is None:
        i, ij = find_iris(grey, pupil.scaled(1 / f))
        iris = i.scaled(f)
        if ij < MIN_IRIS_JUMP:
            raise UserError("found no limbus: nothing round brightens into a sclera around the pupil",
                            "pass --iris X,Y,R in pixels")
    try:
        check_circles(pupil, iris, w, h)
    except UserError as e:
        if len(given) == 2:
            raise
        # what the search found is no eye: say so, with what was wrong with it
        raise UserError(f"found no eye: the best circles found ({pupil.text()} and {iris.text()}) are not one: "
                        f"{e.message}", "pass --pupil X,Y,R and --iris X,Y,R in pixels if the photo does show an eye") from None
    return Detection(pupil, iris, pj, ij, given)


# ---------------------------------------------------------------------------------------------
# 4. The unwrapped annulus


def rho_centres(bins: int = RHO_BINS) -> np.ndarray:
    lo, hi = RHO_RANGE
    return lo + (np.arange(bins) + 0.5) * (hi - lo) / bins


def unwrap_coordinates(pupil: Circle, iris: Circle, bins: int = RHO_BINS,
                       angles: int = ANGLE_BINS) -> Tuple[np.ndarray, np.ndarray]:
    """Pixel coordinates (x, y) of the rubber sheet's samples, bins x angles."""
    rho = rho_centres(bins)[:, None]
    theta = (np.arange(angles) + 0.5) * 2 * np.pi / angles
    ct, st = np.cos(theta)[None, :], np.sin(theta)[None, :]
    x = (1 - rho) * (pupil.x + pupil.r * ct) + rho * (iris.x + iris.r * ct)
    y = (1 - rho) * (pupil.y - pupil.r * st) + rho * (iris.y - iris.r * st)
    return x, y


def unwrap(image: np.ndarray, pupil: Circle, iris: Circle, bins: int = RHO_BINS,
           angles: int = ANGLE_BINS) -> Tuple[np.ndarray, np.ndarray]:
    """Rubber sheet: (bins x angles x C) samples from the pupil's edge (row 0) to the limbus, and
    whether each lies inside the image. Angle 0 is to the right, counter-clockwise (up first)."""
    x, y = unwrap_coordinates(pupil, iris, bins, angles)
    return sample(image, x, y)


def disc_circles(size: int, pupil_ratio: float) -> Tuple[Circle, Circle]:
    """The circles of a flattened disc: the iris spans the image."""
    c = size / 2
    return Circle(c, c, c * pupil_ratio), Circle(c, c, c)


# ---------------------------------------------------------------------------------------------
# 5. What is iris


def kmeans(points: np.ndarray, k: int, iterations: int = 25) -> Tuple[np.ndarray, np.ndarray]:
    """Deterministic k-means: seeds spread along lightness (sorted quantiles), then Lloyd's steps.
    Returns (centres, label of each point)."""
    k = max(1, min(k, len(points)))
    order = np.argsort(points[:, 0], kind="stable")
    centres = points[order[((np.arange(k) + 0.5) * len(points) / k).astype(int)]].copy()
    labels = np.zeros(len(points), np.intp)
    for _ in range(iterations):
        d = ((points[:, None, :] - centres[None, :, :]) ** 2).sum(axis=2)
        new = np.argmin(d, axis=1)
        for j in range(k):
            members = points[new == j]
            if len(members):
                centres[j] = members.mean(axis=0)
        if np.array_equal(new, labels):
            break
        labels = new
    return centres, labels


@dataclass(frozen=True)
class MaskReport:
    usable: np.ndarray          # bins x angles, True where the iris can be measured
    highlight: float            # shares of the annulus removed
    eyelid: float
    outlier: float
    outside: float

    @property
    def share(self) -> float:
        return float(self.usable.mean())


def _safe_sectors(angles: int) -> np.ndarray:
    """Columns within 30 degrees of the horizontal: the iris there is rarely covered."""
    theta = np.degrees((np.arange(angles) + 0.5) * 2 * np.pi / angles)
    off = np.minimum(np.abs(((theta + 180) % 360) - 180), np.abs(theta - 180))
    return off <= 30


def iris_mask(lab: np.ndarray, inside: np.ndarray, lidded: Optional[np.ndarray] = None,
              eyelids: bool = True) -> MaskReport:
    """Which unwrapped samples are iris (see the module docstring, step 5)."""
    bins, angles = inside.shape
    L = lab[..., 0]
    ok = inside.copy()
    ref = ok & _safe_sectors(angles)[None, :]
    if ref.sum() < 50:
        ref = ok
    if ref.sum() < 20:
        return MaskReport(np.zeros_like(ok), 0.0, 0.0, 0.0, 1.0)
    med = float(np.median(L[ref]))
    q25, q75 = np.percentile(L[ref], [25, 75])
    lidded = np.zeros_like(ok) if lidded is None else lidded & ok
    # a catch-light is near white: far lighter than the iris, and light in itself (a pale sphincter
    # ring on a dark brown iris is lighter than the iris too, but not L* 80)
    core = ok & ~lidded & (L > max(HIGHLIGHT_L, med + 20.0))
    # a catch-light's soft halo: brighter than the iris, and touching the core (hysteresis)
    halo = ok & ~lidded & (L > med + max(8.0, 1.5 * (q75 - q25)))
    highlight = core
    for _ in range(6):
        highlight = _grow(highlight, 1) & halo | core
    highlight = _grow(highlight, 2) & ~lidded
    ref &= ~highlight
    centres, _ = kmeans(lab[ref].reshape(-1, 3), 6)
    near = np.sqrt(((lab[..., None, :] - centres) ** 2).sum(axis=-1)).min(axis=-1)
    limit = max(14.0, 1.5 * float(np.percentile(near[ref], 98)))
    unlike = ok & ~highlight & (near > limit)
    eyelid = (_lids(unlike, ok) | lidded) if eyelids else lidded
    usable = ok & ~highlight & ~eyelid & ~_grow(unlike, 1)
    total = inside.size
    return MaskReport(usable, float((highlight & ok).sum() / total), float((eyelid & ~highlight).sum() / total),
                      float((unlike & ~eyelid).sum() / total), float((~inside).sum() / total))


# Eyelids as curves: y = y0 -/+ c (x - cx)^2 / R over the iris (an upper lid rises to the sides,
# a lower lid falls). Colours are taken as residuals from the iris at the sides (where lids rarely
# reach) at the same distance from the pupil. The lid is the candidate whose far side (towards the
# limbus) departs most from that, and from the band of iris just inside it; it is taken only if
# both differences exceed LID_DE (CIELAB, on region means), and only where it is smoother than
# the iris (skin has no crypts or fibres).
LID_DE = 8.0
LID_SMOOTH = 0.7           # a lid's lightness varies less than this share of the iris's
LID_CURVES = (0.0, 0.3, 0.6, 0.9)


@dataclass(frozen=True)
class Lid:
    upper: bool
    y0: float
    c: float
    score: float

    def covers(self, x: np.ndarray, y: np.ndarray, iris: Circle, margin: float) -> np.ndarray:
        if self.upper:
            return y < self.y0 - self.c * (x - iris.x) ** 2 / iris.r + margin
        return y > self.y0 + self.c * (x - iris.x) ** 2 / iris.r - margin


def find_lids(lab: np.ndarray, pupil: Circle, iris: Circle) -> Tuple[Lid, ...]:
    """The upper and lower eyelids crossing the iris, if any (lab: the image in CIELAB)."""
    h, w = lab.shape[:2]
    x0, x1 = max(0, int(iris.x - iris.r)), min(w, int(iris.x + iris.r) + 1)
    y0, y1 = max(0, int(iris.y - iris.r)), min(h, int(iris.y + iris.r) + 1)
    if x1 - x0 < 8 or y1 - y0 < 8:
        return ()
    yy, xx = np.mgrid[y0:y1, x0:x1] + 0.5
    box = lab[y0:y1, x0:x1]
    d = np.hypot(xx - iris.x, yy - iris.y)
    ring = (d < iris.r * 0.97) & (np.hypot(xx - pupil.x, yy - pupil.y) > pupil.r * 1.1)
    angle = np.degrees(np.arctan2(-(yy - iris.y), xx - iris.x))
    side = ring & ((np.abs(angle) < 20) | (np.abs(angle) > 160))
    if side.sum() < 20:
        return ()
    # what the iris looks like at each distance from the pupil, from the sides: an iris is much the
    # same all round, so a lid is what departs from it (the residual), not a ring of another colour
    rho = np.clip((np.hypot(xx - pupil.x, yy - pupil.y) - pupil.r) / max(1.0, iris.r - pupil.r), 0, 0.999)
    bins = (rho * 10).astype(int)
    profile = np.zeros((10, 3))
    for b in range(10):
        sel = side & (bins == b)
        profile[b] = box[sel].mean(axis=0) if sel.any() else box[side].mean(axis=0)
    texture = float(box[side][:, 0].std())
    raw_l = box[..., 0]
    box = box - profile[bins]
    band = 0.2 * iris.r
    found = []
    for upper in (True, False):
        best = None
        starts = np.arange(iris.y - 0.95 * iris.r, iris.y - 0.1 * iris.r, 1.0) if upper else \
            np.arange(iris.y + 0.1 * iris.r, iris.y + 0.95 * iris.r, 1.0)
        for c in LID_CURVES:
            bend = c * (xx - iris.x) ** 2 / iris.r
            for s0 in starts:
                edge = s0 - bend if upper else s0 + bend
                far = ring & ((yy < edge) if upper else (yy > edge))
                near = ring & ((yy >= edge) & (yy < edge + band) if upper else (yy <= edge) & (yy > edge - band))
                if far.sum() < 0.02 * ring.sum() or near.sum() < 0.02 * ring.sum():
                    continue
                if raw_l[far].std() > LID_SMOOTH * texture:
                    continue                 # as textured as the iris: not skin
                a = box[far].mean(axis=0)
                score = min(float(np.linalg.norm(a - box[near].mean(axis=0))), float(np.linalg.norm(a)))
                if best is None or score > best.score:
                    best = Lid(upper, float(s0), c, score)
        if best is not None and best.score >= LID_DE:
            found.append(best)
    return tuple(found)


def _grow(m: np.ndarray, n: int) -> np.ndarray:
    """Dilate a bins x angles mask n samples (angles wrap round)."""
    out = m.copy()
    for _ in range(n):
        g = out.copy()
        g[1:] |= out[:-1]
        g[:-1] |= out[1:]
        g |= np.roll(out, 1, axis=1) | np.roll(out, -1, axis=1)
        out = g
    return out


def _lids(unlike: np.ndarray, inside: np.ndarray) -> np.ndarray:
    """Eyelids: in the upper and lower halves, the run of unlike samples reaching in from the
    limbus (gaps of two rows bridged), smoothed across angles and with a margin. An eyelid covers
    everything between its edge and the limbus, so the whole run goes."""
    bins, angles = unlike.shape
    blocked = unlike | ~inside
    depth = np.zeros(angles)
    for a in range(angles):
        col = blocked[::-1, a]          # from the limbus inwards
        run, gap = 0, 0
        for i, v in enumerate(col):
            if v:
                run, gap = i + 1, 0
            else:
                gap += 1
                if gap > 2:
                    break
        depth[a] = run if run >= 2 else 0
    # a running median over 7 degrees: one stray column neither starts nor stops a lid
    padded = np.concatenate([depth[-3:], depth, depth[:3]])
    smooth = np.median(np.lib.stride_tricks.sliding_window_view(padded, 7), axis=1)
    smooth = np.where(smooth > 0, np.maximum(smooth, depth) + 2, 0)
    rows = np.arange(bins)[::-1][:, None]        # distance of each row from the limbus, in rows
    return rows < smooth[None, :]


# ---------------------------------------------------------------------------------------------
# 6. Measurements


@dataclass(frozen=True)
class Dominant:
    lab: Tuple[float, float, float]
    linear: Tuple[float, float, float]
    coverage: float           # share of the usable iris
    rho: float                # mean position, pupil 0 .. limbus 1
    grain: str                # "fine" (dots, fibres) or "broad" (patches, smears)


@dataclass(frozen=True)
class Measurement:
    base: Tuple[float, float, float]                # linear: the mean of the whole usable iris
    zones: Dict[str, Tuple[float, float, float]]    # linear, per ZONES
    thirds: Dict[str, Tuple[float, float, float]]
    profile: Tuple[Tuple[float, float, float], ...]  # linear, per PROFILE_BINS along rho
    dominant: Tuple[Dominant, ...]
    contrast: float           # std of L* after the radial profile is taken out
    fibre_ratio: float        # correlation length along rho over that along the angle
    grain_deg: float          # correlation length along the angle, in degrees
    usable: float


PROFILE_BINS = 8


def zone_means(linear: np.ndarray, usable: np.ndarray, zones) -> Dict[str, Tuple[float, float, float]]:
    rho = rho_centres(usable.shape[0])
    out = {}
    for name, lo, hi in zones:
        rows = (rho >= lo) & (rho < hi)
        sel = usable & rows[:, None]
        if sel.sum() == 0:
            sel = rows[:, None] & np.ones_like(usable)
        out[name] = tuple(float(v) for v in linear[sel].mean(axis=0))
    return out


def profile_zones(n: int = PROFILE_BINS):
    return tuple((f"{i}", i / n, (i + 1) / n) for i in range(n))


def dominant_colours(lab: np.ndarray, linear: np.ndarray, usable: np.ndarray, k: int = 4,
                     merge_de: float = 6.0, min_share: float = 0.04) -> Tuple[Dominant, ...]:
    """k-means in CIELAB over the usable samples; clusters closer than merge_de (CIEDE2000) are
    merged, those under min_share of the iris dropped. Largest first."""
    pts = lab[usable]
    if len(pts) < k:
        return ()
    centres, labels = kmeans(pts, k)
    groups = [[j] for j in range(len(centres))]
    merged = True
    while merged and len(groups) > 1:
        merged = False
        means = [pts[np.isin(labels, g)].mean(axis=0) for g in groups]
        for a in range(len(groups)):
            for b in range(a + 1, len(groups)):
                if float(delta_e(means[a], means[b])) < merge_de:
                    groups[a] += groups.pop(b)
                    merged = True
                    break
            if merged:
                break
    label_map = np.full(usable.shape, -1)
    rho = rho_centres(usable.shape[0])[:, None] * np.ones_like(usable, dtype=float)
    out = []
    for gi, g in enumerate(groups):
        sel_pts = np.isin(labels, g)
        share = float(sel_pts.mean())
        if share < min_share:
            continue
        where = np.zeros(usable.shape, bool)
        where[usable] = sel_pts
        label_map[where] = gi
        lin = linear[where].mean(axis=0)
        out.append(Dominant(tuple(float(v) for v in linear_to_lab(lin)), tuple(float(v) for v in lin), share,
                            float(rho[where].mean()), _grain(where, usable)))
    return tuple(sorted(out, key=lambda d: -d.coverage))


def _grain(where: np.ndarray, usable: np.ndarray) -> str:
    """'fine' when most of a colour's samples touch another colour (dots, fibres), else 'broad'."""
    same = where.copy()
    same[1:] &= where[:-1]
    same[:-1] &= where[1:]
    same &= np.roll(where, 1, axis=1) & np.roll(where, -1, axis=1)
    interior = same.sum() / max(1, where.sum())
    return "fine" if interior < 0.5 else "broad"


def _correlation_length(residual: np.ndarray, usable: np.ndarray, axis: int, most: int) -> float:
    """Lag (in samples) at which the autocorrelation of the residual L* falls below 0.5."""
    r = np.where(usable, residual, 0.0)
    var = float((r * r).sum() / max(1, usable.sum()))
    if var <= 1e-9:
        return float(most)
    for lag in range(1, most):
        if axis == 1:
            a, b = r, np.roll(r, -lag, axis=1)
            ua, ub = usable, np.roll(usable, -lag, axis=1)
        else:
            a, b, ua, ub = r[:-lag], r[lag:], usable[:-lag], usable[lag:]
        both = ua & ub
        if both.sum() < 20:
            return float(lag)
        c = float((a * b)[both].mean()) / var
        if c < 0.5:
            return float(lag)
    return float(most)


def measure(linear: np.ndarray, lab: np.ndarray, usable: np.ndarray) -> Measurement:
    """Every figure the recipe is fitted to, from an unwrapped annulus (linear and CIELAB)."""
    if usable.sum() == 0:
        raise UserError("no part of the iris can be measured")
    base = tuple(float(v) for v in linear[usable].mean(axis=0))
    prof = zone_means(linear, usable, profile_zones())
    L = lab[..., 0]
    counts = np.maximum(usable.sum(axis=1), 1)
    row_mean = np.where(usable, L, 0).sum(axis=1) / counts
    residual = np.where(usable, L - row_mean[:, None], 0.0)
    contrast = float(np.sqrt((residual[usable] ** 2).mean()))
    along_angle = _correlation_length(residual, usable, 1, 60)
    along_rho = _correlation_length(residual, usable, 0, usable.shape[0] // 2)
    deg_per_col = 360.0 / usable.shape[1]
    # rows and columns in comparable units: a row is 1/RHO_BINS of the annulus, a column one degree
    # at mid-radius; the ratio only needs to say "longer radially than round" for fibres
    return Measurement(base, zone_means(linear, usable, ZONES), zone_means(linear, usable, THIRDS),
                       tuple(prof[z[0]] for z in profile_zones()),
                       dominant_colours(lab, linear, usable), contrast,
                       along_rho / along_angle, along_angle * deg_per_col, float(usable.mean()))


@dataclass(frozen=True)
class Reading:
    """A photo read: the circles, the mask and the measurements, and the unwrapped annulus."""
    detection: Detection
    mask: MaskReport
    measurement: Measurement
    annulus: np.ndarray         # bins x angles x 3, linear


def _lids_on_work_copy(image_linear: np.ndarray, found: Detection) -> Tuple[Lid, ...]:
    """find_lids on a copy at most WORK_SIZE px across, in the photo's coordinates."""
    h, w = image_linear.shape[:2]
    f = max(1, int(math.ceil(max(h, w) / WORK_SIZE)))
    lab = linear_to_lab(_block_mean(image_linear, f))
    lids = find_lids(lab, found.pupil.scaled(1 / f), found.iris.scaled(1 / f))
    return tuple(Lid(l.upper, l.y0 * f, l.c, l.score) for l in lids)


def read_iris(image_linear: np.ndarray, pupil: Optional[Circle] = None, iris: Optional[Circle] = None,
              minimum: float = MIN_USABLE, eyelids: bool = True) -> Reading:
    """Detect, unwrap, mask and measure; refuse when less than `minimum` of the iris is usable."""
    found = detect(image_linear, pupil, iris)
    annulus, inside = unwrap(image_linear, found.pupil, found.iris)
    lab = linear_to_lab(annulus)
    lids = _lids_on_work_copy(image_linear, found) if eyelids else ()
    x, y = unwrap_coordinates(found.pupil, found.iris)
    lidded = np.zeros(inside.shape, bool)
    for lid in lids:
        lidded |= lid.covers(x, y, found.iris, 0.04 * found.iris.r)
    mask = iris_mask(lab, inside, lidded, eyelids)
    if mask.share < minimum:
        raise UserError(f"only {mask.share:.0%} of the iris can be measured (eyelids {mask.eyelid:.0%}, "
                        f"highlights {mask.highlight:.0%}, unlike the iris {mask.outlier:.0%}, outside the "
                        f"photo {mask.outside:.0%}); at least {minimum:.0%} is needed",
                        "a photo with the eye wide open, or pass the circles with --pupil/--iris")
    return Reading(found, mask, measure(annulus, lab, mask.usable), annulus)


def read_disc(rgba_linear: np.ndarray, pupil_ratio: float) -> Reading:
    """A flattened disc (straight alpha): known circles, nothing masked but what alpha leaves out."""
    size = rgba_linear.shape[0]
    pupil, iris = disc_circles(size, pupil_ratio)
    annulus, inside = unwrap(rgba_linear, pupil, iris)
    usable = inside & (annulus[..., 3] > 0.5)
    rgb = annulus[..., :3] / np.maximum(annulus[..., 3:4], 1e-6)
    lab = linear_to_lab(rgb)
    mask = MaskReport(usable, 0.0, 0.0, 0.0, float((~inside).mean()))
    return Reading(Detection(pupil, iris, float("nan"), float("nan")), mask, measure(rgb, lab, usable), rgb)
