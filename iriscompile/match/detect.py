"""Finding the pupil and the iris in a photograph.
"""
from __future__ import annotations

import math
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, replace
from typing import Optional, Tuple

import numpy as np

from iriscompile.diagnostics import UserError
from iriscompile.colour.srgb import linear_to_srgb
from iriscompile.match import photograph
from iriscompile.match.photograph import Circle, WORK_SIZE
from iriscompile.model import GeometrySpec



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
    confidence: Optional[float] = None     # 0..1 for circles found; None when both were given
    how: str = "given"          # "found" (the real-photo finder), "two finders agree", "given"
    iris_axes: Optional[Tuple[float, float, float]] = None   # (a, b, angle in degrees) when off-axis
    checks: Tuple[Tuple[str, float, bool], ...] = ()         # what verified it: (name, value, passed)
    pupil_assumed: bool = False # no pupil could be seen in the given iris: a concentric one of the model's size

    def source(self, which: str) -> str:
        """How the "pupil" or the "iris" circle was decided: given, found or assumed."""
        if which in self.given:
            return "given"
        return "assumed" if which == "pupil" and self.pupil_assumed else "found"


def grey_of(image_linear: np.ndarray) -> np.ndarray:
    """sRGB-encoded luminance: edges in a dark iris are as visible as in a light one."""
    y = image_linear[..., 0] * 0.2126 + image_linear[..., 1] * 0.7152 + image_linear[..., 2] * 0.0722
    return linear_to_srgb(y).astype(np.float64)


def value_of(image_linear: np.ndarray) -> np.ndarray:
    """sRGB-encoded max(R, G, B): the pupil is dark in every channel, a dark but coloured ring
    round it (a red-brown sphincter) is not, so its edge shows here better than in luminance."""
    brightest = np.maximum(np.maximum(image_linear[..., 0], image_linear[..., 1]), image_linear[..., 2])
    return linear_to_srgb(brightest).astype(np.float64)


def legacy_maps(image_linear: np.ndarray) -> Tuple[np.ndarray, np.ndarray]:
    """The search's per-pixel maps at full size (grey_of, value_of): a mirror image's are these
    mirrored, so one detection makes them once for both."""
    return grey_of(image_linear), value_of(image_linear)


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
        kept = ordered[..., lo:max(lo + 1, int(n * (1 - bright)))]
        # np.nanmean's sum and count, without its warning (catch_warnings is not thread-safe, and
        # detect runs this in a thread): a circle wholly outside the image is 0
        count = np.isfinite(kept).sum(axis=2)
        mean = np.where(count > 0, np.nansum(kept, axis=2) / np.maximum(count, 1), 0.0)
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


def check_circles(pupil: Optional[Circle], iris: Circle, width: int, height: int) -> None:
    """Refuse circles that cannot be an eye in this image (the iris alone when pupil is None)."""
    for name, c in (("pupil", pupil), ("iris", iris)):
        if c is not None and not (0 <= c.x <= width and 0 <= c.y <= height):
            raise UserError(f"the {name} circle's centre {c.x:g},{c.y:g} is outside the {width}x{height} image")
    if (iris.x - iris.r < -0.1 * iris.r or iris.x + iris.r > width + 0.1 * iris.r
            or iris.y - iris.r < -0.5 * iris.r or iris.y + iris.r > height + 0.5 * iris.r):
        raise UserError(f"the iris circle {iris.text()} reaches far outside the {width}x{height} image",
                        "the whole width of the iris must be in the photo")
    if pupil is not None and math.hypot(pupil.x - iris.x, pupil.y - iris.y) + pupil.r >= iris.r:
        raise UserError(f"the pupil {pupil.text()} is not inside the iris {iris.text()}")
    if pupil is not None and not 0.1 <= pupil.r / iris.r <= 0.8:
        raise UserError(f"a pupil of {pupil.r:.1f} px in an iris of {iris.r:.1f} px is not an eye "
                        f"(their ratio {pupil.r / iris.r:.2f} is outside 0.1 to 0.8)")
    if iris.r < 12:
        raise UserError(f"the iris is only {iris.r:.1f} px across its radius", "a photo needs at least 12 px")


MIN_PUPIL_JUMP = 0.03      # sRGB grey: the pupil's edge must be at least this clear
MIN_IRIS_JUMP = 0.03


