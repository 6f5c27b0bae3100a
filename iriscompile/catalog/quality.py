"""Iris image quality in the manner of ISO/IEC 29794-6:2015, from an image and its boundaries.

One implementation for both sides of a comparison: a catalog writes these into each item's sidecar
(from its NIR render and ground truth), and bench/realism.py computes the same on real NIR images
from their annotated circles. Every measure takes an 8-bit grey image (floats 0..255, H x W), the
pupil and iris circles (`{"center": [x, y], "radius": r}`, pixels, origin top left, pixel centres
at +0.5) and a mask of the usable iris (the iris annulus less what hides it).

The measures and where they come from (clause numbers of 29794-6; the region sizes and constants
follow the standard as MITRE's reference implementation, BIQT-Iris, reads it):

- usable iris area (6.2.1): the share of the annulus between the pupil and iris circles that is
  usable, in percent; the annulus is counted analytically (pi (r_i^2 - r_p^2)), so iris cut off by the
  image's edge is unusable too (at most 100: pixel centres miscount a circle slightly).
- iris-sclera contrast (6.2.2): medians P of the pupil (disc of 0.8 r_p), I of the outer iris
  (r from (r_p + r_i)/2 to 0.9 r_i) and S of the sclera (1.1 r_i to 1.2 r_i);
  ISC = 100 (S - I) / (S + I - 2 P), at least 0.
- iris-pupil contrast (6.2.3): Weber ratio W = (I - P) / (P + 20) with I the median of the inner
  iris (r_p + 0.1 (r_i - r_p) to (r_p + r_i)/2, next to the boundary it rates); IPC = 100 W / (0.75 + W).
  SIMPLIFIED: BIQT-Iris takes I from the ring 1.1..1.2 r_i (outside the iris), which looks like a
  slip; the inner iris is what borders the pupil.
- pupil boundary circularity (6.2.4): the boundary's radius r(theta) at 256 angles from the pupil
  circle's centre, divided by its mean; PBC = 100 - sum_{k=1..16} |C_k|^2 / N with C_k its discrete
  Fourier coefficients (N = 256), at least 0. The boundary is where a ray from the centre first leaves
  the pupil region (a mask: the label's pupil class, or the dark pixels, see `pupil_region`).
- grey-level spread (6.2.5, "grey scale utilisation"): the entropy in bits of the 256-level histogram
  of the usable iris pixels (8 bits at most; the standard asks for >= 6).
- iris-pupil concentricity (6.2.8): 100 (1 - |c_p - c_i| / r_i), at least 0.
- margin adequacy (6.2.9): the iris circle's distance to each edge of the image, in units of 0.6 r_i
  left and right and 0.2 r_i above and below; 100 times the least, within 0..100.
- sharpness (6.2.10): the 9x9 integer Laplacian-of-Gaussian kernel of the standard at every fourth
  row and column, power = sum of squared responses / (W H); SH = 100 power^2 / (power^2 + c^2),
  c = 180000. Of the whole image, as the standard does: it depends on the image's size and content
  around the eye, so compare images of like framing.

Where a region is empty (no sclera in the frame, no usable iris) the measure is None.
"""
from __future__ import annotations

from typing import Dict, Optional

import numpy as np

PUPIL_DISC = 0.8                  # the pupil's sample: a disc of this share of its radius
SCLERA_RING = (1.1, 1.2)          # the sclera's sample, in iris radii
OUTER_IRIS = (0.5, 0.9)           # the outer iris: from halfway between the boundaries to 0.9 r_i
INNER_IRIS = (0.1, 0.5)           # the inner iris, as a share of the way from pupil edge to limbus
WEBER_OFFSET, WEBER_HALF = 20.0, 0.75
CIRCULARITY_ANGLES, CIRCULARITY_TERMS = 256, 16
MARGIN_SIDE, MARGIN_TOP = 0.6, 0.2
SHARPNESS_C = 180000.0
SHARPNESS_STEP = 4
# the standard's 9x9 integer Laplacian of Gaussian (sums to zero)
SHARPNESS_KERNEL = np.array([
    [0, 1, 1, 2, 2, 2, 1, 1, 0],
    [1, 2, 4, 5, 5, 5, 4, 2, 1],
    [1, 4, 5, 3, 0, 3, 5, 4, 1],
    [2, 5, 3, -12, -24, -12, 3, 5, 2],
    [2, 5, 0, -24, -40, -24, 0, 5, 2],
    [2, 5, 3, -12, -24, -12, 3, 5, 2],
    [1, 4, 5, 3, 0, 3, 5, 4, 1],
    [1, 2, 4, 5, 5, 5, 4, 2, 1],
    [0, 1, 1, 2, 2, 2, 1, 1, 0]], dtype=np.float64)
