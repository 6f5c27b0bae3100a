"""An iris camera's faults, applied to a finished render (a recipe's `sensor:` block, model.SensorSpec),
in the order light meets them:

    optics   defocus: a disc of the circle of confusion's diameter (px), on the linear radiance
             motion:  a line `motion_length` px long at `motion_angle` (the eye or the head moved
                      during the exposure), on the linear radiance
    exposure gain: the linear signal times `gain`, then `black` added: veiling glare and the sensor's
             black level lift every pixel, the black pupil too; what passes full scale clips there
    sensor   shot noise: a pixel at full scale collects `photons` photo-electrons, Poisson-distributed;
             read noise: Gaussian, `read_noise` electrons rms; then clipped to 0..full scale
    file     8-bit sRGB, then through a JPEG encoder at quality `jpeg` (and decoded back)

Each kernel is convolved with OpenImageIO (ImageBufAlgo.convolve, edges clamped); the noise comes from
numpy's PCG64 generator seeded with the spec's own seed and a stream per image (visible 0, NIR 1), so
an item's degraded image is the same on every build. JPEG goes through OpenImageIO's own libjpeg-turbo
writer. The installed OpenImageIO's JPEG 2000 writer (OpenJPEG) is lossless only (it offers no rate
or quality setting), so JPEG 2000 compression is not one of the faults.
"""
from __future__ import annotations

import math
import os
import tempfile
from dataclasses import asdict
from typing import Dict, List, Tuple

import numpy as np

from iriscompile.model import SensorSpec

STREAMS = {"image": 0, "nir": 1}     # one noise stream per picture of an item: they do not share noise
SUPERSAMPLE = 8                      # kernel cells are integrated on an 8 x 8 grid of sub-samples
NONE = SensorSpec()


def is_clean(spec: SensorSpec) -> bool:
    """Whether the spec changes nothing (the seed alone does not)."""
    return asdict(spec) | {"seed": 0} == asdict(NONE)


def disc_kernel(diameter: float) -> np.ndarray:
    """A disc of `diameter` px, each cell weighted by the share of it the disc covers; sums to 1."""
    n = 2 * int(math.ceil(diameter / 2)) + 1
    s = (np.arange(n * SUPERSAMPLE) + 0.5) / SUPERSAMPLE - n / 2
    yy, xx = np.meshgrid(s, s, indexing="ij")
    inside = (xx * xx + yy * yy <= (diameter / 2) ** 2).astype(np.float64)
    k = inside.reshape(n, SUPERSAMPLE, n, SUPERSAMPLE).mean(axis=(1, 3))
    return k / k.sum()


def line_kernel(length: float, angle: float) -> np.ndarray:
    """A line segment `length` px long through the centre at `angle` degrees (from +x towards +y,
    image down), one px wide, as the cells it crosses weighted by how much of it falls in each."""
    half = length / 2
    n = 2 * int(math.ceil(half + 0.5)) + 1
    m = max(1, int(math.ceil(length * SUPERSAMPLE)))          # sample points, at the middles of m equal parts
    t = (np.arange(m) + 0.5) / m - 0.5
    xs = t * length * math.cos(math.radians(angle)) + n / 2
    ys = t * length * math.sin(math.radians(angle)) + n / 2
    k = np.zeros((n, n))
    np.add.at(k, (np.clip(ys.astype(int), 0, n - 1), np.clip(xs.astype(int), 0, n - 1)), 1.0)
    return k / k.sum()