def detect_legacy(image_linear: np.ndarray, pupil: Optional[Circle] = None, iris: Optional[Circle] = None,
                  maps: Optional[Tuple[np.ndarray, np.ndarray]] = None) -> Detection:
    """Find the circles that were not given, on a copy at most WORK_SIZE px across (`maps`: the
    image's legacy_maps, when already made)."""
    h, w = image_linear.shape[:2]
    f = max(1, int(math.ceil(max(h, w) / WORK_SIZE)))
    grey_full, value_full = maps if maps is not None else legacy_maps(image_linear)
    grey = _block_mean(grey_full, f)
    value = _block_mean(value_full, f)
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


AGREE = 0.05      # two finders agree when centres and radii are within this share of the iris radius
PUPIL_AGREE = 0.10        # the pupil's edge is softer (its painted margin, a dark iris): twice that
AGREE_CONFIDENCE = 0.5    # ... and the real-photo finder's own confidence in those circles is at least this
NO_EYE_HINT = ("if the photo does show an eye, give its limbus: --limbus X1,Y1,X2,Y2,X3,Y3 with three points "
               "on the iris's edge against the white (pixels, as an image viewer shows them), or --iris X,Y,R; "
               "--pupil X,Y,R gives the pupil too")


def _refusal_hint(guess) -> str:
    """What to pass: when only the pupil's checks failed (a dark iris in visible light shows little
    pupil edge), the iris circle that passed its own, ready to paste."""
    if guess is None:
        return NO_EYE_HINT
    failed = [k for k, (v, ok) in guess.checks.items() if not ok]
    if failed and all("pupil" in k for k in failed):
        i = guess.iris
        return (f"the iris passed its checks at --iris {i.x:.0f},{i.y:.0f},{i.radius:.0f} and the pupil could not "
                f"be told from it, as in a dark iris in visible light. If that circle is on the limbus (look at "
                f"it on the photo), pass that --iris: the pupil is then looked for inside it, or assumed and "
                f"said so (--pupil X,Y,R gives it)")
    return NO_EYE_HINT


def _pupil_in_given_iris(image_linear: np.ndarray, iris: Circle) -> Detection:
    """--iris without --pupil: the pupil looked for inside that iris and held to the finder's
    pupil checks. Where none passes them (a dark iris in visible light shows no pupil edge), the
    pupil is assumed: concentric, the model's painted size, and the report says so."""
    from iriscompile.match import findeye

    h, w = image_linear.shape[:2]
    check_circles(None, iris, w, h)
    found, verdicts = findeye.pupil_in(image_linear, (iris.x, iris.y, iris.r))
    checks = tuple((k, float(v), bool(ok)) for k, (v, ok) in verdicts.items())
    if found is not None:
        pupil = _circle_of(found)
        check_circles(pupil, iris, w, h)
        return Detection(pupil, iris, float("nan"), float("nan"), ("iris",), None, "pupil found in the given iris",
                         None, checks)
    return Detection(_assumed_pupil(iris), iris, float("nan"), float("nan"), ("iris",), None, "pupil assumed", None,
                     checks, pupil_assumed=True)


def _assumed_pupil(iris: Circle) -> Circle:
    """A pupil that could not be seen: concentric, the model's painted size."""
    return Circle(iris.x, iris.y, iris.r * photograph.pupil_ratio(GeometrySpec().pupil_diameter))


def _circle_of(e) -> Circle:
    return Circle(float(e.x), float(e.y), float(e.radius))


def _agree(a: Circle, b: Circle, iris_r: float, share: float = AGREE) -> bool:
    return math.hypot(a.x - b.x, a.y - b.y) <= share * iris_r and abs(a.r - b.r) <= share * iris_r


def _legacy_or_none(image_linear: np.ndarray, pupil: Optional[Circle], maps=None) -> Optional[Detection]:
    try:
        return detect_legacy(image_linear, pupil, None, maps)
    except UserError:
        return None


