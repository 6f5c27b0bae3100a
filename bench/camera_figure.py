"""The README's iris-camera figure: for the first items of a built catalog with `sensor:` faults, the
clean NIR render, the picture after the faults, and the ground truth tinted over it (the index
page's mask thumbnail), one row per item, with the faults and the gaze written under each row.

    python bench/camera_figure.py CATALOG_DIR [-o docs/iris-camera.png] [--items 4] [--width 256]
"""
from __future__ import annotations

import argparse
import json
import os
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from iriscompile.catalog.gallery import MASK_TINTS, MASK_TINT_SHARE, _thumb, load_catalog_json  # noqa: E402
from iriscompile.compiler.labelscene import MASK_VALUES  # noqa: E402


def _fit(path: str, width: int) -> np.ndarray:
    """The picture at `width` px wide, its aspect kept (the gallery's thumbnail, cropped to it)."""
    sq = _thumb(path, width)
    rows = np.nonzero((np.abs(sq - 0.3) > 1e-6).any(axis=(1, 2)))[0]
    return sq[rows.min():rows.max() + 1] if rows.size else sq


def _tinted(picture: np.ndarray, mask: np.ndarray, highlight) -> np.ndarray:
    classes = np.round(mask[..., 0] * 255)
    out = picture.copy()
    layers = [(classes == MASK_VALUES[k], k) for k in MASK_TINTS if k != "highlight"]
    if highlight is not None:
        layers.append((highlight[..., 0] > 0.5, "highlight"))
    for where, key in layers:
        out[where] = (1 - MASK_TINT_SHARE) * out[where] + MASK_TINT_SHARE * np.array(MASK_TINTS[key], np.float32)
    return out


def caption(sc: dict) -> str:
    s, g = sc["sensor"], sc["gaze"]
    lids = f", lids {sc['lids']['upper']:+.1f}/{sc['lids']['lower']:+.1f} mm" if "lids" in sc else ""
    return (f"{sc['name']}: gaze {g['yaw']:+g}/{g['pitch']:+g} deg{lids}, iris {2 * sc['iris']['radius']:.0f} px, "
            f"usable iris {sc['quality']['measures']['usable_iris_area']:.0f}%\n"
            f"defocus {s['defocus']:g} px, motion {s['motion_length']:g} px at {s['motion_angle']:g} deg, gain "
            f"{s['gain']:g}, black {s.get('black', 0):g}, {s['photons']:g} e- full well + {s['read_noise']:g} e- read, JPEG {s['jpeg'] or 'none'}")


def main(argv=None) -> int:
    import OpenImageIO as oiio
    from iriscompile.files.images import find_font
    from iriscompile.files.store import write_png

    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("folder", metavar="CATALOG_DIR")
    ap.add_argument("-o", "--output", default="docs/iris-camera.png")
    ap.add_argument("--items", type=int, default=4)
    ap.add_argument("--width", type=int, default=256)
    a = ap.parse_args(argv)
    doc = load_catalog_json(a.folder)
    rows, captions = [], []
    for it in doc["items"][:a.items]:
        sc = json.loads((Path(a.folder) / it["sidecar"]).read_text(encoding="utf-8"))
        if "sensor" not in sc or not it.get("nir"):
            ap.error(f"{it['name']} has no sensor faults or no NIR render: build a catalog like iris-camera.yaml")
        base = os.path.dirname(os.path.join(a.folder, it["sidecar"]))
        clean = _fit(os.path.join(base, sc["sensor"]["clean"]["../" + it["nir"]]), a.width)
        seen = _fit(os.path.join(a.folder, it["nir"]), a.width)
        mask = _fit(os.path.join(a.folder, it["mask"]), a.width)
        hi = _fit(os.path.join(a.folder, it["highlight"]), a.width) if it.get("highlight") else None
        rows.append(np.concatenate([clean, seen, _tinted(seen, mask, hi)], axis=1))
        captions.append(caption(sc))
    gap, text_h = 6, 34
    w = rows[0].shape[1]
    h = sum(r.shape[0] + text_h + gap for r in rows) + gap
    canvas = np.full((h, w + 2 * gap, 3), 0.08, np.float32)
    y = gap
    for r in rows:
        canvas[y:y + r.shape[0], gap:gap + r.shape[1]] = r
        y += r.shape[0] + text_h + gap
    buf = oiio.ImageBuf(np.ascontiguousarray(canvas))
    y = gap
    for r, text in zip(rows, captions):
        y += r.shape[0]
        for k, line in enumerate(text.split("\n")):
            oiio.ImageBufAlgo.render_text(buf, gap, y + 13 + 15 * k, line, 12, find_font(), (0.9, 0.9, 0.86))
        y += text_h + gap
    write_png(a.output, np.asarray(buf.get_pixels(oiio.FLOAT)).reshape(canvas.shape))
    print(f"wrote {a.output}: {len(rows)} items of {a.folder}, clean NIR | after the faults | truth over it")
    for text in captions:
        print("  " + text.replace("\n", "; "))
    return 0


if __name__ == "__main__":
    sys.exit(main())