def convolve(linear: np.ndarray, kernel: np.ndarray) -> np.ndarray:
    """HxWxC float convolved with an odd-sized kernel (centred), edges clamped (OpenImageIO)."""
    import OpenImageIO as oiio
    from OpenImageIO import ImageBufAlgo

    n = kernel.shape[0]
    kb = oiio.ImageBuf(np.ascontiguousarray(kernel[..., None], dtype=np.float32))
    kb.set_origin(-(n // 2), -(n // 2))
    src = oiio.ImageBuf(np.ascontiguousarray(linear, dtype=np.float32))
    out = ImageBufAlgo.convolve(src, kb, False, nthreads=1)
    if out.has_error:                       # pragma: no cover - a float buffer and a kernel always convolve
        raise RuntimeError(out.geterror())
    return np.asarray(out.get_pixels(oiio.FLOAT), dtype=np.float64).reshape(linear.shape)


def jpeg_round_trip(srgb8: np.ndarray, quality: int, folder: str) -> np.ndarray:
    """8-bit levels (HxWxC floats 0..255) through OpenImageIO's JPEG writer at `quality` and back,
    by way of a hidden file in `folder` that is removed."""
    import OpenImageIO as oiio

    h, w, c = srgb8.shape
    fd, path = tempfile.mkstemp(prefix=".sensor-", suffix=".jpg", dir=folder)
    os.close(fd)
    try:
        spec = oiio.ImageSpec(w, h, c, oiio.UINT8)
        spec.attribute("Compression", f"jpeg:{int(quality)}")
        out = oiio.ImageOutput.create(path)
        if out is None or not out.open(path, spec):
            raise OSError(f"cannot write a JPEG: {oiio.geterror()}")
        out.write_image(np.ascontiguousarray(srgb8, dtype=np.uint8))
        out.close()
        buf = oiio.ImageBuf(path)
        px = buf.get_pixels(oiio.UINT8)
        if px is None or buf.has_error:
            raise OSError(f"cannot read back a JPEG: {buf.geterror()}")
        return np.asarray(px, dtype=np.float64).reshape(h, w, c)
    finally:
        os.unlink(path)


def degrade(srgb: np.ndarray, spec: SensorSpec, stream: str, folder: str) -> np.ndarray:
    """An sRGB-encoded render (HxWxC, 0..1) as the camera of `spec` records it: sRGB 0..1 on the
    8-bit levels (HxWxC). `stream` is "image" or "nir"; `folder` takes the JPEG's scratch file."""
    from iriscompile.colour.srgb import linear_to_srgb, srgb_to_linear

    px = np.asarray(srgb, dtype=np.float64)
    lin = srgb_to_linear(np.clip(px, 0.0, 1.0))
    if spec.defocus > 0:
        lin = convolve(lin, disc_kernel(spec.defocus))
    if spec.motion_length > 0:
        lin = convolve(lin, line_kernel(spec.motion_length, spec.motion_angle))
    lin = np.clip(lin * spec.gain + spec.black, 0.0, 1.0)
    if spec.photons > 0:
        rng = np.random.Generator(np.random.PCG64([spec.seed, STREAMS[stream]]))
        electrons = rng.poisson(lin * spec.photons).astype(np.float64)
        if spec.read_noise > 0:
            electrons += rng.normal(0.0, spec.read_noise, lin.shape)
        lin = np.clip(electrons / spec.photons, 0.0, 1.0)
    levels = np.round(linear_to_srgb(lin) * 255.0)
    if spec.jpeg > 0:
        levels = jpeg_round_trip(levels, spec.jpeg, folder)
    return levels / 255.0


def apply(spec: SensorSpec, pictures: List[Tuple[str, str, str]]) -> Dict[str, str]:
    """Each (render, clean, stream): the clean render moved to `clean` (its folders made), and the
    degraded picture written where the render was, as an 8-bit PNG. Returns {render: clean}."""
    from iriscompile.files.images import read_image
    from iriscompile.files.store import write_png

    out = {}
    for render, clean, stream in pictures:
        os.makedirs(os.path.dirname(os.path.abspath(clean)), exist_ok=True)
        px = read_image(render)[0]
        os.replace(render, clean)
        # the NIR camera's sensor is monochrome: its grey picture (stored as RGB) is one channel of
        # noise and one JPEG channel, written back as the render's channels; a colour picture, three
        mono = stream == "nir" or px.shape[2] < 3
        seen = degrade(px[..., :1] if mono else px[..., :3], spec, stream, os.path.dirname(os.path.abspath(render)))
        if mono:
            seen = np.repeat(seen, min(3, px.shape[2]), axis=2)
        write_png(render, seen, bits=8, metadata={
            "ImageDescription": f"iriscompile: {os.path.basename(clean)} through the sensor faults of its "
                                f"recipe's `sensor:` block (the item's sidecar lists them)"})
        out[render] = clean
    return out


def describe(spec: SensorSpec, clean: Dict[str, str], folder: str) -> Dict:
    """The sidecar's record of the faults an item's pictures went through, and where the clean
    renders are (relative to the sidecar's folder `folder`)."""
    d = asdict(spec)
    d["clean"] = {os.path.relpath(os.path.abspath(r), folder): os.path.relpath(os.path.abspath(c), folder)
                  for r, c in sorted(clean.items())}
    d["order"] = "defocus, motion, gain and black level (clipped), shot noise + read noise, 8-bit sRGB, JPEG"
    d["units"] = {"defocus": "px (circle of confusion diameter)", "motion_length": "px",
                  "motion_angle": "degrees from +x towards +y (image down)", "gain": "x linear signal", "black": "added to the linear signal, share of full scale",
                  "photons": "photo-electrons at full scale (0: no shot noise)", "read_noise": "electrons rms",
                  "jpeg": "JPEG quality (0: not compressed)"}
    return d