SPECULAR_LEVEL = 250.0            # an 8-bit pixel this bright is a reflection, not paint or tissue


def to_grey8(image: np.ndarray) -> np.ndarray:
    """An image as read (H x W or H x W x C, floats 0..1) -> 8-bit grey levels as floats 0..255: the
    mean of its colour channels, quantised as an 8-bit camera file would be."""
    px = np.asarray(image, dtype=np.float64)
    if px.ndim == 3:
        px = px[..., :3].mean(axis=2)
    return np.clip(np.round(px * 255.0), 0, 255)


def _radius_from(shape, circle: Dict) -> np.ndarray:
    h, w = shape
    yy, xx = np.mgrid[0:h, 0:w] + 0.5
    cx, cy = circle["center"]
    return np.hypot(xx - cx, yy - cy)


def annulus(shape, pupil: Dict, iris: Dict) -> np.ndarray:
    """The pixels whose centres lie inside the iris circle and outside the pupil circle."""
    return (_radius_from(shape, iris) <= iris["radius"]) & (_radius_from(shape, pupil) > pupil["radius"])


def specular(grey: np.ndarray) -> np.ndarray:
    """Pixels bright enough to be a reflection of the illuminator (8-bit >= SPECULAR_LEVEL)."""
    return grey >= SPECULAR_LEVEL


def _median(grey: np.ndarray, where: np.ndarray) -> Optional[float]:
    """np.median of the pixels `where` says, computed as np.median computes it (a partition, then
    the middle value or the mean of the middle two), without its check for NaN (a grey image has
    none), which imports numpy.ma: 10 ms of every catalog item."""
    values = grey[where]
    n = values.size
    if not n:
        return None
    k = n // 2
    if n % 2:
        return float(np.partition(values, k)[k])
    return float(np.mean(np.partition(values, [k - 1, k])[k - 1:k + 1]))


def _ring(shape, circle: Dict, lo: float, hi: float) -> np.ndarray:
    r = _radius_from(shape, circle)
    return (r >= lo) & (r <= hi)


def contrasts(grey: np.ndarray, pupil: Dict, iris: Dict, usable: np.ndarray,
              sclera: Optional[np.ndarray] = None) -> Dict:
    """ISC and IPC (6.2.2, 6.2.3) and the three medians they come from. `sclera`: where sclera may be
    sampled (a mask; default anywhere in the ring): lids and skin in the ring are not sclera."""
    rp, ri = pupil["radius"], iris["radius"]
    bright = specular(grey)
    p = _median(grey, (_radius_from(grey.shape, pupil) <= PUPIL_DISC * rp) & ~bright)
    outer = _ring(grey.shape, iris, rp + OUTER_IRIS[0] * (ri - rp), OUTER_IRIS[1] * ri) & usable
    inner = _ring(grey.shape, pupil, rp + INNER_IRIS[0] * (ri - rp), rp + INNER_IRIS[1] * (ri - rp)) & usable
    ring = _ring(grey.shape, iris, SCLERA_RING[0] * ri, SCLERA_RING[1] * ri) & ~bright
    if sclera is not None:
        ring &= sclera
    i_out, i_in, s = _median(grey, outer), _median(grey, inner), _median(grey, ring)
    isc = ipc = None
    if None not in (p, i_out, s):
        d = s + i_out - 2 * p
        isc = max(0.0, 100.0 * (s - i_out) / d) if d > 0 else 0.0
    if None not in (p, i_in):
        weber = (i_in - p) / (p + WEBER_OFFSET)
        ipc = max(0.0, 100.0 * weber / (WEBER_HALF + weber)) if weber > -WEBER_HALF else 0.0
    return {"iris_sclera_contrast": isc, "iris_pupil_contrast": ipc,
            "medians": {"pupil": p, "iris_outer": i_out, "iris_inner": i_in, "sclera": s}}


def pupil_region(grey: np.ndarray, pupil: Dict, iris: Dict) -> np.ndarray:
    """The pupil as the image shows it, for a picture without a pupil mask: pixels darker than halfway
    between the pupil's median and the inner iris's (reflections, which sit on the pupil, count as
    pupil)."""
    bright = specular(grey)
    rp, ri = pupil["radius"], iris["radius"]
    p = _median(grey, (_radius_from(grey.shape, pupil) <= PUPIL_DISC * rp) & ~bright)
    i = _median(grey, _ring(grey.shape, pupil, rp + INNER_IRIS[0] * (ri - rp), rp + INNER_IRIS[1] * (ri - rp)) & ~bright)
    if p is None or i is None:
        return np.zeros(grey.shape, bool)
    return (grey < (p + i) / 2) | bright


