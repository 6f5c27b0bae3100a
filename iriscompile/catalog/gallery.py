"""The index of a built catalog: a labelled contact sheet (sheet.png) and a static index.html.

Both read DIR/catalog.json (written by `catalog expand`). index.html is plain HTML and CSS with
relative links (recipe, image, NIR image, sidecar, mask, highlight mask, label render; annotations.json
when the build wrote it), so the folder can be copied or served as
it is; one inline script only counts the thumbnails that loaded (`data-loaded` on <body>), for the
headless-browser test.
"""
from __future__ import annotations

import html
import json
import math
import os
import re
from typing import Callable, Dict, List, Optional, Sequence, Tuple

import numpy as np

THUMB = 160


MAX_MANIFEST_BYTES = 64 * 1024 * 1024      # 100,000 items take about 40 MB
_ITEM_PATH = re.compile(r"^[a-z]+/[a-z0-9][a-z0-9._-]{0,79}\.(png|json|yaml)$")


def _no_constant(name: str):
    raise ValueError(f"{name} is not a number JSON allows")


def _bounded_int(text: str) -> int:
    if len(text.lstrip("-")) > 40:
        raise ValueError(f"a number of {len(text.lstrip('-'))} digits")
    return int(text)


def load_catalog_json(folder: str) -> Dict:
    """DIR/catalog.json, checked as a file from elsewhere: it is JSON of the shape `catalog
    expand` writes, every item name is a catalog item name, and every path in it is a plain
    relative path inside DIR (`images/NAME.png`), so that the index writes and links nothing
    outside DIR, whatever the file says. Any problem is one error naming the file (and its line)."""
    from iriscompile.lang.catalogspec import NAME
    from iriscompile.diagnostics import UserError

    path = os.path.join(folder, "catalog.json")
    if not os.path.isdir(folder):
        raise UserError(f"{folder} is not a folder", "give the folder `catalog expand` wrote")
    try:
        size = os.stat(path).st_size
        if size > MAX_MANIFEST_BYTES:
            raise UserError(f"{path} is larger than {MAX_MANIFEST_BYTES // (1024 * 1024)} MB")
        with open(path, "rb") as f:
            text = f.read(MAX_MANIFEST_BYTES + 1).decode("utf-8")
        doc = json.loads(text, parse_constant=_no_constant, parse_int=_bounded_int)
    except FileNotFoundError:
        raise UserError(f"{folder} has no catalog.json: it is not an expanded catalog",
                        "run `iriscompile catalog expand CATALOG.yaml -o DIR` first") from None
    except OSError as e:
        raise UserError(f"cannot read {path}: {e.strerror}") from None
    except UnicodeDecodeError:
        raise UserError(f"{path} is not UTF-8 text") from None
    except json.JSONDecodeError as e:
        raise UserError(f"{path}:{e.lineno}:{e.colno}: not valid JSON: {e.msg}",
                        "`catalog expand` writes it; expand again") from None
    except ValueError as e:          # NaN, Infinity, an integer of thousands of digits
        raise UserError(f"{path}: not valid catalog JSON: {e}", "`catalog expand` writes it; expand again") from None

    def bad(what: str):
        return UserError(f"{path}: {what}", "`catalog expand` writes this file; expand again")

    if not isinstance(doc, dict) or not isinstance(doc.get("items"), list):
        raise bad("expected an object with an 'items' list")
    if not doc["items"]:
        raise bad("it lists no items")
    for key in ("catalog", "source", "order", "description"):
        if not isinstance(doc.get(key, ""), str):
            raise bad(f"'{key}' must be text")
    if not isinstance(doc.get("axes", []), list) or not all(isinstance(a, str) for a in doc.get("axes", [])):
        raise bad("'axes' must be a list of names")
    seen = set()
    for k, it in enumerate(doc["items"], start=1):
        if not isinstance(it, dict):
            raise bad(f"item {k} is not an object")
        name = it.get("name")
        if not isinstance(name, str) or not NAME.match(name):
            raise bad(f"item {k}: {str(name)[:40]!r} is not a catalog item name (lower-case letters, digits, '.', '_', '-')")
        if name in seen:
            raise bad(f"item {k}: '{name}' is listed twice")
        seen.add(name)
        for key in ("image", "recipe", "sidecar", "mask") + OPTIONAL_FILES:
            v = it.get(key)
            if key in OPTIONAL_FILES and v is None:      # no NIR; a catalog.json from before highlights
                continue
            if not isinstance(v, str) or not _ITEM_PATH.match(v) or ".." in v:
                raise bad(f"item '{name}': {key} {str(v)[:60]!r} is not a path inside the catalog folder")
        if not isinstance(it.get("base", ""), str) or not isinstance(it.get("axes", {}), dict):
            raise bad(f"item '{name}': 'base' must be text and 'axes' an object")
        it.setdefault("base", "")
        it.setdefault("axes", {})
    doc.setdefault("catalog", "catalog")
    doc.setdefault("source", "")
    doc.setdefault("order", "")
    doc.setdefault("axes", [])
    return doc


