"""The contact sheet of `match --sheet`: the photo and the recipe's render from the same (front) view,
each cut to the iris with the circles found drawn on it and labelled with its pattern's alignment;
the two unwrapped annuli (photo above, render below, what was masked shown grey) labelled with each
one's radial energy share (both figures from measure.orientation_energy); and one swatch per zone
and dominant colour, the photo's on the left, the render's on the right, with their CIEDE2000.

When no eye is found, the sheet is instead the photo with a labelled pixel grid (`grid_sheet`): the
points that --limbus takes are read off it, in an image viewer that shows no coordinates too."""
from __future__ import annotations

from typing import List, Tuple

import numpy as np

from iriscompile.files import images, store

from iriscompile.colour import srgb
from iriscompile.match import detect
from iriscompile.match import measure
from iriscompile.colour.mixing import delta_e, linear_to_lab

FRAME = 200
SHORT = {"pupillary zone": "pupillary", "ciliary zone": "ciliary", "limbal ring": "limbal ring",
         "inner third": "inner 1/3", "middle third": "middle 1/3", "outer third": "outer 1/3"}


def crop_to_iris(image: np.ndarray, reading: measure.Reading, size: int = FRAME) -> np.ndarray:
    """A square 2.4 iris radii across round the iris, resampled to size px, circles drawn (sRGB)."""
    iris, pupil = reading.detection.iris, reading.detection.pupil
    half = 1.2 * iris.r
    t = (np.arange(size) + 0.5) / size * 2 * half - half
    x = iris.x + t[None, :]
    y = iris.y + t[:, None]
    px, inside = detect.sample(image, np.broadcast_to(x, (size, size)), np.broadcast_to(y, (size, size)))
    out = srgb.linear_to_srgb(np.where(inside[..., None], px, 0.0))
    scale = size / (2 * half)
    for c, colour in ((pupil, (1.0, 0.85, 0.1)), (iris, (0.2, 1.0, 0.4))):
        a = np.linspace(0, 2 * np.pi, 720)
        cx = ((c.x - iris.x + half) * scale + c.r * scale * np.cos(a)).astype(int)
        cy = ((c.y - iris.y + half) * scale + c.r * scale * np.sin(a)).astype(int)
        ok = (cx >= 0) & (cx < size) & (cy >= 0) & (cy < size)
        out[cy[ok], cx[ok]] = colour
    return out.astype(np.float32)


def annuli(photo: measure.Reading, render: measure.Reading, size: int = FRAME) -> np.ndarray:
    """Photo's unwrapped annulus above the render's, masked samples grey (sRGB, size x size)."""
    halves = []
    for r in (photo, render):
        a = srgb.linear_to_srgb(r.annulus)
        a = np.where(r.mask.usable[..., None], a, 0.5)
        rows = (np.arange(size // 2) * a.shape[0] // (size // 2))
        cols = (np.arange(size) * a.shape[1] // size)
        halves.append(a[rows][:, cols][::-1])    # the limbus at the top, as the eye is seen from above
    return np.concatenate(halves, axis=0).astype(np.float32)


def swatch(left, right, size: int = FRAME) -> np.ndarray:
    out = np.empty((size, size, 3), np.float32)
    out[:, : size // 2] = srgb.linear_to_srgb(np.asarray(left))
    out[:, size // 2:] = srgb.linear_to_srgb(np.asarray(right))
    return out


def frames_and_labels(photo_image, photo: measure.Reading, best) -> Tuple[List[np.ndarray], List[str]]:
    render = best.reading
    frames = [crop_to_iris(photo_image, photo), crop_to_iris(best.image, render), annuli(photo, render)]
    pm, rm = photo.measurement, render.measurement
    # the pattern's statistic (measure.orientation_energy) for the unwrapped pair
    # short enough for a frame's width (images.contact_sheet cuts longer labels)
    labels = [f"photo align {pm.alignment:.2f}", f"render align {rm.alignment:.2f}",
              f"radial {pm.radial_share:.2f}|{rm.radial_share:.2f}"]
    for z in list(pm.zones) + list(pm.thirds):
        a = pm.zones.get(z, pm.thirds.get(z))
        b = rm.zones.get(z, rm.thirds.get(z))
        frames.append(swatch(a, b))
        labels.append(f"{SHORT.get(z, z)} {float(delta_e(linear_to_lab(a), linear_to_lab(b))):.1f}")
    for i, d in enumerate(pm.dominant):
        if not rm.dominant:
            break
        near = min(rm.dominant, key=lambda g: float(delta_e(d.lab, g.lab)))
        frames.append(swatch(d.linear, near.linear))
        labels.append(f"colour {i + 1} {d.coverage:.0%}: {float(delta_e(d.lab, near.lab)):.1f}")
    return frames, labels


def _write(path: str, pixels: np.ndarray) -> None:
    from iriscompile.diagnostics import UserError

    try:
        store.write_png(path, pixels, metadata={"Software": "iriscompile match"})
    except OSError as e:
        raise UserError(str(e)) from None


def write_sheet(path: str, photo_image, photo: measure.Reading, best, title: str = "") -> None:
    frames, labels = frames_and_labels(photo_image, photo, best)
    _write(path, images.contact_sheet(frames, labels, columns=5,
                                      title=title + ": swatches photo | render, with their CIEDE2000"))


GRID_WIDTH = 1400                 # px: the grid sheet's longer side (a photo under 350 px: 4 times its own)
GRID_STEPS = (10, 20, 25, 50, 100, 200, 250, 500, 1000)   # photo px between grid lines
GRID_LINES = 12                   # about this many lines across the longer side


def grid_sheet(image: np.ndarray) -> np.ndarray:
    """The photo (linear light, as read) with a grid of lines every GRID_STEPS px of the photo,
    each labelled with its x or y along the top and left edges (sRGB, HxWx3)."""
    h, w = image.shape[:2]
    scale = min(4.0, GRID_WIDTH / max(h, w))     # a small photo enlarged, to point at its pixels
    sw, sh = max(1, int(round(w * scale))), max(1, int(round(h * scale)))
    xs = (np.arange(sw) + 0.5) / scale
    ys = (np.arange(sh) + 0.5) / scale
    px, _ = detect.sample(image, np.broadcast_to(xs[None, :], (sh, sw)), np.broadcast_to(ys[:, None], (sh, sw)))
    if px.ndim == 2:
        px = np.repeat(px[..., None], 3, axis=2)
    out = srgb.linear_to_srgb(np.clip(px[..., :3], 0, None)).astype(np.float32)
    step = next((s for s in GRID_STEPS if max(h, w) / s <= GRID_LINES), GRID_STEPS[-1])
    fontsize = max(11, min(18, int(step * scale * 0.3)))
    labels = []
    line = np.array([1.0, 1.0, 0.6], np.float32)
    for v in range(step, w, step):
        c = int(v * scale)
        out[:, c] = 0.55 * out[:, c] + 0.45 * line
        labels.append((c + 3, fontsize + 2, str(v)))
    for v in range(step, h, step):
        r = int(v * scale)
        out[r, :] = 0.55 * out[r, :] + 0.45 * line
        labels.append((3, r - 3, str(v)))
    return images.with_text(out, labels, fontsize)


def write_grid_sheet(path: str, photo_image: np.ndarray) -> None:
    _write(path, grid_sheet(photo_image))
