"""The emitted SDL: deterministic (same recipe, same bytes), free of absolute paths and dates, and
only calling the macros of templates/iriscompile.inc."""
import re
import shutil
from pathlib import Path

from conftest import compile_recipe, run_cli

from iriscompile.model import Options

ROOT = Path(__file__).resolve().parent.parent
RECIPE = ROOT / "recipes" / "green-30.yaml"


def test_same_recipe_same_bytes_from_the_cli(tmp_path):
    a, b = tmp_path / "a.pov", tmp_path / "b.pov"
    assert run_cli("compile", RECIPE, "-o", a).returncode == 0
    assert run_cli("compile", RECIPE, "-o", b).returncode == 0
    assert a.read_bytes() == b.read_bytes()
    # to standard output: the same text
    assert run_cli("compile", RECIPE).stdout == a.read_text()


def test_the_recipes_folder_does_not_leak_into_the_scene(tmp_path):
    copy = tmp_path / "elsewhere" / "green-30.yaml"
    copy.parent.mkdir()
    shutil.copyfile(RECIPE, copy)
    here = compile_recipe(str(RECIPE), Options(exact=True))[2]
    there = compile_recipe(str(copy), Options(exact=True))[2]
    assert here == there
    assert str(ROOT) not in here and "/tmp" not in here
    assert not re.search(r"20\d\d-\d\d-\d\d", here)              # no dates


def test_the_scene_only_calls_the_templates_macros():
    text = compile_recipe(str(RECIPE), Options(exact=True))[2]
    code = "\n".join(line.split("//")[0] for line in text.splitlines())
    directives = set(re.findall(r"#(\w+)", code))
    assert directives <= {"version", "declare", "include"}
    assert re.findall(r'#include "([^"]+)"', code) == ["iriscompile.inc"]
    calls = set(re.findall(r"\b(IC_\w+)\(", code))
    assert calls >= {"IC_Sclera", "IC_Cornea", "IC_BaseLayer", "IC_PaintedLayer", "IC_Limbus", "IC_PupilMargin",
                     "IC_Light", "IC_Environment"}
    assert code.count("IC_PaintedLayer(") == 30
    template = (ROOT / "templates" / "iriscompile.inc").read_text()
    for name in calls:
        assert f"#macro {name}(" in template, name
    # numbers in one fixed format
    assert not re.search(r"\d\.\d{7,}", code) and not re.search(r"e[+-]\d", code)


def test_version_and_help():
    r = run_cli("--version")
    assert r.returncode == 0 and r.stdout.startswith("iriscompile ")
    for command in ("check", "compile", "render", "compare", "progression", "flatten", "catalog", "textures"):
        h = run_cli(command, "--help")
        assert h.returncode == 0 and "usage: iriscompile " + command in h.stdout


def test_the_trace_level_stays_where_povray_s_render_thread_has_stack_for_it(tmp_path):
    # blue-50 with an off-centre, elliptical pupil counts 16 + 2 x 104 cones = 224 levels; at 220 a ray
    # caught in the tear meniscus overflowed povray's 4 MB thread stack (iris-camera-0091, README)
    from iriscompile.compiler.scene import MAX_TRACE_LEVEL

    root = Path(__file__).resolve().parent.parent
    text = (root / "recipes" / "blue-50.yaml").read_text()
    assert "geometry:" not in text and "file:" not in text     # it renders from another folder as it is
    path = tmp_path / "blue-50-pupil.yaml"
    path.write_text(text.replace("render:", "geometry: {pupil_offset: [0.3, 0.3], pupil_ellipticity: 0.05}\nrender:", 1))
    _, scene, sdl = compile_recipe(path, Options(width=64, height=48, quality="preview"))
    assert scene.max_trace_level == MAX_TRACE_LEVEL <= 210
    assert f"max_trace_level {MAX_TRACE_LEVEL}\n" in sdl
    _, scene, _ = compile_recipe(root / "recipes" / "brown-12.yaml", Options(width=64, height=48, quality="preview"))
    assert scene.max_trace_level < MAX_TRACE_LEVEL      # the paint's own count, where it is lower


def test_the_recipe_hash_is_asdicts_json_hashed(tmp_path):
    """compiler.scene.plain gives what dataclasses.asdict gave recipe_hash, as JSON (all that
    recipe_hash reads of it), so the hash in every scene's header and every sidecar is unchanged:
    every bundled recipe, the first 40 items of the data set and 20 of the iris camera's catalog
    (gaze, lids, sensor faults)."""
    import json
    from dataclasses import asdict

    from iriscompile import pipeline
    from iriscompile.catalog.catalogdir import expand
    from iriscompile.compiler.scene import plain

    paths = sorted((ROOT / "recipes").glob("*.yaml"))
    ex = expand(str(ROOT / "recipes" / "catalogs" / "dataset-1000.yaml"), str(tmp_path / "ds"), count=40)
    paths += [tmp_path / "ds" / job.recipe for job in ex.jobs]
    ex = expand(str(ROOT / "recipes" / "catalogs" / "iris-camera.yaml"), str(tmp_path / "cam"), count=20)
    paths += [tmp_path / "cam" / job.recipe for job in ex.jobs]
    assert len(paths) > 60
    for p in paths:
        r = pipeline.load(str(p))
        assert json.dumps(plain(r), sort_keys=True) == json.dumps(asdict(r), sort_keys=True), p.name
