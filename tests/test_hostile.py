"""Hostile recipes (issue 7): every file in tests/cases/hostile/ is run through the real CLI as a
subprocess and must give exactly the message in NAME.expected (`line:col: error: ...` lines, the
file name stripped), exit 1 and never a traceback. `ok` in NAME.expected means the recipe is valid:
those try to smuggle SDL through free text and must compile to a scene povray parses with none of
their text outside comments.

Regenerate the expected files (then read the diff!) with

    IRISCOMPILE_UPDATE_EXPECTED=1 .venv/bin/python -m pytest -q tests/test_hostile.py tests/test_invalid.py

Cases that need a big or machine-specific input (a >1 MB file, 10^5 aliased layers, symlinks out of
the recipe's folder, --allow-path) are built in tmp_path below.
"""
from __future__ import annotations

import os
import subprocess
import sys
import time
from pathlib import Path

import pytest

from casecheck import POSITIONED, assert_sdl_clean, check_batch, check_case, normalise, run_folder
from conftest import run_cli as cli

ROOT = Path(__file__).resolve().parent.parent
CASES = ROOT / "tests" / "cases" / "hostile"
PY = sys.executable
PWNED = Path("/tmp/iriscompile-pwned")


@pytest.fixture(scope="module")
def hostile_results():
    return run_folder(CASES, subprocess_prefix="yaml-")


def test_hostile_batch():
    check_batch(CASES)


HOSTILE = sorted(p.name for p in CASES.glob("*.yaml"))


def test_there_are_many_hostile_cases():
    assert len(HOSTILE) >= 60


@pytest.mark.parametrize("name", HOSTILE)
def test_hostile_case(name, hostile_results):
    check_case(name, hostile_results[name], CASES)
    assert not PWNED.exists(), "a recipe ran a command"


# --- the SDL a recipe compiles to -----------------------------------------------------------------

INJECTED = ("#system", "/etc/passwd", "#undef", "#macro", "#end", "sphere", "rm -rf", "touch")


def compile_text(path: Path, *extra, cwd=None) -> str:
    proc = cli("compile", path, *extra, cwd=cwd)
    assert proc.returncode == 0 and "Traceback" not in proc.stderr, proc.stderr
    return proc.stdout


@pytest.mark.parametrize("exact", [False, True], ids=["optimised", "exact"])
def test_free_text_never_reaches_sdl(exact):
    recipe = CASES / "inject-free-text.yaml"
    sdl = compile_text(recipe, *(["--exact"] if exact else []))
    assert_sdl_clean(sdl, INJECTED)
    # the labels do reach comments, reduced to a harmless alphabet on one line each
    if exact:
        assert "// Layer 1: stroma" in sdl


def test_free_text_scene_parses_and_renders(tmp_path):
    out = tmp_path / "eye.png"
    proc = cli("render", CASES / "inject-free-text.yaml", "-o", out, "--exact", "--width", 16, "--height", 16,
               "--quality", "draft", "--scene", tmp_path / "eye.pov", timeout=300)
    assert proc.returncode == 0, proc.stderr
    assert out.stat().st_size > 0
    assert_sdl_clean((tmp_path / "eye.pov").read_text(), INJECTED)
    assert not PWNED.exists()


def test_bundled_recipes_emit_clean_sdl():
    for recipe in sorted((ROOT / "recipes").glob("*.yaml")):
        assert_sdl_clean(compile_text(recipe, "--exact"))


# --- inputs built here: too big to keep, or about this machine's folders -------------------------

BASE = "base: {colour: titanium_white}\n"


def check_one(path: Path, *extra, cwd=None):
    proc = cli("check", path, *extra, cwd=cwd)
    assert "Traceback" not in proc.stderr, proc.stderr
    return proc


def one_error(proc, path: Path) -> str:
    assert proc.returncode == 1, proc.stderr
    lines = proc.stderr.splitlines()
    for line in lines:
        m = POSITIONED.match(line)
        assert m and m.group("path") == str(path), line
    return proc.stderr


def test_huge_file_refused(tmp_path):
    p = tmp_path / "huge.yaml"
    p.write_text(BASE + "layers: []\n" + "# padding padding padding\n" * 50_000)
    assert p.stat().st_size > 1_000_000
    err = one_error(check_one(p), p)
    assert f"{p}:1:1: error: the file is larger than 1000 kB" in err


def test_huge_sparse_file_is_not_read_whole(tmp_path):
    p = tmp_path / "sparse.yaml"
    with open(p, "wb") as f:
        f.truncate(8 * 1024 ** 3)  # 8 GB of holes: reading it all would take minutes and the memory
    err = one_error(check_one(p), p)
    assert "larger than 1000 kB" in err


def test_device_file_refused(tmp_path):
    err = one_error(check_one(Path("/dev/zero")), Path("/dev/zero"))
    assert "/dev/zero:1:1: error: cannot read the recipe: it is a device" in err


def test_fifo_refused_at_once(tmp_path):
    """A FIFO with no writer would block open() for ever; it is refused without waiting."""
    p = tmp_path / "pipe.yaml"
    os.mkfifo(p)
    proc = cli("check", p, timeout=20)
    err = one_error(proc, p)
    assert f"{p}:1:1: error: cannot read the recipe: it is a FIFO" in err
    proc = cli("compile", p, timeout=20)
    assert proc.returncode == 1 and "it is a FIFO" in proc.stderr
    # ... and as a texture file, a scan, an image to compare, a catalog
    os.mkfifo(tmp_path / "t.png")
    r = _recipe_with_file(tmp_path, "t.png")
    assert "texture file 't.png' is not a regular file" in one_error(cli("check", r, timeout=20), r)
    proc = cli("compare", tmp_path / "t.png", tmp_path / "t.png", timeout=20)
    assert proc.returncode == 1 and "is not a regular file" in proc.stderr
    proc = cli("import-scan", tmp_path / "t.png", "-o", tmp_path / "o.png", timeout=20)
    assert proc.returncode == 1 and "is not a regular file" in proc.stderr
    proc = cli("catalog", "expand", p, "-o", tmp_path / "out", timeout=20)
    assert proc.returncode == 1 and "cannot read the catalog: it is a FIFO" in proc.stderr, proc.stderr


def test_directory_and_missing_file(tmp_path):
    err = one_error(check_one(tmp_path), tmp_path)
    assert "cannot read the recipe" in err
    missing = tmp_path / "nope.yaml"
    err = one_error(check_one(missing), missing)
    assert f"{missing}:1:1: error: cannot read the recipe: No such file or directory" in err


def test_1e5_layers_by_aliases_bounded(tmp_path):
    """10^5 layers in 400 kB: the aliases would expand to half a million values."""
    p = tmp_path / "many.yaml"
    p.write_text(BASE + "layers: [&l {component: stroma, colour: cobalt_blue}" + ", *l" * 100_000 + "]\n")
    assert p.stat().st_size < 1_000_000
    err = one_error(check_one(p), p)
    assert "expands to more than 50000 values" in err


def test_2000_layers_by_aliases_refused(tmp_path):
    p = tmp_path / "many.yaml"
    p.write_text(BASE + "layers: [&l {component: stroma, colour: cobalt_blue}" + ", *l" * 1999 + "]\n")
    err = one_error(check_one(p), p)
    assert "more than 200 layers" in err
    assert len(err.splitlines()) == 1


def test_long_list_of_layers_refused(tmp_path):
    p = tmp_path / "long.yaml"
    p.write_text(BASE + "layers:\n" + "  - {component: stroma, colour: cobalt_blue}\n" * 5_000)
    err = one_error(check_one(p), p)
    assert ("more than 200 layers" in err) or ("expands to more than" in err)


def _recipe_with_file(folder: Path, rel: str) -> Path:
    p = folder / "r.yaml"
    p.write_text(BASE + f"layers:\n  - {{component: {{file: '{rel}'}}, colour: cobalt_blue}}\n")
    return p


