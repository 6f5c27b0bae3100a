"""The compiled inner loop of the 2D paint model: iriscompile/eye/kernel.c, built by `make` into
iriscompile/eye/_kernel.so and loaded here with ctypes (no Python headers needed, and ctypes releases
the GIL during the call, so one thread per core runs it in parallel).

`composite.composite_fast` uses it when it is there and falls back to the same computation in
numpy when it is not (a plain `pip install`, or no C compiler). IRISCOMPILE_ENGINE=numpy forces
the fallback, IRISCOMPILE_ENGINE=kernel insists on the kernel (an error where it cannot load), and
any other value is an error: a typo must not silently choose an engine. Tests compare both
against `composite.composite`.

It also holds a catalog index's thumbnail scaling (`resize_u8`: OpenImageIO's resize, byte for
byte, faster), which catalog/gallery.py asks OpenImageIO for where the kernel does not load, and
inner loops of the seeded textures' generators (`polar_gather`, `box_blur_axis`, `warp_gather`,
`scatter_max`: the same bits as generators.py's numpy, which runs where the kernel does not load).
"""
from __future__ import annotations

import ctypes
import math
import os
from functools import lru_cache
from pathlib import Path
from typing import Optional

LIBRARY = Path(__file__).with_name("_kernel.so")
ABI = 7                         # IC_ABI in kernel.c
ENGINES = ("kernel", "numpy")   # IRISCOMPILE_ENGINE's values; unset or empty: the kernel where it loads


class Map(ctypes.Structure):
    _fields_ = [("values", ctypes.POINTER(ctypes.c_float)), ("w", ctypes.c_int), ("h", ctypes.c_int),
                ("cos_t", ctypes.c_double), ("sin_t", ctypes.c_double)]


class Layer(ctypes.Structure):
    _fields_ = [("first_map", ctypes.c_int), ("n_maps", ctypes.c_int), ("opacity", ctypes.c_double),
                ("colour", ctypes.c_double * 3), ("r_lo", ctypes.c_double), ("r_hi", ctypes.c_double),
                ("lift", ctypes.c_double), ("colour2", ctypes.c_double * 3)]


class Scene(ctypes.Structure):
    _fields_ = [("size", ctypes.c_int), ("radius", ctypes.c_double),
                ("clip_to_ring", ctypes.c_int), ("with_top", ctypes.c_int),
                ("limbus_r0", ctypes.c_double), ("limbus_r1", ctypes.c_double),
                ("limbus_colour", ctypes.c_double * 3),
                ("margin_width", ctypes.c_double),
                ("with_base", ctypes.c_int), ("base_map", ctypes.c_int),
                ("base_under", ctypes.c_double * 3), ("base_colour", ctypes.c_double * 3),
                ("paint_threshold", ctypes.c_double),
                ("sample_x", ctypes.POINTER(ctypes.c_float)), ("sample_y", ctypes.POINTER(ctypes.c_float)),
                ("edge", ctypes.POINTER(ctypes.c_float)),
                ("shift_x", ctypes.POINTER(ctypes.c_float)), ("shift_y", ctypes.POINTER(ctypes.c_float)),
                ("shift_r", ctypes.POINTER(ctypes.c_float)), ("base_lift", ctypes.c_double),
                ("light_x", ctypes.POINTER(ctypes.c_float)), ("light_y", ctypes.POINTER(ctypes.c_float)),
                ("light_r", ctypes.POINTER(ctypes.c_float)),
                ("sets", ctypes.c_int),
                ("base_under2", ctypes.c_double * 3), ("base_colour2", ctypes.c_double * 3)]


def engine_name() -> str:
    """What composite_fast runs on here: 'kernel' or 'numpy' (and why, for --version)."""
    return "kernel" if load() is not None else "numpy"


