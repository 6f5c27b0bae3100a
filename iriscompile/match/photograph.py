"""A photograph of an eye in linear light (`read_photo`), its white balance (`white_gains`), and
what every stage of the reading shares: the circles (`Circle`), the zones of the iris and the
sizes the reading works at.

Coordinates are pixels, origin the top-left corner, x right, y down, pixel centres at +0.5 (as in
catalog/groundtruth.py). Colours are linear-light sRGB (Rec. 709 primaries, D65) unless a name
says `srgb`. The stages, each a module of this package: detect (pupil and limbus, Daugman's
integro-differential operator), rubbersheet (the annulus unwrapped, catch-lights, eyelids and
lashes masked), measure (zone colours, the radial profile and the dominant colours).
"""
from __future__ import annotations

import math
import os
from dataclasses import dataclass

import numpy as np

from iriscompile import numbers
from iriscompile.diagnostics import UserError
from iriscompile.colour.srgb import srgb_to_linear



# Zones of the iris along rho (0 at the pupillary margin, 1 at the limbus), after paper 2.2: the
# collarette divides the pupillary zone from the ciliary zone; the limbal ring is the painted dark
# border. The thirds are the coarse check the tests use.
ZONES = (("pupillary zone", 0.0, 0.22), ("collarette", 0.22, 0.40), ("ciliary zone", 0.40, 0.84),
         ("limbal ring", 0.84, 1.0))
THIRDS = (("inner third", 0.0, 1 / 3), ("middle third", 1 / 3, 2 / 3), ("outer third", 2 / 3, 1.0))

HIGHLIGHT_L = 90.0         # CIELAB lightness above which a bright spot can be a catch-light
MIN_USABLE = 0.30          # refuse a photo where less of the iris than this can be measured
WORK_SIZE = 320            # circles are searched on a copy at most this many pixels across
RHO_BINS = 40              # rows of the unwrapped annulus
ANGLE_BINS = 360           # columns: one a degree
RHO_RANGE = (0.03, 0.985)  # the unwrapped rows skip the very margins, where the circles blur
IRIS_DIAMETER_MM = 12.0    # the iris a photo's limbus is taken to be (the model's)
PUPIL_SEEN_GAIN = 1.14     # the pupil seen through the cornea, against the limbus: its apparent size over its painted size


def pupil_mm(ratio: float) -> float:
    """The painted pupil diameter (mm) of a photo's pupil/iris radius ratio."""
    return IRIS_DIAMETER_MM * ratio / PUPIL_SEEN_GAIN


def pupil_ratio(mm: float) -> float:
    """The photo's pupil/iris radius ratio of a painted pupil diameter (mm): pupil_mm's inverse."""
    return mm * PUPIL_SEEN_GAIN / IRIS_DIAMETER_MM


@dataclass(frozen=True)
class Circle:
    x: float
    y: float
    r: float

    def text(self) -> str:
        return f"{self.x:.1f},{self.y:.1f},{self.r:.1f}"

    def scaled(self, f: float) -> "Circle":
        return Circle(self.x * f, self.y * f, self.r * f)


def parse_circle(text: str) -> Circle:
    """'X,Y,R' in pixels (the command line's --pupil and --iris), parsed by numbers.py."""
    return Circle(*numbers.circle(text))



# ---------------------------------------------------------------------------------------------
# 1-2. The photograph in linear light, white-balanced
#
# Every photo is read here, and only here, the same guarded way: the name is opened (without
# blocking, so a FIFO cannot hang the open) and must be a regular file of bounded size before any
# decoder sees it; its header must declare a shape an eye photo has; the decoder's warnings
# (OpenImageIO's "Premature end of JPEG file") are errors; the EXIF orientation is applied, so X,Y
# and the circles are in the photo as it is shown; and it is converted a strip of rows at a time
# into the one float32 array returned (or, for `read_patch`, only the rows a patch needs).

PHOTO_SIDES = (16, 8192)    # pixels, each side
PHOTO_MAX_ASPECT = 4.0      # the longer side at most this many times the shorter (a phone shoots 16:9)
STRIP_ROWS = 256            # rows decoded at a time: at most 256 x 8192 x 4 float32 (32 MB) besides the output


