"""Data sets like an iris camera's (issue 27): sensor faults, continuous gaze and the camera block as
catalog axes, their sidecar records, and the iris-camera catalog.

The fault arithmetic is tested on arrays (no render); one 4-item catalog of 128 x 96 draft renders
with NIR is built once for the module, twice over for byte-determinism."""
from __future__ import annotations

import json
import math
import os
import re
import subprocess
import sys
import textwrap
from collections import Counter
from pathlib import Path

import numpy as np
import pytest

from iriscompile.catalog import expansion, quality, runner, sensor
from iriscompile.catalog.jobs import make_job
from iriscompile.compiler.scene import recipe_hash
from iriscompile.diagnostics import RecipeError
from iriscompile.files.images import read_image
from iriscompile.lang import catalogspec
from iriscompile.lang.recipe import load_recipe_text
from iriscompile.model import TEAR_IOR, Options, SensorSpec

ROOT = Path(__file__).resolve().parent.parent
PY = sys.executable
BROWN = (ROOT / "recipes" / "brown-12.yaml").read_text()


# ---------------------------------------------------------------------------------------------
# The faults, on arrays


def _texture(h=96, w=128, seed=1):
    """A sharp test picture: a random checkerboard of 4 px cells between sRGB 0.2 and 0.8."""
    rng = np.random.default_rng(seed)
    cells = rng.random((h // 4, w // 4)) > 0.5
    v = np.where(np.kron(cells, np.ones((4, 4))), 0.8, 0.2)
    return np.repeat(v[..., None], 3, axis=2)


def test_kernels_have_the_size_they_are_given():
    assert sensor.disc_kernel(0.8).shape == (3, 3) and sensor.disc_kernel(0.8)[1, 1] == 1.0
    for d in (3.0, 6.5, 11.0):
        k = sensor.disc_kernel(d)
        n = k.shape[0]
        yy, xx = np.mgrid[0:n, 0:n] - n // 2
        assert abs(k.sum() - 1) < 1e-12
        # a uniform disc of diameter d has E[x^2] = d^2 / 16 (binning it into pixel cells adds about 1/12)
        assert abs((k * xx * xx).sum() - (d * d / 16 + 1 / 12)) < 0.1 + 0.02 * d * d / 16, d
    for length, angle in ((5, 0), (6, 90), (8, 30)):
        k = sensor.line_kernel(length, angle)
        n = k.shape[0]
        yy, xx = np.mgrid[0:n, 0:n] - n // 2
        along = xx * math.cos(math.radians(angle)) + yy * math.sin(math.radians(angle))
        across = -xx * math.sin(math.radians(angle)) + yy * math.cos(math.radians(angle))
        assert abs(k.sum() - 1) < 1e-12 and abs((k * xx).sum()) < 0.05 and abs((k * yy).sum()) < 0.05
        assert abs(math.sqrt((k * along ** 2).sum()) - length / math.sqrt(12)) < 0.25, (length, angle)
        assert (k * across ** 2).sum() < 0.3


def test_no_fault_is_the_8_bit_picture_and_blur_lowers_the_sharpness_measure():
    img = _texture()
    assert np.array_equal(sensor.degrade(img, SensorSpec(), "image", "/tmp"), np.round(img * 255) / 255)
    sharp = [quality.sharpness(quality.to_grey8(sensor.degrade(img, SensorSpec(defocus=d), "image", "/tmp")))
             for d in (0, 2, 4)]
    assert sharp[0] > sharp[1] > sharp[2], sharp
    moved = quality.sharpness(quality.to_grey8(sensor.degrade(img, SensorSpec(motion_length=4), "image", "/tmp")))
    assert moved < sharp[0]
    # a horizontal motion blur leaves vertical stripes' neighbours along y alone, not along x
    stripes = np.repeat(np.tile(np.repeat([0.2, 0.8], 4), 16)[None, :, None], 96, axis=0).repeat(3, axis=2)
    out = sensor.degrade(stripes, SensorSpec(motion_length=6, motion_angle=90), "image", "/tmp")
    assert np.array_equal(out, np.round(stripes * 255) / 255)         # moving along the stripes: no change
    out = sensor.degrade(stripes, SensorSpec(motion_length=6, motion_angle=0), "image", "/tmp")
    assert np.abs(out - stripes).max() > 0.2


def test_shot_and_read_noise_have_their_physical_spread_and_are_seeded():
    from iriscompile.colour.srgb import srgb_to_linear

    flat = np.full((200, 200, 1), 0.5)
    level = float(srgb_to_linear(np.array(0.5)))
    for photons, read in ((400, 0), (2000, 0), (1000, 20)):
        spec = SensorSpec(photons=photons, read_noise=read, seed=9)
        out = sensor.degrade(flat, spec, "nir", "/tmp")
        lin = srgb_to_linear(out)
        want = math.sqrt(level * photons + read * read) / photons
        assert abs(lin.std() / want - 1) < 0.08, (photons, read, lin.std(), want)
        assert abs(lin.mean() - level) < 0.01
        assert np.array_equal(out, sensor.degrade(flat, spec, "nir", "/tmp"))          # the same, again
    a = sensor.degrade(flat, SensorSpec(photons=500, seed=1), "image", "/tmp")
    assert not np.array_equal(a, sensor.degrade(flat, SensorSpec(photons=500, seed=2), "image", "/tmp"))
    assert not np.array_equal(a, sensor.degrade(flat, SensorSpec(photons=500, seed=1), "nir", "/tmp"))


def test_gain_scales_the_linear_signal_and_clips_at_full_scale():
    from iriscompile.colour.srgb import linear_to_srgb, srgb_to_linear

    ramp = np.linspace(0, 1, 256)[None, :, None].repeat(4, axis=0)
    out = sensor.degrade(ramp, SensorSpec(gain=2.0), "image", "/tmp")
    lin = srgb_to_linear(ramp)
    want = np.round(linear_to_srgb(np.clip(lin * 2, 0, 1)) * 255) / 255
    assert np.array_equal(out, want)
    assert (out[0, lin[0, :, 0] >= 0.5, 0] == 1.0).all()
    dark = sensor.degrade(ramp, SensorSpec(gain=0.5), "image", "/tmp")
    assert dark.max() < 0.75
    # the black level lifts everything by a share of full scale, in linear light: a black pupil too
    lifted = sensor.degrade(ramp, SensorSpec(gain=0.5, black=0.01), "image", "/tmp")
    assert np.array_equal(lifted, np.round(linear_to_srgb(np.clip(lin * 0.5 + 0.01, 0, 1)) * 255) / 255)
    assert lifted[0, 0, 0] == round(float(linear_to_srgb(np.array(0.01))) * 255) / 255 > 0.09


def test_jpeg_quality_sets_how_much_it_changes(tmp_path):
    img = _texture()
    err = {q: np.abs(sensor.degrade(img, SensorSpec(jpeg=q), "image", str(tmp_path)) - np.round(img * 255) / 255).mean()
           for q in (10, 50, 95)}
    assert err[10] > err[50] > err[95] > 0, err
    assert not os.listdir(tmp_path)                    # the JPEG's scratch file is gone


# ---------------------------------------------------------------------------------------------
# The languages


def _recipe(extra: str):
    return load_recipe_text(BROWN + textwrap.dedent(extra), str(ROOT / "recipes" / "x.yaml"))


def test_recipe_sensor_and_gaze_are_checked_and_defaults_keep_the_hash():
    base = load_recipe_text(BROWN, str(ROOT / "recipes" / "x.yaml"))
    r = _recipe("sensor: {defocus: 2.5, photons: 800, read_noise: 4, jpeg: 70, seed: 3}\n")
    assert r.sensor == SensorSpec(defocus=2.5, photons=800, read_noise=4, jpeg=70, seed=3)
    assert recipe_hash(r) != recipe_hash(base)
    assert base.sensor is None and base.render.gaze == (0.0, 0.0) and base.render.frame is None
    with pytest.raises(RecipeError) as e:
        _recipe("sensor: {read_noise: 4}\n")
    assert "full well" in str(e.value)
    with pytest.raises(RecipeError) as e:
        _recipe("sensor: {jpeg: 101, blur: 2}\n")
    assert "sensor jpeg (quality) 101 is out of range" in str(e.value) and "unknown key 'blur'" in str(e.value)
    with pytest.raises(RecipeError) as e:
        load_recipe_text(BROWN.replace("render: {", "render: {gaze: [40, 0], "), "x.yaml")
    assert "render gaze yaw" in str(e.value)


def _catalog(tmp_path, body: str, name="c.yaml") -> str:
    p = tmp_path / name
    p.write_text(f"catalog: 1\nrecipes: [{ROOT}/recipes/brown-12.yaml]\n" + textwrap.dedent(body))
    return str(p)


def test_catalog_camera_block_and_fault_axes_are_checked(tmp_path):
    cat = catalogspec.load_catalog(_catalog(tmp_path, "camera: {}\naxes: {gaze_yaw: {from: -10, to: 10, step: 5}}\n"))
    assert dict(cat.camera) == {"width": 640, "height": 480, "iris_px": 200}
    assert [cat.axes[1][k] for k in range(len(cat.axes[1]))] == [-10, -5, 0, 5, 10]
    for body, message in (
            ("camera: {width: 640}\nrender: {width: 320}\n", "both set the image size"),
            ("camera: {iris_px: 600}\n", "more than the sensor's shorter side"),
            ("axes: {defocus: [70]}\n", "axis 'defocus' value (px) 70 is out of range"),
            ("axes: {gaze_pitch: {from: 0, to: 50}}\n", "axis 'gaze_pitch' to 50 is out of range"),
            ("axes: {jpeg: [50, 50]}\n", "listed twice"),
            ("camera: {pixels: 3}\n", "unknown key 'pixels' in camera")):
        with pytest.raises(RecipeError) as e:
            catalogspec.load_catalog(_catalog(tmp_path, body))
        assert message in str(e.value), (body, str(e.value))


def test_an_axis_drawn_per_eye_is_one_value_for_each_eye_and_adds_no_combinations(tmp_path):
    per_item = "order: random\nseed: 5\ncount: 30\naxes:\n  seed: [1, 2, 3, 4]\n  gaze_yaw: {from: -10, to: 10}\n"
    shape = "  pupil_ellipticity: {from: 0, to: 0.3, step: 0.01, per: eye}\n  pupil_offset_x: {from: -0.5, to: 0.5, per: eye}\n"
    plain = catalogspec.load_catalog(_catalog(tmp_path, per_item, "a.yaml"))
    cat = catalogspec.load_catalog(_catalog(tmp_path, per_item + shape, "b.yaml"))
    assert [a.per for a in cat.axes] == ["item", "item", "item", "eye", "eye"]
    items = expansion.expand_items(cat)
    # the axes drawn per item are drawn as they were without the per-eye ones
    assert [it.axes[:2] for it in items] == [it.axes for it in expansion.expand_items(plain)]
    eyes = {}
    for it in items:
        a = dict(it.axes)
        eyes.setdefault(a["seed"], set()).add((a["pupil_ellipticity"], a["pupil_offset_x"]))
    assert len(eyes) == 4 and all(len(v) == 1 for v in eyes.values()), eyes
    assert len({v for vs in eyes.values() for v in vs}) == 4           # 31 x 21 values: four eyes, four draws
    # the eye's value comes from the eye and the axis, not the catalog's seed or the item
    other = catalogspec.load_catalog(_catalog(tmp_path, per_item.replace("seed: 5", "seed: 6") + shape, "c.yaml"))
    assert {dict(it.axes)["seed"]: dict(it.axes)["pupil_ellipticity"] for it in expansion.expand_items(other)} == \
        {s: next(iter(v))[0] for s, v in eyes.items()}
    # a grid of 4 seeds and 21 yaws has 84 combinations, however many values the eyes draw from
    with pytest.raises(RecipeError) as e:
        catalogspec.load_catalog(_catalog(tmp_path, per_item.replace("order: random", "order: grid")
                                          .replace("count: 30", "count: 85") + shape, "d.yaml"))
    assert "more than the 84 combinations" in str(e.value)
    # the item's recipe has the eye's pupil: the recipe's own offset y where no axis draws it
    ex = expansion.item_recipe(cat, items[0], expansion.BaseRecipes(cat))
    a = dict(items[0].axes)
    assert ex["geometry"]["pupil_offset"] == [a["pupil_offset_x"], 0.0]
    assert ex["geometry"]["pupil_ellipticity"] == a["pupil_ellipticity"]
    for body, message in (
            ("axes: {seed: {from: 1, to: 9, per: eye}}\n", "the seed is the eye"),
            ("axes: {pupil_ellipticity: {from: 0, to: 0.1, per: image}}\n", "per must be one of item, eye"),
            ("axes: {pupil_ellipticity: [0.4]}\n", "axis 'pupil_ellipticity' value (1 - minor/major) 0.4 is out of range"),
            ("axes: {pupil_offset_y: {from: -2, to: 0}}\n", "axis 'pupil_offset_y' from -2 is out of range"),
            # an offset that a small pupil no longer covers is refused at the axis, before a render
            ("axes: {pupil_diameter: [2], pupil_offset_x: {from: 0.9, to: 0.9, per: eye}}\n",
             "no longer covers the eye's axis")):
        with pytest.raises(RecipeError) as e:
            path = _catalog(tmp_path, body)
            catalogspec.load_catalog(path)
            from iriscompile.catalog.catalogdir import expand
            expand(path, str(tmp_path / "x"))
        assert message in str(e.value), (body, str(e.value))


def test_iris_camera_catalog_has_several_pictures_per_eye_and_a_small_draw_is_its_prefix(tmp_path):
    from iriscompile.catalog.catalogdir import expand

    cat = catalogspec.load_catalog(str(ROOT / "recipes" / "catalogs" / "iris-camera.yaml"))
    items = expansion.expand_items(cat)
    assert cat.nir and len(items) == 100 and dict(cat.camera)["iris_px"] >= 200
    eyes = Counter((it.recipe, dict(it.axes)["seed"]) for it in items)
    assert len(eyes) >= 25 and sum(n >= 3 for n in eyes.values()) >= 15, eyes
    names = {a.name for a in cat.axes}
    assert {"gaze_yaw", "gaze_pitch", "defocus", "motion_length", "gain", "black", "photons", "read_noise", "jpeg"} <= names
    # the pupil's offset and shape are the eye's: one per eye, nasal and mostly superior, a few per cent
    # out of round (README "An iris camera's pictures")
    shapes = {}
    for it in items:
        a = dict(it.axes)
        shapes.setdefault((it.recipe, a["seed"]), set()).add((a["pupil_offset_x"], a["pupil_offset_y"], a["pupil_ellipticity"]))
    assert all(len(v) == 1 for v in shapes.values())
    drawn = [next(iter(v)) for v in shapes.values()]
    assert all(0.1 <= x <= 0.45 and -0.1 <= y <= 0.5 and 0.01 <= e <= 0.07 for x, y, e in drawn), drawn
    assert len(set(drawn)) >= 0.9 * len(drawn)
    ex = expand(cat.path, str(tmp_path / "small"), count=24, width=128, height=96)
    assert [it.axes for it in ex.items] == [it.axes for it in items[:24]]
    data = (tmp_path / "small" / "items" / f"{items[0].name}.yaml").read_text()
    assert "frame:" in data and "sensor:" in data and "gaze:" in data
    item = load_recipe_text(data, "item.yaml")          # the lash axes are the item's lids' own keys
    axes = dict(items[0].axes)
    assert item.render.lighting == "camera" and item.render.lids.lashes == axes["lashes"]
    assert (item.render.lids.lash_length, item.render.lids.lash_curl) == (axes["lash_length"], axes["lash_curl"])
    r = subprocess.run([PY, "-m", "iriscompile", "catalog", "expand", cat.path, "-o", str(tmp_path / "x"),
                        "--count", "101"], capture_output=True, text=True)
    assert r.returncode == 1 and "has 100 items" in r.stderr and "Traceback" not in r.stderr


def test_two_recipes_drawing_one_seed_are_two_eyes_that_share_no_map():
    """The catalog's seed axis gives brown-12, green-30 and blue-50 the same seeds, and the fifth layer
    of brown-12 and of green-30 paints the same library map (stroma-radial-detail-3). The eye is the
    base recipe and the seed (`identity:`, textures/identity.py), so with one seed the two recipes'
    maps differ in pattern and traits, while every picture of one eye paints the very same map."""
    from iriscompile.compiler import scene as scenelib
    from iriscompile.textures import generate_texture, load_manifest
    from iriscompile.textures.identity import eye_traits, seeded_spec

    specs = load_manifest()
    fibres = next(s for s in specs if s.name == "stroma-radial-detail-3")
    cat = catalogspec.load_catalog(str(ROOT / "recipes" / "catalogs" / "iris-camera.yaml"))
    bases = expansion.BaseRecipes(cat)
    where = str(ROOT / "recipes" / "catalogs" / "item.yaml")

    lids = {}

    def first_fibres(item):
        data = expansion.item_recipe(cat, item, bases)
        assert data["identity"] == Path(item.recipe).name and data["patterns"] == "seeded"
        scene = scenelib.resolve(load_recipe_text(json.dumps(data), where), Options(), specs)
        lids[item.name] = scene.lids.seed           # the skin's mottling and where the lashes grow
        return next(m for layer in scene.layers for m in layer.masks if m.file == "stroma-radial-detail-3.png")

    def painted(mask):
        return generate_texture(seeded_spec(fibres, mask.pattern_seed, mask.eye_seed), 128)

    by_eye = {}
    for it in expansion.expand_items(cat):
        by_eye.setdefault((Path(it.recipe).name, dict(it.axes)["seed"]), []).append(it)
    seed = next(s for (r, s), its in by_eye.items() if r == "brown-12.yaml" and len(its) >= 2
                and ("green-30.yaml", s) in by_eye)
    pictures, theirs = by_eye[("brown-12.yaml", seed)][:2], by_eye[("green-30.yaml", seed)][0]
    one, again = (first_fibres(it) for it in pictures)
    other = first_fibres(theirs)
    assert lids[pictures[0].name] == lids[pictures[1].name] != lids[theirs.name]
    # one eye in two pictures (other pupils, gaze, lids): the same map, painted alike
    assert (one.pattern_seed, one.eye_seed, one.rotate) == (again.pattern_seed, again.eye_seed, again.rotate)
    assert np.array_equal(painted(one), painted(again))
    # another recipe with the same seed: another eye, other traits, fibres that do not line up
    assert one.pattern_seed != other.pattern_seed and eye_traits(one.eye_seed) != eye_traits(other.eye_seed)
    a, b = painted(one), painted(other)
    assert abs(np.corrcoef(a.ravel(), b.ravel())[0, 1]) < 0.2
    # a recipe that names no identity paints from its seed as before (its maps do not move)
    plain = load_recipe_text(BROWN.replace("seed: 12\n", "seed: 12\npatterns: seeded\n"), where)
    first = scenelib.resolve(plain, Options(), specs).layers[0].masks[0]
    assert first.eye_seed == 12 and first.pattern_seed == (plain.layers[0].seed * 4 * 2654435761 + 97) % 2 ** 31
    for value, message in (("5", "identity must be text"), ('"a\\tb"', "identity 'a\tb' is not a valid name")):
        with pytest.raises(RecipeError) as e:
            load_recipe_text(BROWN.replace("seed: 12\n", f"seed: 12\nidentity: {value}\n"), where)
        assert message in str(e.value), str(e.value)


# ---------------------------------------------------------------------------------------------
# A built catalog


CAMERA = dict(width=128, height=96, iris_px=40)


def _build(folder: Path, source: str) -> None:
    r = subprocess.run([PY, "-m", "iriscompile", "catalog", "build", source, "-o", str(folder), "-j", "2"],
                       capture_output=True, text=True, timeout=900)
    assert r.returncode == 0, r.stderr[-2000:]


@pytest.fixture(scope="module")
def built(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("camera")
    # grid order over two yaws of opposite sign and two fault sets: four items, each a different case
    source = tmp / "cam.yaml"
    source.write_text(textwrap.dedent(f"""\
        catalog: 1
        name: cam
        recipes: [{ROOT}/recipes/brown-12.yaml]
        order: grid
        nir: true
        camera: {{width: {CAMERA['width']}, height: {CAMERA['height']}, iris_px: {CAMERA['iris_px']}}}
        axes:
          gaze_yaw: [-20, 0]
          gaze_pitch: [8]
          defocus: [0, 3]
          photons: [600]
          read_noise: [5]
          jpeg: [60]
          # the eye's pupil off centre towards the nose and out of round (one eye: one value each)
          pupil_offset_x: {{from: 0.4, to: 0.4, per: eye}}
          pupil_ellipticity: {{from: 0.15, to: 0.15, per: eye}}
        render: {{quality: draft}}
        """))
    _build(tmp / "a", str(source))
    _build(tmp / "b", str(source))
    return tmp


def _sidecars(folder: Path):
    return {p.stem: json.loads(p.read_text()) for p in sorted((folder / "truth").glob("cam-*[0-9].json"))}


def test_faults_are_recorded_applied_and_the_clean_render_kept(built):
    folder = built / "a"
    sides = _sidecars(folder)
    assert len(sides) == 4
    for name, sc in sides.items():
        item = load_recipe_text((folder / "items" / f"{name}.yaml").read_text(), str(folder / "items" / "x.yaml"))
        rec = sc["sensor"]
        assert {k: rec[k] for k in ("defocus", "photons", "read_noise", "jpeg", "seed")} == \
            {k: getattr(item.sensor, k) for k in ("defocus", "photons", "read_noise", "jpeg", "seed")}
        for kind in ("images", "nir"):
            seen, clean = folder / kind / f"{name}.png", folder / "clean" / kind / f"{name}.png"
            assert rec["clean"][f"../{kind}/{name}.png"] == f"../clean/{kind}/{name}.png"
            a, b = read_image(seen)[0], read_image(clean)[0]
            assert a.shape[:2] == b.shape[:2] == (CAMERA["height"], CAMERA["width"])
            assert np.abs(a[..., :1] - b[..., :1]).mean() > 0.01       # noise + JPEG at least
            if kind == "nir":                                          # a monochrome sensor: grey noise
                assert a.shape[2] == b.shape[2] and all(np.array_equal(a[..., 0], a[..., c]) for c in range(a.shape[2]))
            else:                                                      # a colour one: each channel its own
                assert not np.array_equal(a[..., 0], a[..., 1])
        # the quality measures are the degraded picture's
        assert sc["quality"]["render"] == f"../images/{name}.png"
    seeds = {sc["sensor"]["seed"] for sc in sides.values()}
    assert len(seeds) == 4                                   # every picture its own noise
    by_defocus = {}
    for sc in sides.values():
        by_defocus.setdefault(sc["sensor"]["defocus"], []).append(sc["quality"]["measures"]["sharpness"])
    assert max(by_defocus[3.0]) < min(by_defocus[0.0]), by_defocus


def test_gaze_turns_the_iris_and_the_sidecar_gives_its_vector(built):
    sides = _sidecars(built / "a")
    for sc in sides.values():
        yaw, pitch = math.radians(sc["gaze"]["yaw"]), math.radians(sc["gaze"]["pitch"])
        want = [math.sin(yaw) * math.cos(pitch), -math.sin(pitch), -math.cos(yaw) * math.cos(pitch)]
        assert np.allclose(sc["gaze"]["vector"], want, atol=2e-3), (sc["gaze"], want)
        cx, cy = sc["iris"]["center"]
        # pitch +8 (up): the iris above the image's centre; yaw -20: left of it, yaw 0: on it
        assert cy < CAMERA["height"] / 2 - 1
        if sc["gaze"]["yaw"] < 0:
            assert cx < CAMERA["width"] / 2 - 3
        else:
            assert abs(cx - CAMERA["width"] / 2) < 2.5
        # the camera block: the iris spans iris_px (its ellipse's major axis when the eye is turned)
        major = 2 * sc["iris"]["ellipse"]["axes"][0]
        assert CAMERA["iris_px"] <= major <= 1.08 * CAMERA["iris_px"], major


def test_the_truth_follows_the_eyes_off_centre_elliptical_pupil(built):
    folder = built / "a"
    sides = _sidecars(folder)
    coco = {im["attributes"]["name"]: im["attributes"] for im in
            json.loads((folder / "annotations.json").read_text())["images"]}
    px_per_mm = CAMERA["iris_px"] / (12.0 * expansion.IRIS_SEEN_SHARE)
    for name, sc in sides.items():
        geo = sc["geometry_mm"]
        assert (geo["pupil_offset"], geo["pupil_ellipticity"], geo["eye"]) == ([0.4, 0.0], 0.15, "right")
        assert geo["pupil_offset_seen"] == [0.4, 0.0]          # a right eye's nose is on the image's right
        assert coco[name]["geometry_mm"] == geo
        if sc["gaze"]["yaw"] != 0:
            continue
        # looking into the camera: the pupil's ellipse lies to the nasal side of the limbus's, by the
        # offset magnified by the cornea (about 1.1), and is as much wider than tall as the recipe says
        pupil, iris = sc["pupil"]["ellipse"], sc["iris"]["ellipse"]
        shift = (pupil["center"][0] - iris["center"][0]) / px_per_mm
        assert 0.3 <= shift <= 0.6, shift
        assert abs(pupil["center"][1] - iris["center"][1]) < 0.3 * px_per_mm
        a, b = pupil["axes"]
        assert 0.80 <= b / a <= 0.90 and min(pupil["angle"], 180 - pupil["angle"]) < 10, pupil
        # the circle (what realism.py and the quality measures use) has the ellipse's centre
        assert np.hypot(*np.subtract(sc["pupil"]["center"], pupil["center"])) < 0.2
        assert sc["quality"]["measures"]["iris_pupil_concentricity"] < 97


def test_camera_builds_are_byte_identical_and_a_lost_clean_render_is_rebuilt(built):
    a, b = built / "a", built / "b"
    for sub in ("images", "nir", "clean/images", "clean/nir", "truth"):
        files = sorted(p.name for p in (a / sub).iterdir() if p.is_file())
        assert files and files == sorted(p.name for p in (b / sub).iterdir() if p.is_file())
        for f in files:
            if sub.startswith("clean") or f.endswith("-label.png"):   # povray's own PNGs carry the render date
                assert np.array_equal(read_image(a / sub / f)[0], read_image(b / sub / f)[0]), f"{sub}/{f}"
            else:                                                    # what iriscompile writes: byte for byte
                assert (a / sub / f).read_bytes() == (b / sub / f).read_bytes(), f"{sub}/{f}"
    job = make_job("cam-0001", True)
    assert runner.up_to_date(job, str(b))
    os.unlink(b / "clean" / "nir" / "cam-0001.png")
    assert not runner.up_to_date(job, str(b))


def test_index_shows_each_item_with_its_mask(built):
    folder = built / "a"
    page = (folder / "index.html").read_text()
    for name in _sidecars(folder):
        assert f'src="thumbs/{name}-mask.png"' in page
        thumb = read_image(folder / "thumbs" / f"{name}-mask.png")[0]
        picture = read_image(folder / "thumbs" / f"{name}.png")[0]
        # the tints are there: the mask thumbnail differs from the picture, most in the iris's green
        assert np.abs(thumb[..., :3] - picture[..., :3]).mean() > 0.05


def test_a_cluster_task_brings_the_clean_renders_back(built, tmp_path):
    """What a Dask worker runs and what the client writes (catalog/cluster.py), called here directly:
    the item is up to date afterwards, clean renders included, and equals the local build's."""
    from iriscompile.catalog import cluster
    from iriscompile.catalog.catalogdir import expand

    folder = tmp_path / "c"
    ex = expand(str(built / "cam.yaml"), str(folder))
    job = ex.jobs[0]
    result = cluster.render_item(cluster.item_task(job, str(folder), cluster.fingerprint()))
    assert result["status"] == "ok", result
    cluster.write_result(job, str(folder), result)
    assert runner.up_to_date(job, str(folder))
    for rel in (job.clean_image, job.clean_nir, job.image):
        assert np.array_equal(read_image(folder / rel)[0], read_image(built / "a" / rel)[0]), rel


# ---------------------------------------------------------------------------------------------
# Eyelids


@pytest.fixture(scope="module")
def lidded(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("lids")
    source = tmp / "lids.yaml"
    source.write_text(textwrap.dedent(f"""\
        catalog: 1
        name: lid
        recipes: [{ROOT}/recipes/brown-12.yaml]
        order: grid
        camera: {{width: {CAMERA['width']}, height: {CAMERA['height']}, iris_px: {CAMERA['iris_px']}}}
        axes:
          gaze_yaw: [-15, 15]
          gaze_pitch: [0, 8]
          lid_upper: [3]
          lid_lower: [-4.5]
        render: {{quality: draft}}
        """))
    _build(tmp / "out", str(source))
    return tmp / "out"


def _mask(folder: Path, name: str) -> np.ndarray:
    return np.round(read_image(folder / "truth" / f"{name}-mask.png")[0][..., 0] * 255).astype(int)


def test_lids_are_a_mask_class_and_a_coco_category_and_hide_part_of_the_iris(lidded):
    from pycocotools.coco import COCO
    from iriscompile.compiler.labelscene import MASK_VALUES

    coco = COCO(str(lidded / "annotations.json"))
    lid_cat = next(c["id"] for c in coco.dataset["categories"] if c["name"] == "eyelid")
    for img in coco.dataset["images"]:
        name = Path(img["file_name"]).stem
        sc = json.loads((lidded / "truth" / f"{name}.json").read_text())
        classes = _mask(lidded, name)
        anns = coco.loadAnns(coco.getAnnIds(imgIds=img["id"], catIds=[lid_cat]))
        assert len(anns) == 1 and np.array_equal(coco.annToMask(anns[0]).astype(bool), classes == MASK_VALUES["eyelid"])
        assert 0.3 < sc["fractions"]["eyelid"] < 0.95
        # the upper lid at 3 mm covers the iris's top (radius 6 mm): less usable iris, the circles whole
        assert sc["quality"]["measures"]["usable_iris_area"] < 90
        assert 2 * sc["iris"]["radius"] >= 0.97 * CAMERA["iris_px"], sc["iris"]
        cx, cy = sc["iris"]["center"]
        above = classes[int(cy - 0.9 * sc["iris"]["radius"]), int(cx)]                          # the lid, or a lash
        assert above in (MASK_VALUES["eyelid"], MASK_VALUES["eyelash"])                          # over it, above the iris
        assert classes[int(cy), int(cx + 0.5 * sc["iris"]["radius"])] == MASK_VALUES["iris"]      # beside the pupil


def test_lids_stay_with_the_head_when_the_eye_turns_and_the_upper_lid_follows_its_pitch(lidded):
    from iriscompile.compiler.labelscene import MASK_VALUES

    sides = {p.stem: json.loads(p.read_text()) for p in sorted((lidded / "truth").glob("lid-*[0-9].json"))}
    level = {n: sc for n, sc in sides.items() if sc["gaze"]["pitch"] == 0}
    (a, sa), (b, sb) = sorted(level.items(), key=lambda kv: kv[1]["gaze"]["yaw"])
    assert sb["iris"]["center"][0] - sa["iris"]["center"][0] > 8            # the eye turned ...
    la, lb = _mask(lidded, a) == MASK_VALUES["eyelid"], _mask(lidded, b) == MASK_VALUES["eyelid"]
    assert (la & lb).sum() / (la | lb).sum() > 0.97                          # ... the lids did not
    up = next(sc for sc in sides.values() if sc["gaze"]["pitch"] == 8)
    assert up["lids"]["upper"] - sa["lids"]["upper"] > 0.8                   # the upper lid rose with the gaze
    assert 0 < up["lids"]["lower"] - sa["lids"]["lower"] < up["lids"]["upper"] - sa["lids"]["upper"]


# ---------------------------------------------------------------------------------------------
# Lashes, the caruncle, the tear meniscus, the margins as curves, the iris camera's LEDs


def _scene(extra_render: str = "", eye: str = "", seed: str = ""):
    """The pure lowering of brown-12 with more render keys (and another eye or seed): no files made."""
    from iriscompile.compiler import scene as scenelib
    from iriscompile.textures import load_manifest

    text = BROWN.replace("render: {", "render: {" + extra_render) if extra_render else BROWN
    if eye:
        text = text.replace("geometry:\n", f"geometry:\n  eye: {eye}\n") if "geometry:\n" in text else text + f"geometry: {{eye: {eye}}}\n"
    if seed:
        text = text.replace("\nseed: ", f"\nseed: {seed}\n#was: ", 1)
    recipe = load_recipe_text(text, str(ROOT / "recipes" / "x.yaml"))
    return scenelib.resolve(recipe, Options(), load_manifest())


def test_lashes_are_seeded_strands_on_both_lids_and_off_without_lids():
    from iriscompile.compiler.sdl import emit
    from iriscompile.model import LASH_RANGES

    bare = _scene()
    assert bare.lids is None and "IC_Lash" not in emit(bare) and "IC_Caruncle" not in emit(bare)
    lids = _scene("lids: {upper: 3, lower: -4.5}, ")
    lashes = lids.lids.lashes
    up = [l for l in lashes if l[-1][1] > l[0][1]]            # tips above the roots: the upper lid's
    assert len(up) < len(lashes) and len(up) > 1.5 * (len(lashes) - len(up))        # fewer below
    # the default density over the lashed 0.9 of the 22 mm margin
    assert abs(len(up) - LASH_RANGES["lashes"][2] * 0.9 * 22) <= 1
    centre = np.array([0.0, 0.0, lids.lids.centre_z])
    for lash in lashes:                       # each grows out of the lid, away from the eye
        root, tip = np.array(lash[0]), np.array(lash[-1])
        assert np.linalg.norm(tip - centre) > np.linalg.norm(root - centre) + 0.2
    sdl = emit(lids)
    assert f"IC_Lash_Points = array[{len(lashes)}][5]" in sdl and "IC_Lashes(IC_Lash_Points" in sdl
    assert _scene("lids: {upper: 3, lower: -4.5}, ").lids.lashes == lashes           # seeded: the same
    assert _scene("lids: {upper: 3, lower: -4.5}, ", seed="4242").lids.lashes != lashes
    none = _scene("lids: {upper: 3, lower: -4.5, lashes: 0}, ")
    assert none.lids.lashes == () and "IC_Lash" not in emit(none)
    longer = _scene("lids: {upper: 3, lower: -4.5, lash_length: 12, lash_curl: 90}, ").lids.lashes
    reach = lambda ls: np.mean([np.linalg.norm(np.subtract(l[-1], l[0])) for l in ls])  # noqa: E731
    assert reach(longer) > 1.2 * reach(lashes)
    with pytest.raises(RecipeError) as e:
        _scene("lids: {upper: 3, lower: -4.5, lashes: 12, lash_kurl: 3}, ")
    assert "render lids lashes (per mm of the upper margin) 12 is out of range" in str(e.value)
    assert "unknown key 'lash_kurl'" in str(e.value)


def test_the_caruncle_sits_in_the_nasal_corner_and_the_meniscus_along_both_margins():
    from iriscompile.compiler.labelscene import emit_highlight, emit_label
    from iriscompile.compiler.sdl import emit

    right = _scene("lids: {upper: 3, lower: -4.5}, ", eye="right")
    left = _scene("lids: {upper: 3, lower: -4.5}, ", eye="left")
    # seen from the front a right eye's nose is to the image's right (+x), a left eye's to the left
    assert right.lids.caruncle[0][0] > 8 and left.lids.caruncle[0][0] < -8
    assert right.lids.caruncle[0][1:] == left.lids.caruncle[0][1:]
    upper, lower = right.lids.meniscus
    assert all(p[1] > q[1] for p, q in zip(upper[1:-1], lower[1:-1]))          # two margins, apart
    mid = len(upper) // 2
    assert abs(upper[mid][1] - right.lids.upper) < 0.01 and abs(lower[mid][1] - right.lids.lower) < 0.01
    assert "IC_Caruncle(" in emit(right) and "IC_TearMeniscus(" in emit(right)
    assert "IC_LabelCaruncle(" in emit_label(right) and "IC_TearMeniscus(" not in emit_label(right)
    assert "IC_TearMeniscus(" in emit_highlight(right)        # its reflections are highlights
    # a dielectric: a clear shell of tears, thinner than its tube, with the tear film's ior, the same
    # in the picture and in the highlight pass
    assert 0 < right.lids.meniscus_shell < right.lids.meniscus_radius
    call = re.search(r"IC_TearMeniscus\(IC_Meniscus_Points, ([\d.]+), ([\d.]+), .*, ([\d.]+)\)", emit(right))
    assert call and float(call.group(1)) == right.lids.meniscus_radius and float(call.group(2)) == right.lids.meniscus_shell
    assert float(call.group(3)) == TEAR_IOR == 1.336 and call.group(0) in emit_highlight(right)
    inc = (ROOT / "templates" / "iriscompile.inc").read_text(encoding="utf-8")
    macro = inc[inc.index("#macro IC_TearMeniscus("):]
    macro = macro[:macro.index("\n#end")]          # its own #end, at the start of a line
    assert "interior { ior Ior }" in macro and "rgbf <1, 1, 1, 1>" in macro and "no_reflection" in macro


def test_the_camera_lighting_puts_two_leds_level_with_the_lens():
    cam = _scene("lighting: camera, ")
    a, b = cam.lights
    loc = cam.camera.location
    assert a.location[1] == b.location[1] == loc[1] and a.location[2] == b.location[2] == loc[2]
    assert a.location[0] - loc[0] == pytest.approx(loc[0] - b.location[0], abs=1e-5)
    off = math.degrees(math.atan2(abs(a.location[0] - b.location[0]) / 2, cam.camera.look_at[2] - loc[2]))
    assert 8 <= off <= 16


def test_lashes_are_a_mask_class_and_a_coco_category_and_not_usable_iris(lidded):
    from pycocotools.coco import COCO
    from iriscompile.catalog.groundtruth import disc
    from iriscompile.compiler.labelscene import MASK_VALUES

    coco = COCO(str(lidded / "annotations.json"))
    cat = next(c["id"] for c in coco.dataset["categories"] if c["name"] == "eyelash")
    over_iris = 0
    for img in coco.dataset["images"]:
        name = Path(img["file_name"]).stem
        sc = json.loads((lidded / "truth" / f"{name}.json").read_text())
        classes = _mask(lidded, name)
        lash = classes == MASK_VALUES["eyelash"]
        anns = coco.loadAnns(coco.getAnnIds(imgIds=img["id"], catIds=[cat]))
        assert len(anns) == 1 and np.array_equal(coco.annToMask(anns[0]).astype(bool), lash)
        assert sc["fractions"]["eyelash"] > 0.002 and sc["lids"]["lashes"] > 50
        # the usable iris is the iris class less the highlights: no lash pixel in it
        highlight = read_image(lidded / "truth" / f"{name}-highlight.png")[0][..., 0] > 0.5
        usable = (classes == MASK_VALUES["iris"]) & ~highlight
        assert sc["quality"]["usable_iris_px"] == int(usable.sum()) and not (usable & lash).any()
        over_iris += int((lash & disc(classes.shape, sc["iris"])).sum())
    assert over_iris > 0                      # some lashes hang over the iris and are taken out of it


def test_the_lid_margins_are_curves_on_the_eyelid_boundary(lidded):
    from iriscompile.compiler.labelscene import MASK_VALUES

    lid, lash = MASK_VALUES["eyelid"], MASK_VALUES["eyelash"]
    for path in sorted((lidded / "truth").glob("lid-*[0-9].json")):
        sc = json.loads(path.read_text())
        classes = _mask(lidded, path.stem)
        margins = sc["lids"]["margins"]
        upper, lower = np.array(margins["upper"]), np.array(margins["lower"])
        assert len(upper) == len(lower) > 10 and (np.diff(upper[:, 0]) > 0).all()      # left to right
        assert (lower[:, 1] > upper[:, 1]).all()
        on_edge = []
        for (x, y), side in [(p, +1) for p in upper] + [(p, -1) for p in lower]:
            i, j = int(x), int(round(y))
            lid_side, eye_side = (classes[j - 1, i], classes[j, i]) if side > 0 else (classes[j, i], classes[j - 1, i])
            # the lid (or a lash over its edge) on one side, the fissure (or a lash over it) on the other
            on_edge.append(lid_side in (lid, lash) and eye_side != lid)
        assert np.mean(on_edge) >= 0.95, (path.stem, np.mean(on_edge))
        # level gaze: the upper margin's highest point is where the sidecar's height puts it, 3 mm
        # above the eye's centre, which is the image's middle row (the frame: expansion.camera_frame)
        if sc["gaze"]["pitch"] == 0:
            px_per_mm = sc["image"]["height"] / expansion.camera_frame(12.0, CAMERA)
            expected = sc["image"]["height"] / 2 - sc["lids"]["upper"] * px_per_mm
            assert abs(upper[:, 1].min() - expected) < 3, (upper[:, 1].min(), expected)
