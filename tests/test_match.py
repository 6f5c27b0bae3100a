"""Matching the fellow eye (issue 16): photo -> recipe, and the paint-mix solver.

The test photographs are made here, at run time: recipes the matcher has never seen (seeded colours
drawn from the palette's gamut and beyond it) are rendered by povray, then degraded the way a clinic's
photo is: a white-balance shift with a grey card in the picture, a catch-light, eyelids over the top
third and bottom fifth of the iris with lashes, sensor noise, JPEG at quality 80. The ground-truth
circles come from the label render (groundtruth.py), through the same cornea.
"""
from __future__ import annotations

import json
import math
import random
from concurrent.futures import ThreadPoolExecutor
from itertools import combinations

import numpy as np
import pytest

from conftest import ROOT, run_cli
from iriscompile.files import images, store
from iriscompile.colour import srgb
from iriscompile.colour import mixing, paint
from iriscompile.match import measure
from iriscompile.match import photograph
from iriscompile.match import sheet

SIZE = 192              # test photographs, px


# ---------------------------------------------------------------------------------------------
# Unseen recipes

STYLES = {
    "smeared": ("stroma-smear-smeared-3", "stroma-dots-smeared-2", "collarette-dots-smeared-1",
                "sphincter-ring-smeared-2", "limbus-ring-smeared-2"),
    "dit-dot": ("stroma-dots-dit-dot-4", "stroma-dots-dit-dot-2", "collarette-spokes-dit-dot-1",
                "sphincter-ring-dit-dot-2", "limbus-ring-dit-dot-1"),
    "detail": ("stroma-radial-detail-3", "stroma-crypts-detail-1", "collarette-dots-detail-1",
               "sphincter-ring-detail-2", "limbus-ring-detail-2"),
}


def random_colour(rng: random.Random, names) -> str:
    a, b = rng.sample(names, 2)
    return f"{{mix: [{a}, {b}], ratio: {rng.uniform(0.15, 0.85):.2f}}}"


def unseen_recipe(seed: int, family: str, style: str, beyond: bool) -> str:
    """A recipe with seeded colours; `beyond` adds a paint outside what the palette mixes."""
    rng = random.Random(seed)
    warm = ["raw_sienna", "burnt_umber", "yellow_ochre", "raw_umber", "burnt_sienna"]
    cool = {"blue": ["cobalt_blue", "cerulean_blue", "titanium_white", "payne_grey"],
            "green": ["viridian", "yellow_ochre", "raw_sienna", "titanium_white"],
            "brown": warm}[family]
    stroma, accent, coll, sph, limbus = STYLES[style]
    palette = ""
    accent_colour = random_colour(rng, warm)
    if beyond:
        palette = f'palette:\n  odd_paint: "#{rng.randrange(0x30, 0x90):02x}{rng.randrange(0xa0, 0xf0):02x}{rng.randrange(0x20, 0x60):02x}"\n'
        accent_colour = "odd_paint"
    return f"""iriscompile: 1
name: unseen-{seed}
seed: {seed}
style: {style}
{palette}base:
  family: {family}
  colour: {random_colour(rng, cool)}
layers:
  - component: {{texture: {stroma}}}
    colour: {random_colour(rng, cool)}
    opacity: {rng.uniform(0.35, 0.6):.2f}
  - component: {{texture: {accent}}}
    colour: {accent_colour}
    opacity: {rng.uniform(0.4, 0.7):.2f}
  - component: {{texture: {coll}}}
    colour: {random_colour(rng, warm)}
    opacity: {rng.uniform(0.4, 0.7):.2f}
  - component: {{texture: {sph}}}
    colour: {random_colour(rng, warm + ["titanium_white", "yellow_ochre"])}
    opacity: 0.5
  - component: {{texture: {limbus}}}
    colour: {{mix: [{rng.choice(cool)}, ivory_black], ratio: {rng.uniform(0.3, 0.6):.2f}}}
    opacity: 0.6
geometry:
  pupil_diameter: {rng.uniform(3.2, 5.0):.2f}
"""


def render(recipe_path, out, size=SIZE):
    from iriscompile.model import Options
    from iriscompile.pipeline import emit, load, render_scene, resolve

    scene = resolve(load(str(recipe_path)), Options(width=size, height=size, quality="preview"))
    render_scene(scene, emit(scene), str(out))
    return out


def truth(recipe_path, tmp_path, size=SIZE):
    """The pupil and iris circles seen through the cornea, from the label render."""
    from iriscompile.catalog import groundtruth
    from iriscompile.model import Options
    from iriscompile.pipeline import emit, label_scene, load, render_scene

    scene = label_scene(load(str(recipe_path)), Options(width=size, height=size, quality="preview"))
    label = tmp_path / "label.png"
    render_scene(scene, emit(scene), str(label))
    fit = groundtruth.truth_from_label(groundtruth.classify(groundtruth.read_rgb(str(label))))
    return tuple(photograph.Circle(*fit[k]["center"], fit[k]["radius"]) for k in ("pupil", "iris"))


# ---------------------------------------------------------------------------------------------
# Degradations, on linear light


GREY_CARD = (slice(8, 30), slice(8, 30))
WB_GAINS = np.array([1.22, 1.0, 0.74])


