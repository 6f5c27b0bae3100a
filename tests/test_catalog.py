"""Catalogs (issue 5): expansion, determinism, make dependencies, ground truth, resume, gallery.

Renders are tiny (64-96 px, quality draft) and few: one 3-item catalog is built once with
`make -j2` for the whole module, in a private copy of the texture library (so touching a texture
here never disturbs anyone else's build).
"""
from __future__ import annotations

import json
import os
import shutil
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import numpy as np
import pytest

from iriscompile.catalog import catalogdir as cat
from iriscompile.catalog import expansion, runner
from iriscompile.files import deps
from iriscompile.lang import catalogspec
from iriscompile.catalog import groundtruth
from iriscompile import pipeline
from iriscompile.compiler import labelscene
from iriscompile.diagnostics import RecipeError, format_diagnostic
from iriscompile.model import Options

ROOT = Path(__file__).resolve().parent.parent
CATALOGS = ROOT / "recipes" / "catalogs"
PY = sys.executable
CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")


def _read(path) -> np.ndarray:
    import OpenImageIO as oiio
    buf = oiio.ImageBuf(str(path))
    return np.asarray(buf.get_pixels(oiio.FLOAT), np.float32)


def _write_catalog(folder: Path, text: str, name: str = "cat.yaml") -> Path:
    p = folder / name
    p.write_text(textwrap.dedent(text))
    return p


def _tiny_catalog(folder: Path, width: int = 96) -> Path:
    return _write_catalog(folder, f"""\
        catalog: 1
        name: t
        recipes: [{ROOT}/recipes/minimal.yaml, {ROOT}/recipes/brown-12.yaml]
        count: 3
        axes:
          seed: [5, 6]
          layers: [2]
        render: {{width: {width}, height: {width}, quality: draft}}
        """)


@pytest.fixture(scope="module")
def built(tmp_path_factory, textures):
    """The tiny catalog expanded and built with make -j2 (64-96 px draft, 3 items)."""
    work = tmp_path_factory.mktemp("catalog")
    c = _tiny_catalog(work)
    out = work / "out"
    ex = cat.expand(str(c), str(out), nir=True)
    r = subprocess.run(["make", "-f", str(out / "build.mk"), "-j2"], cwd=work, capture_output=True, text=True)
    assert r.returncode == 0, r.stdout + r.stderr
    return ex, out


# ---------------------------------------------------------------------------------------------
# Expansion


def test_example_catalogs_validate_and_example_has_24_items():
    for p in sorted(CATALOGS.glob("*.yaml")):
        c = catalogspec.load_catalog(str(p))
        assert c.count >= 1
    ex = catalogspec.load_catalog(str(CATALOGS / "example.yaml"))
    items = expansion.expand_items(ex)
    assert len(items) >= 24
    assert {i.recipe for i in items} == {"../brown-12.yaml", "../green-30.yaml", "../blue-50.yaml"}
    assert len({i.axes for i in items if i.recipe == "../brown-12.yaml"}) == len(items) // 3


@pytest.fixture(scope="module")
def dataset_1000(tmp_path_factory):
    """dataset-1000.yaml expanded once (the two tests below read it; neither changes it)."""
    folder = tmp_path_factory.mktemp("dataset-1000") / "ds"
    return cat.expand(str(CATALOGS / "dataset-1000.yaml"), str(folder)), folder