def read_photo(path: str) -> np.ndarray:
    """HxWx3 float32 linear light, as the photo is shown (EXIF orientation applied), from any
    image OpenImageIO reads (8/16-bit, float). The file's colour space is honoured when it says
    linear (EXR, a tagged TIFF); anything else is sRGB. Raises UserError for anything else."""
    with _Photo(path, verify=True) as photo:
        out = np.empty(photo.shown_shape + (3,), np.float32)
        stored = _stored_view(out, photo.orientation)     # `out` seen in the file's own row order
        for y0 in range(0, photo.height, STRIP_ROWS):
            y1 = min(photo.height, y0 + STRIP_ROWS)
            stored[y0:y1] = photo.linear_rows(y0, y1)
        return out


def read_patch(path: str, x: float, y: float, radius: int = 3) -> np.ndarray:
    """What patch_colour(read_photo(path), x, y, radius) gives, reading only the rows the patch
    needs (`mix PHOTO@X,Y`: memory and time bounded by the patch, not the photo)."""
    with _Photo(path, verify=False) as photo:
        h, w = photo.shown_shape
        i, j = _pixel_index(x, y, w, h)
        x0, x1, y0, y1 = max(0, i - radius), min(w, i + radius + 1), max(0, j - radius), min(h, j + radius + 1)
        corners = [_shown_to_stored(photo.orientation, photo.width, photo.height, a, b)
                   for a in (x0, x1 - 1) for b in (y0, y1 - 1)]
        sx0, sx1 = min(c[0] for c in corners), max(c[0] for c in corners) + 1
        sy0, sy1 = min(c[1] for c in corners), max(c[1] for c in corners) + 1
        block = photo.linear_rows(sy0, sy1)[:, sx0:sx1]
        patch = _orient(block, photo.orientation)
        return np.median(patch.reshape(-1, 3), axis=0)


class _Photo:
    """An open, checked photo: its stored size, orientation, channels and colour space."""

    def __init__(self, path: str, verify: bool):
        self.path, self.verify = str(path), verify

    def __enter__(self) -> "_Photo":
        import OpenImageIO as oiio
        from iriscompile.files import imagefiles

        path = self.path
        try:
            self.fd = os.open(path, os.O_RDONLY | os.O_NONBLOCK | os.O_NOCTTY | getattr(os, "O_CLOEXEC", 0))
        except OSError as e:
            raise UserError(f"cannot read the photo {path}: {e.strerror}") from None
        try:
            self.name = f"/proc/self/fd/{self.fd}"
            try:
                imagefiles.check_regular(self.name)
                if self.verify:
                    with open(self.name, "rb") as f:
                        is_png = f.read(8) == imagefiles.PNG_SIGNATURE
                    if is_png:    # every chunk, CRC and the image data's length, a piece at a time
                        imagefiles.probe_png(self.name, verify=True)
            except imagefiles.ImageProblem as e:
                raise UserError(f"the photo {path} {e}") from None
            self.inp = oiio.ImageInput.open(self.name)
            if self.inp is None:
                raise UserError(f"cannot read {path} as an image", self._why(oiio.geterror()))
        except BaseException:
            os.close(self.fd)
            raise
        try:
            spec = self.inp.spec()
            self.width, self.height = spec.width, spec.height
            lo, hi = PHOTO_SIDES
            if not (lo <= spec.width <= hi and lo <= spec.height <= hi) or spec.depth > 1:
                raise UserError(f"{path} is {spec.width}x{spec.height} px; a photo must be {lo} to {hi} px a side")
            if max(spec.width, spec.height) > PHOTO_MAX_ASPECT * min(spec.width, spec.height):
                raise UserError(f"{path} is {spec.width}x{spec.height} px: not the shape of an eye photo",
                                f"the longer side may be at most {PHOTO_MAX_ASPECT:g} times the shorter; crop it")
            if not 1 <= spec.nchannels <= 16:
                raise UserError(f"{path} has {spec.nchannels} channels; a photo has 1 to 16")
            self.orientation = int(spec.getattribute("Orientation") or 1)
            if not 1 <= self.orientation <= 8:
                self.orientation = 1      # EXIF defines 1-8; anything else is shown as stored
            colour = [c for c in range(spec.nchannels) if c != spec.alpha_channel] or [0]
            self.colour = (colour[:3] if len(colour) >= 3 else colour[:1] * 3)
            self.channels = max(self.colour) + 1
            space = str(spec.getattribute("oiio:ColorSpace") or "").lower()
            self.linear = "linear" in space or space in ("scene_linear", "lin_rec709", "lin_srgb")
        except BaseException:
            self.__exit__()
            raise
        return self

    def __exit__(self, *exc) -> None:
        self.inp.close()
        os.close(self.fd)

    @property
    def shown_shape(self):
        return (self.width, self.height) if self.orientation >= 5 else (self.height, self.width)

    def _why(self, message: str) -> str:
        return _short((message or "").replace(self.name, self.path))

    def linear_rows(self, y0: int, y1: int) -> np.ndarray:
        """Stored rows y0..y1-1 as float32 linear RGB; a decoder warning is an error."""
        import OpenImageIO as oiio

        px = self.inp.read_scanlines(y0, y1, 0, 0, self.channels, oiio.FLOAT)
        err = self.inp.geterror()
        if px is None or err:
            raise UserError(f"cannot read the pixels of {self.path}", self._why(err) or "the decoder failed")
        px = np.asarray(px, np.float32).reshape(y1 - y0, self.width, self.channels)[..., self.colour]
        px = np.nan_to_num(px, nan=0.0, posinf=1.0, neginf=0.0)
        if self.linear:
            return np.clip(px, 0.0, None)
        return srgb_to_linear(px).astype(np.float32)