OPTIONAL_FILES = ("nir", "highlight", "label")
SHORT = {"pupil_diameter": "pupil", "lighting": "light", "paints": "paint"}


def _axes_text(axes: Dict, short: bool = False) -> str:
    parts = []
    for k, v in axes.items():
        if short:
            k = SHORT.get(k, k)
        if isinstance(v, dict):
            v = "+".join(f"{a}>{b}" for a, b in sorted(v.items())) or "none"
        parts.append(f"{k} {v}")
    return ", ".join(parts)


def _thumb(path: str, size: int) -> np.ndarray:
    """An image scaled to size x size, RGB float 0..1 as stored (sRGB); grey if it is missing."""
    import OpenImageIO as oiio

    from iriscompile.files.imagefiles import ImageProblem, check_image

    try:       # a render from elsewhere: bounded and whole before it is decoded
        check_image(path, max_side=8192)
    except ImageProblem:
        return np.full((size, size, 3), 0.3, np.float32)
    buf = oiio.ImageBuf(path)
    if buf.has_error or not os.path.isfile(path):
        buf.geterror()
        return np.full((size, size, 3), 0.3, np.float32)
    # its aspect kept (a 640 x 480 iris camera's picture is not squeezed): fitted, centred on grey
    spec = buf.spec()
    w, h = spec.width, spec.height
    tw, th = (size, max(1, round(size * h / w))) if w >= h else (max(1, round(size * w / h)), size)
    out = np.full((size, size, 3), 0.3, np.float32)
    y0, x0 = (size - th) // 2, (size - tw) // 2
    out[y0:y0 + th, x0:x0 + tw] = _scaled(buf, tw, th)
    return out


def _scaled(buf, tw: int, th: int) -> np.ndarray:
    """buf's first three channels (a grey image's one, thrice) scaled to tw x th, float as
    OpenImageIO gives an 8-bit image's values (v * (1/255)). An 8-bit picture made smaller is
    scaled by the kernel (eye/kernel.py resize_u8: the same bytes as OpenImageIO's resize, ~8x
    cheaper: ~0.1 CPU-s an item's four thumbnails were); anything else by OpenImageIO."""
    import OpenImageIO as oiio
    from iriscompile.eye.kernel import resize_u8

    spec = buf.spec()
    grey = spec.nchannels < 3
    small = None
    if spec.format == oiio.UINT8 and (spec.x, spec.y, spec.full_x, spec.full_y) == (0, 0, 0, 0) \
            and (spec.full_width, spec.full_height, spec.depth) == (spec.width, spec.height, 1):
        first = 1 if grey else 3       # each channel is scaled alone: a grey one once, not thrice
        pixels = np.asarray(buf.get_pixels(oiio.UINT8)).reshape(spec.height, spec.width, spec.nchannels)
        small = resize_u8(pixels[..., :first], tw, th)
    if small is None:
        rgb = oiio.ImageBufAlgo.channels(buf, (0, 0, 0) if grey else (0, 1, 2))
        return np.asarray(oiio.ImageBufAlgo.resize(rgb, roi=oiio.ROI(0, tw, 0, th, 0, 1, 0, 3))
                          .get_pixels(oiio.FLOAT), np.float32).reshape(th, tw, 3)
    values = small.astype(np.float32) * np.float32(1 / 255)
    return np.repeat(values, 3, axis=2) if grey else values