@pytest.fixture
def outside_texture(tmp_path):
    """A real PNG outside the recipe's folder."""
    out = tmp_path / "elsewhere"
    out.mkdir()
    from iriscompile.textures import generate_library

    src = generate_library(ROOT / "build" / "textures", names=["stroma-dots-dit-dot-1"])[0]
    (out / "mask.png").write_bytes(src.read_bytes())
    (tmp_path / "recipe").mkdir()
    return out / "mask.png"


def test_symlink_out_refused_unless_allowed(tmp_path, outside_texture):
    folder = tmp_path / "recipe"
    (folder / "link.png").symlink_to(outside_texture)
    p = _recipe_with_file(folder, "link.png")
    err = one_error(check_one(p), p)
    assert "texture file 'link.png' points outside the recipe's folder" in err
    assert check_one(p, "--allow-path", outside_texture.parent).returncode == 0
    # a linked folder is the same escape
    (folder / "sub").symlink_to(outside_texture.parent, target_is_directory=True)
    p = _recipe_with_file(folder, "sub/mask.png")
    assert "points outside" in one_error(check_one(p), p)
    # ... a link to /etc too
    (folder / "etc").symlink_to("/etc", target_is_directory=True)
    p = _recipe_with_file(folder, "etc/passwd")
    assert "points outside" in one_error(check_one(p), p)


def test_absolute_path_only_with_allow_path(tmp_path, outside_texture):
    folder = tmp_path / "recipe"
    p = _recipe_with_file(folder, str(outside_texture))
    assert "must be a relative path" in one_error(check_one(p), p)
    assert check_one(p, "--allow-path", outside_texture.parent).returncode == 0
    sdl = compile_text(p, "--exact", "--allow-path", outside_texture.parent)
    assert_sdl_clean(sdl)
    # the file itself, or its copy filtered to the output's resolution (iriscompile/eye/resolution.py)
    assert f'"{outside_texture}"' in sdl or f'"{outside_texture.stem}-' in sdl
    # --allow-path DIR does not open its parent, nor '..'
    p = _recipe_with_file(folder, str(outside_texture.parent.parent / "x.png"))
    assert "must be a relative path" in one_error(check_one(p, "--allow-path", outside_texture.parent), p)
    p = _recipe_with_file(folder, "../elsewhere/mask.png")
    assert "must be a relative path" in one_error(check_one(p, "--allow-path", outside_texture.parent), p)


def test_absolute_path_renders_with_allow_path(tmp_path, outside_texture):
    folder = tmp_path / "recipe"
    p = _recipe_with_file(folder, str(outside_texture))
    out = tmp_path / "eye.png"
    proc = cli("render", p, "-o", out, "--exact", "--allow-path", outside_texture.parent, "--width", 16,
               "--height", 16, "--quality", "draft", timeout=300)
    assert proc.returncode == 0, proc.stderr
    assert out.stat().st_size > 0


def test_unsafe_absolute_path_refused_even_if_allowed(tmp_path):
    allowed = tmp_path / "tex"
    allowed.mkdir()
    (allowed / 'a".png').write_bytes(b"")
    (tmp_path / "recipe").mkdir()
    p = tmp_path / "recipe" / "r.yaml"
    p.write_text(BASE + f"layers:\n  - {{component: {{file: '{allowed}/a\".png'}}, colour: cobalt_blue}}\n")
    err = one_error(check_one(p, "--allow-path", allowed), p)
    assert "must be a relative path" in err


def test_texture_in_recipe_folder_is_fine(tmp_path, outside_texture):
    folder = tmp_path / "recipe"
    (folder / "sub").mkdir()
    (folder / "sub" / "mine.png").write_bytes(outside_texture.read_bytes())
    p = _recipe_with_file(folder, "sub/mine.png")
    assert check_one(p).returncode == 0
    assert_sdl_clean(compile_text(p, "--exact"))


# --- files from elsewhere: texture files, images to compare, catalog folders (issue 12) -----------

BAD_TEXTURES = sorted(p.name for p in (CASES / "files").glob("*.png"))


def test_every_bad_texture_file_has_a_case():
    cases = {p.name for p in CASES.glob("texture-*.yaml")}
    assert {f"texture-{n[:-4]}.yaml" for n in BAD_TEXTURES} <= cases


@pytest.mark.parametrize("name", BAD_TEXTURES)
def test_bad_texture_file_refused_alike_by_every_command(name, tmp_path):
    """What check refuses, compile, render and flatten refuse with the same positioned message
    (naming the texture, not the output), quickly, before anything is decoded or written."""
    recipe = f"texture-{name[:-4]}.yaml"
    expected = (CASES / (recipe[:-5] + ".expected")).read_text()
    for cmd in (["compile", recipe, "-o", tmp_path / "x.pov"], ["compile", recipe, "--exact"],
                ["render", recipe, "-o", tmp_path / "x.png", "--width", 16, "--height", 16, "--quality", "draft"],
                ["flatten", recipe, "-o", tmp_path / "f.png", "--size", 64]):
        proc = cli(*cmd, cwd=CASES, timeout=60)
        assert "Traceback" not in proc.stderr and proc.returncode == 1, (cmd, proc.stderr)
        assert normalise(proc.stderr, recipe, CASES) == expected, cmd
    assert list(tmp_path.iterdir()) == []


VALID_PROFILE = """\
base: {colour: titanium_white}
layers: [{component: stroma, colour: cobalt_blue, repeat: 3}]
geometry:
  profile:
    sclera: [[2.4, 5.65], [12.5, 11.5], [24, 0.5]]
    cornea_front: [[0, 0], [1.2, 4.2], [2.5, 5.8]]
    cornea_back: [[0.55, 0], [1.5, 4.0], [2.6, 5.7]]
    iris: [[2.9, 2.0], [3.1, 4.0], [3.3, 6.0]]
"""


def test_what_check_accepts_compile_and_povray_accept(tmp_path):
    """A custom profile check accepts compiles (both scenes) and renders; the refused ones are
    tests/cases/invalid/profile-*.yaml and geometry-stack-reaches-cornea.yaml."""
    p = tmp_path / "profile.yaml"
    p.write_text(VALID_PROFILE)
    assert check_one(p).returncode == 0
    assert_sdl_clean(compile_text(p))
    assert_sdl_clean(compile_text(p, "--exact"))
    proc = cli("render", p, "-o", tmp_path / "eye.png", "--width", 16, "--height", 16, "--quality", "draft",
               timeout=300)
    assert proc.returncode == 0, proc.stderr


USAGE_ERRORS = [
    ["render", "R", "-o", "x.png", "--timeout", "-1"], ["render", "R", "-o", "x.png", "--timeout", "nan"],
    ["render", "R", "-o", "x.png", "--solo", "0"], ["render", "R", "-o", "x.png", "--threads", "-2"],
    ["render", "R", "-o", "x.png", "--only", ""], ["render", "R", "-o", "x.png", "--only", ","],
    ["render", "R", "-o", "x.png", "--without", "1,,2"], ["render", "R", "-o", "x.png", "--only", "0-3"],
    ["render", "R", "-o", "x.png", "--width", "9" * 5000],
    ["compare", "a.png", "b.png", "--rms", "nan"], ["compare", "a.png", "b.png", "--pixel", "-0.1"],
    ["compare", "a.png", "b.png", "--fail-fraction", "inf"],
    ["import-scan", "s.png", "-o", "o.png", "--size", "0"], ["import-scan", "s.png", "-o", "o.png", "--size", "-5"],
    ["import-scan", "s.png", "-o", "o.png", "--crop", "nan,0,10,10"],
    ["import-scan", "s.png", "-o", "o.png", "--centre", "1,1,inf"],
    ["import-scan", "s.png", "-o", "o.png", "--black", "2"],
    ["new", "x", "--seed", "-1"], ["new", "x", "--seed", "99999999999"],
    ["texture-sheet", "--thumb", "0"], ["texture-sheet", "--columns", "0"],
    ["textures", "--size", "100000"], ["textures", "--jobs", "0"],
    ["progression", "R", "-o", "x.png", "--every", "0"], ["progression", "R", "-o", "x.png", "--jobs", "0"],
    ["watch", "R", "--interval", "0"], ["flatten", "R", "-o", "x.png", "--dpi", "nan"],
    ["catalog", "build", "C.yaml", "-o", "d", "--jobs", "0"],
]


