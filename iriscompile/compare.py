"""Comparing a render with a golden image, with OpenImageIO.

A golden image passes when the RMS error over all channels is small *and* almost no pixel differs by
much: a few stray pixels on an edge (anti-aliasing) pass, a shifted texture or a wrong colour fails.
Pixel values are compared decoded (PNG bytes always differ: povray writes dates into them).
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Optional

from .diagnostics import UserError

# Defaults, documented in the README ("Golden images").
RMS_LIMIT = 0.01           # root mean square error, 0..1 per channel
PIXEL_LIMIT = 0.10         # a pixel "fails" when one channel differs by more than this
FAIL_FRACTION = 0.005      # at most this share of pixels may fail


@dataclass(frozen=True)
class Comparison:
    width: int
    height: int
    rms: float
    mean: float
    max: float
    psnr: float
    failed_pixels: int
    fail_fraction: float
    passed: bool

    def summary(self) -> str:
        verdict = "PASS" if self.passed else "FAIL"
        return (f"{verdict}: rms {self.rms:.5f} (limit {RMS_LIMIT}), mean {self.mean:.5f}, max {self.max:.4f}, "
                f"PSNR {self.psnr:.1f} dB, {self.failed_pixels} of {self.width * self.height} pixels "
                f"({100 * self.fail_fraction:.3f}%) differ by more than {PIXEL_LIMIT} "
                f"(limit {100 * FAIL_FRACTION:.2f}%)")


def _read(path: str):
    import OpenImageIO as oiio

    buf = oiio.ImageBuf(path)
    if buf.has_error or not buf.initialized:
        raise UserError(f"cannot read image {path}: {buf.geterror() or 'unknown format'}")
    return buf


def compare(image: str, golden: str, diff_out: Optional[str] = None, *, rms_limit: float = RMS_LIMIT,
            pixel_limit: float = PIXEL_LIMIT, fail_fraction: float = FAIL_FRACTION) -> Comparison:
    from OpenImageIO import ImageBufAlgo

    a, b = _read(image), _read(golden)
    sa, sb = a.spec(), b.spec()
    if (sa.width, sa.height) != (sb.width, sb.height):
        raise UserError(f"{image} is {sa.width}x{sa.height} but {golden} is {sb.width}x{sb.height}",
                        "render at the golden's size")
    if sa.nchannels != sb.nchannels:
        channels = min(sa.nchannels, sb.nchannels, 3)
        a = ImageBufAlgo.channels(a, tuple(range(channels)))
        b = ImageBufAlgo.channels(b, tuple(range(channels)))
    r = ImageBufAlgo.compare(a, b, pixel_limit, pixel_limit / 2)
    n = sa.width * sa.height
    fraction = r.nfail / n
    passed = r.rms_error <= rms_limit and fraction <= fail_fraction
    if diff_out:
        from . import store

        diff = ImageBufAlgo.absdiff(a, b)
        diff = ImageBufAlgo.mul(diff, 4.0)       # small differences made visible
        store.write_via(diff_out, lambda tmp: diff.write(tmp, "uint8"),
                        lambda tmp: store.verify_png(tmp, sa.width, sa.height) if tmp.lower().endswith(".png")
                        else store.verify_any(tmp))
    return Comparison(sa.width, sa.height, float(r.rms_error), float(r.meanerror), float(r.maxerror),
                      float(r.PSNR), int(r.nfail), fraction, passed)