# The mask thumbnail: each class of the sidecar's mask tinted over the item's picture (its NIR render
# when it has one: what an iris camera records), and the highlight mask over that.
MASK_TINTS = {"pupil": (0.95, 0.2, 0.2), "iris": (0.2, 0.9, 0.3), "sclera": (0.25, 0.45, 1.0),
              "eyelid": (0.8, 0.35, 0.95), "eyelash": (0.1, 0.95, 0.95), "highlight": (1.0, 0.9, 0.1)}
MASK_TINT_SHARE = 0.45


def _mask_thumb(folder: str, it: Dict, size: int, image: Optional[np.ndarray] = None) -> np.ndarray:
    """The item's picture with its truth classes tinted over it (MASK_TINTS), size x size (`image`:
    the thumbnail of its RGB image, already made, used when the item has no NIR render)."""
    from iriscompile.compiler.labelscene import MASK_VALUES

    if it.get("nir") or image is None:
        picture = _thumb(os.path.join(folder, it.get("nir") or it["image"]), size)
    else:
        picture = image
    classes = np.round(_thumb(os.path.join(folder, it["mask"]), size)[..., 0] * 255)
    out = picture.copy()
    layers = [(classes == MASK_VALUES[k], k) for k in MASK_TINTS if k != "highlight"]
    if it.get("highlight"):
        layers.append((_thumb(os.path.join(folder, it["highlight"]), size)[..., 0] > 0.5, "highlight"))
    for where, key in layers:
        out[where] = (1 - MASK_TINT_SHARE) * out[where] + MASK_TINT_SHARE * np.array(MASK_TINTS[key], np.float32)
    return out


def contact_sheet(folder: str, items: Sequence[Dict], title: str, size: int = THUMB,
                  columns: int = 0, thumb: Optional[Callable[[Dict], np.ndarray]] = None) -> np.ndarray:
    """Thumbnails in a grid, each with its name and its axes (two lines) under it. `thumb(item)`:
    the item's thumbnail, when the caller makes it (write_index, which writes it too)."""
    import OpenImageIO as oiio
    from iriscompile.files.images import find_font

    n = len(items)
    columns = columns or min(n, max(4, math.ceil(math.sqrt(n * 1.6))))
    rows = math.ceil(n / columns)
    gap, fs, small = 8, 13, 10
    label_h = fs + 2 * small + 14
    title_h = 30
    cw, ch = size + gap, size + label_h + gap
    width, height = columns * cw + gap, rows * ch + gap + title_h
    canvas = np.empty((height, width, 3), np.float32)
    canvas[:] = (0.08, 0.08, 0.085)
    for i, it in enumerate(items):
        r, c = divmod(i, columns)
        x, y = gap + c * cw, title_h + gap + r * ch
        canvas[y:y + size, x:x + size] = (thumb(it) if thumb is not None
                                          else _thumb(os.path.join(folder, it["image"]), size))
    buf = oiio.ImageBuf(oiio.ImageSpec(width, height, 3, oiio.FLOAT))
    buf.set_pixels(oiio.ROI(0, width, 0, height, 0, 1, 0, 3), canvas)
    font = find_font()
    oiio.ImageBufAlgo.render_text(buf, gap, 21, title, 16, font, (0.95, 0.95, 0.92))
    for i, it in enumerate(items):
        r, c = divmod(i, columns)
        x, y = gap + c * cw + size // 2, title_h + gap + r * ch + size
        oiio.ImageBufAlgo.render_text(buf, x, y + fs + 3, it["name"], fs, font, (0.95, 0.95, 0.9), alignx="center")
        lines = _wrap(f"{os.path.basename(it['base'])[:-5]}: {_axes_text(it['axes'], short=True)}", size, small)
        for k, line in enumerate(lines[:2]):
            oiio.ImageBufAlgo.render_text(buf, x, y + fs + 5 + (k + 1) * (small + 3), line, small, font,
                                          (0.7, 0.72, 0.72), alignx="center")
    return np.asarray(buf.get_pixels(oiio.FLOAT), np.float32).reshape(height, width, 3)