def detect(image_linear: np.ndarray, pupil: Optional[Circle] = None, iris: Optional[Circle] = None) -> Detection:
    """The pupil and the limbus, found or honestly refused.

    Both given: used as they are. --iris alone: the pupil looked for inside it. Otherwise the eye
    is found in the photo and in its mirror image (_settled each), and the two answers must be
    one eye (_mirror_agreed): a finder's answer should not depend on which way the camera saved
    the picture, and on real photos the answers that did were the wrong ones."""
    h, w = image_linear.shape[:2]
    if pupil is not None and iris is not None:
        check_circles(pupil, iris, w, h)
        return Detection(pupil, iris, float("nan"), float("nan"), ("pupil", "iris"))
    if iris is not None:
        return _pupil_in_given_iris(image_linear, iris)
    mirror = None if pupil is not None else np.ascontiguousarray(image_linear[:, ::-1])
    # the finders spend their time in numpy, which lets go of the GIL: the search (on both
    # pictures, from one set of maps) and the finder on the mirror image run in threads beside
    # the finder on the photo
    with ThreadPoolExecutor(max_workers=2) as pool:
        searched = pool.submit(_searched, image_linear, mirror is not None, pupil)
        mirror_finder = pool.submit(_finder, mirror) if mirror is not None else None
        found = _finder(image_linear)
        legacy, mirror_legacy = searched.result()
        mirror_found = mirror_finder.result() if mirror_finder is not None else None
    this = _settled(image_linear, found, legacy, pupil)
    if mirror is None:      # the pupil given: its circle is not mirrored
        if isinstance(this, UserError):
            raise this
        return this
    that = _settled(mirror, mirror_found, mirror_legacy, None)
    return _mirror_agreed(this, _unmirrored(that, w), w, h)


MIRROR_AGREE = AGREE      # the photo's iris and its mirror image's agree within this share of its radius


def _finder(image_linear: np.ndarray):
    """The real-photo finder's answer: (found or its best guess, reason refused or "")."""
    from iriscompile.match import findeye

    try:
        return findeye.find_eye(image_linear), ""
    except findeye.NoEye as e:
        return e.found, e.reason or "nothing like an iris"


def _searched(image_linear: np.ndarray, mirrored_too: bool, pupil: Optional[Circle]):
    """The search on the photo and, with mirrored_too, on its mirror image (None where it found nothing)."""
    maps = legacy_maps(image_linear)
    legacy = _legacy_or_none(image_linear, pupil, maps)
    if not mirrored_too:
        return legacy, None
    # (the search reads only the picture's size from it; its maps are these, mirrored)
    return legacy, _legacy_or_none(image_linear[:, ::-1], None, (maps[0][:, ::-1], maps[1][:, ::-1]))


def _mirrored_circle(c: Circle, w: int) -> Circle:
    return Circle(w - c.x, c.y, c.r)     # pixel centres at +0.5: x and w - x are mirror images


def _unmirrored(d, w: int):
    """A detection made on the mirror image, in the photo's coordinates (a refusal as it is)."""
    if isinstance(d, UserError):
        return d
    axes = None if d.iris_axes is None else (d.iris_axes[0], d.iris_axes[1], (180.0 - d.iris_axes[2]) % 180)
    return replace(d, pupil=_mirrored_circle(d.pupil, w), iris=_mirrored_circle(d.iris, w), iris_axes=axes)


def _mean_circle(a: Circle, b: Circle) -> Circle:
    return Circle((a.x + b.x) / 2, (a.y + b.y) / 2, (a.r + b.r) / 2)


def _mean_axes(a, b):
    if a is None or b is None:
        return a or b
    # angles are axial (0-180 degrees): averaged as doubled angles
    t = math.radians(2 * a[2]), math.radians(2 * b[2])
    ang = math.degrees(math.atan2(math.sin(t[0]) + math.sin(t[1]), math.cos(t[0]) + math.cos(t[1]))) / 2
    return ((a[0] + b[0]) / 2, (a[1] + b[1]) / 2, ang % 180)


def _mirror_agreed(this, that, w: int, h: int) -> Detection:
    """One eye from the photo's detection and its mirror image's (in the photo's coordinates),
    each a Detection or the refusal. Both refused: refused. One found: that one (the mirror
    image's finder is the same finder, it saw the same eye). Both found: the iris circles must
    agree within MIRROR_AGREE, and the answer is their mean, so that the photo and its mirror
    image get the same eye; pupils that do not agree within PUPIL_AGREE, or that only one pass
    saw, are not trusted and one is assumed, as when none could be seen."""
    if isinstance(this, UserError) and isinstance(that, UserError):
        raise this
    if isinstance(that, UserError):
        return replace(this, checks=this.checks + (("mirror image: found", 0.0, False),))
    if isinstance(this, UserError):
        return replace(that, how=f"{that.how}, in the mirror image", checks=that.checks + (("mirror image: found", 1.0, True),))
    r = (this.iris.r + that.iris.r) / 2
    moved = max(math.hypot(this.iris.x - that.iris.x, this.iris.y - that.iris.y), abs(this.iris.r - that.iris.r)) / r
    if moved > MIRROR_AGREE:
        raise UserError(f"found no eye that holds up: the iris found in the photo ({this.iris.text()}) and in its "
                        f"mirror image ({that.iris.text()}) are {moved:.0%} of its radius apart, so neither is sure",
                        "look at both on the photo: pass the one on the limbus as --iris X,Y,R, or give three "
                        "points on the iris's edge with --limbus X1,Y1,X2,Y2,X3,Y3")
    iris = _mean_circle(this.iris, that.iris)
    checks = this.checks + (("mirror image: iris moved (share of R)", round(moved, 4), True),)
    both_seen = not (this.pupil_assumed or that.pupil_assumed)
    if both_seen and _agree(this.pupil, that.pupil, r, PUPIL_AGREE):
        pupil, assumed, how = _mean_circle(this.pupil, that.pupil), False, this.how
    else:
        pupil, assumed = _assumed_pupil(iris), True
        how = this.how if this.pupil_assumed else f"{this.how}, the pupil not confirmed in the mirror image"
        checks += (("mirror image: pupil agrees", 0.0, False),)
    check_circles(pupil, iris, w, h)
    confidence = min(c for c in (this.confidence, that.confidence) if c is not None)
    return replace(this, pupil=pupil, iris=iris, confidence=confidence, how=how, checks=checks,
                   iris_axes=_mean_axes(this.iris_axes, that.iris_axes), pupil_assumed=assumed)


