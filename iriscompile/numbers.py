"""Numbers typed by a user (the command line's --white X,Y, --pupil/--iris X,Y,R, match's --limbus
X1,Y1,X2,Y2,... (and the circle through them), mix's PHOTO@X,Y
and rgb(R, G, B), every ranged option): the one parser. A number is plain decimal text (an
optional sign, digits, a point, an exponent) of at most MAX_CHARS characters, finite, and within
the bounds the caller gives; anything else is a NumberError whose message quotes at most
QUOTE_CHARS characters of what was typed (a 300-digit number is not echoed whole).

It sits at the bottom of the package so that every layer that reads such text (match's
photograph, the commands) shares it; commands/common.py turns it into argparse types.
"""
from __future__ import annotations

import math
import re
from typing import Optional, Tuple

import numpy as np

MAX_CHARS = 32                  # '-1234567.891e-05' and the like; a longer "number" is refused
QUOTE_CHARS = 40                # how much of a bad argument a message repeats
PIXEL_LIMIT = 1_000_000.0       # |x|, |y|, r in pixels: far beyond any photo (at most 8192 px a side)

_DECIMAL = re.compile(r"^[+-]?(?:\d+(?:\.\d*)?|\.\d+)(?:[eE][+-]?\d{1,3})?$")


class NumberError(ValueError):
    """What is wrong with a number the user typed, as one short sentence."""


def quote(text: str) -> str:
    """`text` in quotes for a message: at most QUOTE_CHARS characters, control characters escaped."""
    shown = text if len(text) <= QUOTE_CHARS else text[:QUOTE_CHARS - 3] + "..."
    return "'" + "".join(c if c.isprintable() else ascii(c)[1:-1] for c in shown) + "'"


def fmt(v: float) -> str:
    """A number for a message: short (%g), whatever its size."""
    return f"{v:g}"


def number(text: str, lo: float = -math.inf, hi: float = math.inf, *, what: str = "a number",
           integer: bool = False) -> float:
    """One number from text, finite and lo <= v <= hi (NaN, inf, '1.2.3', '0x10', '1_000' refused)."""
    t = text.strip()
    if len(t) > MAX_CHARS or not _DECIMAL.match(t) or (integer and not re.match(r"^[+-]?\d+$", t)):
        raise NumberError(f"{quote(text)} is not {'a whole number' if integer else what}")
    v = int(t) if integer else float(t)
    if not math.isfinite(v):
        raise NumberError(f"{quote(text)} is not a finite number")
    if not lo <= v <= hi:
        raise NumberError(f"{fmt(v)} is out of range ({fmt(lo)} to {fmt(hi)})")
    return v


def numbers(text: str, count: int, form: str, lo: float = -math.inf, hi: float = math.inf) -> Tuple[float, ...]:
    """`count` comma-separated numbers (e.g. form 'X,Y' or 'X,Y,R'), each as `number`."""
    parts = text.split(",")
    if len(parts) != count:
        raise NumberError(f"{quote(text)} is not {form} ({count} numbers separated by commas)")
    try:
        return tuple(number(p, lo, hi) for p in parts)
    except NumberError as e:
        raise NumberError(f"{quote(text)} is not {form}: {e}") from None


def pixel(text: str) -> Tuple[float, float]:
    """'X,Y' in pixels."""
    x, y = numbers(text, 2, "X,Y in pixels", -PIXEL_LIMIT, PIXEL_LIMIT)
    return x, y


def points(text: str, least: int, most: int) -> Tuple[Tuple[float, float], ...]:
    """'X1,Y1,X2,Y2,...' in pixels: from `least` to `most` points, each as `number`."""
    parts = text.split(",")
    if len(parts) % 2 or not least <= len(parts) // 2 <= most:
        raise NumberError(f"{quote(text)} is not {least} to {most} points X1,Y1,X2,Y2,... "
                          f"(pixels, separated by commas)")
    try:
        v = [number(p, -PIXEL_LIMIT, PIXEL_LIMIT) for p in parts]
    except NumberError as e:
        raise NumberError(f"{quote(text)} is not points X1,Y1,X2,Y2,...: {e}") from None
    return tuple(zip(v[0::2], v[1::2]))


def circle(text: str) -> Tuple[float, float, float]:
    """'X,Y,R' in pixels, R > 0."""
    x, y, r = numbers(text, 3, "X,Y,R in pixels", -PIXEL_LIMIT, PIXEL_LIMIT)
    if r <= 0:
        raise NumberError(f"{quote(text)}: the radius must be a positive number")
    return x, y, r


LIMBUS_POINTS = (3, 24)     # how many points --limbus takes
LIMBUS_MIN_SPAN = 8.0       # px: the points' spread at least this, or the circle is a guess
LIMBUS_OFF_CIRCLE = 0.08    # the points' RMS distance from their circle at most this share of its radius


def circle_fit(x: np.ndarray, y: np.ndarray, w: Optional[np.ndarray] = None) -> Tuple[float, float, float]:
    """The circle (cx, cy, r) through points x, y (weights w) in the least-squares sense of Kasa's
    algebraic fit: --limbus's points, and the real-photo finder's edge points."""
    if w is None:
        w = np.ones_like(x)
    a = np.stack([x, y, np.ones_like(x)], axis=1) * w[:, None]
    sol, *_ = np.linalg.lstsq(a, (x * x + y * y) * w, rcond=None)
    cx, cy = sol[0] / 2, sol[1] / 2
    return float(cx), float(cy), float(math.sqrt(max(sol[2] + cx * cx + cy * cy, 1e-9)))


def circle_through(text: str) -> Tuple[float, float, float]:
    """'X1,Y1,X2,Y2,X3,Y3[,...]': points on the limbus, read off the photo (the command line's
    --limbus), and the circle X, Y, R through them (least squares, Kasa's algebraic fit). Points on a
    line, bunched together or not on one circle are refused with what to do: a radius is hard to
    read off a photo, points on the iris's edge are not."""
    pts = np.array(points(text, *LIMBUS_POINTS), dtype=float)
    around = "give points round the iris's edge: on its left, right and lower side, say"
    mx, my = pts.mean(axis=0)
    span = float(np.hypot(pts[:, 0] - mx, pts[:, 1] - my).max())
    if span < LIMBUS_MIN_SPAN:
        raise NumberError(f"the points lie within {span:.1f} px of each other: {around}")
    x, y = pts[:, 0] - mx, pts[:, 1] - my
    a = np.stack([x, y, np.ones_like(x)], axis=1)
    if np.linalg.matrix_rank(a, tol=1e-6 * span) < 3:
        raise NumberError(f"the points lie on a line: {around}")
    cx, cy, r = circle_fit(x, y)
    # nearly straight points make a huge circle: no iris is wider than the largest photo
    if not 1.0 <= r <= PIXEL_LIMIT / 100:
        raise NumberError(f"the points lie nearly on a line (a circle of radius {r:.0f} px): {around}")
    off = float(np.sqrt(np.mean((np.hypot(x - cx, y - cy) - r) ** 2)))
    if off > LIMBUS_OFF_CIRCLE * r:
        raise NumberError(f"the points are not on one circle (they lie {off:.1f} px from the best one, of radius "
                          f"{r:.1f} px): give points on the limbus only, not on a lid's edge")
    return float(cx + mx), float(cy + my), r
