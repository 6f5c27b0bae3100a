"""What the iris measures: zone colours, the radial profile and the dominant colours, and the
whole reading of a photo (detect, unwrap, mask, measure).
"""
from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import Dict, NamedTuple, Optional, Tuple

import numpy as np

from iriscompile.diagnostics import UserError
from iriscompile.colour.mixing import delta_e, linear_to_lab
from iriscompile.match.photograph import Circle, MIN_USABLE, THIRDS, WORK_SIZE, ZONES, pupil_ratio
from iriscompile.match.detect import Detection, _block_mean, detect, detect_legacy, sample
from iriscompile.match.rubbersheet import Lid, MaskReport, disc_circles, find_lids, grow, iris_mask, kmeans, rho_centres, unwrap, unwrap_coordinates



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
    radial_share: float = float("nan")   # share of the pattern's energy in radial structure (orientation_energy)
    frequency: float = float("nan")      # its energy-weighted spatial frequency, cycles per iris radius
    alignment: float = float("nan")      # share of it aligned with the iris's axes (orientation_energy)

    @property
    def pattern(self) -> "Pattern":
        return Pattern(self.radial_share, self.frequency, self.alignment)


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


ORIENTATION_LOWEST = 4.0     # cycles per iris radius: slower than this is shading, not pattern


class Pattern(NamedTuple):
    """The pattern's character in three figures (orientation_energy)."""
    radial_share: float
    frequency: float
    alignment: float


NO_PATTERN = Pattern(float("nan"), float("nan"), float("nan"))
ALIGNED_DEG = 20.0   # energy within this many degrees of the radial or the concentric axis is aligned;
                     # structure of no orientation scores 2 x 20 / 90 = 0.44 of it


def orientation_energy(residual: np.ndarray, usable: np.ndarray, pupil_ratio: float) -> Pattern:
    """The pattern's character in three figures, from the power spectrum of the unwrapped iris's L*
    (its radial profile taken out, unusable samples zero, a Hann window along rho, round the
    angle periodic), with both axes in cycles per iris radius (a row spans (1 - pupil_ratio) / rows
    of it, a column the circumference at mid-radius / columns):

    - the radial share: the energy whose frequency runs more round the iris than along its radius,
      over all of it. Radial fibres and spokes vary round the iris: they score near 1; concentric
      rings, furrows and the collarette's ring near 0; dots and crypts in between (0.5 for
      structure of no orientation);
    - the frequency centroid: the energy-weighted mean frequency, fine speckle high, broad
      patches low;
    - the alignment: the share of the energy within ALIGNED_DEG of either axis, radial or
      concentric. Spokes and rings score near 1, and dots, crypts and speckle of no orientation
      0.44, so it tells what the radial share cannot: rings and spokes together (0.5 radial)
      from dots (0.5 too).

    All count frequencies from ORIENTATION_LOWEST to the coarser axis's Nyquist limit. NaN when the
    iris has no pattern."""
    rows, cols = residual.shape
    r = np.where(usable, residual, 0.0) * np.hanning(rows)[:, None]
    power = np.abs(np.fft.fft2(r)) ** 2
    row_len = (1.0 - pupil_ratio) / rows
    col_len = math.pi * (1.0 + pupil_ratio) / cols
    k_rho = np.abs(np.fft.fftfreq(rows, row_len))[:, None]
    k_angle = np.abs(np.fft.fftfreq(cols, col_len))[None, :]
    k = np.hypot(k_rho, k_angle)
    band = (k >= ORIENTATION_LOWEST) & (k <= 0.5 / max(row_len, col_len))
    total = float(power[band].sum())
    if total <= 1e-12:
        return NO_PATTERN
    radial = float(power[band & (k_angle > k_rho)].sum())
    off_axis = np.degrees(np.arctan2(k_rho, k_angle))     # 0: varies round the iris; 90: along rho
    aligned = float(power[band & ((off_axis <= ALIGNED_DEG) | (off_axis >= 90 - ALIGNED_DEG))].sum())
    return Pattern(radial / total, float((power * k)[band].sum()) / total, aligned / total)