def boundary_radii(region: np.ndarray, pupil: Dict, angles: int = CIRCULARITY_ANGLES) -> np.ndarray:
    """The radius, along `angles` rays from the pupil circle's centre, where each first leaves
    `region` (sampled every 0.25 px, nearest pixel; up to 2 r_p)."""
    cx, cy = pupil["center"]
    h, w = region.shape
    t = np.linspace(0, 2 * np.pi, angles, endpoint=False)[:, None]
    r = np.arange(0.0, 2.0 * pupil["radius"], 0.25)[None, :]
    x = np.clip(np.floor(cx + r * np.cos(t)).astype(int), 0, w - 1)
    y = np.clip(np.floor(cy - r * np.sin(t)).astype(int), 0, h - 1)
    inside = region[y, x]
    # the first sample outside the region, past the first 0.3 r_p (a dark spot at the very centre
    # of a reflection-free pupil is fine either way)
    start = int(np.ceil(0.3 * pupil["radius"] / 0.25))
    out = ~inside[:, start:]
    first = np.where(out.any(axis=1), out.argmax(axis=1) + start, r.shape[1] - 1)
    return r[0, first]


def circularity(radii: np.ndarray) -> Optional[float]:
    """PBC (6.2.4) of a boundary given as radii at equal angles."""
    if radii.size == 0 or radii.mean() <= 0:
        return None
    c = np.fft.fft(radii / radii.mean())
    return max(0.0, 100.0 - float(np.sum(np.abs(c[1:CIRCULARITY_TERMS + 1]) ** 2)) / radii.size)


def sharpness(grey: np.ndarray) -> float:
    """SH (6.2.10): the LoG kernel at every fourth pixel of the whole image."""
    h, w = grey.shape
    ys = np.arange(4, h - 4, SHARPNESS_STEP)
    xs = np.arange(4, w - 4, SHARPNESS_STEP)
    resp = np.zeros((ys.size, xs.size))
    for dy in range(-4, 5):
        for dx in range(-4, 5):
            k = SHARPNESS_KERNEL[dy + 4, dx + 4]
            if k:
                resp += k * grey[np.ix_(ys + dy, xs + dx)]
    power = float(np.sum(resp * resp)) / (w * h)
    return 100.0 * power * power / (power * power + SHARPNESS_C ** 2)


def grey_spread(grey: np.ndarray, usable: np.ndarray) -> Optional[float]:
    """Grey-level spread (6.2.5): entropy in bits of the usable iris's 256-level histogram."""
    v = grey[usable]
    if v.size == 0:
        return None
    p = np.bincount(np.clip(v, 0, 255).astype(int), minlength=256) / v.size
    p = p[p > 0]
    return float(-(p * np.log2(p)).sum())


def margin(shape, iris: Dict) -> float:
    """Margin adequacy (6.2.9), 0..100."""
    h, w = shape
    (cx, cy), r = iris["center"], iris["radius"]
    sides = [(cx - r) / (MARGIN_SIDE * r), (w - cx - r) / (MARGIN_SIDE * r),
             (cy - r) / (MARGIN_TOP * r), (h - cy - r) / (MARGIN_TOP * r)]
    return float(np.clip(100.0 * min(sides), 0.0, 100.0))


def measures(grey: np.ndarray, pupil: Dict, iris: Dict, usable: Optional[np.ndarray] = None, *,
             sclera: Optional[np.ndarray] = None, pupil_mask: Optional[np.ndarray] = None) -> Dict:
    """Every measure of the module docstring, rounded for a sidecar. `usable` defaults to the annulus
    less specular pixels; `pupil_mask` (for circularity) to `pupil_region` of the image."""
    grey = np.asarray(grey, dtype=np.float64)
    ring = annulus(grey.shape, pupil, iris)
    usable = (ring & ~specular(grey)) if usable is None else (usable & ring)
    rp, ri = pupil["radius"], iris["radius"]
    area = np.pi * (ri * ri - rp * rp)
    c = contrasts(grey, pupil, iris, usable, sclera)
    region = pupil_region(grey, pupil, iris) if pupil_mask is None else pupil_mask
    (px, py), (ix, iy) = pupil["center"], iris["center"]
    out = {
        # pixel centres miscount a circle by a fraction of a pixel per boundary pixel: at most 100
        "usable_iris_area": min(100.0, 100.0 * float(usable.sum()) / area) if area > 0 else None,
        "iris_sclera_contrast": c["iris_sclera_contrast"],
        "iris_pupil_contrast": c["iris_pupil_contrast"],
        "pupil_boundary_circularity": circularity(boundary_radii(region, pupil)),
        "grey_level_spread": grey_spread(grey, usable),
        "sharpness": sharpness(grey),
        "margin_adequacy": margin(grey.shape, iris),
        "iris_pupil_concentricity": max(0.0, 100.0 * (1.0 - float(np.hypot(px - ix, py - iy)) / ri)),
        "iris_pupil_ratio": 100.0 * rp / ri,
        "iris_diameter_px": 2.0 * ri,
    }
    return {k: (None if v is None else round(float(v), 3)) for k, v in out.items()}