def degrade(clean: np.ndarray, iris: photograph.Circle, seed: int) -> np.ndarray:
    rng = np.random.default_rng(seed)
    img = clean.copy()
    h, w = img.shape[:2]
    yy, xx = np.mgrid[0:h, 0:w] + 0.5
    cx, cy, R = iris.x, iris.y, iris.r
    # eyelids: skin down to the top third of the iris at its middle, up to the bottom fifth
    top = cy - R / 3 - 0.6 * (xx - cx) ** 2 / R
    bottom = cy + 0.6 * R + 0.5 * (xx - cx) ** 2 / R
    skin = np.array([0.52, 0.30, 0.21]) * (0.85 + 0.15 * np.sin(xx / 9.0))[..., None]
    lid = (yy < top) | (yy > bottom)
    img[lid] = skin[lid]
    # lashes: dark thin curves hanging from the upper lid
    for k in range(14):
        x0 = cx + (k - 6.5) * R / 8
        t = np.linspace(0, 1, 60)
        lx = x0 + 0.15 * R * t * np.sign(x0 - cx)
        ly = cy - R / 3 - 0.6 * (x0 - cx) ** 2 / R + 0.3 * R * t
        for x, y in zip(lx, ly):
            i, j = int(x), int(y)
            if 0 <= i < w and 0 <= j < h:
                img[j, i] = 0.015
    # a catch-light on the iris, up and left of the pupil
    d = np.hypot(xx - (cx - 0.45 * R), yy - (cy - 0.2 * R))
    img += np.clip(1.5 - d / (0.05 * R), 0, 1)[..., None] * 3.0
    img[GREY_CARD] = 0.18                                    # a grey card held by the eye
    img = img * WB_GAINS                                     # the camera's colour cast
    encoded = srgb.linear_to_srgb(np.clip(img, 0, 1))
    encoded = encoded + rng.normal(0.0, 0.015, encoded.shape)   # sensor noise
    return np.clip(encoded, 0, 1).astype(np.float32)


def write_jpeg(path, encoded: np.ndarray, quality: int = 80) -> None:
    import OpenImageIO as oiio

    h, w = encoded.shape[:2]
    spec = oiio.ImageSpec(w, h, 3, oiio.UINT8)
    spec.attribute("compression", f"jpeg:{quality}")
    spec.attribute("jpeg:subsampling", "4:4:4")
    buf = oiio.ImageBuf(spec)
    buf.set_pixels(oiio.ROI(0, w, 0, h, 0, 1, 0, 3), np.ascontiguousarray(np.rint(encoded * 255).astype(np.uint8)))
    assert buf.write(str(path)), buf.geterror()


# ---------------------------------------------------------------------------------------------
# The photo cases

# The photo cases known to miss a target of issue 16 (none now): their test is an expected failure
# while they do, and asserts once they meet it.
DOMINANT_NOT_MET = ()
ZONES_NOT_MET = ()

CASES = [
    (161, "blue", "detail", False),
    (262, "green", "dit-dot", False),
    (363, "brown", "smeared", True),
]


GREY_CARD_PIXEL = f"{(GREY_CARD[1].start + GREY_CARD[1].stop) / 2:g},{(GREY_CARD[0].start + GREY_CARD[0].stop) / 2:g}"


def _photo_matched(folder, seed, family, style, beyond):
    """One case from start to end: its photo made, `match` run on it, and the fitted recipe
    rendered with its label render's circles. (folder, clean image, pupil, iris, finished match
    process, fitted image or None, fitted circles or None)."""
    recipe = folder / "original.yaml"
    recipe.write_text(unseen_recipe(seed, family, style, beyond))
    clean_png = render(recipe, folder / "clean.png")
    pupil, iris = truth(recipe, folder)
    clean = photograph.read_photo(str(clean_png))
    write_jpeg(folder / "photo.jpg", degrade(clean, iris, seed))
    done = run_cli("match", folder / "photo.jpg", "-o", folder / "fitted.yaml", "--white", GREY_CARD_PIXEL,
                   "--json", folder / "match.json", timeout=600)
    fitted = fitted_circles = None
    if done.returncode == 0:
        fitted = photograph.read_photo(str(render(folder / "fitted.yaml", folder / "fitted.png")))
        fitted_circles = truth(folder / "fitted.yaml", folder)
    return folder, clean, pupil, iris, done, fitted, fitted_circles


@pytest.fixture(scope="module")
def matched_cases(tmp_path_factory):
    """The three cases side by side, each from its photo to its fitted render (_photo_matched): a
    fit spends much of its time waiting on POV-Ray's start-up, so together they take far less than
    one after another, and one case's renders overlap another's fit. {seed: _photo_matched(...)}."""
    folders = {seed: tmp_path_factory.mktemp(f"photo-{seed}") for seed, *_ in CASES}
    with ThreadPoolExecutor(len(CASES)) as pool:
        runs = {case[0]: pool.submit(_photo_matched, folders[case[0]], *case) for case in CASES}
        return {seed: run.result() for seed, run in runs.items()}


@pytest.fixture(scope="module", params=CASES, ids=lambda c: f"{c[1]}-{c[2]}{'-beyond' if c[3] else ''}")
def photo_case(request, matched_cases):
    seed, family, style, beyond = request.param
    folder, clean, pupil, iris, done, fitted, fitted_circles = matched_cases[seed]
    assert done.returncode == 0, done.stderr
    return dict(folder=folder, family=family, clean=clean, pupil=pupil, iris=iris, report=json.loads((folder / "match.json").read_text()),
                fitted=fitted, fitted_circles=fitted_circles, stderr=done.stderr, stdout=done.stdout)


def test_circles_found_within_2_percent_of_the_iris_radius(photo_case):
    """Centres and the limbus within 2% of the iris radius of the label render's circles. The
    pupil's radius: the label's pupil is the hole in the iris cones; a photo (and so the matcher)
    sees the dark painted pupillary margin round it too (README, 3.3: 0.15 mm from opaque black to
    clear), so its edge may lie up to that margin further out."""
    found = photo_case["report"]["circles"]
    iris = photo_case["iris"]
    tolerance = 0.02 * iris.r
    margin_px = 0.15 * iris.r / 6.0          # 0.15 mm on an iris of 6 mm radius
    for name in ("pupil", "iris"):
        want = photo_case[name]
        x, y, r = found[name]
        assert abs(x - want.x) <= tolerance and abs(y - want.y) <= tolerance, (name, found[name], want)
        extra = margin_px if name == "pupil" else 0.0
        assert -tolerance <= r - want.r <= tolerance + extra, (name, found[name], want)