def _settled(image_linear: np.ndarray, finder, legacy: Optional[Detection], pupil: Optional[Circle]):
    """The eye in one picture from the two finders, a Detection or the UserError refusing it.
    The real-photo finder (findeye.py) verifies what it finds (sclera on both sides, a pupil
    darker than the iris, a consistent ring, a plausible size) and gives a confidence; the
    integro-differential search (detect_legacy) checks little. The search's circles are also a
    hint the finder tries when its own candidates failed. What the finder accepts is kept; what
    it refuses counts only when the search landed on the same circles within AGREE, and is
    refused with what was found otherwise. When the two agree, the search's circles are kept
    (finer on a clean picture)."""
    try:
        return _settle(image_linear, finder, legacy, pupil)
    except UserError as e:
        return e


def _settle(image_linear: np.ndarray, finder, legacy: Optional[Detection], pupil: Optional[Circle]) -> Detection:
    from iriscompile.match import findeye

    iris = None
    h, w = image_linear.shape[:2]
    guess, reason = finder
    how = "" if reason else "found"

    def agrees(f) -> bool:
        return (f is not None and legacy is not None and f.confidence >= AGREE_CONFIDENCE
                and _agree(_circle_of(f.iris), legacy.iris, legacy.iris.r)
                and _agree(_circle_of(f.pupil), legacy.pupil, legacy.iris.r, PUPIL_AGREE))

    agree = agrees(guess)
    if not how and not agree and legacy is not None:
        # the search's circles as a hint: the finder, starting there and trying nothing else, may
        # find what its own candidates missed (held to the same checks), or land where the search
        # put them, with at least AGREE_CONFIDENCE (its checks may still doubt it: a light iris
        # has parts as bright as the sclera)
        try:
            guess, reason, how = findeye.find_eye(
                image_linear, hints=((legacy.iris.x, legacy.iris.y, legacy.iris.r),), only_hints=True), "", "found"
            agree = agrees(guess)
        except findeye.NoEye as e:
            if agrees(e.found):
                guess, agree = e.found, True
    checks = tuple((k, float(v[0]) if isinstance(v[0], (int, float)) else float("nan"), bool(v[1]))
                   for k, v in (guess.checks.items() if guess is not None else ()))
    unseen = False
    if agree:
        how, p, i = "two finders agree", legacy.pupil, legacy.iris
    elif how and guess.pupil.a == 0:
        # the finder took the eye on its limbus alone: the pupil could not be seen
        how, i = "found by the limbus alone, the pupil not seen", _circle_of(guess.iris)
        p, unseen = _assumed_pupil(i), True
    elif how:
        p, i = _circle_of(guess.pupil), _circle_of(guess.iris)
    else:
        raise UserError(f"found no eye that holds up: {reason}", _refusal_hint(guess))
    p, i = pupil or p, iris or i
    try:
        check_circles(p, i, w, h)
    except UserError as e:
        raise UserError(f"found no eye that holds up: {e.message}", NO_EYE_HINT) from None
    axes = None
    if guess.off_axis:
        axes = (float(guess.iris.a), float(guess.iris.b), math.degrees(guess.iris.angle) % 180)
    given = tuple(n for n, c in (("pupil", pupil), ("iris", iris)) if c is not None)
    return Detection(p, i, float("nan"), float("nan"), given, float(guess.confidence), how, axes, checks,
                     pupil_assumed=unseen and pupil is None)