@pytest.mark.parametrize("argv", USAGE_ERRORS, ids=lambda a: " ".join(a)[:60])
def test_usage_errors_exit_2(argv, tmp_path):
    recipe = str(ROOT / "recipes" / "minimal.yaml")
    argv = [recipe if a == "R" else a for a in argv]
    proc = cli(*argv, cwd=tmp_path, timeout=60)
    assert proc.returncode == 2, (proc.returncode, proc.stderr)
    assert "Traceback" not in proc.stderr
    assert proc.stderr.splitlines()[-1].startswith(f"iriscompile {argv[0]}") or "error: argument" in proc.stderr
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("argv,message", [
    (["--only", "1", "--without", "1"], "--without removes every layer that --only keeps (1)"),
    (["--only", "1-2", "--without", "1,2"], "--without removes every layer that --only keeps (1, 2)"),
    (["--solo", "2", "--without", "2"], "--without removes every layer that --solo keeps (2)"),
    (["--only", "3"], "layer 3 does not exist: the recipe has 2 layers"),
])
def test_selections_that_leave_nothing_are_errors(argv, message, tmp_path):
    proc = cli("render", ROOT / "recipes" / "minimal.yaml", "-o", tmp_path / "x.png", *argv, timeout=60)
    assert proc.returncode == 1 and "Traceback" not in proc.stderr
    assert proc.stderr.startswith("iriscompile: error: " + message), proc.stderr
    assert not (tmp_path / "x.png").exists()


# --- compare: the verdict is about every channel of both whole images ----------------------------

def _write(path: Path, pixels):
    import numpy as np
    import OpenImageIO as oiio

    px = np.asarray(pixels, np.float32)
    buf = oiio.ImageBuf(oiio.ImageSpec(px.shape[1], px.shape[0], px.shape[2], oiio.UINT8))
    buf.set_pixels(oiio.ROI(0, px.shape[1], 0, px.shape[0], 0, 1, 0, px.shape[2]), px)
    assert buf.write(str(path))
    return path


@pytest.fixture
def images(tmp_path):
    import numpy as np

    grey = _write(tmp_path / "grey.png", np.full((32, 32, 1), 0.5))
    red = np.zeros((32, 32, 3))
    red[..., 0] = 0.5
    return {"grey": grey, "red": _write(tmp_path / "red.png", red),
            "rgb": _write(tmp_path / "rgb.png", np.full((32, 32, 3), 0.5)),
            "rgb2": _write(tmp_path / "rgb2.png", np.full((32, 32, 3), 0.52)),
            "small": _write(tmp_path / "small.png", np.full((16, 32, 3), 0.5)),
            "rgba": _write(tmp_path / "rgba.png", np.full((32, 32, 4), 0.5))}


@pytest.mark.parametrize("a,b,message", [
    ("red", "grey", "red.png has 3 channels (RGB) but <dir>/grey.png has 1 channel (Y)"),
    ("rgba", "rgb", "rgba.png has 4 channels (RGBA) but <dir>/rgb.png has 3 channels (RGB)"),
    ("small", "rgb", "small.png is 32x16 but <dir>/rgb.png is 32x32"),
])
def test_compare_refuses_images_of_another_kind(images, a, b, message, tmp_path):
    """Only channel 0 was compared before: an RGB render painted in red alone passed a grey golden."""
    proc = cli("compare", images[a], images[b], "--diff", "none")
    assert proc.returncode == 1 and "Traceback" not in proc.stderr
    got = proc.stderr.replace(str(tmp_path), "<dir>")
    assert got.startswith("iriscompile: error: <dir>/" + message), got


def test_compare_shows_the_limits_it_used(images):
    proc = cli("compare", images["rgb2"], images["rgb"], "--diff", "none", "--rms", "0.9", "--pixel", "0.25",
               "--fail-fraction", "0.1")
    assert proc.returncode == 0, proc.stderr
    assert "(limit 0.9)" in proc.stdout and "more than 0.25" in proc.stdout and "(limit 10.00%)" in proc.stdout
    proc = cli("compare", images["rgb2"], images["rgb"], "--diff", "none", "--rms", "0.001")
    assert proc.returncode == 1 and proc.stdout.startswith("FAIL: rms 0.0") and "(limit 0.001)" in proc.stdout


@pytest.mark.parametrize("name", BAD_TEXTURES)
def test_compare_bad_image_is_a_read_error(images, name, tmp_path):
    proc = cli("compare", CASES / "files" / name, images["rgb"], "--diff", tmp_path / "d.png")
    assert proc.returncode == 1 and "Traceback" not in proc.stderr
    assert proc.stderr.startswith(f"iriscompile: error: cannot read image {CASES / 'files' / name}: it "), proc.stderr
    assert len(proc.stderr.splitlines()) == 1, "libpng's noise reached the terminal"
    assert "PASS" not in proc.stdout and "FAIL" not in proc.stdout
    assert not (tmp_path / "d.png").exists()


@pytest.mark.parametrize("name", ["truncated.png", "declares-100000.png", "not-a-png.png"])
def test_import_scan_bad_scan_is_a_read_error(name, tmp_path):
    proc = cli("import-scan", CASES / "files" / name, "-o", tmp_path / "out.png", timeout=60)
    assert proc.returncode == 1 and "Traceback" not in proc.stderr
    assert f"cannot read scan {CASES / 'files' / name}: it " in proc.stderr
    assert not (tmp_path / "out.png").exists()


# --- catalogs from elsewhere: a crafted catalog folder, catalog files, odd folder names -----------

def _index(folder: Path, doc) -> subprocess.CompletedProcess:
    import json

    folder.mkdir(exist_ok=True)
    (folder / "catalog.json").write_text(doc if isinstance(doc, str) else json.dumps(doc))
    return cli("catalog", "index", folder, timeout=60)


def _item(name="x-0001", **kw):
    it = {"name": name, "index": 1, "recipe": f"items/{name}.yaml", "base": "b.yaml", "axes": {},
          "image": f"images/{name}.png", "nir": None, "sidecar": f"truth/{name}.json", "mask": f"truth/{name}-mask.png"}
    it.update(kw)
    return it


@pytest.mark.parametrize("doc,message", [
    ({"items": [_item("../../X")]}, "item 1: '../../X' is not a catalog item name"),
    ({"items": [_item("/tmp/iriscompile-pwned")]}, "item 1: '/tmp/iriscompile-pwned' is not a catalog item name"),
    ({"items": [_item(image="../../../etc/passwd")]}, "item 'x-0001': image '../../../etc/passwd' is not a path inside"),
    ({"items": [_item(image="/etc/passwd")]}, "item 'x-0001': image '/etc/passwd' is not a path inside"),
    ({"items": [_item(), _item()]}, "item 2: 'x-0001' is listed twice"),
    ({"items": [_item(name=7)]}, "item 1: '7' is not a catalog item name"),
    ({"items": "all"}, "expected an object with an 'items' list"),
    ([1, 2], "expected an object with an 'items' list"),
    ({"items": [_item()], "catalog": {"x": 1}}, "'catalog' must be text"),
    ('{"items": [', "catalog.json:1:12: not valid JSON"),
    ("\xff\xfe", "not valid JSON"),
    ('{"items": [], "index": ' + "9" * 5000 + "}", "not valid catalog JSON: a number of 5000 digits"),
    ('{"items": [], "x": NaN}', "not valid catalog JSON: NaN is not a number JSON allows"),
])
def test_crafted_catalog_json_refused_and_nothing_written(tmp_path, doc, message):
    folder = tmp_path / "deep" / "er" / "cat"
    folder.parent.mkdir(parents=True)
    proc = _index(folder, doc)
    assert proc.returncode == 1 and "Traceback" not in proc.stderr, proc.stderr
    assert message in proc.stderr, proc.stderr
    assert sorted(p.name for p in folder.iterdir()) == ["catalog.json"]
    assert sorted(p.name for p in tmp_path.rglob("*")) == ["cat", "catalog.json", "deep", "er"]
    assert not PWNED.exists()


