"""Image helpers on OpenImageIO: PNGs written atomically with metadata, sRGB encoding, and a
labelled contact sheet of frames (the progression, paper Figure 9).

Every function here is self-contained: it takes numpy arrays or file names and returns arrays or
writes one file; nothing depends on the recipe or scene types.
"""
from __future__ import annotations

import math
import os
import tempfile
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
# Colour encoding


def linear_to_srgb(x: np.ndarray) -> np.ndarray:
    """The sRGB transfer function (IEC 61966-2-1), on values clipped to 0..1; float32 stays float32
    (ample for 16-bit output, and 3x faster on a 1024 px disc), anything else is float64."""
    x = np.asarray(x)
    dtype = np.float32 if x.dtype == np.float32 else np.float64
    x = np.clip(x.astype(dtype, copy=False), dtype(0.0), dtype(1.0))
    curve = np.power(x, dtype(1.0 / 2.4))
    curve *= dtype(1.055)
    curve -= dtype(0.055)
    return np.where(x <= dtype(0.0031308), dtype(12.92) * x, curve)


def srgb_to_linear(x: np.ndarray) -> np.ndarray:
    x = np.clip(np.asarray(x, dtype=np.float64), 0.0, 1.0)
    return np.where(x <= 0.04045, x / 12.92, np.power((x + 0.055) / 1.055, 2.4))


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


def write_png(path: Union[str, os.PathLike], pixels: np.ndarray, *, bits: int = 8,
              metadata: Optional[Dict[str, object]] = None, dpi: Optional[float] = None,
              straight_alpha: bool = True) -> str:
    """Write HxWxC (C = 1..4) values in 0..1, already encoded (e.g. sRGB), to a PNG of 8 or 16 bits,
    atomically: a temporary file beside the target, renamed when complete. The options are
    PngWriter's."""
    px = np.asarray(pixels, dtype=np.float32)
    if px.ndim == 2:
        px = px[..., None]
    h, w, c = px.shape
    with PngWriter(path, w, h, c, bits=bits, metadata=metadata, dpi=dpi, straight_alpha=straight_alpha) as png:
        png.write_rows(0, px)
    return os.fspath(path)


