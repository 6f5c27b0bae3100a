"""Tests for the standard texture library: measurable properties of every texture kind."""

from __future__ import annotations

import dataclasses

import numpy as np
import OpenImageIO as oiio
import pytest

from iriscompile.cli import main
from iriscompile.textures import TextureError, find_texture, generate_library, generate_texture, load_manifest, read_opacity_png, texture_path, write_opacity_png
from iriscompile.textures.generators import PUPIL_RHO, SCLERA_LIMBUS_RHO, polar_grid, smoothstep
from iriscompile.textures.library import IRIS_COMPONENTS, STYLES
from iriscompile.textures.scan import import_scan
from iriscompile.textures.sheet import contact_sheet

SIZE = 256
SPECS = load_manifest()


def specs_of(component, style=None):
    return [s for s in SPECS if s.component == component and (style is None or s.style == style)]


@pytest.fixture(scope="module")
def images():
    """Every generated texture at 256 px, computed once."""
    return {s.name: generate_texture(s, SIZE) for s in SPECS if not s.is_scan}


def ink_fraction(image, inside):
    """Share of the total paint that lies where ``inside`` is true."""
    return float(image[inside].sum() / image.sum())


def rho():
    return polar_grid(SIZE)[0]


def polar_resample(image, rho_min, rho_max):
    """Bilinear resampling onto a (theta, rho) grid with about 1 px spacing both ways."""
    half = SIZE / 2
    n_rho = max(int((rho_max - rho_min) * half), 2)
    n_theta = int(2 * np.pi * rho_max * half)
    radii = np.linspace(rho_min, rho_max, n_rho)
    angles = np.linspace(0, 2 * np.pi, n_theta, endpoint=False)
    x = half + radii[None, :] * np.cos(angles[:, None]) * half - 0.5
    y = half - radii[None, :] * np.sin(angles[:, None]) * half - 0.5
    x0, y0 = np.floor(x).astype(int), np.floor(y).astype(int)
    fx, fy = x - x0, y - y0
    def at(r, c):
        return image[np.clip(r, 0, SIZE - 1), np.clip(c, 0, SIZE - 1)]
    top = at(y0, x0) * (1 - fx) + at(y0, x0 + 1) * fx
    bottom = at(y0 + 1, x0) * (1 - fx) + at(y0 + 1, x0 + 1) * fx
    return top * (1 - fy) + bottom * fy, radii, angles


def gradient_energy_ratio(image, rho_min, rho_max):
    """Energy of d/d(arc length) across the radius over energy of d/d(rho) along it."""
    polar, radii, angles = polar_resample(image, rho_min, rho_max)
    d_theta = np.diff(polar, axis=0, append=polar[:1]) / (radii[None, :] * (angles[1] - angles[0]))
    d_rho = np.diff(polar, axis=1) / (radii[1] - radii[0])
    return float(np.mean(d_theta ** 2) / np.mean(d_rho ** 2))


def high_frequency_share(image):
    """Share of the (non-DC) spectral power above a quarter of the Nyquist frequency.

    Measured inside rho < ~0.95 (smooth window) so the iris' own hard edge at rho = 1, which
    every limbus texture has, does not swamp the texture's own detail.
    """
    image = image * (1.0 - smoothstep(0.85, 0.97, rho()))
    power = np.abs(np.fft.fft2(image - image.mean())) ** 2
    freq = np.fft.fftfreq(image.shape[0])
    radius = np.hypot(freq[:, None], freq[None, :])
    return float(power[radius > 0.125].sum() / power.sum())


# --- manifest ---------------------------------------------------------------------------------


def test_manifest_names_unique_and_well_formed():
    names = [s.name for s in SPECS]
    assert len(names) == len(set(names))
    assert all(set(n) <= set("abcdefghijklmnopqrstuvwxyz0123456789-") for n in names)
    assert all(s.size == 1024 for s in SPECS)