def _wrap(text: str, width_px: int, fontsize: int) -> List[str]:
    most = max(6, int(width_px / (fontsize * 0.55)))
    lines, line = [], ""
    for word in text.split(" "):
        if line and len(line) + 1 + len(word) > most:
            lines.append(line)
            line = word
        else:
            line = f"{line} {word}" if line else word
    lines.append(line)
    if len(lines) > 2:
        lines = lines[:2]
        lines[1] = lines[1][: most - 1] + "…"
    return [ln if len(ln) <= most else ln[: most - 1] + "…" for ln in lines]


def index_html(doc: Dict, sheet_names: Sequence[str] = ("sheet.png",), annotations: bool = False) -> str:
    """The page; `sheet_names`: its contact sheets (sheet_names()); `annotations`: link
    annotations.json (COCO), which the build writes beside it."""
    e = html.escape
    if len(sheet_names) == 1:
        sheets = f'Contact sheet: <a href="{e(sheet_names[0])}">{e(sheet_names[0])}</a>'
    else:
        sheets = (f"Contact sheets, {SHEET_ITEMS} items each: "
                  + ", ".join(f'<a href="{e(n)}">{e(n)}</a>' for n in sheet_names))
    cards = []
    for it in doc["items"]:
        links = [("recipe", it["recipe"]), ("image", it["image"])]
        if it.get("nir"):
            links.append(("NIR", it["nir"]))
        links += [("sidecar", it["sidecar"]), ("mask", it["mask"])]
        links += [(key, it[key]) for key in ("highlight", "label") if it.get(key)]
        axes = "".join(f"<dt>{e(k)}</dt><dd>{e(_axes_text({k: v}).split(' ', 1)[1])}</dd>"
                       for k, v in it["axes"].items())
        cards.append(
            f'<figure class="item" id="{e(it["name"])}">\n'
            f'  <a href="{e(it["image"])}"><img src="thumbs/{e(it["name"])}.png" width="{THUMB}" height="{THUMB}" '
            f'alt="{e(it["name"])}" class="thumb"></a>\n'
            f'  <a href="{e(it["mask"])}"><img src="thumbs/{e(it["name"])}-mask.png" width="{THUMB}" '
            f'height="{THUMB}" alt="{e(it["name"])} mask" class="mask"></a>\n'
            f'  <figcaption><b class="name">{e(it["name"])}</b> <span class="base">{e(os.path.basename(it["base"]))}</span>\n'
            f'  <dl>{axes}</dl>\n'
            f'  <nav>{" · ".join(f"<a href={chr(34)}{e(h)}{chr(34)}>{e(t)}</a>" for t, h in links)}</nav></figcaption>\n'
            f'</figure>')
    title = f"Catalog {doc['catalog']}"
    coco = ' and <a href="annotations.json">annotations.json</a> (COCO)' if annotations else ""
    return f"""<!DOCTYPE html>
<html lang="en">
<head>
<meta charset="utf-8">
<title>{e(title)}</title>
<style>
body {{ font-family: "DejaVu Sans", sans-serif; background: #161617; color: #e8e8e4; margin: 1.5em; }}
a {{ color: #9cc8ff; }}
main {{ display: grid; grid-template-columns: repeat(auto-fill, minmax(190px, 1fr)); gap: 14px; }}
figure.item {{ margin: 0; background: #222224; padding: 8px; border-radius: 6px; }}
figure.item img {{ display: block; margin: 0 auto 6px; background: #333; }}
figcaption {{ font-size: 12px; }}
.base {{ color: #999; }}
dl {{ display: grid; grid-template-columns: auto 1fr; gap: 0 6px; margin: 4px 0; color: #bbb; }}
dt {{ color: #888; }} dd {{ margin: 0; overflow-wrap: anywhere; }}
</style>
</head>
<body data-items="{len(doc['items'])}">
<h1>{e(title)}</h1>
<p>{e(doc.get('description') or '')} {len(doc['items'])} items from <code>{e(doc['source'])}</code>
(order: {e(doc['order'])}; axes: {e(', '.join(doc['axes']))}).
{sheets}; the catalog as data: <a href="catalog.json">catalog.json</a>{coco}.
Under each picture its ground truth over it{' (over the NIR render)' if any(it.get('nir') for it in doc['items']) else ''}:
{', '.join(f'<span style="color: rgb({",".join(str(round(255 * c)) for c in t)})">{k}</span>' for k, t in MASK_TINTS.items())}.</p>
<main>
{chr(10).join(cards)}
</main>
<script>
window.addEventListener("load", function () {{
  function loaded(sel) {{
    var imgs = document.querySelectorAll(sel), ok = 0;
    for (var i = 0; i < imgs.length; i++) if (imgs[i].complete && imgs[i].naturalWidth > 0) ok++;
    return String(ok);
  }}
  document.body.setAttribute("data-loaded", loaded("figure.item img.thumb"));
  document.body.setAttribute("data-masks-loaded", loaded("figure.item img.mask"));
}});
</script>
</body>
</html>
"""