class PngWriter:
    """A PNG written a band of rows at a time, top to bottom, atomically: into a temporary file
    beside the target, renamed over it by close() only when every row is in; on an error, or if
    the `with` block ends early, the temporary file is removed and the target is untouched. Lets a
    producer write the first rows while it computes the next (`flatten`).

    Rows are HxWxC values in 0..1, already encoded (e.g. sRGB). straight_alpha: the 4th channel is
    straight (unassociated) alpha, as PNG defines it; OIIO is told so ("oiio:UnassociatedAlpha" = 1)
    and writes the colours unchanged rather than dividing them by alpha. dpi: written as
    XResolution/YResolution with ResolutionUnit "in" (PNG's pHYs chunk). metadata: extra attributes
    written as PNG text chunks (numbers as text)."""

    def __init__(self, path: Union[str, os.PathLike], width: int, height: int, channels: int, *, bits: int = 8,
                 metadata: Optional[Dict[str, object]] = None, dpi: Optional[float] = None,
                 straight_alpha: bool = True):
        import OpenImageIO as oiio

        if bits not in (8, 16):
            raise ValueError("bits must be 8 or 16")
        self.path = os.fspath(path)
        self.width, self.height, self.channels = width, height, channels
        self.bits, self.rows_written = bits, 0
        spec = oiio.ImageSpec(width, height, channels, oiio.UINT16 if bits == 16 else oiio.UINT8)
        # Fast zlib, no row filters: 4x faster to write a 16-bit RGBA disc, and hardly larger.
        spec.attribute("png:compressionLevel", 1)
        spec.attribute("png:filter", 8)  # PNG_FILTER_NONE
        if channels == 4:
            spec.alpha_channel = 3
            if straight_alpha:
                spec.attribute("oiio:UnassociatedAlpha", 1)
        spec.attribute("oiio:ColorSpace", "sRGB")
        if dpi is not None:
            spec.attribute("XResolution", float(dpi))
            spec.attribute("YResolution", float(dpi))
            spec.attribute("ResolutionUnit", "in")
            spec.attribute("PixelAspectRatio", 1.0)
        for k, v in (metadata or {}).items():
            # PNG text chunks: OIIO's PNG writer silently drops numeric attributes, so write text.
            spec.attribute(k, v if isinstance(v, str) else (f"{v:.6g}" if isinstance(v, float) else str(v)))

        folder = os.path.dirname(os.path.abspath(self.path))
        if not os.path.isdir(folder):
            raise OSError(f"the output folder {folder} does not exist")
        fd, self.tmp = tempfile.mkstemp(prefix="." + os.path.basename(self.path) + ".", suffix=".tmp.png",
                                        dir=folder)
        os.close(fd)
        self.out = oiio.ImageOutput.create(self.tmp)
        if self.out is None or not self.out.open(self.tmp, spec):
            err = oiio.geterror() if self.out is None else self.out.geterror()
            self._discard()
            raise OSError(f"cannot write {self.path}: {err}")

    def write_rows(self, y: int, rows: np.ndarray) -> None:
        """Rows y .. y + len(rows) - 1; PNG is written in order, so y must follow the last row."""
        px = np.asarray(rows, dtype=np.float32)
        if px.ndim == 2:
            px = px[..., None]
        if y != self.rows_written or px.shape[1:] != (self.width, self.channels) or y + len(px) > self.height:
            raise ValueError(f"rows {y}..{y + len(px) - 1} of shape {px.shape} do not continue a "
                             f"{self.width}x{self.height}x{self.channels} image at row {self.rows_written}")
        top = 65535.0 if self.bits == 16 else 255.0
        data = np.clip(px, 0.0, 1.0)
        data *= top
        data = np.rint(data, out=data).astype(np.uint16 if self.bits == 16 else np.uint8)
        if not self.out.write_scanlines(y, y + len(data), 0, np.ascontiguousarray(data)):
            raise OSError(f"cannot write {self.path}: {self.out.geterror()}")
        self.rows_written += len(data)

    def close(self) -> None:
        """Finish the file and put it in place of the target (all rows must be in)."""
        if self.rows_written != self.height:
            self._discard()
            raise ValueError(f"{self.rows_written} of {self.height} rows written")
        ok = self.out.close()
        err = self.out.geterror() if not ok else ""
        self.out = None
        if not ok:
            self._discard()
            raise OSError(f"cannot write {self.path}: {err}")
        from .pipeline import publish
        try:
            publish(self.tmp, self.path)
        except BaseException:
            self._discard()
            raise

    def _discard(self) -> None:
        if self.out is not None:
            self.out.close()
            self.out = None
        try:
            os.unlink(self.tmp)
        except OSError:
            pass

    def __enter__(self) -> "PngWriter":
        return self

    def __exit__(self, kind, value, traceback) -> None:
        if kind is None:
            self.close()
        else:
            self._discard()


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
    n = len(frames)
    if columns is None:
        columns = n if n <= 6 else math.ceil(math.sqrt(n * 1.5))
    columns = max(1, min(columns, n))
    rows = math.ceil(n / columns)
    fontsize = max(11, min(22, fw // 10))
    label_height = label_height or int(fontsize * 1.8)
    title_h = int(fontsize * 2.0) if title else 0
    cell_w, cell_h = fw + gap, fh + label_height + gap
    width, height = columns * cell_w + gap, rows * cell_h + gap + title_h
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
        row, col = divmod(i, columns)
        x, y = gap + col * cell_w, title_h + gap + row * cell_h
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


def _fit(label: str, width_px: int, fontsize: int) -> str:
    """Shorten a label to about what fits under a frame (DejaVu Sans averages ~0.55 em)."""
    most = max(4, int(width_px / (fontsize * 0.56)))
    return label if len(label) <= most else label[: most - 1] + "…"