def test_catalog_index_of_a_folder_without_catalog_json(tmp_path):
    proc = cli("catalog", "index", tmp_path)
    assert proc.returncode == 1 and "has no catalog.json: it is not an expanded catalog" in proc.stderr
    proc = cli("catalog", "index", tmp_path / "nope")
    assert proc.returncode == 1 and "is not a folder" in proc.stderr
    assert list(tmp_path.iterdir()) == []


def test_catalog_index_with_hostile_images_shows_grey(tmp_path):
    """Images from elsewhere in a catalog folder (truncated, huge declared size) become grey
    thumbnails, never a hang or a crash."""
    folder = tmp_path / "cat"
    (folder / "images").mkdir(parents=True)
    names = ["a-0001", "a-0002", "a-0003"]
    for n, f in zip(names, ["truncated.png", "declares-100000.png", "empty.png"]):
        (folder / "images" / f"{n}.png").write_bytes((CASES / "files" / f).read_bytes())
    proc = _index(folder, {"catalog": "a", "items": [_item(n) for n in names]})
    assert proc.returncode == 0, proc.stderr
    assert (folder / "sheet.png").stat().st_size > 0 and (folder / "index.html").exists()


CATALOG = """\
catalog: 1
recipes: [{recipe}]
axes:
  seed: {seeds}
render: {{width: 16, height: 16, quality: draft}}
"""


def _catalog(folder: Path, seeds="[3, 4]", recipe="../minimal.yaml") -> Path:
    folder.mkdir(parents=True, exist_ok=True)
    if recipe == "../minimal.yaml":
        (folder.parent / "minimal.yaml").write_text((ROOT / "recipes" / "minimal.yaml").read_text())
    p = folder / "cat.yaml"
    p.write_text(CATALOG.format(recipe=recipe, seeds=seeds))
    return p


def test_seed_range_without_count_is_an_error(tmp_path):
    p = _catalog(tmp_path / "c", seeds="{from: 1, to: 2000000000}")
    proc = cli("catalog", "expand", p, "-o", tmp_path / "out")
    assert proc.returncode == 1
    assert proc.stderr.startswith(f"{p}:4:3: error: the axes make 2,000,000,000 combinations: say how many "
                                  "items you want with `count:`"), proc.stderr
    assert not (tmp_path / "out").exists()
    p.write_text(p.read_text() + "count: 3\n")
    proc = cli("catalog", "expand", p, "-o", tmp_path / "out")
    assert proc.returncode == 0, proc.stderr
    assert len(list((tmp_path / "out" / "items").glob("*.yaml"))) == 3


@pytest.mark.parametrize("name", ["build.mk", "catalog.json", "index.html", "items/cat-0001.yaml"])
def test_expand_never_replaces_a_file_it_did_not_write(tmp_path, name):
    p = _catalog(tmp_path / "c")
    out = tmp_path / "out"
    (out / name).parent.mkdir(parents=True, exist_ok=True)
    (out / name).write_text("mine, not iriscompile's\n")
    proc = cli("catalog", "expand", p, "-o", out)
    assert proc.returncode == 1 and "Traceback" not in proc.stderr
    assert f"already has {name}, not written by `iriscompile catalog`" in proc.stderr
    assert (out / name).read_text() == "mine, not iriscompile's\n"
    assert sorted(str(q.relative_to(out)) for q in out.rglob("*") if q.is_file()) == [name]


def test_expand_into_a_file_or_another_catalogs_folder(tmp_path):
    p = _catalog(tmp_path / "c")
    (tmp_path / "afile").write_text("x")
    proc = cli("catalog", "expand", p, "-o", tmp_path / "afile")
    assert proc.returncode == 1 and "afile exists and is not a folder" in proc.stderr
    assert (tmp_path / "afile").read_text() == "x"
    assert cli("catalog", "expand", p, "-o", tmp_path / "out").returncode == 0
    assert cli("catalog", "expand", p, "-o", tmp_path / "out").returncode == 0    # again: its own files
    other = tmp_path / "c" / "other.yaml"
    other.write_text(p.read_text().replace("catalog: 1", "catalog: 1\nname: other"))
    proc = cli("catalog", "expand", other, "-o", tmp_path / "out")
    assert proc.returncode == 1 and "holds catalog 'cat' (from cat.yaml), not 'other'" in proc.stderr


def test_expanded_items_are_standalone_and_read_as_written(tmp_path):
    """A base recipe's file: texture is copied beside the items; its text is read by the same safe
    composer as check (yaml.safe_load read `name: 10:30` as the sexagesimal 630)."""
    base = tmp_path / "base"
    base.mkdir()
    (base / "mine.png").write_bytes((ROOT / "tests" / "golden" / "minimal.png").read_bytes())
    import OpenImageIO as oiio
    buf = oiio.ImageBuf(str(base / "mine.png"))
    assert oiio.ImageBufAlgo.channels(buf, (0,)).write(str(base / "mine.png"))
    (base / "r.yaml").write_text("name: r\nbase: {colour: titanium_white}\nlayers:\n"
                                 "  - {name: 10:30, component: {file: mine.png}, colour: cobalt_blue, note: 1:2:3}\n")
    (base / "cat.yaml").write_text(CATALOG.format(recipe="r.yaml", seeds="[1, 2]"))
    out = tmp_path / "elsewhere" / "out"
    out.parent.mkdir()
    proc = cli("catalog", "expand", base / "cat.yaml", "-o", out)
    assert proc.returncode == 0, proc.stderr
    import shutil
    moved = tmp_path / "moved"
    shutil.move(str(out), str(moved))     # standalone: no path back to base/
    shutil.rmtree(base)
    item = moved / "items" / "cat-0001.yaml"
    text = item.read_text()
    assert "name: '10:30'" in text and "note: '1:2:3'" in text, text
    assert check_one(item).returncode == 0
    proc = cli("render", item, "-o", tmp_path / "eye.png", "--quality", "draft", timeout=300)
    assert proc.returncode == 0, proc.stderr


def test_catalog_in_a_folder_with_spaces_colons_and_hashes_builds_with_make(tmp_path):
    """build.mk and every .d file are escaped for make; povray is given quoted paths."""
    folder = tmp_path / "my eyes: #1"
    p = _catalog(tmp_path / "c", seeds="[3]")
    proc = cli("catalog", "expand", p, "-o", folder)
    assert proc.returncode == 0, proc.stderr
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    make = subprocess.run(["make", "-f", "build.mk", "-j2"], cwd=folder, env=env, capture_output=True, text=True,
                          timeout=600)
    assert make.returncode == 0, make.stdout[-2000:] + make.stderr[-2000:]
    assert (folder / "images" / "cat-0001.png").stat().st_size > 0
    assert (folder / "truth" / "cat-0001.json").exists()
    assert "\\:" in (folder / "deps" / "cat-0001.d").read_text()
    q = subprocess.run(["make", "-q", "-f", "build.mk"], cwd=folder, env=env, capture_output=True, timeout=60)
    assert q.returncode == 0, "make thinks something is out of date"
    time.sleep(0.01)
    (folder / "items" / "cat-0001.yaml").touch()
    n = subprocess.run(["make", "-n", "-f", "build.mk"], cwd=folder, env=env, capture_output=True, text=True,
                       timeout=60)
    assert "catalog item" in n.stdout, "the dependency on the item's recipe was lost"
    from iriscompile.files.deps import read_deps
    assert str(folder / "items" / "cat-0001.yaml") in read_deps(str(folder / "deps" / "cat-0001.d"))