def why_not() -> Optional[str]:
    """Why composite_fast runs on numpy here, or None when it runs on the kernel."""
    from iriscompile.diagnostics import UserError

    asked = os.environ.get("IRISCOMPILE_ENGINE", "")
    if asked not in ENGINES + ("",):
        raise UserError(f"IRISCOMPILE_ENGINE={asked[:40]!r} is not an engine",
                        f"use {' or '.join(ENGINES)}, or leave it unset for the kernel where it is built")
    if asked == "numpy":
        return "IRISCOMPILE_ENGINE=numpy"
    reason = _unloadable()
    if reason is not None and asked == "kernel":
        raise UserError(f"IRISCOMPILE_ENGINE=kernel, but {reason}", "or unset it to use numpy")
    return reason


def _unloadable() -> Optional[str]:
    if not LIBRARY.exists():
        return f"{LIBRARY.name} is not built (run make)"
    try:
        lib = ctypes.CDLL(str(LIBRARY))
    except OSError as e:
        return f"cannot load {LIBRARY.name}: {e}"
    if lib.ic_abi() != ABI:
        return f"{LIBRARY.name} is stale (ABI {lib.ic_abi()}, want {ABI}): run make"
    return None


@lru_cache(maxsize=1)
def load():
    """The loaded library, or None when it is missing, stale or switched off."""
    if why_not() is not None:
        return None
    lib = ctypes.CDLL(str(LIBRARY))
    lib.ic_composite_rows.restype = ctypes.c_int
    lib.ic_composite_rows.argtypes = [
        ctypes.POINTER(Scene), ctypes.POINTER(Map), ctypes.c_int, ctypes.POINTER(Layer), ctypes.c_int,
        ctypes.c_int, ctypes.c_int,
        ctypes.POINTER(ctypes.c_float), ctypes.POINTER(ctypes.c_float), ctypes.POINTER(ctypes.c_float),
        ctypes.POINTER(ctypes.c_float), ctypes.POINTER(ctypes.c_float)]
    u8, f32, i32 = (ctypes.POINTER(t) for t in (ctypes.c_uint8, ctypes.c_float, ctypes.c_int))
    lib.ic_resize_u8.restype = ctypes.c_int
    lib.ic_resize_u8.argtypes = [u8, ctypes.c_int, ctypes.c_int, ctypes.c_int, u8, ctypes.c_int, ctypes.c_int,
                                 f32, i32, f32, i32, f32, ctypes.c_int, f32, f32, i32]
    lib.ic_polar_gather.restype = None
    lib.ic_polar_gather.argtypes = [f32, ctypes.POINTER(ctypes.c_int64), ctypes.POINTER(ctypes.c_int64), f32, f32,
                                    ctypes.c_long, f32]
    lib.ic_box_blur_axis.restype = ctypes.c_int
    lib.ic_box_blur_axis.argtypes = [f32, ctypes.c_int, ctypes.c_int, ctypes.c_int, ctypes.c_int, f32,
                                     ctypes.POINTER(ctypes.c_double)]
    lib.ic_warp_gather.restype = None
    lib.ic_warp_gather.argtypes = [f32, ctypes.c_int, ctypes.c_int, f32, ctypes.POINTER(ctypes.c_double)]
    lib.ic_scatter_max.restype = None
    lib.ic_scatter_max.argtypes = [f32, ctypes.POINTER(ctypes.c_int64), f32, ctypes.c_long]
    return lib


def _ptr(a, t):
    return a.ctypes.data_as(ctypes.POINTER(t))


def polar_gather(flat, i00, i10, wt, wr):
    """textures/generators.py polar_to_square's bilinear gather (kernel.c ic_polar_gather: the
    same float operations), or None where the kernel does not load (generators.py then does it
    in numpy). flat: the float32 canvas, raveled; the rest its cached tables (int64, float32)."""
    import numpy as np

    lib = load()
    if lib is None:
        return None
    out = np.empty(wt.shape, np.float32)
    lib.ic_polar_gather(_ptr(flat, ctypes.c_float), _ptr(i00, ctypes.c_int64), _ptr(i10, ctypes.c_int64),
                        _ptr(wt, ctypes.c_float), _ptr(wr, ctypes.c_float), wt.size, _ptr(out, ctypes.c_float))
    return out