def test_the_pattern_figures_are_reported_for_photo_and_render_alike(photo_case):
    """--json's pattern gives the photo's and the render's three figures (measure.Pattern), each in
    its range, and the report's pattern line prints the same ones."""
    pattern = photo_case["report"]["pattern"]
    for side in ("photo", "render"):
        p = pattern[side]
        assert 0.0 <= p["radial_share"] <= 1.0 and 0.0 <= p["alignment"] <= 1.0 and p["frequency"] > 0, (side, p)
    photo, render = pattern["photo"], pattern["render"]
    line = next(l for l in photo_case["stdout"].splitlines() if l.startswith("pattern:"))
    assert (f"aligned with the axes {photo['alignment']:.2f} (render {render['alignment']:.2f})" in line
            and f"radial energy share {photo['radial_share']:.2f} (render {render['radial_share']:.2f})" in line), line


def test_eyelids_and_catch_light_are_masked(photo_case):
    mask = photo_case["report"]["mask"]
    assert 0.2 <= mask["eyelids"] <= 0.5, mask
    assert mask["highlights"] > 0.002, mask
    assert mask["usable"] >= photograph.MIN_USABLE


def zone_lab(image, pupil=None, iris=None):
    reading = measure.read_iris(image, pupil, iris, minimum=0.0)
    m = reading.measurement
    return {z: mixing.linear_to_lab(c) for z, c in m.thirds.items()}, m


# Both renders are read the same way, through their label renders' circles (the ground truth, not
# the matcher's own detector).


def test_fitted_render_matches_the_clean_render_per_zone(photo_case):
    want, _ = zone_lab(photo_case["clean"], photo_case["pupil"], photo_case["iris"])
    got, _ = zone_lab(photo_case["fitted"], *photo_case["fitted_circles"])
    errors = {z: float(mixing.delta_e(want[z], got[z])) for z in want}
    print("zone dE00", errors)
    if photo_case["family"] in ZONES_NOT_MET and max(errors.values()) > 3.0:
        # No case is known to miss it. The blue case's outer third was 5.12 once the limbus cone
        # ran under the sclera (6b32e77): the fit compared render and flatten rows at the same rho,
        # though through the cornea a render's limbus is 5.5 mm out on the painting, not 6 mm.
        # With each row traced to the radius it shows (fitting.seen_radii), the dominant colours in
        # the fit and the maps chosen (below): blue 1.70, 1.44, 1.09; green 0.96, 0.68, 0.69; brown
        # 1.49, 1.01, 1.43.
        pytest.xfail(f"zone colours {errors} not all within dE00 3 yet")
    assert max(errors.values()) <= 3.0, errors


def test_the_sclera_is_fitted_and_reported(photo_case):
    """The report gives the sclera's colour beside the limbus in the photo and in the kept render,
    the render's is what an independent reading of the fitted recipe's render finds, the recipe
    paints a sclera of its own, and its render's sclera is the photo's."""
    report = photo_case["report"]["sclera"]
    print("sclera", report)
    assert "sclera beside the limbus" in photo_case["stdout"]
    lab = lambda rgb: mixing.linear_to_lab(np.asarray(rgb))  # noqa: E731
    rendered = measure.sclera_colour(photo_case["fitted"], photo_case["fitted_circles"][1])
    got = paint.to_linear(paint.hex_to_srgb(report["render"]))
    assert float(mixing.delta_e(lab(rendered), lab(got))) <= 1.0
    assert report["paint"] and "match_sclera" in (photo_case["folder"] / "fitted.yaml").read_text()
    assert report["delta_e"] <= 2.0, report


def test_the_sclera_paint_scales_the_paint_by_what_the_render_showed():
    from iriscompile.compiler.scene import LIVING_SCLERA_SRGB
    from iriscompile.match import fit

    # a render that showed the default paint at half the photo's red: the red paint doubles
    default = np.array(paint.to_linear(LIVING_SCLERA_SRGB))
    new = np.array(paint.to_linear(fit.sclera_paint(None, (0.4, 0.3, 0.2), (0.2, 0.3, 0.4))))
    assert np.allclose(new, np.clip(default * [2.0, 1.0, 0.5], *fit.SCLERA_PAINT_RANGE), atol=1e-6), new
    # never past white, never black
    assert max(fit.sclera_paint((0.9, 0.9, 0.9), (1, 1, 1), (0.1, 0.1, 0.1))) <= 1.0
    assert min(paint.to_linear(fit.sclera_paint((0.9, 0.9, 0.9), (0, 0, 0), (0.5, 0.5, 0.5)))) >= fit.SCLERA_PAINT_RANGE[0] - 1e-6


def test_fitted_render_matches_the_dominant_colours(photo_case):
    _, want = zone_lab(photo_case["clean"], photo_case["pupil"], photo_case["iris"])
    _, got = zone_lab(photo_case["fitted"], *photo_case["fitted_circles"])
    errors = []
    for d in want.dominant:
        if d.coverage >= 0.1:
            errors.append(min(float(mixing.delta_e(d.lab, g.lab)) for g in got.dominant))
    print("dominant dE00", errors)
    if photo_case["family"] in DOMINANT_NOT_MET:
        # No case is known to miss it. It was missed (blue [2.11, 6.42, 9.84], green [2.37, 6.17,
        # 7.61], brown [3.58, 6.22, 1.54, 1.17]) while the fit pulled the pixels nearest the photo's
        # cluster centres and kept the render with the best zones: the fitted layers' textures are
        # not the original's, so their colours cluster differently. The fit now also pulls the
        # render's own nearest cluster towards each photo colour, scores renders on the zones and
        # dominant colours together ([2.26, 2.89, 3.30], [1.33, 4.54, 2.98], [3.35, 1.34, 1.82,
        # 0.80]) and chooses each layer's map (fit.choose_textures).
        # Measured: blue [1.85, 2.42, 2.21], green [0.34, 1.69, 2.63], brown [3.35, 1.34, 1.82, 0.80].
        if not (errors and max(errors) <= 5.0):
            pytest.xfail(f"dominant colours {['%.2f' % e for e in errors]} not all within dE00 5 yet")
    assert errors and max(errors) <= 5.0, errors