def test_every_component_and_style_has_entries():
    for component in IRIS_COMPONENTS:
        for style in STYLES:
            assert specs_of(component, style), f"no {component} texture in style {style}"
    for style in STYLES:
        assert len(specs_of("stroma", style)) >= 3
        assert len(specs_of("collarette", style)) >= 2
    for family in ("blue", "green", "brown"):
        assert len([s for s in specs_of("base") if s.family == family]) >= 2
    assert find_texture("sclera-vessels", SPECS).component == "sclera"


def test_bad_manifests_are_rejected_with_a_message(tmp_path):
    entry = ("  - {name: NAME, component: stroma, style: detail, generator: stroma_dots,"
             " params: PARAMS, seed: 1}\n")
    cases = {
        "Bad_Name": ("Bad_Name", "{}"),
        "appears twice": ("a-1", "{}") ,
        "no parameter": ("a-2", "{radiuss: 0.1}"),
    }
    for expected, (name, params) in cases.items():
        body = entry.replace("NAME", name).replace("PARAMS", params)
        if expected == "appears twice":
            body = body * 2
        manifest = tmp_path / "manifest.yaml"
        manifest.write_text("textures:\n" + body)
        with pytest.raises(TextureError, match=expected):
            load_manifest(manifest)
    with pytest.raises(TextureError, match="cannot read"):
        load_manifest(tmp_path / "missing.yaml")


# --- where each component puts its paint -------------------------------------------------------


def test_collarette_ink_lies_inside_half_the_iris_radius(images):
    r = rho()
    for spec in specs_of("collarette"):
        image = images[spec.name]
        assert image.sum() > 0, spec.name
        assert image[r >= 0.5].max() == 0.0, spec.name
        assert ink_fraction(image, (r > PUPIL_RHO - 0.01) & (r < 0.5)) == pytest.approx(1.0)
        # ...and the wavy ring is there: the band 0.42-0.5 holds a good share of the paint.
        assert ink_fraction(image, r > 0.42) > 0.2, spec.name


def test_sphincter_ink_lies_near_the_pupil(images):
    r = rho()
    for spec in specs_of("sphincter"):
        assert ink_fraction(images[spec.name], (r > 0.31) & (r < 0.45)) > 0.97, spec.name


def test_limbus_ink_lies_at_the_outer_edge(images):
    r = rho()
    for spec in specs_of("limbus"):
        image = images[spec.name]
        assert ink_fraction(image, r > 0.72) > 0.95, spec.name
        assert image[(r > 0.96) & (r < 0.99)].mean() > 0.8, spec.name
        assert image[r > 1.0 + 2.0 / SIZE].max() == 0.0, spec.name


def test_pupil_is_a_soft_black_dot(images):
    r = rho()
    for spec in specs_of("pupil"):
        image = images[spec.name]
        assert image[r < 0.28].min() > 0.99, spec.name
        assert ink_fraction(image, r < 0.4) > 0.97, spec.name
        # soft edge: some values strictly between no paint and full paint at the margin
        margin = image[(r > 0.31) & (r < 0.37)]
        assert ((margin > 0.05) & (margin < 0.95)).mean() > 0.05, spec.name