# ---------------------------------------------------------------------------------------------
# Summary statistics of the iris's texture (for comparing sets of images)


def iris_histogram(grey: np.ndarray, usable: np.ndarray, bins: int = 8) -> np.ndarray:
    """The share of the usable iris's pixels in each of `bins` equal grey-level bins of 0..255."""
    v = grey[usable]
    h, _ = np.histogram(v, bins=bins, range=(0, 256))
    return h / max(1, v.size)


def unwrap(grey: np.ndarray, pupil: Dict, iris: Dict, usable: np.ndarray, rings: int = 32, angles: int = 256):
    """The rubber sheet (rings x angles) of the iris between the two circles, bilinear, and which of
    its samples are usable (nearest pixel of `usable`)."""
    h, w = grey.shape
    t = np.linspace(0, 2 * np.pi, angles, endpoint=False)[None, :]
    s = np.linspace(0.05, 0.95, rings)[:, None]
    (px, py), (ix, iy) = pupil["center"], iris["center"]
    x0, y0 = px + pupil["radius"] * np.cos(t), py - pupil["radius"] * np.sin(t)
    x1, y1 = ix + iris["radius"] * np.cos(t), iy - iris["radius"] * np.sin(t)
    x, y = x0 + s * (x1 - x0) - 0.5, y0 + s * (y1 - y0) - 0.5
    xc, yc = np.clip(x, 0, w - 1.001), np.clip(y, 0, h - 1.001)
    xi, yi = np.floor(xc).astype(int), np.floor(yc).astype(int)
    ax, ay = xc - xi, yc - yi
    sheet = ((grey[yi, xi] * (1 - ax) + grey[yi, xi + 1] * ax) * (1 - ay)
             + (grey[yi + 1, xi] * (1 - ax) + grey[yi + 1, xi + 1] * ax) * ay)
    inside = (x >= 0) & (y >= 0) & (x <= w - 1) & (y <= h - 1)
    ok = inside & usable[np.clip(np.round(yc).astype(int), 0, h - 1), np.clip(np.round(xc).astype(int), 0, w - 1)]
    return sheet, ok


SPECTRUM_BANDS = ((2, 8), (8, 32), (32, 128))   # cycles per turn of the iris


def angular_spectrum(grey: np.ndarray, pupil: Dict, iris: Dict, usable: np.ndarray) -> Optional[Dict]:
    """The power spectrum of the unwrapped iris along its angle (each ring's own, averaged over the
    rings that are at least 80% usable; unusable samples set to the ring's usable mean): the share
    of power in SPECTRUM_BANDS and the slope of log power against log frequency over 2..128 cycles
    (about -2 to -3 for natural texture; flatter is noisier, steeper is blurrier)."""
    sheet, ok = unwrap(grey, pupil, iris, usable)
    keep = ok.mean(axis=1) >= 0.8
    if not keep.any():
        return None
    rows = []
    for row, good in zip(sheet[keep], ok[keep]):
        m = row[good].mean()
        rows.append(np.where(good, row, m) - m)
    power = (np.abs(np.fft.rfft(np.array(rows), axis=1)) ** 2).mean(axis=0)
    f = np.arange(power.size)
    total = power[2:128].sum()
    if total <= 0:
        return None
    bands = {f"{lo}-{hi}": round(float(power[lo:hi].sum() / total), 4) for lo, hi in SPECTRUM_BANDS}
    sel = (f >= 2) & (f <= 128) & (power > 0)
    slope = float(np.polyfit(np.log(f[sel]), np.log(power[sel]), 1)[0])
    return {"bands": bands, "slope": round(slope, 3)}