def box_blur_axis(image, radius: int, axis: int):
    """textures/generators.py _box_blur_axis of a float32 H x W image (kernel.c ic_box_blur_axis:
    the same sums in double, in the same order), or None where the kernel does not load."""
    import numpy as np

    lib = load()
    if lib is None:
        return None
    src = np.ascontiguousarray(image, dtype=np.float32)
    h, w = src.shape
    out = np.empty_like(src)
    sums = np.empty((h + 2 * radius + 1) * w if axis == 0 else w + 2 * radius + 1, np.float64)
    if lib.ic_box_blur_axis(_ptr(src, ctypes.c_float), h, w, radius, axis, _ptr(out, ctypes.c_float),
                            _ptr(sums, ctypes.c_double)) != 0:
        raise ValueError(f"ic_box_blur_axis refused {h} x {w}, radius {radius}, axis {axis}")
    return out


def warp_gather(canvas, f):
    """textures/generators.py warp_around's gather and blend (kernel.c ic_warp_gather: numpy's
    types, float64 out), or None where the kernel does not load. canvas: float32 n_theta x n_rho;
    f: float32 of its shape, the row each pixel reads."""
    import numpy as np

    lib = load()
    if lib is None:
        return None
    flat = np.ascontiguousarray(canvas, dtype=np.float32)
    rows = np.ascontiguousarray(f, dtype=np.float32)
    out = np.empty(flat.shape, np.float64)
    lib.ic_warp_gather(_ptr(flat, ctypes.c_float), flat.shape[0], flat.shape[1], _ptr(rows, ctypes.c_float),
                       _ptr(out, ctypes.c_double))
    return out


def scatter_max(image, at, values) -> bool:
    """np.maximum.at(image, at, values) for a contiguous float32 image, `at` its flat indices
    (int64) and float32 values (kernel.c ic_scatter_max); False where the kernel does not load
    (nothing done: the caller does it in numpy)."""
    import numpy as np

    lib = load()
    if lib is None:
        return False
    at = np.ascontiguousarray(at, dtype=np.int64)
    values = np.ascontiguousarray(values, dtype=np.float32)
    lib.ic_scatter_max(_ptr(image, ctypes.c_float), _ptr(at, ctypes.c_int64), _ptr(values, ctypes.c_float), at.size)
    return True


def resize_u8(pixels, width: int, height: int):
    """8-bit pixels (H x W x C, C 1..4) made width x height as OpenImageIO's ImageBufAlgo.resize
    makes them with its default filter for a reduction (lanczos3), byte for byte (kernel.c's
    ic_resize_u8), in about an eighth of its time. None where the kernel does not load or the new
    size is larger on either axis (OpenImageIO then picks another filter): the caller asks
    OpenImageIO itself."""
    import numpy as np

    lib = load()
    src = np.ascontiguousarray(pixels, dtype=np.uint8)
    h, w, c = src.shape
    if lib is None or not (1 <= width <= w and 1 <= height <= h and 1 <= c <= 4):
        return None
    taps = 2 * math.ceil(3 * max(w / width, h / height)) + 3      # more than the kernel's rounding can ask
    wx, wy = np.empty(taps * width, np.float32), np.empty(taps * height, np.float32)
    fx, fy = np.empty(width, np.intc), np.empty(height, np.intc)
    pel = np.empty(width * c, np.float32)
    fsrc, xw_t, cols_t = np.empty(w * h * c, np.float32), np.empty(taps * width, np.float32), np.empty(taps * width, np.intc)
    out = np.empty((height, width, c), np.uint8)
    if lib.ic_resize_u8(_ptr(src, ctypes.c_uint8), w, h, c, _ptr(out, ctypes.c_uint8), width, height,
                        _ptr(wx, ctypes.c_float), _ptr(fx, ctypes.c_int),
                        _ptr(wy, ctypes.c_float), _ptr(fy, ctypes.c_int), _ptr(pel, ctypes.c_float), taps,
                        _ptr(fsrc, ctypes.c_float), _ptr(xw_t, ctypes.c_float), _ptr(cols_t, ctypes.c_int)) != 0:
        raise ValueError(f"ic_resize_u8 refused {w} x {h} x {c} -> {width} x {height}")
    return out