def test_stroma_covers_the_iris_but_not_the_pupil(images):
    r = rho()
    for spec in specs_of("stroma"):
        image = images[spec.name]
        assert image[r < 0.3].max() == 0.0, spec.name
        assert ink_fraction(image, (r > 0.36) & (r < 0.66)) > 0.15, spec.name
        assert ink_fraction(image, (r > 0.66) & (r <= 1.0)) > 0.3, spec.name
        # paint in each quadrant of the circle, not in one patch
        quadrants = [image[: SIZE // 2, : SIZE // 2], image[: SIZE // 2, SIZE // 2:],
                     image[SIZE // 2:, : SIZE // 2], image[SIZE // 2:, SIZE // 2:]]
        assert min(q.sum() for q in quadrants) > 0.1 * image.sum() / 4, spec.name


def test_base_layers_are_dense_and_fill_the_square(images):
    for spec in specs_of("base"):
        image = images[spec.name]
        assert image.mean() > 0.6, spec.name
        assert image[0, 0] > 0.3 and image[-1, -1] > 0.3, spec.name  # corners filled
    brown = np.mean([images[s.name].mean() for s in specs_of("base") if s.family == "brown"])
    blue = np.mean([images[s.name].mean() for s in specs_of("base") if s.family == "blue"])
    assert brown > blue  # brown bases are denser


def test_sclera_vessels_run_outside_the_limbus(images):
    image = images["sclera-vessels"]
    r = rho()
    assert image[r < SCLERA_LIMBUS_RHO].max() == 0.0
    assert image.max() > 0.5
    assert 0.002 < image.mean() < 0.1  # thin vessels, not a wash


# --- structure ---------------------------------------------------------------------------------


def test_radial_smears_have_more_energy_across_the_radius_than_along_it(images):
    for spec in SPECS:
        # brown bases are smooth clouds by design (Figure 5), so only blue and green here
        if spec.generator == "stroma_fibres" or spec.family in ("blue", "green"):
            ratio = gradient_energy_ratio(images[spec.name], 0.45, 0.9)
            assert ratio > 4.0, f"{spec.name}: across/along gradient energy {ratio:.2f}"
    for spec in SPECS:
        if spec.generator == "collarette_spokes":
            ratio = gradient_energy_ratio(images[spec.name], 0.37, 0.41)
            assert ratio > 4.0, f"{spec.name}: across/along gradient energy {ratio:.2f}"


def test_isotropic_dots_are_not_radially_streaked(images):
    # the measure above must be able to fail: round dots give a ratio near 1
    ratio = gradient_energy_ratio(images["stroma-dots-dit-dot-1"], 0.45, 0.9)
    assert ratio < 1.5


def test_smeared_variants_have_less_high_frequency_energy_than_detail_ones(images):
    for component in ("stroma", "collarette", "sphincter", "limbus", "pupil"):
        smeared = [high_frequency_share(images[s.name]) for s in specs_of(component, "smeared")]
        detail = [high_frequency_share(images[s.name]) for s in specs_of(component, "detail")]
        assert max(smeared) < min(detail), (component, smeared, detail)


# --- determinism and files ---------------------------------------------------------------------


def test_same_seed_same_bytes_other_seed_different(tmp_path):
    spec = find_texture("stroma-radial-detail-1", SPECS)
    first = write_opacity_png(tmp_path / "a.png", generate_texture(spec, SIZE))
    second = write_opacity_png(tmp_path / "b.png", generate_texture(spec, SIZE))
    assert first.read_bytes() == second.read_bytes()
    other = dataclasses.replace(spec, seed=spec.seed + 1)
    difference = np.abs(generate_texture(other, SIZE) - generate_texture(spec, SIZE))
    assert difference.mean() > 0.02


def test_png_is_16_bit_single_channel_square(tmp_path):
    path = write_opacity_png(tmp_path / "t.png", np.linspace(0, 1, 64 * 64).reshape(64, 64))
    image = oiio.ImageInput.open(str(path))
    spec = image.spec()
    image.close()
    assert (spec.width, spec.height, spec.nchannels) == (64, 64, 1)
    assert spec.format == oiio.TypeDesc("uint16")
    values = read_opacity_png(path)
    assert values[0, 0] == 0.0 and values[-1, -1] == 1.0
    assert values[0, 1] > values[0, 0]  # row 0 stays row 0, columns in order
    assert not list(tmp_path.glob(".*tmp*"))  # no temp file left behind


def test_generate_library_regenerates_only_what_changed(tmp_path):
    chosen = [find_texture(n, SPECS) for n in ("pupil-disc-smeared-1", "limbus-ring-smeared-1")]
    made = []
    paths = generate_library(tmp_path, chosen, size=64, jobs=1,
                             on_generated=lambda spec, path: made.append(spec.name))
    assert made == [s.name for s in chosen]
    assert paths == [texture_path(s, tmp_path) for s in chosen]
    assert all(p.is_file() for p in paths)
    made.clear()
    generate_library(tmp_path, chosen, size=64, jobs=1, on_generated=lambda s, p: made.append(s.name))
    assert made == []
    changed = [dataclasses.replace(chosen[0], params={"soft": 0.05}), chosen[1]]
    generate_library(tmp_path, changed, size=64, jobs=1, on_generated=lambda s, p: made.append(s.name))
    assert made == ["pupil-disc-smeared-1"]
    with pytest.raises(TextureError, match="no texture named"):
        generate_library(tmp_path, chosen, names=["nope"], size=64)


def test_textures_command(tmp_path, capsys):
    assert main(["textures", "--out", str(tmp_path), "--size", "32", "pupil-disc-detail-1"]) == 0
    assert capsys.readouterr().out.startswith("textures: 1 generated, 0 up to date")
    assert (tmp_path / "pupil-disc-detail-1.png").is_file()
    # errors go through the one error handler of cli.main, as every command's do
    assert main(["textures", "--out", str(tmp_path), "--size", "32", "no-such-texture"]) == 1
    assert capsys.readouterr().err.startswith("iriscompile: error: no texture named")


# --- import-scan ----------------------------------------------------------------------------


def write_scan(path, rgb):
    buf = oiio.ImageBuf(oiio.ImageSpec(rgb.shape[1], rgb.shape[0], 3, oiio.FLOAT))
    buf.set_pixels(oiio.ROI(0, rgb.shape[1], 0, rgb.shape[0], 0, 1, 0, 3), rgb.astype(np.float32))
    assert buf.write(str(path))


def test_import_scan_inverts_and_applies_black_and_white_points(tmp_path):
    scan = np.ones((120, 160, 3))           # white paper
    scan[20:60, 40:80] = 0.0                # black ink
    scan[20:60, 100:140] = [0.5, 0.5, 0.5]  # grey wash
    write_scan(tmp_path / "scan.tif", scan)
    out = import_scan(tmp_path / "scan.tif", tmp_path / "plain.png", crop=(20, 0, 120, 120),
                      size=120)
    opacity = read_opacity_png(out)
    assert opacity.shape == (120, 120)
    assert opacity[5, 5] == 0.0        # paper -> no paint
    assert opacity[40, 40] == 1.0      # ink -> full paint (scan x=60)
    assert opacity[40, 100] == pytest.approx(0.5, abs=1e-3)  # grey (scan x=120)
    leveled = read_opacity_png(import_scan(tmp_path / "scan.tif", tmp_path / "lv.png",
                                           crop=(20, 0, 120, 120), size=120, black=0.25,
                                           white=0.5))
    assert leveled[40, 100] == 0.0     # grey at the white point -> paper
    leveled = read_opacity_png(import_scan(tmp_path / "scan.tif", tmp_path / "lv2.png",
                                           centre=(100, 40, 60), size=60, black=0.5, white=1.0))
    assert leveled[30, 40] == 1.0      # grey at the black point -> full paint (scan 121, 41)
    assert leveled[0, 0] == 0.0        # off the scan: paper


def test_import_scan_reads_transparent_pixels_as_paper(tmp_path):
    """An RGBA scan (a layer cut out in an image editor): alpha 0 is no paint, whatever colour the
    pixel stores; half-transparent black ink is half paint (the pixel over white paper)."""
    px = np.zeros((64, 64, 4), np.float32)        # transparent black: the PNG stores 0, 0, 0, 0
    px[:, :16] = (0, 0, 0, 1)                     # opaque black ink
    px[:, 16:32] = (0, 0, 0, 0.5)                 # half-transparent black ink
    px[:32, 48:] = (0.2, 0.1, 0.0, 0)             # transparent, a dark colour stored under alpha 0
    buf = oiio.ImageBuf(oiio.ImageSpec(64, 64, 4, oiio.UINT8))
    buf.specmod().attribute("oiio:UnassociatedAlpha", 1)      # write these straight, as an editor does
    buf.set_pixels(oiio.ROI(0, 64, 0, 64, 0, 1, 0, 4), px)
    assert buf.write(str(tmp_path / "cut.png"))
    opacity = read_opacity_png(import_scan(tmp_path / "cut.png", tmp_path / "op.png", size=64))
    assert opacity[:, 2:14].min() == 1.0                      # ink
    assert opacity[:, 18:30] == pytest.approx(0.5, abs=0.01)  # half the ink over paper
    assert opacity[:, 36:].max() == 0.0                       # transparent: paper, not full paint


def test_import_scan_command_errors_are_one_line(tmp_path, capsys):
    (tmp_path / "garbage.png").write_text("not an image")
    for source in ("missing.tif", "garbage.png"):
        assert main(["import-scan", str(tmp_path / source), "-o", str(tmp_path / "out.png")]) == 1
        err = capsys.readouterr().err
        assert err.startswith("iriscompile: error: cannot read scan") and err.count("\n") == 1
    write_scan(tmp_path / "wide.tif", np.ones((10, 20, 3)))
    assert main(["import-scan", str(tmp_path / "wide.tif"), "-o", str(tmp_path / "out.png")]) == 1
    assert "not square" in capsys.readouterr().err


def test_a_bad_manifest_is_a_positioned_diagnostic(tmp_path, capsys):
    manifest = tmp_path / "manifest.yaml"
    manifest.write_text("textures:\n  - name: a-2\n    component: stroma\n    style: detail\n"
                        "    generator: stroma_dots\n    params: {radiuss: 0.1}\n    seed: 1\n")
    assert main(["textures", "--manifest", str(manifest), "--out", str(tmp_path / "t")]) == 1
    assert capsys.readouterr().err == (f"{manifest}:6:13: error: texture 'a-2': stroma_dots has no "
                                       "parameter(s) radiuss\n")
    manifest.write_text("textures: [\n")
    assert main(["textures", "--manifest", str(manifest), "--out", str(tmp_path / "t")]) == 1
    err = capsys.readouterr().err
    assert err.startswith(f"{manifest}:2:1: error: YAML syntax") and err.count("\n") == 1


def test_import_scan_register_appends_a_usable_entry(tmp_path):
    manifest = tmp_path / "manifest.yaml"
    manifest.write_text("# comment kept\nsize: 64\ntextures:\n")
    write_scan(tmp_path / "scan.tif", np.ones((32, 32, 3)) * 0.25)
    assert main(["import-scan", str(tmp_path / "scan.tif"), "-o", str(tmp_path / "scans" / "my-stroma.png"),
                 "--size", "32", "--register", "--component", "stroma", "--style", "detail",
                 "--manifest", str(manifest)]) == 0
    specs = load_manifest(manifest)
    assert [s.name for s in specs] == ["my-stroma"] and specs[0].is_scan
    assert manifest.read_text().startswith("# comment kept")
    assert texture_path(specs[0], tmp_path / "build") == tmp_path / "scans" / "my-stroma.png"
    assert generate_library(tmp_path / "build", specs) == [tmp_path / "scans" / "my-stroma.png"]
    assert read_opacity_png(specs[0].file).mean() == pytest.approx(0.75, abs=1e-3)


# --- contact sheet ---------------------------------------------------------------------------


def test_contact_sheet_has_the_expected_size_and_shows_ink_on_paper(tmp_path):
    paths = []
    for i, value in enumerate((0.0, 1.0, 0.5)):
        paths.append((write_opacity_png(tmp_path / f"t{i}.png", np.full((40, 40), value)),
                      f"tex-{i}"))
    out = contact_sheet(paths, tmp_path / "sheet.png", thumb=32, columns=2)
    sheet = oiio.ImageBuf(str(out))
    spec = sheet.spec()
    # 2 columns x 2 rows of (thumb + gap) plus a gap, label strip under each thumbnail
    assert (spec.width, spec.height, spec.nchannels) == (2 * 38 + 6, 2 * (32 + 18 + 6) + 6, 3)
    pixels = sheet.get_pixels(oiio.FLOAT)
    assert pixels[6 + 16, 6 + 16].min() > 0.99          # no paint -> white paper
    assert pixels[6 + 16, 6 + 38 + 16].max() < 0.25     # full paint -> dark ink
    label_strip = pixels[6 + 32:6 + 32 + 18, 6:6 + 32]
    assert label_strip.min() < 0.5                      # a label was drawn


# --- what a seed varies (patterns: seeded, textures/identity.py) ------------------------------


def _collarette_radius(image):
    """The collarette ring's radius: per angle the radius of the most ink between the pupil and
    half the iris radius (the ring, which the spokes feed into), the median over the angles."""
    polar, radii, _ = polar_resample(image, 0.34, 0.5)
    return float(np.median(radii[np.argmax(polar, axis=1)]))


def test_a_seed_is_an_eye_whose_traits_every_seeded_layer_shares():
    """An eye's traits come from its seed alone: two layers of one eye (two pattern seeds) have
    their collarette at one radius, another eye has it elsewhere, by the offset its traits draw;
    the manifest's own texture keeps the library's radius."""
    from iriscompile.textures.identity import TRAITS, eye_params, eye_traits, seeded_spec

    spec = find_texture("collarette-spokes-detail-1", SPECS)
    assert eye_traits(101) == eye_traits(101) and eye_traits(101) != eye_traits(103)
    low, high = TRAITS["collarette radius"][:2]
    for eye in (101, 103):
        want = spec.params["ring_radius"] + eye_traits(eye)["collarette radius"]
        assert spec.params["ring_radius"] + low <= want <= spec.params["ring_radius"] + high
        layers = [_collarette_radius(generate_texture(seeded_spec(spec, s, eye), SIZE)) for s in (11, 12)]
        assert abs(layers[0] - layers[1]) < 0.01, (eye, layers)
        assert abs(np.mean(layers) - want) < 0.012, (eye, layers, want)
    # 101 and 103 draw collarettes 0.048 apart: each eye's is measured where its traits put it
    assert abs(eye_traits(101)["collarette radius"] - eye_traits(103)["collarette radius"]) > 0.03
    assert abs(_collarette_radius(generate_texture(spec, SIZE)) - spec.params["ring_radius"]) < 0.012
    # a trait scales only what the kind has: no dots appear where the library paints none
    limbus = find_texture("limbus-ring-detail-1", SPECS)
    assert eye_params(limbus.generator, limbus.params, 101).get("dots", 0) == 0


def _pattern(image):
    from iriscompile.match import measure

    return measure.map_pattern(image, PUPIL_RHO)


def _radial_share(image):
    return _pattern(image).radial_share


def test_contraction_furrows_run_round_the_iris_unlike_every_dot_and_smear(images):
    """Real irises' unwrapped texture has radial shares of 0.31-0.69 (bench/realphotos.py), lower
    than any dot or smear map: the furrow maps run round the iris, below all of those."""
    furrows = [s for s in SPECS if s.generator == "stroma_furrows"]
    others = [s for s in specs_of("stroma") if s.generator != "stroma_furrows"]
    assert {s.style for s in furrows} == set(STYLES)
    highest = max(_radial_share(images[s.name]) for s in furrows)
    lowest = min(_radial_share(images[s.name]) for s in others)
    assert highest < lowest, (highest, lowest)


def test_the_alignment_tells_every_furrow_map_from_every_dot_map(images):
    """Dots have no orientation (alignment near 2 x 20 / 90 = 0.44); furrows run round the iris, so
    their energy lies along the concentric axis: every furrow map's alignment is above every dot
    map's, whatever their radial shares (bench/texture_patterns.py prints them all)."""
    furrows = [s for s in SPECS if s.generator == "stroma_furrows"]
    dots = [s for s in SPECS if s.generator == "stroma_dots"]
    lowest = min(_pattern(images[s.name]).alignment for s in furrows)
    highest = max(_pattern(images[s.name]).alignment for s in dots)
    assert lowest > highest + 0.05, (lowest, highest)


def test_a_map_only_a_layer_naming_it_paints_is_never_picked_by_seed():
    """`pick: named` maps (the furrows) join the library without repainting any recipe whose layer
    names only its component; the matcher still sees them."""
    from iriscompile.compiler.scene import TexturePicker

    picker = TexturePicker(SPECS)
    for style in STYLES:
        seeded = {s.name for s in picker.variants("stroma", style)}
        named = {s.name for s in picker.variants("stroma", style, named=True)}
        assert named - seeded == {f"stroma-furrows-{style}-1", f"stroma-furrows-{style}-2"}, (style, named - seeded)
        assert all(picker.pick("stroma", style, seed) in seeded for seed in range(200))


def test_the_kernels_generator_loops_give_numpys_bits(monkeypatch):
    """polar_to_square and the box blur on the kernel (eye/kernel.py polar_gather, box_blur_axis)
    give the bits generators.py's numpy gives (IRISCOMPILE_ENGINE=numpy): every generator of the
    manifest, at the library's size scaled down and at two sizes a catalog item asks for, with a
    seed of an item's."""
    from iriscompile.eye import kernel

    if kernel.load() is None:
        pytest.skip("the kernel is not built")
    specs = [s for s in load_manifest() if not s.is_scan]
    sizes = (160, 288, 384)
    made = {(s.name, n): generate_texture(dataclasses.replace(s, seed=s.seed + 7919), n) for s in specs for n in sizes}
    monkeypatch.setenv("IRISCOMPILE_ENGINE", "numpy")
    kernel.load.cache_clear()
    try:
        assert kernel.load() is None
        for s in specs:
            for n in sizes:
                assert np.array_equal(made[s.name, n], generate_texture(dataclasses.replace(s, seed=s.seed + 7919), n)), \
                    (s.name, n)
    finally:
        monkeypatch.undo()
        kernel.load.cache_clear()
    assert len({s.generator for s in specs}) >= 8


def test_the_kernels_warp_gather_wraps_any_row_as_numpy_does():
    """warp_around's gather on the kernel (kernel.c ic_warp_gather) rounds the circle by a step
    either way for the few rows a warp moves, and by the modulo beyond: rows far outside either
    way, and at exact multiples of the row count, give numpy's bits (warp_around's own path)."""
    from iriscompile.eye import kernel
    from iriscompile.textures.generators import warp_around

    if kernel.load() is None:
        pytest.skip("the kernel is not built")
    rng = np.random.default_rng(5)
    n_theta, n_rho = 48, 7
    canvas = rng.random((n_theta, n_rho), dtype=np.float32)
    rows = np.arange(n_theta, dtype=np.float32)[:, None]
    for shift in (0.0, 0.3, -0.3, 1.0, -1.0, 2.0, -2.0, 3.7, -3.7):
        turns = np.full((n_theta, n_rho), shift, np.float32) + (rng.random((n_theta, n_rho), dtype=np.float32) - 0.5) * 0.1
        f = rows + turns * n_theta
        assert f.dtype == np.float32
        fast = kernel.warp_gather(canvas, f)
        i0 = np.floor(f).astype(np.int32)
        t = f - i0
        i0 %= n_theta
        i1 = i0 + 1
        i1[i1 == n_theta] = 0
        cols = np.arange(n_rho, dtype=np.int32)[None, :]
        flat = canvas.ravel()
        a = flat[i0 * n_rho + cols]
        want = a + (flat[i1 * n_rho + cols] - a) * t
        assert fast.dtype == want.dtype and np.array_equal(fast, want), shift
    for k in (-3, -2, -1, 1, 2, 3):        # a whole number of turns: row 0, t = 0
        exact = np.full((n_theta, n_rho), k * n_theta, np.float32)
        assert np.array_equal(kernel.warp_gather(canvas, exact), np.broadcast_to(canvas[0], (n_theta, n_rho))), k
    assert np.array_equal(warp_around(canvas, np.zeros((n_theta, n_rho), np.float32)), canvas)