def test_catalog_folder_make_cannot_name_is_refused(tmp_path):
    p = _catalog(tmp_path / "c")
    proc = cli("catalog", "expand", p, "-o", tmp_path / "a;b=c")
    assert proc.returncode == 1 and "make cannot name files in" in proc.stderr
    assert not (tmp_path / "a;b=c").exists()


def test_control_characters_in_file_names_are_escaped(tmp_path):
    """Not only recipe text: a file name on the command line reaches the messages too."""
    name = tmp_path / "no such \x1b[2J\x1b[1;1H folder\r" / "x.pov"
    proc = cli("compile", ROOT / "recipes" / "minimal.yaml", "-o", name)
    assert proc.returncode == 1 and "Traceback" not in proc.stderr
    assert "\x1b" not in proc.stderr and "\r" not in proc.stderr
    assert "\\x1b[2J\\x1b[1;1H folder\\x0d" in proc.stderr, proc.stderr
    proc = cli("check", tmp_path / "bell\x07.yaml")
    assert "\x07" not in proc.stderr and "bell\\x07.yaml:1:1: error: cannot read the recipe" in proc.stderr


@pytest.mark.parametrize("text,message", [
    ("recipes: ''\n", "2:10: error: a base recipe path is empty"),
    ("recipes: ['', ../minimal.yaml]\n", "2:11: error: a base recipe path is empty"),
    ("recipes: [../minimal.yaml]\naxes: {seed: [1, -5]}\n", "3:18: error: axis 'seed' value -5 is out of range"),
    ("recipes: [../minimal.yaml]\naxes: {pupil_diameter: [1.2]}\n",
     "3:24: error: item cat-0001 (pupil_diameter=1.2) would not be a valid recipe: pupil_diameter (mm) 1.2 is out "
     "of range"),
    ("recipes: [../minimal.yaml]\naxes: {paints: [{cobalt_blue: nope}]}\n",
     "3:16: error: item cat-0001 (paints=cobalt_blue>nope) would not be a valid recipe: base colour: unknown "
     "paint 'nope'"),
])
def test_catalog_yaml_errors_found_by_fuzzing(tmp_path, text, message):
    p = _catalog(tmp_path / "c")
    p.write_text("catalog: 1\n" + text)
    proc = cli("catalog", "expand", p, "-o", tmp_path / "out")
    assert proc.returncode == 1 and "Traceback" not in proc.stderr, proc.stderr
    assert message in proc.stderr, proc.stderr
    assert not (tmp_path / "out" / "items").exists() or not list((tmp_path / "out" / "items").glob("*.yaml"))


# --- issue 24: photos, numbers, the cache, outputs, scheduler options, the environment ------------

def _photo(path: Path, pixels, orientation: int = 0) -> Path:
    """An 8-bit image file written by OpenImageIO (its format from the name), with an EXIF
    orientation when given."""
    import numpy as np
    import OpenImageIO as oiio

    px = np.ascontiguousarray(pixels, dtype=np.uint8)
    spec = oiio.ImageSpec(px.shape[1], px.shape[0], px.shape[2], oiio.UINT8)
    if orientation:
        spec.attribute("Orientation", orientation)
    out = oiio.ImageOutput.create(str(path))
    assert out.open(str(path), spec) and out.write_image(px) and out.close()
    return path


def _noise(h: int, w: int, seed: int = 1):
    import numpy as np

    return (np.random.RandomState(seed).rand(h, w, 3) * 255).astype("uint8")


@pytest.mark.parametrize("orientation", range(1, 9))
def test_photo_orientation_is_applied_as_openimageio_does(tmp_path, orientation):
    """A photo stored rotated (EXIF orientation 2-8) is read as it is shown, the same pixels as
    OpenImageIO's ImageBufAlgo.reorient gives; mix's patch read (only the rows it needs) agrees
    with the whole photo read at every corner."""
    import numpy as np
    import OpenImageIO as oiio
    from OpenImageIO import ImageBufAlgo

    from iriscompile.colour.srgb import srgb_to_linear
    from iriscompile.match import photograph

    path = _photo(tmp_path / "o.tif", _noise(40, 64), orientation)
    image = photograph.read_photo(str(path))
    shown = ImageBufAlgo.reorient(oiio.ImageBuf(str(path))).get_pixels(oiio.FLOAT)
    assert image.shape == shown.shape == ((64, 40, 3) if orientation >= 5 else (40, 64, 3))
    assert np.allclose(image, srgb_to_linear(shown), atol=1e-6)
    h, w = image.shape[:2]
    for x, y in ((0, 0), (w - 1, h - 1), (5, h - 2), (w - 2, 1), (17.5, 3.2)):
        assert np.allclose(photograph.read_patch(str(path), x, y), photograph.patch_colour(image, x, y))


def test_rotated_phone_photo_gives_the_shown_colour(tmp_path):
    """mix PHOTO@X,Y names the pixel of the photo as shown: a photo stored sideways with
    orientation 6 (rotate 90 degrees clockwise to show) and the same photo stored upright agree."""
    import numpy as np

    upright = np.zeros((60, 80, 3), np.uint8)
    upright[:20, :20] = (200, 30, 30)              # a red top-left corner, as shown
    stored = np.rot90(upright, 1)                  # what the camera stored: turn it clockwise to show it
    _photo(tmp_path / "upright.jpg", upright)
    _photo(tmp_path / "sideways.jpg", stored, orientation=6)
    out = [cli("mix", tmp_path / f"{n}.jpg@5,5", "--count", "1").stdout.split()[0] for n in ("upright", "sideways")]
    assert out[0] == out[1] and out[0].startswith("#c"), out