def test_the_recipe_is_commented_and_every_layer_says_what_it_matches(photo_case):
    text = (photo_case["folder"] / "fitted.yaml").read_text()
    assert text.startswith("#")
    from iriscompile.pipeline import load

    recipe = load(str(photo_case["folder"] / "fitted.yaml"))
    assert recipe.layers and all(layer.note.startswith("matches") for layer in recipe.layers)
    assert "ΔE00" in photo_case["stdout"] or "dE00" in photo_case["stdout"]


def test_the_paint_list_is_what_paint_gives_under_three_lights(photo_case):
    """Every measured colour's mix is Kubelka-Munk's, with its dE00 under D65, A and F11; the
    report flags exactly the mixes past 3 under A or F11 (those in reach in daylight)."""
    from iriscompile.colour import kubelka_munk as km

    rows = photo_case["report"]["colours"]
    assert rows and all(r["mixing"] == "kubelka-munk" for r in rows)
    stdout = photo_case["stdout"].splitlines()
    for r in rows:
        lights = r["delta_e_by_light"]
        assert set(lights) == set(km.ILLUMINANTS) and abs(lights["D65"] - r["delta_e"]) < 0.05
        assert r["flagged_under"] == [k for k in km.ILLUMINANTS if lights[k] > km.METAMERISM_DE]
        line = next(s for s in stdout if s.startswith(f"{r['colour']:<16} {r['measured']}"))
        assert (f" past {km.METAMERISM_DE:g} under " in line) == (bool(r["flagged_under"])
                                                                and r["delta_e"] <= mixing.REACHABLE_DE)


def test_kmeans_finds_the_clusters_where_one_start_along_lightness_does_not():
    """Half the samples one dark colour spread along L*, three light ones, two at the same L*: seeds
    at the lightness quantiles split the dark colour and merge the two light ones (a poor local
    minimum, as a brown test render fell into); the restarts find the four colours."""
    from iriscompile.match import rubbersheet

    rng = np.random.default_rng(3)
    want = np.array([(25, 0, 0), (60, 0, -30), (60, 0, 30), (75, 0, 0)], float)
    spread = [(8, 1, 1), (2, 2, 2), (2, 2, 2), (2, 2, 2)]
    pts = np.concatenate([c + rng.normal(0, 1, (n, 3)) * s for c, s, n in zip(want, spread, (5000, 1700, 1700, 1600))])
    one_start = pts[np.argsort(pts[:, 0], kind="stable")[((np.arange(4) + 0.5) * len(pts) / 4).astype(int)]]
    _, _, poor = rubbersheet._lloyd(pts, one_start, rubbersheet.KMEANS_ITERATIONS)
    centres, labels = rubbersheet.kmeans(pts, 4)
    error = float(((pts - centres[labels]) ** 2).sum(axis=1).mean())
    assert error < 0.5 * poor, (error, poor)
    for c in want:
        assert np.abs(centres - c).max(axis=1).min() < 1.0, (c, centres)
    again, _ = rubbersheet.kmeans(pts, 4)
    assert np.array_equal(again, centres)                        # deterministic


def test_a_renders_catch_lights_are_left_out_as_its_black_render_shows_them():
    """A light iris with a soft catch-light whose core stays under the photo's highlight lightness:
    read as a photo, its halo counts as iris; given the reflections alone (what the fit's black
    render shows), the reading leaves them out and measures the paint."""
    from iriscompile.match.detect import Detection

    size, iris_colour = 160, np.array([0.30, 0.42, 0.55])
    yy, xx = np.mgrid[0:size, 0:size] + 0.5
    r = np.hypot(xx - 80, yy - 80)
    image = np.full((size, size, 3), 0.8, np.float32)                     # sclera
    image[r < 60] = iris_colour
    image[r < 25] = 0.01                                                  # pupil
    glare = (0.35 * np.exp(-((xx - 58) ** 2 + (yy - 66) ** 2) / (2 * 8.0 ** 2)))[..., None] * np.ones(3)
    circles = Detection(photograph.Circle(80, 80, 25), photograph.Circle(80, 80, 60), 1.0, 1.0, ("pupil", "iris"))
    plain = measure.read_render((image + glare).astype(np.float32), circles)
    masked = measure.read_render((image + glare).astype(np.float32), circles, glare.astype(np.float32))
    assert plain.mask.highlight == 0.0 and masked.mask.highlight > 0.05   # its peak is L* 89.6, under 90
    want = mixing.linear_to_lab(iris_colour)
    for reading, most in ((plain, None), (masked, 0.3)):
        got = mixing.linear_to_lab(np.array(reading.measurement.thirds["inner third"]))
        de = float(mixing.delta_e(want, got))
        if most is None:
            assert de > 1.0, de              # the halo lightens the paint as read from the render
        else:
            assert de <= most, de


# ---------------------------------------------------------------------------------------------
# The mix solver


