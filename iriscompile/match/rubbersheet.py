"""The iris unwrapped (Daugman's rubber sheet) and which of its pixels are iris: catch-lights,
eyelids and lashes masked.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Optional, Tuple

import numpy as np

from iriscompile.match.photograph import ANGLE_BINS, Circle, HIGHLIGHT_L, RHO_BINS, RHO_RANGE
from iriscompile.match.detect import sample



# 4. The unwrapped annulus


def rho_centres(bins: int = RHO_BINS) -> np.ndarray:
    lo, hi = RHO_RANGE
    return lo + (np.arange(bins) + 0.5) * (hi - lo) / bins


def stretch(theta: np.ndarray, axes: Optional[Tuple[float, float, float]]) -> np.ndarray:
    """Along unwrap angles theta, the radius of an ellipse of `axes`' shape (a, b, the angle of a
    in degrees, image axes: y down) and of radius 1 as a circle of the same area; 1 without axes."""
    if axes is None:
        return np.ones_like(theta)
    a, b, angle = axes
    q = math.sqrt(b / a)
    t = -theta - math.radians(angle)       # unwrap angles turn up first, image angles down
    return 1.0 / np.sqrt((q * np.cos(t)) ** 2 + (np.sin(t) / q) ** 2)


def unwrap_coordinates(pupil: Circle, iris: Circle, bins: int = RHO_BINS, angles: int = ANGLE_BINS,
                       axes: Optional[Tuple[float, float, float]] = None) -> Tuple[np.ndarray, np.ndarray]:
    """Pixel coordinates (x, y) of the rubber sheet's samples, bins x angles. With `axes` (an
    off-axis eye's limbus ellipse: a, b, angle in degrees), the pupil and the limbus are ellipses
    of that shape with the circles' areas."""
    rho = rho_centres(bins)[:, None]
    theta = (np.arange(angles) + 0.5) * 2 * np.pi / angles
    k = stretch(theta, axes)[None, :]
    ct, st = np.cos(theta)[None, :] * k, np.sin(theta)[None, :] * k
    x = (1 - rho) * (pupil.x + pupil.r * ct) + rho * (iris.x + iris.r * ct)
    y = (1 - rho) * (pupil.y - pupil.r * st) + rho * (iris.y - iris.r * st)
    return x, y


def unwrap(image: np.ndarray, pupil: Circle, iris: Circle, bins: int = RHO_BINS,
           angles: int = ANGLE_BINS, axes: Optional[Tuple[float, float, float]] = None) -> Tuple[np.ndarray, np.ndarray]:
    """Rubber sheet: (bins x angles x C) samples from the pupil's edge (row 0) to the limbus, and
    whether each lies inside the image. Angle 0 is to the right, counter-clockwise (up first)."""
    x, y = unwrap_coordinates(pupil, iris, bins, angles, axes)
    return sample(image, x, y)


def disc_circles(size: int, pupil_ratio: float) -> Tuple[Circle, Circle]:
    """The circles of a flattened disc: the iris spans the image."""
    c = size / 2
    return Circle(c, c, c * pupil_ratio), Circle(c, c, c)


# ---------------------------------------------------------------------------------------------
# 5. What is iris


KMEANS_RESTARTS = 6        # k-means starts: the lightness quantiles, then seeded k-means++ draws
KMEANS_ITERATIONS = 100    # Lloyd's steps at most per start (a start stops when no label changes)


def _lloyd(points: np.ndarray, centres: np.ndarray, iterations: int) -> Tuple[np.ndarray, np.ndarray, float]:
    """Lloyd's steps from the given centres: (centres, labels, mean squared distance)."""
    centres = centres.copy()
    labels = np.full(len(points), -1, np.intp)
    for _ in range(iterations):
        d = ((points[:, None, :] - centres[None, :, :]) ** 2).sum(axis=2)
        new = np.argmin(d, axis=1)
        if np.array_equal(new, labels):
            break
        labels = new
        for j in range(len(centres)):
            members = points[labels == j]
            if len(members):
                centres[j] = members.mean(axis=0)
    d = ((points[:, None, :] - centres[None, :, :]) ** 2).sum(axis=2)
    labels = np.argmin(d, axis=1)
    return centres, labels, float(d[np.arange(len(points)), labels].mean())


def _plus_plus(points: np.ndarray, k: int, rng: np.random.Generator) -> np.ndarray:
    """k-means++ seeds: each next centre drawn with probability its squared distance to the nearest."""
    centres = [points[rng.integers(len(points))]]
    nearest = ((points - centres[0]) ** 2).sum(axis=1)
    for _ in range(1, k):
        total = float(nearest.sum())
        pick = rng.integers(len(points)) if total <= 0 else rng.choice(len(points), p=nearest / total)
        centres.append(points[pick])
        nearest = np.minimum(nearest, ((points - points[pick]) ** 2).sum(axis=1))
    return np.array(centres, dtype=points.dtype)


def kmeans(points: np.ndarray, k: int, iterations: int = KMEANS_ITERATIONS,
           restarts: int = KMEANS_RESTARTS) -> Tuple[np.ndarray, np.ndarray]:
    """Deterministic k-means: the partition with the least squared error of `restarts` starts (seeds
    spread along lightness, as sorted quantiles, then k-means++ draws from fixed seeds), each run by
    Lloyd's steps to convergence. One start alone fell into a poor local minimum on a small change:
    a render whose catch-light moved by a few pixels clustered its brown iris as (45.7, 26.0, 11.6,
    35.1) L* at a squared error of 172.5 instead of (33.9, 14.7, 33.4, 58.6) at 106.4, and match's
    dominant colours with it. Returns (centres, label of each point)."""
    k = max(1, min(k, len(points)))
    order = np.argsort(points[:, 0], kind="stable")
    starts = [points[order[((np.arange(k) + 0.5) * len(points) / k).astype(int)]]]
    rng = np.random.default_rng(0)
    starts += [_plus_plus(points, k, rng) for _ in range(restarts - 1)]
    best = None
    for seeds in starts:
        centres, labels, error = _lloyd(points, seeds, iterations)
        if best is None or error < best[2] - 1e-9:
            best = (centres, labels, error)
    return best[0], best[1]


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
        highlight = grow(highlight, 1) & halo | core
    highlight = grow(highlight, 2) & ~lidded
    ref &= ~highlight
    centres, _ = kmeans(lab[ref].reshape(-1, 3), 6)
    near = np.sqrt(((lab[..., None, :] - centres) ** 2).sum(axis=-1)).min(axis=-1)
    limit = max(14.0, 1.5 * float(np.percentile(near[ref], 98)))
    unlike = ok & ~highlight & (near > limit)
    eyelid = (_lids(unlike, ok) | lidded) if eyelids else lidded
    usable = ok & ~highlight & ~eyelid & ~grow(unlike, 1)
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


def grow(m: np.ndarray, n: int) -> np.ndarray:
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