def test_truncated_jpeg_refused(tmp_path):
    """OpenImageIO's 'Premature end of JPEG file' is a warning; for a photo it is an error."""
    whole = _photo(tmp_path / "whole.jpg", _noise(128, 128))
    cut = tmp_path / "cut.jpg"
    cut.write_bytes(whole.read_bytes()[:len(whole.read_bytes()) // 2])
    proc = cli("mix", f"{cut}@64,120")
    assert proc.returncode == 1 and "Traceback" not in proc.stderr
    assert proc.stderr.startswith(f"iriscompile: error: cannot read the pixels of {cut} (") \
        and "Premature end of JPEG file" in proc.stderr, proc.stderr
    proc = cli("match", cut, "-o", tmp_path / "r.yaml")
    assert proc.returncode == 1 and "Premature end of JPEG file" in proc.stderr, proc.stderr
    assert not (tmp_path / "r.yaml").exists()


@pytest.mark.parametrize("shape", [(16, 8192), (8192, 16), (16, 100)])
def test_photo_of_extreme_shape_refused(tmp_path, shape):
    import numpy as np

    path = _photo(tmp_path / "wide.png", np.full(shape + (3,), 128, np.uint8))
    for argv in (["mix", f"{path}@1,1"], ["match", path, "-o", tmp_path / "r.yaml"]):
        proc = cli(*argv)
        assert proc.returncode == 1 and "Traceback" not in proc.stderr
        assert f"is {shape[1]}x{shape[0]} px: not the shape of an eye photo" in proc.stderr, proc.stderr
    assert not (tmp_path / "r.yaml").exists()


@pytest.mark.parametrize("kind", ["fifo", "device", "folder"])
def test_photo_that_is_not_a_file_refused_at_once(tmp_path, kind):
    """Refused before any decoder opens it: a FIFO with no writer would block the decoder for ever."""
    path = {"fifo": tmp_path / "eye.jpg", "device": Path("/dev/zero"), "folder": tmp_path}[kind]
    if kind == "fifo":
        os.mkfifo(path)
    for argv in (["mix", f"{path}@1,1"], ["match", path, "-o", tmp_path / "r.yaml"]):
        proc = cli(*argv, timeout=20)
        assert proc.returncode == 1 and "Traceback" not in proc.stderr
        assert f"the photo {path} is " in proc.stderr and "regular file" in proc.stderr or \
            "is a folder" in proc.stderr, proc.stderr


def test_mix_reads_only_the_rows_it_needs(tmp_path):
    """An 8192 x 2048 photo, whose whole read is 200 MB of float32 (and was 600 MB more while
    it was converted): one pixel of it costs a few rows."""
    import numpy as np

    px = np.empty((2048, 8192, 3), np.uint8)
    px[..., 0] = np.arange(8192, dtype=np.uint8)[None, :]
    px[..., 1] = np.arange(2048, dtype=np.uint8)[:, None]
    px[..., 2] = 90
    path = _photo(tmp_path / "big.jpg", px)
    del px
    # VmHWM: this process's peak resident memory (ru_maxrss would include the forking test's)
    code = ("import re, sys; from iriscompile.cli import main; s = main(sys.argv[1:]); "
            "print('maxrss', re.search(r'VmHWM:\\s*(\\d+)', open('/proc/self/status').read()).group(1)); sys.exit(s)")
    proc = subprocess.run([PY, "-c", code, "mix", f"{path}@4000,2000", "--count", "1"], capture_output=True,
                          text=True, env=dict(os.environ, PYTHONPATH=str(ROOT)), timeout=120)
    assert proc.returncode == 0, proc.stderr
    assert "(pixel 4000,2000 of" in proc.stdout
    rss_mb = int(proc.stdout.split("maxrss")[1]) / 1024
    assert rss_mb < 250, f"{rss_mb:.0f} MB to read one pixel"


@pytest.mark.parametrize("colour,message", [
    ("P@nan,5", "'nan,5' is not X,Y in pixels: 'nan' is not a number"),
    ("P@inf,5", "'inf,5' is not X,Y in pixels: 'inf' is not a number"),
    ("P@1e400,5", "'1e400,5' is not X,Y in pixels: '1e400' is not a finite number"),
    ("P@1e300,5", "'1e300,5' is not X,Y in pixels: 1e+300 is out of range (-1e+06 to 1e+06)"),
    ("P@5", "'5' is not X,Y in pixels (2 numbers separated by commas)"),
    ("P@0x10,5", "'0x10,5' is not X,Y in pixels: '0x10' is not a number"),
    ("P@1_0,5", "'1_0,5' is not X,Y in pixels: '1_0' is not a number"),
    ("P@300,5", "the pixel 300,5 is outside the 256x256 image"),
    ("rgb(1.2.3,0,0)", "'1.2.3,0,0' is not rgb(R, G, B): '1.2.3' is not a number"),
    ("rgb(nan,0,0)", "'nan,0,0' is not rgb(R, G, B): 'nan' is not a number"),
    ("rgb(256,0,0)", "'256,0,0' is not rgb(R, G, B): 256 is out of range (0 to 255)"),
    ("rgb(-1,0,0)", "'-1,0,0' is not rgb(R, G, B): -1 is out of range (0 to 255)"),
    ("rgb(1,2)", "'1,2' is not rgb(R, G, B) (3 numbers separated by commas)"),
    ("rgb(" + "9" * 300 + ",0,0)", "is not rgb(R, G, B): '" + "9" * 37 + "...' is not a number"),
])
def test_mix_numbers_are_numbers(colour, message):
    photo = ROOT / "docs" / "match-photo.jpg"
    proc = cli("mix", colour.replace("P@", f"{photo}@"))
    assert proc.returncode == 1 and "Traceback" not in proc.stderr, proc.stderr
    assert message in proc.stderr, proc.stderr
    assert len(proc.stderr.splitlines()) == 1 and len(proc.stderr) < 250, proc.stderr


@pytest.mark.parametrize("option,value,message", [
    ("--iris", "128,128,1e300", "'128,128,1e300' is not X,Y,R in pixels: 1e+300 is out of range"),
    ("--iris", "128,128," + "9" * 300, "is not X,Y,R in pixels: '" + "9" * 37 + "...' is not a number"),
    ("--pupil", "nan,1,2", "'nan,1,2' is not X,Y,R in pixels: 'nan' is not a number"),
    ("--pupil", "1,2,-3", "'1,2,-3': the radius must be a positive number"),
    ("--pupil", "1,2", "'1,2' is not X,Y,R in pixels (3 numbers separated by commas)"),
])
def test_match_circles_are_numbers(tmp_path, option, value, message):
    proc = cli("match", ROOT / "docs" / "match-photo.jpg", "-o", tmp_path / "r.yaml", option, value)
    assert proc.returncode == 2 and "Traceback" not in proc.stderr, proc.stderr
    assert message in proc.stderr and len(proc.stderr.splitlines()[-1]) < 250, proc.stderr
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("value,message", [
    ("1,2,3", "'1,2,3' is not 3 to 24 points X1,Y1,X2,Y2,..."),
    ("10,10,20,20,30,30", "the points lie on a line"),
    ("100,100,101,100,100,101", "the points lie within 0.7 px of each other"),
    ("10,10,20,20,30,30.01", "the points lie nearly on a line"),
    ("60,100,140,100,100,140,100,60,100,80", "the points are not on one circle"),
    ("1,2,3,nan,5,6", "is not points X1,Y1,X2,Y2,...: 'nan' is not a number"),
])
def test_match_limbus_points_are_points_on_a_circle(tmp_path, value, message):
    proc = cli("match", ROOT / "docs" / "match-photo.jpg", "-o", tmp_path / "r.yaml", "--limbus", value)
    assert proc.returncode == 2 and "Traceback" not in proc.stderr, proc.stderr
    assert message in proc.stderr and len(proc.stderr.splitlines()[-1]) < 250, proc.stderr
    assert list(tmp_path.iterdir()) == []


def test_match_takes_iris_or_limbus_not_both(tmp_path):
    proc = cli("match", ROOT / "docs" / "match-photo.jpg", "-o", tmp_path / "r.yaml",
               "--iris", "100,100,40", "--limbus", "60,100,140,100,100,140")
    assert proc.returncode == 2 and "not allowed with argument" in proc.stderr, proc.stderr
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("value", ["nan,5", "5,inf", "1e300,5"])
def test_match_white_reference_must_be_a_pixel(tmp_path, value):
    proc = cli("match", ROOT / "docs" / "match-photo.jpg", "-o", tmp_path / "r.yaml", "--white", value)
    assert proc.returncode in (1, 2) and "Traceback" not in proc.stderr, proc.stderr
    # argparse's usage lines (about 300 characters with --limbus) and the one-line error
    assert len(proc.stderr) < 500 and ("not a pixel" in proc.stderr or "out of range" in proc.stderr
                                       or "outside the" in proc.stderr or "is not X,Y in pixels" in proc.stderr), proc.stderr
    assert list(tmp_path.iterdir()) == []


def test_one_number_parser():
    """numbers.py, which every option above goes through."""
    from iriscompile import numbers

    assert numbers.number("1.5e3") == 1500.0 and numbers.number(" -.5 ") == -0.5
    assert numbers.circle("1,2,3.5") == (1.0, 2.0, 3.5)
    for bad in ("nan", "inf", "-Infinity", "1.2.3", "0x10", "1_000", "", "1e", "e5", "1e1000", "9" * 33):
        with pytest.raises(numbers.NumberError) as e:
            numbers.number(bad)
        assert len(str(e.value)) < 80
    with pytest.raises(numbers.NumberError, match=r"out of range \(0 to 255\)"):
        numbers.number("300", 0, 255)


def test_photo_file_name_cannot_inject_recipe_keys(tmp_path):
    """The photo's file name reaches the matched recipe's header comment: a newline (or another
    YAML line break) in it must not end the comment and start keys (here: a black sclera)."""
    import shutil

    import yaml

    name = "eye\nsclera: {colour: '#000000'}\r\u2028base: {family: green}\udc80.jpg"
    photo = tmp_path / name
    shutil.copy(ROOT / "docs" / "match-photo.jpg", photo)
    out = tmp_path / "r.yaml"
    proc = cli("match", photo, "-o", out, "--rounds", "1", timeout=300)
    assert proc.returncode == 0, proc.stderr
    text = out.read_text(encoding="utf-8")
    data = yaml.safe_load(text)
    # the recipe's own sclera is the fitted one, not the black the name tried to set
    assert data["sclera"] == {"colour": "match_sclera"} and data["palette"]["match_sclera"] != "#000000", data
    assert data["base"]["family"] == "brown", data
    header = [line for line in text.splitlines() if "matched by" in line]
    assert header == ["# r: matched by `iriscompile match eye\\x0asclera: {colour: '#000000'}\\x0d\\u2028"
                      "base: {family: green}\\udc80.jpg` from the photograph."], header
    assert cli("check", out).returncode == 0


def test_recipe_text_escapes_every_line_break():
    """plan.py's comment writer and quoted strings, for every character YAML ends a line at."""
    import yaml

    from iriscompile.match import plan

    for ch in "\n\r\x85\u2028\u2029\x00\x1b\ufeff\udc80":
        comment = "# " + plan._comment_text(f"a{ch}b: 1")
        assert yaml.safe_load(comment + "\nx: 2\n") == {"x": 2}, repr(ch)
        quoted = yaml.safe_load("x: " + plan._yaml_text(f"a{ch}\"\\b"))["x"]
        assert quoted == f"a{ch if ch != chr(0xdc80) else chr(0xfffd)}\"\\b", repr(ch)


def test_lone_surrogate_refused_before_catalog_expand_writes(tmp_path):
    """A recipe whose text holds an escaped lone surrogate is refused by check, and so by
    `catalog expand` before it makes anything (it used to crash half-way, leaving a half-made folder)."""
    recipe = tmp_path / "r.yaml"
    recipe.write_text((ROOT / "recipes" / "minimal.yaml").read_text().replace(
        "note: pale grey dots over the whole stroma", 'note: "pale \\uDC80 dots"'))
    proc = cli("check", recipe)
    assert proc.returncode == 1 and "U+DC80, a lone surrogate" in proc.stderr, proc.stderr
    cat = _catalog(tmp_path / "c", recipe="../r.yaml")
    proc = cli("catalog", "expand", cat, "-o", tmp_path / "out")
    assert proc.returncode == 1 and "Traceback" not in proc.stderr and "lone surrogate" in proc.stderr, proc.stderr
    assert not (tmp_path / "out").exists()


SMALL = ("--width", "96", "--height", "96", "--quality", "draft")


def _pixels(path: Path):
    import OpenImageIO as oiio

    return oiio.ImageBuf(str(path)).get_pixels()


def test_cache_entry_replaced_by_another_png_is_made_again(tmp_path):
    """A composite is named by what went into it; a valid PNG put in its place is not used."""
    import numpy as np

    cache = tmp_path / "cache"
    env = {"IRISCOMPILE_CACHE": str(cache)}
    recipe = ROOT / "recipes" / "minimal.yaml"
    assert cli("render", recipe, "-o", tmp_path / "a.png", *SMALL, env=env).returncode == 0
    entries = sorted(p for p in (cache / "composites").glob("group-*.png") if "shadow" not in p.name)
    assert entries and all(Path(str(p) + ".sha256").is_file() for p in entries)
    good = entries[0].read_bytes()
    _photo(entries[0], np.full((64, 64, 3), 255, np.uint8))         # a valid PNG, the wrong one
    proc = cli("render", recipe, "-o", tmp_path / "b.png", *SMALL, env=env)
    assert proc.returncode == 0, proc.stderr
    assert np.array_equal(_pixels(tmp_path / "a.png"), _pixels(tmp_path / "b.png"))
    assert entries[0].read_bytes() == good


def test_cache_entry_that_is_a_symlink_is_never_followed(tmp_path):
    """A cached file replaced by a link to a private file: the bundle gets the real composite,
    the private file's bytes go nowhere, and the link is replaced (not its target)."""
    cache = tmp_path / "cache"
    env = {"IRISCOMPILE_CACHE": str(cache)}
    recipe = ROOT / "recipes" / "minimal.yaml"
    assert cli("compile", recipe, "--bundle", tmp_path / "b1", *SMALL, env=env).returncode == 0
    entry = next(p for p in (cache / "composites").glob("group-*.png") if "shadow" not in p.name)
    good = entry.read_bytes()
    secret = tmp_path / "secret.png"
    secret.write_bytes(b"private " * 100)
    secret.chmod(0o600)
    entry.unlink()
    entry.symlink_to(secret)
    proc = cli("compile", recipe, "--bundle", tmp_path / "b2", *SMALL, env=env)
    assert proc.returncode == 0, proc.stderr
    copied = [p.read_bytes() for p in (tmp_path / "b2").rglob("*.png")]
    assert good in copied and not any(b"private" in c for c in copied)
    assert not entry.is_symlink() and entry.read_bytes() == good
    assert secret.read_bytes() == b"private " * 100


def test_relative_cache_folder_is_made_absolute(tmp_path):
    proc = cli("render", ROOT / "recipes" / "minimal.yaml", "-o", "a.png", *SMALL, cwd=tmp_path,
               env={"IRISCOMPILE_CACHE": "rel/cache"})
    assert proc.returncode == 0, proc.stderr
    assert (tmp_path / "a.png").is_file() and list((tmp_path / "rel").rglob("group-*.png"))


def test_relative_xdg_cache_home_is_made_absolute(tmp_path, monkeypatch):
    """XDG_CACHE_HOME counts for an installed package (a checkout uses its build/ first)."""
    from iriscompile.files import places

    monkeypatch.setattr(places, "checkout_root", lambda: None)
    monkeypatch.delenv("IRISCOMPILE_CACHE", raising=False)
    monkeypatch.setenv("XDG_CACHE_HOME", "rel/cache")
    monkeypatch.chdir(tmp_path)
    assert places.cache_root() == tmp_path / "rel" / "cache" / "iriscompile"


def test_bundle_never_replaces_a_file_it_did_not_write(tmp_path):
    recipe = ROOT / "recipes" / "minimal.yaml"
    folder = tmp_path / "b"
    folder.mkdir()
    (folder / "scene.pov").write_text("// my own scene\n")
    proc = cli("compile", recipe, "--bundle", folder, *SMALL)
    assert proc.returncode == 1 and "Traceback" not in proc.stderr
    assert f"{folder}/scene.pov is not a file an iriscompile bundle wrote: refusing to replace it" in proc.stderr
    assert (folder / "scene.pov").read_text() == "// my own scene\n"
    assert sorted(p.name for p in folder.iterdir()) == ["scene.pov"]
    # a folder a bundle wrote may be written again
    (folder / "scene.pov").unlink()
    assert cli("compile", recipe, "--bundle", folder, *SMALL).returncode == 0
    assert cli("compile", recipe, "--bundle", folder, *SMALL).returncode == 0


def test_watch_never_overwrites_a_texture_the_recipe_reads(tmp_path):
    """A recipe edited to use the preview as a texture: the watch says so and renders nothing."""
    import shutil

    shutil.copy(ROOT / "recipes" / "minimal.yaml", tmp_path / "r.yaml")
    preview = tmp_path / "preview.png"
    assert cli("watch", tmp_path / "r.yaml", "-o", preview, "--once", *SMALL).returncode == 0
    before = preview.read_bytes()
    text = (tmp_path / "r.yaml").read_text().replace("component: {texture: limbus-ring-detail-2}",
                                                     "component: {file: preview.png}")
    (tmp_path / "r.yaml").write_text(text)
    proc = cli("watch", tmp_path / "r.yaml", "-o", preview, "--once", *SMALL)
    assert proc.returncode == 1 and "Traceback" not in proc.stderr
    assert "is an input" in proc.stderr and "refusing to overwrite it" in proc.stderr, proc.stderr
    assert preview.read_bytes() == before
    # ... and the same once the watch is running (the Watcher's render after an edit)
    from iriscompile.workflow.watch import Watcher
    from iriscompile.model import Options

    shutil.copy(ROOT / "recipes" / "minimal.yaml", tmp_path / "r2.yaml")
    logs = []
    w = Watcher(str(tmp_path / "r2.yaml"), str(preview), Options(width=96, height=96, quality="draft"), log=logs.append)
    (tmp_path / "r2.yaml").write_text(text)
    assert w.step() is False and any("refusing to overwrite" in line for line in logs), logs
    assert preview.read_bytes() == before


def test_an_overwritten_output_keeps_its_mode(tmp_path):
    out = tmp_path / "scene.pov"
    out.write_text("old\n")
    out.chmod(0o600)
    assert cli("compile", ROOT / "recipes" / "minimal.yaml", "-o", out).returncode == 0
    assert out.read_text() != "old\n" and (out.stat().st_mode & 0o777) == 0o600
    fresh = tmp_path / "new.pov"
    assert cli("compile", ROOT / "recipes" / "minimal.yaml", "-o", fresh).returncode == 0
    assert (fresh.stat().st_mode & 0o777) == 0o666 & ~_umask()


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


MINI_CATALOG = "catalog: 1\nname: c\nrecipes: [{recipe: ../minimal.yaml, count: 1}]\n"


@pytest.mark.parametrize("argv,status,message", [
    (["--scheduler", "ucx://10.0.0.5:8786"], 2, "the ucx:// transport is not supported here; use tcp:// or tls://"),
    (["--scheduler", "inproc://x"], 2, "the inproc:// transport is not supported here"),
    (["--scheduler="], 2, "the scheduler address is empty"),
    (["--scheduler", "  "], 2, "the scheduler address is empty"),
    (["--scheduler", "tcp://a\nb:1"], 2, "is not a Dask scheduler address"),
    (["--scheduler", "tcp://" + "a" * 400], 2, "is not a Dask scheduler address"),
    (["--scheduler-file", "FIFO"], 1, "is not a regular file (a FIFO or a device?)"),
    (["--scheduler-file", "/dev/zero"], 1, "/dev/zero is not a regular file"),
    (["--scheduler-file", "DEEP"], 1, "is not a Dask scheduler file (not JSON)"),
    (["--scheduler-file", "BIG"], 1, "is not a Dask scheduler file (larger than 64 kB)"),
    (["--scheduler-file", "UCX"], 1, "the ucx:// transport is not supported here"),
])
def test_scheduler_options_are_clear_errors(tmp_path, argv, status, message):
    """Before Dask is imported or anything is built; a FIFO or /dev/zero is never read."""
    (tmp_path / "minimal.yaml").write_text((ROOT / "recipes" / "minimal.yaml").read_text())
    (tmp_path / "c").mkdir()
    (tmp_path / "c" / "cat.yaml").write_text(MINI_CATALOG)
    os.mkfifo(tmp_path / "fifo.json")
    (tmp_path / "deep.json").write_text('{"address": ' + "[" * 20000 + "]" * 20000 + "}")
    (tmp_path / "big.json").write_text('{"address": "tcp://1.2.3.4:1", "x": "' + "a" * 70000 + '"}')
    (tmp_path / "ucx.json").write_text('{"address": "ucx://1.2.3.4:1"}')
    names = {"FIFO": "fifo.json", "DEEP": "deep.json", "BIG": "big.json", "UCX": "ucx.json"}
    argv = [str(tmp_path / names[a]) if a in names else a for a in argv]
    proc = cli("catalog", "build", tmp_path / "c" / "cat.yaml", "-o", tmp_path / "out", *argv, timeout=30)
    assert proc.returncode == status and "Traceback" not in proc.stderr, proc.stderr
    assert message in proc.stderr and len(proc.stderr.splitlines()[-1]) < 300, proc.stderr
    assert not (tmp_path / "out").exists()


def _run_raw(argv, cwd=None, **kw):
    return subprocess.run([PY, "-m", "iriscompile", *map(str, argv)], cwd=cwd or ROOT, capture_output=False,
                          env=dict(os.environ, PYTHONPATH=str(ROOT)), timeout=120, **kw)


@pytest.mark.parametrize("argv,status", [
    (["compile", "R"], 1), (["mix", "#336699"], 1), (["--version"], 1), (["compile", "R", "-o", "OUT"], 0),
])
def test_closed_standard_output(tmp_path, argv, status):
    """`cmd >&-`: writing to it is one error line (exit 1); a command that writes only files
    succeeds, and never takes the file it opens for its standard output."""
    argv = [ROOT / "recipes" / "minimal.yaml" if a == "R" else tmp_path / "s.pov" if a == "OUT" else a for a in argv]
    proc = subprocess.run([PY, "-m", "iriscompile", *map(str, argv)], stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
                          text=True, env=dict(os.environ, PYTHONPATH=str(ROOT)), timeout=120,
                          preexec_fn=lambda: os.close(1))
    assert proc.returncode == status, proc.stderr
    assert "Traceback" not in proc.stderr and "Exception ignored" not in proc.stderr, proc.stderr
    if status:
        assert proc.stderr == "iriscompile: error: cannot write to standard output: it is closed\n", proc.stderr
    else:
        assert proc.stderr == "" and (tmp_path / "s.pov").read_text().startswith("//")


@pytest.mark.parametrize("argv", [["--version"], ["--help"], ["schema"], ["compile", "R"]])
def test_broken_pipe_is_quiet(argv):
    argv = [str(ROOT / "recipes" / "minimal.yaml") if a == "R" else a for a in argv]
    proc = subprocess.run(f"{PY} -m iriscompile {' '.join(argv)} | true", shell=True, capture_output=True, text=True,
                          env=dict(os.environ, PYTHONPATH=str(ROOT)), timeout=120)
    assert proc.stderr == "", proc.stderr


def test_long_output_name_is_fine(tmp_path):
    """A 250-byte name the filesystem accepts: its temporary neighbour is cut to fit."""
    for ext in (".pov", ".png"):
        out = tmp_path / ("a" * (250 - len(ext)) + ext)
        argv = ["compile", ROOT / "recipes" / "minimal.yaml", "-o", out] if ext == ".pov" else \
            ["render", ROOT / "recipes" / "minimal.yaml", "-o", out, *SMALL]
        proc = cli(*argv)
        assert proc.returncode == 0, proc.stderr
        assert out.is_file() and sorted(p.name for p in tmp_path.iterdir() if p.name.startswith(".")) == []


def test_working_folder_deeper_than_path_max(tmp_path):
    deep = tmp_path
    fd = os.open(tmp_path, os.O_RDONLY)
    try:                          # made one level at a time, relative to the last (no long paths)
        for _ in range(22):
            os.mkdir("d" * 200, dir_fd=fd)
            new = os.open("d" * 200, os.O_RDONLY, dir_fd=fd)
            os.close(fd)
            fd = new
        with open(os.open("r.yaml", os.O_WRONLY | os.O_CREAT, 0o644, dir_fd=fd), "w") as f:
            f.write((ROOT / "recipes" / "minimal.yaml").read_text())
        proc = subprocess.run([PY, "-m", "iriscompile", "flatten", "r.yaml", "-o", "f.png", "--size", "64"],
                              capture_output=True, text=True, env=dict(os.environ, PYTHONPATH=str(ROOT)),
                              timeout=120, preexec_fn=lambda: os.fchdir(fd), pass_fds=(fd,))
    finally:
        os.close(fd)
    assert proc.returncode == 1 and "Traceback" not in proc.stderr, proc.stderr
    assert proc.stderr.startswith("iriscompile: error: r.yaml: its absolute path is ") and \
        "more than the system's limit" in proc.stderr, proc.stderr
    del deep


def test_same_recipe_listed_twice_under_two_names(tmp_path):
    (tmp_path / "r.yaml").write_text((ROOT / "recipes" / "minimal.yaml").read_text())
    (tmp_path / "c.yaml").write_text("catalog: 1\nname: c\nrecipes: [r.yaml, ./r.yaml]\n")
    proc = cli("catalog", "expand", tmp_path / "c.yaml", "-o", tmp_path / "out")
    assert proc.returncode == 1 and "base recipe './r.yaml' is listed twice (as 'r.yaml' too)" in proc.stderr, proc.stderr
    assert not (tmp_path / "out").exists()