def test_expand_1000_items_each_a_valid_standalone_recipe(tmp_path, dataset_1000):
    """(How long expansion takes is measured by make bench, not here: a shared machine's time is noise.)"""
    from iriscompile.pipeline import load

    ex, folder = dataset_1000
    files = sorted((folder / "items").glob("*.yaml"))
    assert len(files) == 1000 == len(ex.items) == len(ex.jobs)
    combos = {(i.recipe, json.dumps(i.axes, sort_keys=True)) for i in ex.items}
    assert len(combos) == 1000, "no two items alike"
    seen_axes = {k for i in ex.items for k, _ in i.axes}
    assert seen_axes == {"seed", "paints", "style", "pupil_diameter", "layers", "view", "lighting"}
    for item, f in list(zip(ex.items, files))[::37]:          # a sample: `check` on each
        r = load(str(f))
        axes = dict(item.axes)
        assert r.name == item.name and r.seed == axes["seed"] and r.style == axes["style"]
        assert r.geometry.pupil_diameter == pytest.approx(axes["pupil_diameter"])
        assert r.render.view == axes["view"] and r.render.lighting == axes["lighting"]
        assert (r.render.width, r.render.height, r.render.quality) == (256, 256, "preview")
        assert len(r.palette) >= 12, "the palette is written out in full"
        if axes["layers"] != "all":
            assert len(r.layers) <= axes["layers"]
    # the standalone recipe still renders from anywhere: copy one out of the tree and check it
    lone = tmp_path / "lone.yaml"
    shutil.copy(files[0], lone)
    r = subprocess.run([PY, "-m", "iriscompile", "check", str(lone)], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr


def test_axes_substitute_paints_and_truncate_layers(tmp_path):
    from iriscompile.pipeline import load

    c = _write_catalog(tmp_path, f"""\
        name: sub
        recipes: [{ROOT}/recipes/blue-50.yaml]
        axes:
          paints: [{{}}, {{cerulean_blue: viridian}}, {{cerulean_blue: '#ff0000'}}]
          layers: [7, all]
        """)
    ex = cat.expand(str(c), str(tmp_path / "o"))
    assert len(ex.items) == 6
    by = {(dict(i.axes)["paints"].get("cerulean_blue", ""), dict(i.axes)["layers"]): i for i in ex.items}
    rec = {k: load(str(tmp_path / "o" / "items" / (i.name + ".yaml"))) for k, i in by.items()}
    assert len(rec[("", 7)].layers) == 7 and len(rec[("", "all")].layers) == 50
    full = rec[("", "all")]
    # truncation keeps the kept layers' seeds: a truncated item is a step of the whole painting
    assert [l.seed for l in rec[("", 7)].layers] == [l.seed for l in full.layers[:7]]
    used = lambda r: {p for l in r.layers for p in l.colour.paints}  # noqa: E731
    assert "cerulean_blue" in used(full)
    assert "cerulean_blue" not in used(rec[("viridian", "all")]) and "viridian" in used(rec[("viridian", "all")])
    assert rec[("#ff0000", "all")].paint("cerulean_blue").srgb == (1.0, 0.0, 0.0)


def test_expansion_is_deterministic_byte_for_byte(tmp_path, dataset_1000):
    for name in ("example.yaml", "dataset-1000.yaml"):
        a, b = tmp_path / f"a-{name}", tmp_path / f"b-{name}"
        if name == "dataset-1000.yaml":
            a = dataset_1000[1]                    # its first expansion, in a folder of its own
        else:
            cat.expand(str(CATALOGS / name), str(a))
        cat.expand(str(CATALOGS / name), str(b))
        fa = sorted(p.relative_to(a) for p in a.rglob("*") if p.is_file())
        fb = sorted(p.relative_to(b) for p in b.rglob("*") if p.is_file())
        assert fa == fb and fa
        for rel in fa:
            assert (a / rel).read_bytes() == (b / rel).read_bytes(), rel
    # expanding again changes no file (so make rebuilds nothing)
    again = cat.expand(str(CATALOGS / "example.yaml"), str(tmp_path / "a-example.yaml"))
    assert again.written == 0


def test_catalog_errors_are_positioned_like_recipe_errors(tmp_path):
    c = _write_catalog(tmp_path, """\
        catalog: 1
        recipes: [../nowhere.yaml]
        axes:
          sed: [1, 2]
          style: [smeared, blotchy]
          pupil_diameter: {from: 6, to: 3}
        count: many
        """, name="bad.yaml")
    with pytest.raises(RecipeError) as e:
        catalogspec.load_catalog(str(c))
    lines = [format_diagnostic(d) for d in e.value.diagnostics]
    text = "\n".join(lines)
    assert f"{c}:2:11: error: base recipe '../nowhere.yaml' does not exist" in text
    assert f"{c}:4:3: error: unknown key 'sed' in axes (did you mean 'seed'?)" in text
    assert "5:20: error: axis 'style' value must be one of smeared, dit-dot, detail, not 'blotchy'" in text
    assert "is below 'from'" in text and "count must be a whole number" in text
    r = subprocess.run([PY, "-m", "iriscompile", "catalog", "expand", str(c), "-o", str(tmp_path / "x")],
                       capture_output=True, text=True)
    assert r.returncode == 1 and r.stderr.startswith(f"{c}:")


# ---------------------------------------------------------------------------------------------
# Distinct irises


def test_two_seeds_differ_in_pattern_not_only_colour(tmp_path, textures):
    """Resolved scenes: textures and rotations come from the seeds. Images: see test below."""
    from iriscompile.pipeline import load, resolve

    c = _write_catalog(tmp_path, f"""\
        name: s
        recipes: [{ROOT}/recipes/green-30.yaml]
        axes: {{seed: [101, 202]}}
        """)
    ex = cat.expand(str(c), str(tmp_path / "o"))
    # at 64 px: the seeded maps are made at the size the render needs (96 px here, 608 at the
    # recipe's own size, 8x the time), and which map and turn each layer gets does not depend on it
    small = Options(exact=True, width=64, height=64)
    scenes = [resolve(load(str(tmp_path / "o" / "items" / f"{i.name}.yaml")), small) for i in ex.items]
    a, b = scenes
    assert a.base.mask != b.base.mask
    masks = lambda s: [m for l in s.layers for m in l.masks]  # noqa: E731
    pairs = list(zip(masks(a), masks(b)))
    assert sum(x != y for x, y in pairs) == len(pairs), "every painted component turns or changes"
    assert sum(x.file != y.file for x, y in pairs) >= len(pairs) // 4, "texture variants differ too"
    assert [l.colour for l in a.layers] == [l.colour for l in b.layers], "same paints"


def _structure(path, mask_path) -> np.ndarray:
    """High-passed grey of the iris ring (pupil and sclera out), zero mean, unit norm."""
    img = _read(path)[..., :3].mean(axis=2)
    m = _read(mask_path)[..., 0]
    ring = np.abs(m - 128 / 255) < 0.01
    # away from the pupil and limbus edges: those are the
    # same in every item and would dominate the high-pass of a small image
    for _ in range(4):
        ring = ring & np.roll(ring, 1, 0) & np.roll(ring, -1, 0) & np.roll(ring, 1, 1) & np.roll(ring, -1, 1)
    k = np.ones(5) / 5
    blur = np.apply_along_axis(lambda r: np.convolve(r, k, "same"), 1, img)
    blur = np.apply_along_axis(lambda r: np.convolve(r, k, "same"), 0, blur)
    v = (img - blur)[ring]
    v = v - v.mean()
    return v / (np.linalg.norm(v) + 1e-9)


def test_seed_changes_the_image_structure_paints_do_not(built, textures, tmp_path):
    ex, out = built
    one, two = ex.items[0], ex.items[1]            # minimal.yaml, seeds 5 and 6
    assert dict(one.axes)["seed"] != dict(two.axes)["seed"] and one.recipe == two.recipe
    s1 = _structure(out / "images" / f"{one.name}.png", out / "truth" / f"{one.name}-mask.png")
    s2 = _structure(out / "images" / f"{two.name}.png", out / "truth" / f"{two.name}-mask.png")
    across_seeds = float(s1 @ s2)
    # the same seed with other paints: the same structure in other colours
    recolour = tmp_path / "recolour.yaml"
    text = (out / "items" / f"{one.name}.yaml").read_text()
    text = text.replace("- cobalt_blue\n", "- burnt_sienna\n").replace("colour: prussian_blue", "colour: burnt_umber")
    assert text != (out / "items" / f"{one.name}.yaml").read_text()
    recolour.write_text(text)
    r = subprocess.run([PY, "-m", "iriscompile", "render", str(recolour), "-o", str(tmp_path / "r.png"),
                        "--threads", "1"], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    same_seed = float(s1 @ _structure(tmp_path / "r.png", out / "truth" / f"{one.name}-mask.png"))
    assert across_seeds < 0.5 < same_seed, (across_seeds, same_seed)


# ---------------------------------------------------------------------------------------------
# Ground truth


def test_sidecar_circles_agree_with_the_rendered_mask(built):
    ex, out = built
    for item in ex.items:
        sc = json.loads((out / "truth" / f"{item.name}.json").read_text())
        m = np.round(_read(out / "truth" / f"{item.name}-mask.png")[..., 0] * 255).astype(np.uint8)
        assert m.shape == (96, 96)
        pupil = m == labelscene.MASK_VALUES["pupil"]
        iris = pupil | (m == labelscene.MASK_VALUES["iris"])
        assert groundtruth.iou(groundtruth.disc(m.shape, sc["pupil"]), pupil) > 0.97
        assert groundtruth.iou(groundtruth.disc(m.shape, sc["iris"]), iris) > 0.97
        assert sc["seed"] == dict(item.axes)["seed"] and len(sc["recipe_hash"]) == 16
        # the front view through the cornea: centred, and the iris fills most of the 16 mm frame
        for k in ("pupil", "iris"):
            assert sc[k]["center"] == pytest.approx([48, 48], abs=1.0)
        assert 0.6 < sc["iris"]["radius"] / 48 < 0.9 and sc["pupil"]["radius"] < sc["iris"]["radius"] / 2
        # and the RGB render agrees: the pupil disc is dark, the sclera beyond the iris bright
        rgb = _read(out / "images" / f"{item.name}.png")[..., :3].mean(axis=2)
        inner = dict(sc["pupil"], radius=sc["pupil"]["radius"] * 0.8)
        assert rgb[groundtruth.disc(m.shape, inner)].mean() < 0.15
        assert rgb[m == labelscene.MASK_VALUES["sclera"]].mean() > 0.5


def test_label_render_emits_flat_classes_and_keeps_the_cornea(textures):
    from iriscompile.pipeline import emit, load

    recipe = load(str(ROOT / "recipes" / "minimal.yaml"))
    scene = pipeline.label_scene(recipe)
    text = emit(scene)
    assert scene.label_render and scene.antialias == 0
    assert "IC_LabelCornea(" in text and "IC_LabelBase(" in text and "IC_LabelSclera(" in text
    assert "IC_Light" not in text and "IC_PaintedLayer" not in text and "IC_Limbus(" not in text
    # the normal scene is untouched by label mode
    from iriscompile.pipeline import resolve
    normal = emit(resolve(recipe, Options(exact=True)))
    assert "IC_Label" not in normal and "IC_PaintedLayer" in normal


def test_nir_render_makes_a_brown_iris_light(built):
    ex, out = built
    brown = next(i for i in ex.items if "brown" in i.recipe)
    m = np.round(_read(out / "truth" / f"{brown.name}-mask.png")[..., 0] * 255)
    ring = m == labelscene.MASK_VALUES["iris"]
    rgb = _read(out / "images" / f"{brown.name}.png")[..., :3]
    nir = _read(out / "nir" / f"{brown.name}.png")[..., :3]
    assert np.abs(nir[..., 0] - nir[..., 1]).max() < 0.02, "the NIR render is grey"
    assert nir[ring].mean() > rgb[ring].mean() * 1.5, "melanin-like browns reflect far more in NIR"


# ---------------------------------------------------------------------------------------------
# make: exact rebuilds


def test_make_is_up_to_date_then_touching_a_texture_rebuilds_only_its_users(built, textures):
    ex, out = built
    mk = out / "build.mk"
    dry = lambda: subprocess.run(["make", "-n", "-f", str(mk)], capture_output=True, text=True).stdout  # noqa: E731
    assert "iriscompile" not in dry(), "a complete build has nothing to do"
    users = {}
    for item in ex.items:
        for d in deps.read_deps(str(out / "deps" / f"{item.name}.d")):
            if d.startswith(str(textures)):
                users.setdefault(d, set()).add(item.name)
    lone = sorted(t for t, u in users.items() if len(u) == 1)
    assert lone, "some texture is used by one item only"
    texture = Path(lone[0])
    (user,) = users[str(texture)]
    later = time.time() + 5
    os.utime(texture, (later, later))
    try:
        plan = dry()
        # one rule a batch: `catalog item --skip-up-to-date DIR/items/NAME.yaml ...` remakes what
        # of its render, NIR and truth is out of date (tests/test_catalog_batch.py runs it)
        rebuilt = [line.split(" catalog item --skip-up-to-date ")[1].split(" --")[0].split()
                   for line in plan.splitlines() if " catalog item " in line]
        assert len(rebuilt) == 1 and any(r.endswith(f"items/{user}.yaml") for r in rebuilt[0]), plan
        # the catalog build agrees: only that item is out of date
        stale = [j.name for j in ex.jobs if not runner.up_to_date(j, str(out))]
        assert stale == [user]
    finally:
        st = (out / "images" / f"{user}.png").stat()
        os.utime(texture, (st.st_mtime - 10, st.st_mtime - 10))


# ---------------------------------------------------------------------------------------------
# catalog build: resume after interruption


def _sidecars(out: Path) -> list:
    """The finished sidecars: not a writer's hidden temporary (.NAME.XXXX.tmp.json), which
    pathlib's glob matches too (a kill then seemed to leave a whole item that was not)."""
    return sorted(p.name for p in (out / "truth").glob("*.json") if not p.name.startswith("."))


def test_build_resumes_after_being_killed_and_leaves_no_partial_files(tmp_path, textures):
    c = _tiny_catalog(tmp_path, width=64)
    out = tmp_path / "out"
    # one item a batch, so that the kill comes between items (a batch's items end together)
    proc = subprocess.Popen([PY, "-m", "iriscompile", "catalog", "build", str(c), "-o", str(out), "--jobs", "1",
                             "--batch", "1", "--no-index"], stdout=subprocess.PIPE, stderr=subprocess.PIPE, start_new_session=True)
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline and proc.poll() is None:
        if (out / "truth").is_dir() and _sidecars(out):
            break
        time.sleep(0.05)
    os.killpg(proc.pid, signal.SIGKILL)       # the worst case: no chance to clean up
    proc.wait()
    done = _sidecars(out)
    assert 1 <= len(done) < 3, done
    # killed mid-render: temporary files may remain (hidden), but no output is ever half written
    for sub in ("images", "truth", "items"):
        for p in (out / sub).iterdir():
            if not p.name.startswith("."):
                assert p.stat().st_size > 0
                if p.suffix == ".png":
                    assert _read(p).size > 0
    r = subprocess.run([PY, "-m", "iriscompile", "catalog", "build", str(c), "-o", str(out), "--jobs", "2",
                        "--no-index"], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    assert f"{3 - len(done)} rendered, {len(done)} already up to date, 0 failed" in r.stderr
    r = subprocess.run([PY, "-m", "iriscompile", "catalog", "build", str(c), "-o", str(out), "--no-index"],
                       capture_output=True, text=True)
    assert "0 rendered, 3 already up to date" in r.stderr
    # a changed item (another seed) is rebuilt, the others are not
    text = c.read_text().replace("seed: [5, 6]", "seed: [5, 7]")
    c.write_text(text)
    ran = []
    ex = cat.expand(str(c), str(out))
    res = runner.run_jobs(ex.jobs, str(out), workers=2, runner=lambda js, f, report: ran.extend(j.name for j in js))
    assert ran == ["t-0002"] and res.skipped == 2


def test_jobs_are_independent_command_lists():
    jobs = cat.plan([cat.Item(1, "x-0001", "a.yaml", ())], nir=True)
    (j,) = jobs
    assert [s.argv[:2] for s in j.steps] == [("iriscompile", "render")] * 2 + [("iriscompile", "catalog")]
    assert j.outputs[-1] == j.sidecar == "truth/x-0001.json", "the sidecar is written last"
    assert all(not os.path.isabs(a) for s in j.steps for a in s.argv if "/" in a)


# ---------------------------------------------------------------------------------------------
# The gallery


def test_the_index_scales_each_picture_once_and_draws_what_each_part_draws_alone(built, tmp_path, monkeypatch):
    """write_index makes an item's picture's thumbnail once, for its page and for the sheet (the
    scaling is most of an index's CPU), and what it writes is what contact_sheet and _mask_thumb
    draw each on their own; the items have NIR, so their mask thumbnails scale the NIR render."""
    import shutil

    from iriscompile.catalog import gallery

    ex, out = built
    folder = tmp_path / "out"
    shutil.copytree(out, folder)
    scaled = []
    real = gallery._thumb
    monkeypatch.setattr(gallery, "_thumb", lambda path, size: scaled.append(path) or real(path, size))
    gallery.write_index(str(folder))
    assert len(scaled) == len(set(scaled)) > 0, "no picture scaled twice"
    monkeypatch.setattr(gallery, "_thumb", real)
    from iriscompile.files.store import write_png

    doc = gallery.load_catalog_json(str(folder))
    write_png(str(tmp_path / "sheet.png"),
              gallery.contact_sheet(str(folder), doc["items"], f"catalog {doc['catalog']}: {len(doc['items'])} items"))
    assert (tmp_path / "sheet.png").read_bytes() == (folder / "sheet.png").read_bytes()
    for it in doc["items"]:
        assert it.get("nir")
        write_png(str(tmp_path / "mask.png"), gallery._mask_thumb(str(folder), it, gallery.THUMB))
        assert (tmp_path / "mask.png").read_bytes() == (folder / "thumbs" / f"{it['name']}-mask.png").read_bytes()


def test_a_large_catalogs_index_has_a_contact_sheet_per_page(built, tmp_path, monkeypatch):
    """More than SHEET_ITEMS items: sheet.png holds the first SHEET_ITEMS, sheet-2.png the next, and
    index.html links each; the catalog back at one page has its one sheet.png as before (the same
    bytes as a folder indexed only so), and the page sheet it no longer needs is gone."""
    from iriscompile.catalog import gallery

    ex, out = built
    folder, once = tmp_path / "paged", tmp_path / "once"
    shutil.copytree(out, folder)
    shutil.copytree(out, once)
    gallery.write_index(str(once))
    monkeypatch.setattr(gallery, "SHEET_ITEMS", 2)
    assert gallery.sheet_names(3) == ["sheet.png", "sheet-2.png"] and gallery.sheet_names(2) == ["sheet.png"]
    sheet, page = gallery.write_index(str(folder))
    assert sheet == str(folder / "sheet.png")
    first, second = _read(folder / "sheet.png"), _read(folder / "sheet-2.png")
    assert first.shape[1] > second.shape[1], "two thumbnails across against one"
    text = Path(page).read_text(encoding="utf-8")
    assert 'Contact sheets, 2 items each: <a href="sheet.png">sheet.png</a>, <a href="sheet-2.png">sheet-2.png</a>' in text
    monkeypatch.setattr(gallery, "SHEET_ITEMS", 500)
    gallery.write_index(str(folder))
    assert not (folder / "sheet-2.png").exists()
    for name in ("sheet.png", "index.html"):
        assert (folder / name).read_bytes() == (once / name).read_bytes()


def _oiio_resize(pixels: np.ndarray, tw: int, th: int) -> np.ndarray:
    """OpenImageIO's own resize of 8-bit pixels (its default filter), as bytes."""
    import OpenImageIO as oiio

    h, w, c = pixels.shape
    buf = oiio.ImageBuf(oiio.ImageSpec(w, h, c, oiio.UINT8))
    buf.set_pixels(oiio.ROI(0, w, 0, h, 0, 1, 0, c), np.ascontiguousarray(pixels))
    small = oiio.ImageBufAlgo.resize(buf, roi=oiio.ROI(0, tw, 0, th, 0, 1, 0, c))
    assert small.spec().format == oiio.UINT8
    return np.asarray(small.get_pixels(oiio.UINT8)).reshape(th, tw, c)


@pytest.mark.parametrize("shape, size", [((256, 256, 3), (160, 160)), ((256, 256, 1), (160, 160)),
                                         ((480, 640, 3), (160, 120)), ((97, 131, 4), (37, 23)),
                                         ((192, 192, 3), (192, 100)), ((64, 64, 1), (1, 1)),
                                         ((300, 1024, 2), (160, 47))])
def test_the_kernel_scales_a_thumbnail_to_openimageios_bytes(shape, size):
    """eye/kernel.py resize_u8 (kernel.c's ic_resize_u8) gives OpenImageIO's resize byte for byte:
    noise (every rounding), and a picture with hard edges and flat areas (negative lobes, clamping
    at 0 and 255). Built with fused multiply-adds it would not (thousands of values differ)."""
    from iriscompile.eye.kernel import load, resize_u8

    if load() is None:
        pytest.skip("the kernel is not built")
    rng = np.random.default_rng(sum(shape) + sum(size))
    noise = rng.integers(0, 256, shape, dtype=np.uint8)
    yy, xx = np.mgrid[0:shape[0], 0:shape[1]]
    edges = np.where(((xx // 9 + yy // 13) % 2)[..., None] == 1, 255, 0).astype(np.uint8) * np.ones(shape[2], np.uint8)
    edges[: shape[0] // 3] = np.uint8(200)
    for pixels in (noise, edges):
        tw, th = size
        assert np.array_equal(resize_u8(pixels, tw, th), _oiio_resize(pixels, tw, th))
    assert resize_u8(noise, shape[1] + 1, shape[0]) is None, "an enlargement is OpenImageIO's (another filter)"


def test_an_index_thumbnail_is_the_same_with_the_kernel_and_with_openimageio(tmp_path, monkeypatch):
    """gallery._thumb's picture, grey or RGB, 8-bit or 16-bit, square or not, is the same float
    values whether the kernel or OpenImageIO scales it (IRISCOMPILE_ENGINE=numpy: no kernel)."""
    from iriscompile.catalog import gallery
    from iriscompile.eye import kernel
    from iriscompile.files.store import write_png

    rng = np.random.default_rng(26)
    paths = []
    for name, shape, bits in (("rgb", (256, 256, 3), 8), ("grey", (256, 256, 1), 8), ("wide", (120, 200, 3), 8),
                              ("deep", (200, 200, 3), 16), ("small", (100, 100, 3), 8)):
        paths.append(tmp_path / f"{name}.png")
        write_png(paths[-1], rng.random(shape, dtype=np.float32), bits=bits)
    with_kernel = [gallery._thumb(str(p), gallery.THUMB) for p in paths]
    monkeypatch.setenv("IRISCOMPILE_ENGINE", "numpy")
    kernel.load.cache_clear()
    try:
        assert kernel.load() is None
        for p, got in zip(paths, with_kernel):
            assert np.array_equal(got, gallery._thumb(str(p), gallery.THUMB)), p.name
    finally:
        monkeypatch.undo()
        kernel.load.cache_clear()


@pytest.mark.skipif(CHROMIUM is None, reason="chromium is not installed (make test installs it)")
def test_gallery_loads_in_headless_chromium_and_shows_every_item(built, tmp_path):
    from iriscompile.catalog.gallery import write_index

    ex, out = built
    sheet, page = write_index(str(out))
    s = _read(sheet)
    assert s.shape[0] > 160 and s.shape[1] > 3 * 160
    flags = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-background-networking",
             "--disable-component-update", "--disable-sync", "--no-first-run",
             f"--user-data-dir={tmp_path / 'profile'}"]
    r = subprocess.run([CHROMIUM, *flags, "--dump-dom", Path(page).as_uri()], capture_output=True, text=True,
                       timeout=120)
    dom = r.stdout
    assert f'data-items="{len(ex.items)}"' in dom and f'data-loaded="{len(ex.items)}"' in dom, dom[:500]
    for item in ex.items:
        assert f'id="{item.name}"' in dom
        for link in (f"items/{item.name}.yaml", f"images/{item.name}.png", f"truth/{item.name}.json",
                     f"truth/{item.name}-mask.png", f"truth/{item.name}-highlight.png", f"truth/{item.name}-label.png"):
            assert f'href="{link}"' in dom
            assert (out / link).is_file()
    # make built it: no annotations.json yet, so no link to one; `catalog index` writes both
    assert "annotations.json" not in dom
    from iriscompile.catalog.annotations import write_annotations
    write_annotations(str(out))
    write_index(str(out))
    assert 'href="annotations.json"' in Path(page).read_text(encoding="utf-8")
    shot = tmp_path / "shot.png"
    subprocess.run([CHROMIUM, *flags, "--window-size=1000,800", f"--screenshot={shot}", Path(page).as_uri()],
                   capture_output=True, timeout=120)
    img = _read(shot)
    assert img.shape[:2] == (800, 1000) and img.std() > 0.05, "the page drew something"


def _tiny_folder(tmp_path):
    """The tiny catalog expanded: three items, nothing built."""
    out = tmp_path / "tiny"
    cat.expand(str(CATALOGS / "tiny.yaml"), str(out))
    return out


def test_an_item_builds_in_one_process_and_a_failing_stage_is_named(tmp_path, textures):
    """runner.run_job builds an item in a process of its own (iriscompile/jobprocess.py), which calls
    the library (catalog.item.build_item), never the command line; a stage that fails is named with
    the command that does it alone, without a traceback."""
    out = _tiny_folder(tmp_path)
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    spec = json.dumps({"name": "tiny-0001", "nir": False, "threads": 1})
    ok = subprocess.run([PY, "-m", "iriscompile.jobprocess", spec], cwd=out, env=env, capture_output=True,
                        text=True, timeout=300)
    assert ok.returncode == 0, ok.stderr
    assert (out / "images" / "tiny-0001.png").is_file() and (out / "truth" / "tiny-0001.json").is_file()
    no_povray = dict(env, PATH=os.path.dirname(PY))
    bad = subprocess.run([PY, "-m", "iriscompile.jobprocess", spec.replace("0001", "0002")], cwd=out, env=no_povray,
                         capture_output=True, text=True, timeout=300)
    assert bad.returncode == 1, bad.stderr
    assert "tiny-0002: `iriscompile render items/tiny-0002.yaml" in bad.stderr, bad.stderr
    assert "Traceback" not in bad.stderr and not (out / "truth" / "tiny-0002.json").exists()
    usage = subprocess.run([PY, "-m", "iriscompile.jobprocess", "not json"], cwd=out, env=env,
                           capture_output=True, text=True, timeout=60)
    assert usage.returncode == 2 and usage.stderr.startswith("usage:"), usage.stderr
    assert "import iriscompile.cli" not in (ROOT / "iriscompile" / "catalog" / "item.py").read_text()


def test_run_job_names_the_failing_item_and_stops_a_povray_past_its_timeout(tmp_path, textures):
    """Through runner.run_job, as a build runs an item: a missing recipe names the item; a povray
    run past the per-run timeout is stopped and said so."""
    from iriscompile.diagnostics import UserError
    from iriscompile.catalog.jobs import make_job
    from iriscompile.catalog.runner import run_job

    out = _tiny_folder(tmp_path)
    (out / "items" / "tiny-0003.yaml").unlink()
    with pytest.raises(UserError) as e:
        run_job(make_job("tiny-0003", False), str(out), timeout=60)
    assert "tiny-0003.yaml" in str(e.value) and "Traceback" not in str(e.value), str(e.value)
    with pytest.raises(UserError) as e:
        run_job(make_job("tiny-0001", False), str(out), timeout=0.2)
    assert "povray took longer than" in str(e.value) and "tiny-0001: `iriscompile render" in str(e.value), str(e.value)
    assert not (out / "images" / "tiny-0001.png").exists()
    run_job(make_job("tiny-0002", False), str(out), timeout=300)          # all well: no error
    assert (out / "truth" / "tiny-0002.json").is_file()
