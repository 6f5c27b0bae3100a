"""Image helpers on OpenImageIO: sRGB encoding, reading with metadata, and a labelled contact
sheet of frames (the progression, paper Figure 9). Writing is store.py's.

Every function here is self-contained: it takes numpy arrays or file names and returns arrays or
writes one file; nothing depends on the recipe or scene types.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
import os
from typing import Dict, Optional, Sequence, Tuple, Union

import numpy as np


FONT_CANDIDATES = (
    "/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf",
    "/usr/share/fonts/dejavu/DejaVuSans.ttf",
    "DejaVuSans",
    "DroidSans",
)
MM_PER_INCH = 25.4


# ---------------------------------------------------------------------------------------------
# Reading and writing


def read_image(path: Union[str, os.PathLike], *, unassociated: bool = True) -> Tuple[np.ndarray, Dict[str, object]]:
    """Pixels as float32 HxWxC in 0..1 *as stored* (no colour conversion; alpha left straight
    when `unassociated`), and the file's metadata as a dict (name -> value)."""
    import OpenImageIO as oiio

    config = oiio.ImageSpec()
    if unassociated:
        config.attribute("oiio:UnassociatedAlpha", 1)
    buf = oiio.ImageBuf(str(path), 0, 0, config)
    if buf.has_error:
        raise OSError(f"cannot read {path}: {buf.geterror().strip()}")
    px = buf.get_pixels(oiio.FLOAT)
    if px is None or buf.has_error:
        raise OSError(f"cannot read {path}: {buf.geterror().strip()}")
    px = np.asarray(px, dtype=np.float32)
    if px.ndim == 2:
        px = px[..., None]
    spec = buf.spec()
    meta = {a.name: a.value for a in spec.extra_attribs}
    return px, meta


# PNG writing is the store's (store.write_png, store.PngWriter): one writer, verified, atomic.


def dpi_of(meta: Dict[str, object]) -> Optional[float]:
    """The DPI a file's metadata states (XResolution in ResolutionUnit), or None."""
    x = meta.get("XResolution")
    if x is None:
        return None
    unit = str(meta.get("ResolutionUnit", "in")).lower()
    x = float(x)
    if unit in ("cm", "centimeter", "3"):
        return x * 2.54
    if unit in ("in", "inch", "2"):
        return x
    if unit in ("m", "meter"):
        return x * 0.0254
    return None


# ---------------------------------------------------------------------------------------------
# Contact sheet


def find_font() -> str:
    """A TrueType font OIIO's render_text can use (DejaVu Sans from fonts-dejavu-core)."""
    for f in FONT_CANDIDATES:
        if os.path.isabs(f):
            if os.path.isfile(f):
                return f
        else:
            return f
    return ""


@dataclass(frozen=True)
class SheetLayout:
    """Where a contact sheet puts things (pixels, origin top left): one place for the sums, used by
    contact_sheet and by whoever reads a frame back."""
    columns: int
    rows: int
    frame_w: int
    frame_h: int
    gap: int
    fontsize: int
    label_height: int
    title_height: int

    @property
    def width(self) -> int:
        return self.columns * (self.frame_w + self.gap) + self.gap

    @property
    def height(self) -> int:
        return self.rows * (self.frame_h + self.label_height + self.gap) + self.gap + self.title_height

    def frame_origin(self, i: int) -> Tuple[int, int]:
        """(x, y) of frame i's top-left pixel."""
        row, col = divmod(i, self.columns)
        return (self.gap + col * (self.frame_w + self.gap),
                self.title_height + self.gap + row * (self.frame_h + self.label_height + self.gap))