def lightness_residual(lab: np.ndarray, usable: np.ndarray) -> np.ndarray:
    """L* with each ring's mean taken out (the radial profile is colour, not pattern); unusable
    samples 0."""
    L = lab[..., 0]
    counts = np.maximum(usable.sum(axis=1), 1)
    row_mean = np.where(usable, L, 0).sum(axis=1) / counts
    return np.where(usable, L - row_mean[:, None], 0.0)


def pattern(linear: np.ndarray, usable: np.ndarray, pupil_ratio: float) -> Pattern:
    """The Pattern of an unwrapped annulus in linear RGB: orientation_energy of its lightness
    residual, as `measure` reads a photo."""
    return orientation_energy(lightness_residual(linear_to_lab(linear), usable), usable, pupil_ratio)


def map_pattern(image: np.ndarray, pupil_ratio: float) -> Pattern:
    """The Pattern of one map of the texture library (a square of paint weights whose disc is the
    iris, the pupil `pupil_ratio` of its radius), unwrapped as an iris is: so that a map can be set
    beside the photos."""
    pupil, iris = disc_circles(image.shape[0], pupil_ratio)
    sheet = unwrap(np.repeat(image[..., None], 3, 2), pupil, iris)[0][..., 0]
    residual = sheet - sheet.mean(axis=1, keepdims=True)
    return orientation_energy(residual, np.ones_like(residual, bool), pupil_ratio)


SHARE_UNIT = 0.1     # a pattern distance of 1: this much radial energy share,
OCTAVE_UNIT = 0.5    # or this many octaves of frequency


def pattern_distance(a: Pattern, b: Pattern) -> float:
    """How far apart two patterns are, in units of SHARE_UNIT of radial share and OCTAVE_UNIT of
    frequency (a ratio: twice as fine is as far as half as fine); 0 where either has no pattern.
    The alignment is reported, not weighed: weighed like the share, it took the fits of the 13
    real photos the bench finds from 8 to 6 within dE00 3, and their share and frequency further
    from the photos', for 0.03 of alignment (README, The pattern, in figures)."""
    if not all(np.isfinite(v) and v > 0 for v in (a.frequency, b.frequency)) or not np.isfinite(a.radial_share - b.radial_share):
        return 0.0
    return math.hypot((a.radial_share - b.radial_share) / SHARE_UNIT, math.log2(a.frequency / b.frequency) / OCTAVE_UNIT)


