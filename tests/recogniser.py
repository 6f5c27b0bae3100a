"""A small iris recogniser for the tests (numpy only), in the manner of Daugman's:

1. rubber-sheet normalisation: the iris between the pupil's and the iris's circles (from a render's
   ground truth) sampled on a polar grid, linear in radius from the pupil's edge to the limbus;
2. a phase code: each ring of the normalised iris filtered along the angle by log-Gabor filters at
   a few scales, the signs of the real and imaginary parts as bits;
3. the fractional Hamming distance between two codes over the bits both images can use (not in a
   highlight), the smallest over a search of rotations.

Independent irises give distances near 0.5; the same iris far less. It knows nothing of how the
renders were made: it sees pixels and circles, as a deployed recogniser does.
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


def normalise(image: np.ndarray, pupil: dict, iris: dict):
    """The rubber sheet: RINGS x ANGLES samples of the grey image, and which of them lie in a
    specular highlight (too bright to be paint)."""
    g = grey(image)
    t = np.linspace(0, 2 * np.pi, ANGLES, endpoint=False)
    s = np.linspace(INNER, OUTER, RINGS)[:, None]
    (px, py), pr = pupil["center"], pupil["radius"]
    (ix, iy), ir = iris["center"], iris["radius"]
    # image y grows downwards; the angle runs anticlockwise as seen
    inner_x, inner_y = px + pr * np.cos(t), py - pr * np.sin(t)
    outer_x, outer_y = ix + ir * np.cos(t), iy - ir * np.sin(t)
    x = inner_x + s * (outer_x - inner_x)
    y = inner_y + s * (outer_y - inner_y)
    sheet = bilinear(g, x, y)
    highlight = sheet > np.percentile(sheet, 50) + 4 * (np.percentile(sheet, 75) - np.percentile(sheet, 25) + 1e-3)
    return sheet, highlight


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


def template(image: np.ndarray, pupil: dict, iris: dict):
    sheet, highlight = normalise(image, pupil, iris)
    # a bit near a highlight is unusable (the filter spreads it along the ring)
    usable = ~np.convolve(highlight.ravel(), np.ones(9), "same").reshape(highlight.shape).astype(bool)
    return code(sheet), usable