def sheet_layout(n: int, frame_h: int, frame_w: int, *, columns: Optional[int] = None, gap: int = 8,
                 label_height: Optional[int] = None, title: str = "") -> SheetLayout:
    """The grid for n frames: with no `columns`, one row up to 6 frames, otherwise near square."""
    if columns is None:
        columns = n if n <= 6 else math.ceil(math.sqrt(n * 1.5))
    columns = max(1, min(columns, n))
    fontsize = max(11, min(22, frame_w // 10))
    label_height = label_height or int(fontsize * 1.8)
    return SheetLayout(columns, math.ceil(n / columns), frame_w, frame_h, gap, fontsize, label_height,
                       int(fontsize * 2.0) if title else 0)


def contact_sheet(frames: Sequence[np.ndarray], labels: Sequence[str], *, columns: Optional[int] = None,
                  gap: int = 8, label_height: Optional[int] = None, title: str = "",
                  background: Tuple[float, float, float] = (0.08, 0.08, 0.085),
                  text_colour: Tuple[float, float, float] = (0.92, 0.92, 0.9)) -> np.ndarray:
    """Lay out frames (HxWx3 or HxWx4, encoded 0..1, all the same size) in a grid with a label
    under each (and an optional title above); returns the sheet as HxWx3 float32 (same encoding).
    With no `columns`, one row up to 6 frames, otherwise a near-square grid."""
    import OpenImageIO as oiio

    if not frames:
        raise ValueError("no frames for the contact sheet")
    if len(labels) != len(frames):
        raise ValueError("one label per frame")
    fh, fw = frames[0].shape[:2]
    layout = sheet_layout(len(frames), fh, fw, columns=columns, gap=gap, label_height=label_height, title=title)
    columns, fontsize, label_height = layout.columns, layout.fontsize, layout.label_height
    title_h, cell_w, cell_h = layout.title_height, fw + gap, fh + label_height + gap
    width, height = layout.width, layout.height
    canvas = np.empty((height, width, 3), np.float32)
    canvas[:] = np.asarray(background, np.float32)
    bg = np.asarray(background, np.float32)
    for i, frame in enumerate(frames):
        f = np.asarray(frame, np.float32)
        if f.shape[:2] != (fh, fw):
            raise ValueError("all frames must have the same size")
        if f.ndim == 2:
            f = f[..., None]
        rgb = f[..., :3] if f.shape[2] >= 3 else np.repeat(f[..., :1], 3, axis=2)
        if f.shape[2] in (2, 4):        # straight alpha over the background
            a = f[..., -1:]
            rgb = rgb * a + bg * (1 - a)
        x, y = layout.frame_origin(i)
        canvas[y:y + fh, x:x + fw] = rgb
    buf = oiio.ImageBuf(oiio.ImageSpec(width, height, 3, oiio.FLOAT))
    buf.set_pixels(oiio.ROI(0, width, 0, height, 0, 1, 0, 3), canvas)
    font = find_font()
    if title:
        oiio.ImageBufAlgo.render_text(buf, gap, int(title_h * 0.75), title, fontsize, font, text_colour)
    for i, label in enumerate(labels):
        row, col = divmod(i, columns)
        x = gap + col * cell_w + fw // 2
        y = title_h + gap + row * cell_h + fh + int(label_height * 0.72)
        oiio.ImageBufAlgo.render_text(buf, x, y, _fit(label, fw, fontsize), fontsize, font, text_colour,
                                      alignx="center")
    out = buf.get_pixels(oiio.FLOAT)
    return np.asarray(out, np.float32).reshape(height, width, 3)


def with_text(pixels: np.ndarray, items: Sequence[Tuple[int, int, str]], fontsize: int,
              colour: Tuple[float, float, float] = (1.0, 1.0, 0.6)) -> np.ndarray:
    """pixels (HxWx3, encoded 0..1) with each (x, y, text) written at x, y (the text's baseline,
    left end), as the contact sheet writes its labels; returns a new HxWx3 float32 array."""
    import OpenImageIO as oiio

    h, w = pixels.shape[:2]
    buf = oiio.ImageBuf(oiio.ImageSpec(w, h, 3, oiio.FLOAT))
    buf.set_pixels(oiio.ROI(0, w, 0, h, 0, 1, 0, 3), np.ascontiguousarray(pixels[..., :3], np.float32))
    font = find_font()
    for x, y, text in items:
        oiio.ImageBufAlgo.render_text(buf, int(x), int(y), text, fontsize, font, colour)
    return np.asarray(buf.get_pixels(oiio.FLOAT), np.float32).reshape(h, w, 3)


def _fit(label: str, width_px: int, fontsize: int) -> str:
    """Shorten a label to about what fits under a frame (DejaVu Sans averages ~0.55 em)."""
    most = max(4, int(width_px / (fontsize * 0.56)))
    return label if len(label) <= most else label[: most - 1] + "…"