# Items on one contact sheet. A 10,000-item catalog's single sheet would be 21,344 x 17,023 px, a
# 4.4 GB float canvas held two or three times over; a sheet of 500 is ~4,900 x 3,900 px (230 MB).
# A catalog of up to this many items has its one sheet.png, as before pages.
SHEET_ITEMS = 500


def sheet_names(count: int) -> List[str]:
    """The contact sheets of `count` items: sheet.png, then sheet-2.png, sheet-3.png, ..."""
    pages = max(1, math.ceil(count / SHEET_ITEMS))
    return ["sheet.png"] + [f"sheet-{k}.png" for k in range(2, pages + 1)]


_PAGE_SHEET = re.compile(r"^sheet-[0-9]+\.png$")


def write_index(folder: str, size: int = THUMB) -> Tuple[str, str]:
    """Write DIR/thumbs/*.png, DIR/sheet.png (and sheet-2.png ... for more than SHEET_ITEMS items)
    and DIR/index.html; returns the (first sheet, html) paths."""
    from iriscompile.files.store import write_png, write_text

    doc = load_catalog_json(folder)
    items = doc["items"]
    names = sheet_names(len(items))
    for stale in os.listdir(folder):     # a larger catalog's pages, written here before
        if _PAGE_SHEET.match(stale) and stale not in names:
            os.remove(os.path.join(folder, stale))
    os.makedirs(os.path.join(folder, "thumbs"), exist_ok=True)

    def thumb(it: Dict) -> np.ndarray:
        """The item's two thumbnails written, and its picture's for the sheet: each image is
        scaled once (OpenImageIO's resize was ~0.04 CPU-s a thumbnail at 256 px)."""
        image = _thumb(os.path.join(folder, it["image"]), size)
        write_png(os.path.join(folder, "thumbs", it["name"] + ".png"), image)
        write_png(os.path.join(folder, "thumbs", it["name"] + "-mask.png"), _mask_thumb(folder, it, size, image))
        return image

    if size != THUMB:       # the sheet's thumbnails are THUMB wide whatever the page's are
        for it in items:
            thumb(it)
    for k, name in enumerate(names):
        part = items[k * SHEET_ITEMS:(k + 1) * SHEET_ITEMS]
        title = (f"catalog {doc['catalog']}: {len(items)} items" if len(names) == 1 else
                 f"catalog {doc['catalog']}: items {k * SHEET_ITEMS + 1}-{k * SHEET_ITEMS + len(part)} of {len(items)}")
        write_png(os.path.join(folder, name),
                  contact_sheet(folder, part, title, thumb=thumb if size == THUMB else None))
    page = os.path.join(folder, "index.html")
    write_text(page, index_html(doc, names, annotations=os.path.isfile(os.path.join(folder, "annotations.json"))))
    return os.path.join(folder, names[0]), page