def test_the_radial_energy_share_tells_spokes_from_rings_the_alignment_lines_from_dots_and_the_centroid_fine_from_broad():
    """measure.orientation_energy on unwrapped patterns drawn in numpy (40 rings x 360 degrees, a
    pupil 0.3 of the iris): spokes round the iris score near 1, concentric rings near 0, noise of
    no orientation in between; spokes and rings drawn together score as noise does on the radial
    share, and the alignment tells them apart (near 1 against 2 x ALIGNED_DEG / 90); finer spokes
    have the higher frequency centroid."""
    rows, cols = photograph.RHO_BINS, photograph.ANGLE_BINS
    rho = (np.arange(rows)[:, None] + 0.5) / rows * np.ones((1, cols))
    theta = np.arange(cols)[None, :] * 2 * np.pi / cols * np.ones((rows, 1))
    usable = np.ones((rows, cols), bool)
    spokes = measure.orientation_energy(10 * np.sin(48 * theta), usable, 0.3)
    rings = measure.orientation_energy(10 * np.sin(2 * np.pi * 6 * rho), usable, 0.3)
    noise = measure.orientation_energy(np.random.default_rng(1).normal(0, 10, (rows, cols)), usable, 0.3)
    assert spokes.radial_share > 0.95 and rings.radial_share < 0.05 and 0.3 < noise.radial_share < 0.7, (spokes, rings, noise)
    both = measure.orientation_energy(10 * np.sin(48 * theta) + 10 * np.sin(2 * np.pi * 6 * rho), usable, 0.3)
    assert 0.3 < both.radial_share < 0.7, both
    isotropic = 2 * measure.ALIGNED_DEG / 90
    assert min(spokes.alignment, rings.alignment, both.alignment) > 0.9, (spokes, rings, both)
    assert abs(noise.alignment - isotropic) < 0.1, noise
    coarse = measure.orientation_energy(10 * np.sin(24 * theta), usable, 0.3)
    fine = measure.orientation_energy(10 * np.sin(96 * theta), usable, 0.3)
    assert fine.frequency > 2 * coarse.frequency, (coarse, fine)
    flat = measure.orientation_energy(np.zeros((rows, cols)), usable, 0.3)
    assert all(v != v for v in flat), flat


def test_pattern_distance_and_the_flatten_s_target():
    """measure.pattern_distance counts SHARE_UNIT of radial share or OCTAVE_UNIT of frequency as 1,
    twice as fine as far as half as fine, and not the alignment (reported, not weighed);
    fit.pattern_target moves the photo's pattern by what the render showed beyond its flatten
    (shares by difference, frequency by ratio)."""
    from iriscompile.match import fit

    P = measure.Pattern
    assert measure.pattern_distance(P(0.5, 10.0, 0.5), P(0.5, 10.0, 0.5)) == 0.0
    assert measure.pattern_distance(P(0.5 + measure.SHARE_UNIT, 10.0, 0.5), P(0.5, 10.0, 0.5)) == pytest.approx(1.0)
    assert measure.pattern_distance(P(0.5, 10.0, 0.9), P(0.5, 10.0, 0.5)) == 0.0
    assert measure.pattern_distance(P(0.5, 10.0 * 2 ** measure.OCTAVE_UNIT, 0.5), P(0.5, 10.0, 0.5)) == pytest.approx(1.0)
    assert (measure.pattern_distance(P(0.5, 20.0, 0.5), P(0.5, 10.0, 0.5))
            == pytest.approx(measure.pattern_distance(P(0.5, 5.0, 0.5), P(0.5, 10.0, 0.5))))
    assert measure.pattern_distance(measure.NO_PATTERN, P(0.5, 10.0, 0.5)) == 0.0
    wanted = fit.pattern_target(photo=P(0.4, 8.0, 0.5), render=P(0.6, 12.0, 0.7), flat=P(0.5, 15.0, 0.8))
    assert wanted == pytest.approx(P(0.3, 10.0, 0.6))


def test_the_style_follows_the_pattern_when_the_colours_leave_it_open(textures):
    """fit.choose_style flattens the plan in each style's first maps; with the colour features
    weighed at nothing, the style whose flatten shows the wanted pattern is the one chosen, for
    each style in turn (a choice that ignored the pattern would keep one style for every target)."""
    from iriscompile.match import fit, plan as plans

    rng = np.random.default_rng(3)
    rows, cols = photograph.RHO_BINS, photograph.ANGLE_BINS
    linear = np.clip(0.2 + 0.05 * rng.normal(size=(rows, cols, 3)), 0.01, 1)
    usable = np.ones((rows, cols), bool)
    m = measure.measure(linear, mixing.linear_to_lab(linear), usable, 0.35)
    start = plans.initial_plan(m, 0.35, "pattern-test", 7)
    plans.quantise(start, paint.DEFAULT_PALETTE)
    space = fit.Workspace()
    try:
        radii = np.linspace(2.2, 5.8, rows)
        n_rings = len(measure.profile_zones())
        ring = (np.ones((rows, 1, 3)), np.zeros((rows, 1, 3)))

        def choice(wanted):
            return fit.Choice(space, radii, ring, np.ones((0, 3)), [], np.zeros((n_rings, 3)), np.zeros(n_rings),
                              n_rings, wanted, 0.35)

        seen = {}
        for style in plans.TEXTURES:
            trial = fit._copy(start)
            plans.restyle(trial, style)
            flat, ok = fit.flat_annulus(fit.flat_scene(space.recipe(trial)), radii)
            seen[style] = measure.pattern(flat, ok, 0.35)
        assert len({round(v[0], 2) for v in seen.values()}) == len(seen), seen
        for style, wanted in seen.items():
            assert fit.choose_style(start, choice(wanted)).style == style, (style, seen)
    finally:
        space.close()


def test_mix_solver_recovers_every_palette_pair_within_1():
    rng = random.Random(16)
    worst = 0.0
    for a, b in combinations(paint.DEFAULT_PALETTE, 2):
        for _ in range(2):
            ratio = rng.uniform(0.02, 0.98)
            target = mixing.srgb_to_lab(paint.mix_hsl(a.srgb, b.srgb, ratio))
            found = mixing.best_mix(target, paint.DEFAULT_PALETTE)
            mixed = mixing.srgb_to_lab(found.srgb)
            de = float(mixing.delta_e(target, mixed))
            assert abs(de - found.delta_e) < 1e-6
            worst = max(worst, de)
    assert worst <= 1.0, worst