def measure(linear: np.ndarray, lab: np.ndarray, usable: np.ndarray, pupil_ratio: float) -> Measurement:
    """Every figure the recipe is fitted to, from an unwrapped annulus (linear and CIELAB) of an
    iris whose pupil is `pupil_ratio` of its radius."""
    if usable.sum() == 0:
        raise UserError("no part of the iris can be measured")
    base = tuple(float(v) for v in linear[usable].mean(axis=0))
    prof = zone_means(linear, usable, profile_zones())
    residual = lightness_residual(lab, usable)
    contrast = float(np.sqrt((residual[usable] ** 2).mean()))
    along_angle = _correlation_length(residual, usable, 1, 60)
    along_rho = _correlation_length(residual, usable, 0, usable.shape[0] // 2)
    deg_per_col = 360.0 / usable.shape[1]
    # rows and columns in comparable units: a row is 1/RHO_BINS of the annulus, a column one degree
    # at mid-radius; the ratio only needs to say "longer radially than round" for fibres
    return Measurement(base, zone_means(linear, usable, ZONES), zone_means(linear, usable, THIRDS),
                       tuple(prof[z[0]] for z in profile_zones()),
                       dominant_colours(lab, linear, usable), contrast,
                       along_rho / along_angle, along_angle * deg_per_col, float(usable.mean()),
                       *orientation_energy(residual, usable, pupil_ratio))


@dataclass(frozen=True)
class Reading:
    """A photo read: the circles, the mask and the measurements, and the unwrapped annulus."""
    detection: Detection
    mask: MaskReport
    measurement: Measurement
    annulus: np.ndarray         # bins x angles x 3, linear
    sclera: Optional[Tuple[float, float, float]] = None   # linear RGB beside the limbus (sclera_colour)


SCLERA_RING = (1.12, 1.45)     # the sclera is read this many iris radii from the centre,
SCLERA_SIDE_DEG = 25           # within this many degrees of the horizontal on either side


def sclera_colour(image_linear: np.ndarray, iris: Circle) -> Optional[Tuple[float, float, float]]:
    """The sclera's colour beside the limbus, left and right (the lids cover it above and below):
    the median of the brighter half of the samples, so that lashes, a lid's shadow, the skin of a
    corner and the vessels' red do not pull it; None when too little of it is in the photo."""
    i = iris
    a = np.radians(np.linspace(-SCLERA_SIDE_DEG, SCLERA_SIDE_DEG, 15))
    angles = np.concatenate([a, np.pi - a])
    radii = i.r * np.linspace(*SCLERA_RING, 8)
    x = i.x + radii[None, :] * np.cos(angles)[:, None]
    y = i.y + radii[None, :] * np.sin(angles)[:, None]
    rgb, inside = sample(image_linear, x, y)
    rgb = rgb[inside]
    if len(rgb) < 40:
        return None
    luma = rgb @ np.array([0.2126, 0.7152, 0.0722])
    bright = rgb[luma >= np.median(luma)]
    return tuple(float(v) for v in np.median(bright, axis=0))


def _lids_on_work_copy(image_linear: np.ndarray, found: Detection) -> Tuple[Lid, ...]:
    """find_lids on a copy at most WORK_SIZE px across, in the photo's coordinates."""
    h, w = image_linear.shape[:2]
    f = max(1, int(math.ceil(max(h, w) / WORK_SIZE)))
    lab = linear_to_lab(_block_mean(image_linear, f))
    lids = find_lids(lab, found.pupil.scaled(1 / f), found.iris.scaled(1 / f))
    return tuple(Lid(l.upper, l.y0 * f, l.c, l.score) for l in lids)


# The pupil assumed where none can be seen (a dark iris, a reflection over the pupil) in a photo
# in colour, that is in visible light: the pupil of an eye in daylight or under a studio's or a
# flash's light is 2-4 mm (Stanley & Davies' formula, as Watson & Yellott 2012 give it, makes
# 2.9 mm at 100 cd/m2 and 2.4 mm at 1000 for a 60 degree field). The model's 4 mm (its reference
# pupil, detect's assumption) is a pupil in dim light; a greyscale or NIR frame, taken in the
# dark, keeps it.
DAYLIGHT_PUPIL_MM = 3.0
COLOUR_CHROMA = 3.0     # CIELAB C*: above it in most of the iris, the photo is in colour (session.GREY_CHROMA)


def _in_colour(lab: np.ndarray, inside: np.ndarray) -> bool:
    """lab: the unwrapped iris in CIELAB."""
    chroma = np.hypot(*lab[inside][:, 1:].T)
    return bool(chroma.size) and float(np.median(chroma)) >= COLOUR_CHROMA


# A window's or the sky's reflection on the cornea is lighter than the iris round it, often far
# under the L* 90 of a catch-light's core (rubbersheet.iris_mask): what it adds is the light's
# colour, near neutral, where a lighter part of the iris (a collarette, a crypt's edge) is
# lighter in the iris's own pigment. A patch (3 rows by 7 degrees) more than REFLECTION_DL
# lighter than its ring's median whose added light has every channel at least REFLECTION_NEUTRAL
# of its largest is a reflection where such patches make a region at least REFLECTION_WIDTH
# samples across every way (a window's image, not the light fibres and flecks of a blue iris:
# without that, 10% of the blue test photo's iris went); it is left out, with a sample round it,
# and counted as highlights. Only in colour: in a grey frame every difference is neutral.
REFLECTION_DL = 12.0
REFLECTION_NEUTRAL = 0.5
REFLECTION_WIDTH = 5


def _patch_means(values: np.ndarray, weights: np.ndarray) -> np.ndarray:
    """bins x angles x 3: the weighted mean over 3 rows by 7 columns (the columns wrap round)."""
    def box(x):
        padded = np.concatenate([x[:, -3:], x, x[:, :3]], axis=1)
        s = np.lib.stride_tricks.sliding_window_view(padded, 7, axis=1).sum(axis=-1)
        out = s.copy()
        out[1:] += s[:-1]
        out[:-1] += s[1:]
        return out
    w = weights.astype(float)
    total = box(w)
    return np.stack([box(values[..., c] * w) for c in range(3)], axis=-1) / np.maximum(total, 1e-9)[..., None]


def _without_reflections(mask: MaskReport, annulus: np.ndarray) -> MaskReport:
    """The mask with a window's reflections left out (see REFLECTION_DL)."""
    usable = mask.usable
    rows = [np.median(annulus[k][usable[k]], axis=0) if usable[k].sum() >= 10 else np.full(3, np.nan)
            for k in range(usable.shape[0])]
    ring = np.array(rows)
    patch = _patch_means(annulus, usable)
    added = patch - ring[:, None, :]
    lighter = linear_to_lab(patch)[..., 0] - linear_to_lab(np.nan_to_num(ring))[:, None, 0]
    neutral = added.min(axis=-1) / np.maximum(added.max(axis=-1), 1e-6)
    reflection = usable & np.isfinite(ring).all(axis=1)[:, None] & (lighter > REFLECTION_DL) & \
        (neutral >= REFLECTION_NEUTRAL)
    # the regions REFLECTION_WIDTH samples across: what is left of them once shrunk by half that,
    # grown back one sample further within them
    core = ~grow(~reflection, REFLECTION_WIDTH // 2)
    reflection = grow(core, REFLECTION_WIDTH // 2 + 1) & reflection
    reflection = grow(reflection, 1) & usable
    extra = float(reflection.sum() / usable.size)
    return replace(mask, usable=usable & ~reflection, highlight=mask.highlight + extra)


def read_iris(image_linear: np.ndarray, pupil: Optional[Circle] = None, iris: Optional[Circle] = None,
              minimum: float = MIN_USABLE, eyelids: bool = True,
              axes: Optional[Tuple[float, float, float]] = None) -> Reading:
    """Detect, unwrap, mask and measure; refuse when less than `minimum` of the iris is usable.
    `axes`: given circles' off-axis limbus shape (a, b, angle in degrees), as a detection reports it."""
    found = detect(image_linear, pupil, iris)
    if axes is not None:
        found = replace(found, iris_axes=tuple(float(v) for v in axes))
    annulus, inside = unwrap(image_linear, found.pupil, found.iris, axes=found.iris_axes)
    lab = linear_to_lab(annulus)
    if found.pupil_assumed and _in_colour(lab, inside):
        # a pupil that could not be seen in a colour photo is a pupil in visible light
        found = replace(found, pupil=Circle(found.iris.x, found.iris.y,
                                            found.iris.r * pupil_ratio(DAYLIGHT_PUPIL_MM)))
        annulus, inside = unwrap(image_linear, found.pupil, found.iris, axes=found.iris_axes)
        lab = linear_to_lab(annulus)
    lids = _lids_on_work_copy(image_linear, found) if eyelids else ()
    x, y = unwrap_coordinates(found.pupil, found.iris, axes=found.iris_axes)
    lidded = np.zeros(inside.shape, bool)
    for lid in lids:
        lidded |= lid.covers(x, y, found.iris, 0.04 * found.iris.r)
    mask = iris_mask(lab, inside, lidded, eyelids)
    if eyelids and _in_colour(lab, inside):
        mask = _without_reflections(mask, annulus)
    if mask.share < minimum:
        raise UserError(f"only {mask.share:.0%} of the iris can be measured (eyelids {mask.eyelid:.0%}, "
                        f"highlights {mask.highlight:.0%}, unlike the iris {mask.outlier:.0%}, outside the "
                        f"photo {mask.outside:.0%}); at least {minimum:.0%} is needed",
                        "a photo with the eye wide open, or pass the circles with --pupil/--iris")
    return Reading(found, mask, measure(annulus, lab, mask.usable, found.pupil.r / found.iris.r), annulus,
                   sclera_colour(image_linear, found.iris))


def render_circles_by_finder(image_linear: np.ndarray, why: str) -> Detection:
    """A very dark recipe's render, where the integro-differential search finds no pupil edge: the
    real-photo finder looks for it in log light. A render holds one eye, so the finder's best
    circles are taken when they are confident, even if a check meant for photographs (a sclera of
    one flat colour) doubts them."""
    from iriscompile.match import findeye

    try:
        found = findeye.find_eye(image_linear)
    except findeye.NoEye as e:
        found = e.found
    if found is None or found.pupil.a <= 0 or found.confidence < findeye.MIN_CONFIDENCE:
        raise UserError(f"the fit could not find the pupil and the iris in its own render of the recipe ({why})",
                        "nothing was written: match cannot fit this photo yet")
    circle = lambda e: Circle(float(e.x), float(e.y), float(e.radius))  # noqa: E731
    return Detection(circle(found.pupil), circle(found.iris), float("nan"), float("nan"), ("pupil", "iris"))


# A render's catch-lights are known exactly: the same render with every paint black shows nothing
# but the cornea's reflections. Where they add more than this lightness (CIELAB L*, on black), a
# render's sample is the light's, not the paint's. The photo's own are found by their lightness
# (rubbersheet.iris_mask), which on a light iris misses a smooth catch-light's soft edge.
REFLECTION_L = 12.0


def catch_lights(reflections: np.ndarray, found: Detection) -> np.ndarray:
    """bins x angles: the samples of an annulus unwrapped on `found`'s circles where the image of
    the cornea's reflections alone (`reflections`, linear) is brighter than REFLECTION_L, and one
    sample round them."""
    annulus, _ = unwrap(reflections, found.pupil, found.iris)
    bright = linear_to_lab(annulus)[..., 0] > REFLECTION_L
    return grow(bright, 1)


def without(reading: Reading, excluded: np.ndarray) -> Reading:
    """The reading measured again with the `excluded` samples left out (counted as highlights)."""
    m = reading.mask
    usable = m.usable & ~excluded
    extra = float((m.usable & excluded).sum() / usable.size)
    mask = replace(m, usable=usable, highlight=m.highlight + extra)
    return replace(reading, mask=mask,
                   measurement=measure(reading.annulus, linear_to_lab(reading.annulus), usable,
                                       reading.detection.pupil.r / reading.detection.iris.r))


def read_render(image_linear: np.ndarray, circles: Optional[Detection] = None,
                reflections: Optional[np.ndarray] = None) -> Reading:
    """One of the project's own renders (a front view, no eyelids, lashes or glare) read as a photo
    is, but for the finder: the integro-differential search alone finds its circles, unless they
    are given (the real-photo finder's checks are for photographs, and refused a green iris in a
    white sclera by its hue spread). `reflections`: the same view with every paint black, whose
    catch-lights are left out (catch_lights)."""
    if circles is None:
        try:
            circles = detect_legacy(image_linear)
        except UserError as e:
            circles = render_circles_by_finder(image_linear, e.message)
    reading = read_iris(image_linear, circles.pupil, circles.iris, minimum=0.0, eyelids=False)
    if reflections is not None:
        reading = without(reading, catch_lights(reflections, reading.detection))
    return reading
