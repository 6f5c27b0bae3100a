"""A small iris recogniser for the tests (numpy only), in the manner of Daugman's:

1. rubber-sheet normalisation: the iris between the pupil's and the iris's boundaries (from a
   render's ground truth: the sidecar's ellipses when it has them, else its circles) sampled on a
   polar grid, linear in radius from the pupil's edge to the limbus;
2. a phase code: each ring of the normalised iris filtered along the angle by log-Gabor filters at
   a few scales, the signs of the real and imaginary parts as bits;
3. the fractional Hamming distance between two codes over the bits both images can use (not in a
   highlight: the ground truth's highlight mask when given, and any sample too bright to be paint),
   the smallest over a search of rotations.

Independent irises give distances near 0.5; the same iris far less. It knows nothing of how the
renders were made: it sees pixels, boundaries and a highlight mask, as a recogniser trained on a
data set's annotations does.
"""
from __future__ import annotations

import numpy as np

RINGS = 16          # radial samples
ANGLES = 256        # angular samples
INNER, OUTER = 0.05, 0.9     # the band of the iris used, as a share of pupil edge .. limbus
WAVELENGTHS = (16.0, 32.0)   # log-Gabor centre wavelengths, in angular samples
MAX_SHIFT = 12               # rotation search, in angular samples (about +-17 degrees)


def grey(rgb: np.ndarray) -> np.ndarray:
    return 0.2126 * rgb[..., 0] + 0.7152 * rgb[..., 1] + 0.0722 * rgb[..., 2]


def bilinear(img: np.ndarray, x: np.ndarray, y: np.ndarray) -> np.ndarray:
    h, w = img.shape
    x = np.clip(x - 0.5, 0, w - 1.001)
    y = np.clip(y - 0.5, 0, h - 1.001)
    x0, y0 = np.floor(x).astype(int), np.floor(y).astype(int)
    ax, ay = x - x0, y - y0
    top = img[y0, x0] * (1 - ax) + img[y0, x0 + 1] * ax
    bottom = img[y0 + 1, x0] * (1 - ax) + img[y0 + 1, x0 + 1] * ax
    return top * (1 - ay) + bottom * ay


def boundary(shape: dict, t: np.ndarray):
    """Points of a boundary in the directions t (radians, anticlockwise as seen, from +x) from its
    centre: on its ellipse when it has one, else on its circle. Image y grows downwards, so the
    direction t is (cos t, -sin t) in image coordinates."""
    ellipse = shape.get("ellipse")
    if ellipse:
        (cx, cy), (a, b), phi = ellipse["center"], ellipse["axes"], np.radians(ellipse["angle"])
        # the radius of the ellipse along the image direction -t, from its centre
        d = -t - phi
        r = 1.0 / np.sqrt((np.cos(d) / a) ** 2 + (np.sin(d) / b) ** 2)
    else:
        (cx, cy), r = shape["center"], shape["radius"]
    return cx + r * np.cos(t), cy - r * np.sin(t)


def normalise(image: np.ndarray, pupil: dict, iris: dict, highlight: np.ndarray = None):
    """The rubber sheet: RINGS x ANGLES samples of the grey image, and which of them lie in a
    specular highlight (in the highlight mask, when given, or too bright to be paint)."""
    g = grey(image)
    t = np.linspace(0, 2 * np.pi, ANGLES, endpoint=False)
    s = np.linspace(INNER, OUTER, RINGS)[:, None]
    inner_x, inner_y = boundary(pupil, t)
    outer_x, outer_y = boundary(iris, t)
    x = inner_x + s * (outer_x - inner_x)
    y = inner_y + s * (outer_y - inner_y)
    sheet = bilinear(g, x, y)
    bright = sheet > np.percentile(sheet, 50) + 4 * (np.percentile(sheet, 75) - np.percentile(sheet, 25) + 1e-3)
    if highlight is not None:
        # a sample is in the highlight if any of the four pixels it is read from is
        bright |= bilinear(highlight.astype(np.float64), x, y) > 0
    return sheet, bright


def code(sheet: np.ndarray):
    """Phase bits: for each wavelength, the signs of the real and imaginary log-Gabor responses
    along the angle of every ring (the sheet is periodic in angle)."""
    spectrum = np.fft.fft(sheet - sheet.mean(axis=1, keepdims=True), axis=1)
    f = np.fft.fftfreq(ANGLES)
    bits = []
    for wl in WAVELENGTHS:
        f0 = 1.0 / wl
        filt = np.where(f > 0, np.exp(-(np.log(np.where(f > 0, f, 1) / f0) ** 2) / (2 * np.log(0.55) ** 2)), 0.0)
        resp = np.fft.ifft(spectrum * filt, axis=1)
        bits += [resp.real > 0, resp.imag > 0]
    return np.stack(bits)          # (2 x len(WAVELENGTHS)) x RINGS x ANGLES


def hamming(a, b) -> float:
    """The fractional Hamming distance of two (code, usable) pairs, smallest over the rotations."""
    (ca, ua), (cb, ub) = a, b
    best = 1.0
    for shift in range(-MAX_SHIFT, MAX_SHIFT + 1):
        cs, us = np.roll(cb, shift, axis=2), np.roll(ub, shift, axis=1)
        both = ua & us
        n = both.sum() * ca.shape[0]
        if n == 0:
            continue
        best = min(best, float(((ca != cs) & both[None]).sum() / n))
    return best


def template(image: np.ndarray, pupil: dict, iris: dict, highlight: np.ndarray = None):
    """(code, usable) of an image, from its pupil and iris boundaries (sidecar dicts: an "ellipse"
    when they have one, else "center" and "radius") and optionally its highlight mask (bool, HxW)."""
    sheet, bright = normalise(image, pupil, iris, highlight)
    # a bit near a highlight is unusable (the filter spreads it along the ring)
    usable = ~np.convolve(bright.ravel(), np.ones(9), "same").reshape(bright.shape).astype(bool)
    return code(sheet), usable