def test_an_unreachable_colour_proposes_a_paint():
    done = run_cli("mix", "#00ff00")
    assert done.returncode == 0, done.stderr
    assert "add a paint" in done.stdout


def test_mix_command_reads_hex_rgb_and_a_pixel(tmp_path):
    done = run_cli("mix", "#8a5a3c")
    assert done.returncode == 0 and "parts" in done.stdout, done.stderr
    assert run_cli("mix", "rgb(138, 90, 60)").stdout == done.stdout
    png = tmp_path / "p.png"
    store.write_png(png, np.full((20, 20, 3), [138 / 255, 90 / 255, 60 / 255], np.float32))
    pixel = run_cli("mix", f"{png}@5,5")
    assert pixel.returncode == 0 and pixel.stdout.splitlines()[1:] == done.stdout.splitlines()[1:], pixel.stderr


def test_mix_predicts_what_paint_gives_unless_asked_for_hsl():
    from iriscompile.colour import kubelka_munk as km

    lab = mixing.srgb_to_lab(paint.hex_to_srgb("#9e6e2e"))   # an amber
    real = run_cli("mix", "#9e6e2e", "--count", "1")
    hsl = run_cli("mix", "#9e6e2e", "--count", "1", "--model", "hsl")
    assert real.returncode == 0 and hsl.returncode == 0, real.stderr + hsl.stderr
    want_km, want_hsl = km.best_mixes(lab, paint.DEFAULT_PALETTE, 1)[0], mixing.best_mixes(lab, paint.DEFAULT_PALETTE, 1)[0]
    assert want_km.yaml() != want_hsl.yaml()
    km_line, = [s for s in real.stdout.splitlines() if s.startswith(" 1.")]
    hsl_line, = [s for s in hsl.stdout.splitlines() if s.startswith(" 1.")]
    assert want_km.yaml() in km_line and " A " in km_line and " F11 " in km_line
    assert want_hsl.yaml() in hsl_line and "F11" not in hsl.stdout
    as_paint = float(mixing.delta_e(km.spectrum_to_lab(km.mix_reflectance(want_hsl, paint.DEFAULT_PALETTE)), lab))
    assert f"as paint {as_paint:5.2f}" in hsl_line and as_paint > 8      # the HSL recipe, mixed, is far off


def test_palette_chart(tmp_path):
    chart = tmp_path / "chart.png"
    done = run_cli("palette", "--sheet", chart)
    assert done.returncode == 0, done.stderr
    px, _ = images.read_image(chart)
    assert px.shape[0] > 200 and px.shape[1] > 400
    assert run_cli("palette", "--sheet", tmp_path / "x.png", "--model", "cmyk").returncode == 2