# EXIF orientation (1-8): how the stored rows are turned to show the photo. _orient turns stored
# pixels to shown ones; _stored_view is its inverse as a view (writing into it fills the shown
# array); _shown_to_stored maps one shown pixel to its stored one (W, H: the stored size).

def _orient(a: np.ndarray, o: int) -> np.ndarray:
    return {1: lambda: a, 2: lambda: a[:, ::-1], 3: lambda: a[::-1, ::-1], 4: lambda: a[::-1],
            5: lambda: a.transpose(1, 0, 2), 6: lambda: np.rot90(a, -1),
            7: lambda: np.rot90(a, -1)[::-1], 8: lambda: np.rot90(a, 1)}[o]()


def _stored_view(d: np.ndarray, o: int) -> np.ndarray:
    return {1: lambda: d, 2: lambda: d[:, ::-1], 3: lambda: d[::-1, ::-1], 4: lambda: d[::-1],
            5: lambda: d.transpose(1, 0, 2), 6: lambda: np.rot90(d, 1),
            7: lambda: np.rot90(d[::-1], 1), 8: lambda: np.rot90(d, -1)}[o]()


def _shown_to_stored(o: int, W: int, H: int, x: int, y: int):
    return {1: (x, y), 2: (W - 1 - x, y), 3: (W - 1 - x, H - 1 - y), 4: (x, H - 1 - y), 5: (y, x),
            6: (y, H - 1 - x), 7: (W - 1 - y, H - 1 - x), 8: (W - 1 - y, x)}[o]


def _short(message: str) -> str:
    return (message or "").strip().splitlines()[0][:200] if message else ""


def _pixel_index(x: float, y: float, w: int, h: int):
    if not (math.isfinite(x) and math.isfinite(y)):
        raise UserError(f"the pixel {x:g},{y:g} is not a pixel of the {w}x{h} image")
    i, j = int(math.floor(x)), int(math.floor(y))
    if not (0 <= i < w and 0 <= j < h):
        raise UserError(f"the pixel {x:g},{y:g} is outside the {w}x{h} image")
    return i, j


def patch_colour(image: np.ndarray, x: float, y: float, radius: int = 3) -> np.ndarray:
    """The median linear colour of a small square around pixel (x, y)."""
    h, w = image.shape[:2]
    i, j = _pixel_index(x, y, w, h)
    patch = image[max(0, j - radius):j + radius + 1, max(0, i - radius):i + radius + 1].reshape(-1, 3)
    return np.median(patch, axis=0)


def white_gains(reference: np.ndarray) -> np.ndarray:
    """Per-channel gains that make a grey or white reference neutral and keep its luminance:
    a grey card of unknown reflectance fixes the colour cast, not the exposure."""
    ref = np.asarray(reference, np.float64)
    if ref.min() <= 1e-4:
        raise UserError("the white reference is black in at least one channel", "name a pixel of a grey or white card")
    if ref.max() >= 0.995:
        raise UserError("the white reference is clipped", "name a grey card, or a white one that is not overexposed")
    luminance = float(np.dot([0.2126, 0.7152, 0.0722], ref))
    return (luminance / ref).astype(np.float32)


# ---------------------------------------------------------------------------------------------