def test_palette_chart_shows_hsl_over_kubelka_munk_for_each_pair():
    from iriscompile.colour import kubelka_munk as km
    from iriscompile.match import paintchart

    paints = paint.DEFAULT_PALETTE
    px = paintchart.chart(paints, [0.5])
    i, j = 2, 7                                  # burnt umber with 50 % cobalt blue
    assert (paints[i].name, paints[j].name) == ("burnt_umber", "cobalt_blue")
    x = paintchart.LEFT + j * (paintchart.CELL + paintchart.GAP) + paintchart.CELL // 2
    y = paintchart.TOP + i * (paintchart.CELL + paintchart.GAP)
    (t0, t1), (b0, b1) = paintchart._bands(2)
    top, bottom = px[y + (t0 + t1) // 2, x], px[y + (b0 + b1) // 2, x]
    np.testing.assert_allclose(top, paint.mix_hsl(paints[i].srgb, paints[j].srgb, 0.5), atol=1e-6)
    np.testing.assert_allclose(bottom, km.mix_km(paints[i].srgb, paints[j].srgb, 0.5), atol=1e-6)
    one = paintchart.chart(paints, [0.5], ("kubelka-munk",))
    np.testing.assert_allclose(one[y + 5, x], bottom, atol=1e-6)


# ---------------------------------------------------------------------------------------------
# Bad input: exit 1 and one clear line


def test_not_an_image(tmp_path):
    bad = tmp_path / "notes.jpg"
    bad.write_text("not a picture")
    done = run_cli("match", bad, "-o", tmp_path / "r.yaml")
    assert done.returncode == 1 and "cannot read" in done.stderr and "Traceback" not in done.stderr


def test_an_image_with_no_eye(tmp_path):
    flat = tmp_path / "grey.png"
    rng = np.random.default_rng(1)
    store.write_png(flat, np.clip(0.6 + rng.normal(0, 0.01, (160, 160, 3)), 0, 1).astype(np.float32))
    done = run_cli("match", flat, "-o", tmp_path / "r.yaml")
    assert done.returncode == 1 and "no eye" in done.stderr, done.stderr
    assert not (tmp_path / "r.yaml").exists()


def test_circles_outside_the_image(tmp_path):
    flat = tmp_path / "grey.png"
    store.write_png(flat, np.full((100, 100, 3), 0.5, np.float32))
    done = run_cli("match", flat, "-o", tmp_path / "r.yaml", "--pupil", "300,50,10", "--iris", "300,50,40")
    assert done.returncode == 1 and "outside" in done.stderr, done.stderr


def test_an_iris_under_the_usable_minimum(tmp_path):
    folder = tmp_path
    recipe = folder / "eye.yaml"
    recipe.write_text(unseen_recipe(7, "blue", "detail", False))
    clean = photograph.read_photo(str(render(recipe, folder / "clean.png", 160)))
    h, w = clean.shape[:2]
    closed = clean.copy()
    closed[: int(h * 0.47)] = [0.5, 0.3, 0.2]        # an eye nearly closed: a slit of iris is left
    closed[int(h * 0.56):] = [0.5, 0.3, 0.2]
    photo_file = folder / "slit.png"
    store.write_png(photo_file, srgb.linear_to_srgb(closed))
    done = run_cli("match", photo_file, "-o", folder / "r.yaml", "--pupil", "80,80,20", "--iris", "80,80,57")
    assert done.returncode == 1 and "can be measured" in done.stderr, done.stderr


def test_limbus_points_give_the_circle_through_them():
    """--limbus: points read off the photo on the iris's edge; three give the circle exactly, more
    (a hand's few pixels off) its least-squares circle."""
    from iriscompile import numbers

    assert tuple(round(v, 6) for v in numbers.circle_through("60,100,140,100,100,140")) == (100.0, 100.0, 40.0)
    rng = np.random.default_rng(3)
    a = np.radians([-30, 0, 30, 60, 90, 120, 150, 180, 210])      # no points under the upper lid
    x, y = 812.5 + 131 * np.cos(a) + rng.normal(0, 1.5, a.size), 604 + 131 * np.sin(a) + rng.normal(0, 1.5, a.size)
    cx, cy, r = numbers.circle_through(",".join(f"{v:.1f}" for p in zip(x, y) for v in p))
    assert abs(cx - 812.5) < 1.5 and abs(cy - 604) < 1.5 and abs(r - 131) < 1.5, (cx, cy, r)


def test_usage_errors_exit_2(tmp_path):
    assert run_cli("match", "x.png").returncode == 2
    assert run_cli("match", "x.png", "-o", "r.yaml", "--pupil", "1,2").returncode == 2


# ---------------------------------------------------------------------------------------------
# Real-photo cases made at run time: pictures without an eye are refused, never fitted, and every
# output is claimed before a minute of fitting starts


def _skin(rng, h, w):
    """A warm skin-like field with pores and a soft gradient (no eye in it)."""
    base = np.array([0.55, 0.33, 0.24], np.float32)
    yy = np.linspace(0.85, 1.1, h)[:, None, None]
    img = base * yy * (1 + rng.normal(0, 0.03, (h, w, 1))).astype(np.float32)
    return np.clip(img, 0, 1)


def _brow(rng, h, w):
    """Skin crossed by a band of dark, slanted hair strokes: an eyebrow crop."""
    img = _skin(rng, h, w)
    for _ in range(900):
        x, y = rng.uniform(0, w), rng.uniform(0.3 * h, 0.7 * h)
        n = rng.integers(8, 24)
        t = np.arange(n)
        xs = np.clip((x + t * 1.5).astype(int), 0, w - 1)
        ys = np.clip((y - t * 0.35).astype(int), 0, h - 1)
        img[ys, xs] = [0.06, 0.04, 0.03]
    return img


@pytest.mark.parametrize("make", [_skin, _brow], ids=["skin", "eyebrow"])
def test_a_picture_without_an_eye_is_refused(tmp_path, make):
    rng = np.random.default_rng(3)
    photo_file = tmp_path / "noeye.png"
    store.write_png(photo_file, srgb.linear_to_srgb(make(rng, 300, 480)))
    done = run_cli("match", photo_file, "-o", tmp_path / "r.yaml", timeout=120)
    assert done.returncode == 1, done.stderr
    assert "found no eye" in done.stderr and "--pupil" in done.stderr and "Traceback" not in done.stderr, done.stderr
    assert not (tmp_path / "r.yaml").exists()


def test_a_refusal_with_sheet_draws_the_pixel_grid_to_point_at_the_limbus(tmp_path):
    """No eye found and --sheet asked: the sheet is the photo with a labelled grid, so the
    --limbus points can be read off it; the refusal says so and no recipe is written."""
    rng = np.random.default_rng(3)
    photo_file = tmp_path / "brow.png"
    store.write_png(photo_file, srgb.linear_to_srgb(_brow(rng, 200, 300)))
    done = run_cli("match", photo_file, "-o", tmp_path / "r.yaml", "--sheet", tmp_path / "s.png", timeout=120)
    assert done.returncode == 1 and "found no eye" in done.stderr and "--limbus" in done.stderr, done.stderr
    assert f"{tmp_path / 's.png'} shows the photo with a pixel grid" in done.stderr, done.stderr
    assert not (tmp_path / "r.yaml").exists()
    grid, _ = images.read_image(tmp_path / "s.png")
    # 300 px across: a line every 25 px of the photo, the photo enlarged 4 times
    assert grid.shape[:2] == (800, 1200), grid.shape
    black = np.zeros((200, 300, 3), np.float32)
    drawn = sheet.grid_sheet(black)
    assert drawn.shape == (800, 1200, 3)
    assert drawn[410, 100].min() > 0.2 and drawn[410, 102].max() == 0.0     # x = 25 is a line, x = 25.5 is not
    assert drawn[100, 610].min() > 0.2 and drawn[102, 610].max() == 0.0     # y = 25
    assert drawn[:20, 100:160].max() > 0.5 and drawn[40:60, 100:160].max() < 0.5   # its label along the top


def test_match_claims_its_outputs_before_it_fits(tmp_path):
    """An output that is an input, two outputs in one file, or a missing folder: refused at once."""
    photo_file = tmp_path / "p.png"
    store.write_png(photo_file, srgb.linear_to_srgb(_skin(np.random.default_rng(1), 64, 64)))
    palette = tmp_path / "pal.yaml"
    palette.write_text((ROOT / "recipes" / "minimal.yaml").read_text())
    before = photo_file.read_bytes(), palette.read_text()
    cases = [(["--sheet", photo_file], "is an input"),
             (["--json", tmp_path / "r.yaml"], "two outputs cannot share it"),
             (["--sheet", tmp_path / "nowhere" / "s.png"], "does not exist")]
    for extra, said in cases:
        done = run_cli("match", photo_file, "-o", tmp_path / "r.yaml", *extra, timeout=60)
        assert done.returncode == 1 and said in done.stderr, (extra, done.stderr)
    done = run_cli("match", photo_file, "--palette", palette, "-o", palette, "--force", timeout=60)
    assert done.returncode == 1 and "is an input" in done.stderr, done.stderr
    assert (photo_file.read_bytes(), palette.read_text()) == before


def test_a_render_s_circles_are_checked_against_where_a_front_render_puts_the_eye():
    """The search once took a dark iris's pupil for the limbus in the fit's own render (p3-006, a
    real portrait crop): circles a front render cannot have send the fit to the real-photo finder."""
    from iriscompile.match import detect, fit
    from iriscompile.match.photograph import Circle

    w = 216
    r = fit.RENDER_IRIS_SHARE * w
    nan = float("nan")
    expected = detect.Detection(Circle(108.0, 108.0, 13.0), Circle(108.0, 108.0, r), nan, nan)
    good = detect.Detection(Circle(108.5, 107.6, 13.4), Circle(108.2, 108.1, r), nan, nan)
    assert fit._plausible_render_circles(good, expected)
    pupil_as_iris = detect.Detection(Circle(108.2, 107.9, 13.3), Circle(104.1, 107.9, 28.8), nan, nan)
    assert not fit._plausible_render_circles(pupil_as_iris, expected)
    off_centre = detect.Detection(Circle(96.0, 108.0, 13.0), Circle(96.0, 108.0, r), nan, nan)
    assert not fit._plausible_render_circles(off_centre, expected)
    pupil_aside = detect.Detection(Circle(118.0, 108.0, 13.0), Circle(108.0, 108.0, r), nan, nan)
    assert not fit._plausible_render_circles(pupil_aside, expected)
    pupil_too_small = detect.Detection(Circle(108.0, 108.0, 9.0), Circle(108.0, 108.0, r), nan, nan)
    assert not fit._plausible_render_circles(pupil_too_small, expected)


def test_central_heterochromia_is_fitted_as_a_pupillary_zone_of_its_own_colour(tmp_path):
    """A blue iris with an amber pupillary zone (central heterochromia), drawn with numpy as the
    finder's tests draw their eyes: the recipe paints the zone amber over a blue base, and its
    render's inner third is amber and its outer third blue, each within dE00 3 of the photo's.
    (The other cases read photo and render through label circles; a drawing has no painted
    pupillary margin, so its render is read as the fit reads one.)"""
    from test_findeye import draw_eye

    photo = tmp_path / "heterochromia.png"
    store.write_png(str(photo), draw_eye(w=640, h=420, r=110, iris=(0.10, 0.16, 0.26),
                                         collarette=(0.5, (0.40, 0.20, 0.05)), opening=(2.2, 1.2)))
    fitted = tmp_path / "fitted.yaml"
    done = run_cli("match", photo, "-o", fitted, "--rounds", "3", timeout=300)
    assert done.returncode == 0, done.stderr
    text = fitted.read_text()
    assert "family: blue" in text and "pupillary zone" in text, text
    photo_thirds, _ = zone_lab(photograph.read_photo(str(photo)), photograph.Circle(320, 215, 33),
                               photograph.Circle(320, 215, 110))          # as drawn
    rendered = render(fitted, tmp_path / "fitted.png", size=256)
    # the render read as the fit reads its renders (the pupil's edge where it shows, with the
    # painted pupillary margin inside it, as in the photo, not through the label's hole; its
    # catch-lights from the same recipe painted black)
    import yaml

    black = yaml.safe_load(text)
    black["palette"]["test_black"] = "#000000"
    black["base"]["colour"] = "test_black"
    for layer in black["layers"]:
        layer["colour"] = "test_black"
    (tmp_path / "black.yaml").write_text(yaml.safe_dump(black))
    lights = photograph.read_photo(str(render(tmp_path / "black.yaml", tmp_path / "black.png", size=256)))
    reading = measure.read_render(photograph.read_photo(str(rendered)), reflections=lights)
    render_thirds = {z: mixing.linear_to_lab(c) for z, c in reading.measurement.thirds.items()}
    hue = lambda lab: math.degrees(math.atan2(lab[2], lab[1])) % 360  # noqa: E731
    for thirds in (photo_thirds, render_thirds):
        assert 30 <= hue(thirds["inner third"]) <= 80 and thirds["inner third"][2] > 15, thirds   # amber
        assert thirds["outer third"][2] < -10, thirds                                             # blue
    errors = {z: float(mixing.delta_e(photo_thirds[z], render_thirds[z])) for z in photo_thirds}
    print("heterochromia thirds dE00", errors)
    assert max(errors.values()) <= 3.0, errors


def test_a_render_s_circles_from_its_geometry_are_its_label_render_s(tmp_path):
    """The last resort for a render whose circles neither finder can read (a very dark fitted iris):
    the circles the geometry puts there, against the label render's."""
    from iriscompile.match import fit
    from iriscompile.model import Options
    from iriscompile.pipeline import load, resolve

    import yaml

    size = 192
    for diameter in (None, 2.5, 7.0):       # as painted, constricted, dilated
        path = ROOT / "recipes" / "blue-50.yaml"
        if diameter is not None:
            data = yaml.safe_load(path.read_text())
            data.setdefault("geometry", {})["pupil_diameter"] = diameter
            path = tmp_path / f"blue-50-pupil-{diameter}.yaml"
            path.write_text(yaml.safe_dump(data))
        recipe = load(str(path))
        scene = resolve(recipe, Options(width=size, height=size, quality="preview", view="front"))
        got = fit.geometric_render_circles(scene, recipe.geometry, size)
        pupil, iris = truth(path, tmp_path, size=size)
        for want, have in ((pupil, got.pupil), (iris, got.iris)):
            assert math.hypot(want.x - have.x, want.y - have.y) <= 0.02 * iris.r, (diameter, want, have)
            assert abs(want.r - have.r) <= 0.03 * iris.r, (diameter, want, have)
