"""The small things a newcomer trips on (issue 25, point 7), each through the real command line."""
from __future__ import annotations

import os
import subprocess
import sys

import OpenImageIO as oiio
import pytest

from conftest import ROOT, RECIPES, run_cli


def _on_a_terminal(*args, cwd):
    """`python -m iriscompile ARGS` with stderr on a pseudo-terminal (progress lines are drawn
    only there): (exit status, everything it wrote there)."""
    import pty

    leader, follower = pty.openpty()
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    proc = subprocess.Popen([sys.executable, "-m", "iriscompile", *map(str, args)], cwd=cwd, env=env,
                            stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL, stderr=follower)
    os.close(follower)
    out = bytearray()
    while True:
        try:
            chunk = os.read(leader, 4096)
        except OSError:                      # EIO: the child closed the terminal
            break
        if not chunk:
            break
        out += chunk
    os.close(leader)
    return proc.wait(timeout=300), out.decode("utf-8", "replace")


def test_render_counts_the_layers_in_composites_and_ends_its_progress_line(tmp_path):
    status, text = _on_a_terminal("render", RECIPES / "green-30.yaml", "-o", "g.png", "--width", "512",
                                  "--height", "512", cwd=tmp_path)       # final: long enough for povray to report progress
    assert status == 0, text
    assert "rendering g.png:" in text                               # the progress line was drawn
    wrote = [line for line in text.replace("\r\n", "\n").split("\n") if "wrote g.png" in line]
    assert wrote and wrote[0].startswith("wrote g.png"), f"the wrote line runs into the progress line: {text!r}"
    assert "30 layers" in wrote[0], wrote[0]                           # optimised: inside the composites
    status, text = _on_a_terminal("render", RECIPES / "green-30.yaml", "-o", "w.png", "--width", "64",
                                  "--height", "64", "--quality", "preview", "--without", "3,7", cwd=tmp_path)
    assert status == 0 and "28 layers" in text, text


def test_flatten_dpi_is_the_one_asked_for_and_too_few_pixels_are_refused(tmp_path):
    r = run_cli("flatten", RECIPES / "minimal.yaml", "-o", tmp_path / "a.png", "--dpi", "600")
    assert r.returncode == 0, r.stderr
    spec = oiio.ImageInput.open(str(tmp_path / "a.png")).spec()
    assert spec.width == 283                                           # 12 mm at 600 dpi, rounded
    assert spec.getattribute("XResolution") == pytest.approx(600, abs=0.01)
    r = run_cli("flatten", RECIPES / "minimal.yaml", "-o", tmp_path / "b.png", "--dpi", "10")
    assert r.returncode == 1 and not (tmp_path / "b.png").exists()
    assert r.stderr.strip() == ("iriscompile: error: --dpi 10 makes the 12 mm iris 5 px across, fewer than 16 "
                                "(ask for at least --dpi 33)")
    r = run_cli("flatten", RECIPES / "minimal.yaml", "-o", tmp_path / "c.png", "--dpi", "33")
    assert r.returncode == 0 and oiio.ImageInput.open(str(tmp_path / "c.png")).spec().width == 16


def test_catalog_without_a_subcommand_is_a_usage_error():
    r = run_cli("catalog")
    assert r.returncode == 2 and "catalog needs a subcommand" in r.stderr and "Traceback" not in r.stderr


@pytest.mark.parametrize("value", ["Numpy", "c", "kernal"])
def test_an_unknown_engine_is_an_error_naming_the_engines(value, tmp_path):
    for args in (["--version"], ["flatten", RECIPES / "minimal.yaml", "-o", tmp_path / "f.png", "--size", "32"]):
        r = run_cli(*args, env={"IRISCOMPILE_ENGINE": value})
        assert r.returncode == 1, (args, r.stdout, r.stderr)
        assert r.stderr.strip() == (f"iriscompile: error: IRISCOMPILE_ENGINE='{value}' is not an engine "
                                    "(use kernel or numpy, or leave it unset for the kernel where it is built)")
    assert not (tmp_path / "f.png").exists()
    assert "numpy (IRISCOMPILE_ENGINE=numpy)" in run_cli("--version", env={"IRISCOMPILE_ENGINE": "numpy"}).stdout


def test_check_takes_a_catalog_and_its_base_recipes(tmp_path):
    r = run_cli("check", ROOT / "recipes" / "catalogs" / "example.yaml", RECIPES / "minimal.yaml")
    assert r.returncode == 0, r.stderr
    assert "example.yaml: ok (catalog example: 24 items from 3 base recipes)" in r.stdout
    (tmp_path / "broken.yaml").write_text((RECIPES / "minimal.yaml").read_text().replace("seed:", "sede:"))
    (tmp_path / "cat.yaml").write_text("catalog: 1\nrecipes: [broken.yaml, missing.yaml]\ncount: 0\n")
    r = run_cli("check", "cat.yaml", cwd=tmp_path)
    lines = r.stderr.splitlines()
    assert r.returncode == 1 and len(lines) == 2, r.stdout + r.stderr
    assert lines[0].startswith("cat.yaml:2:24: error: base recipe 'missing.yaml' does not exist")
    assert lines[1].startswith("cat.yaml:3:8: error: count 0 is out of range")
    (tmp_path / "good.yaml").write_text("catalog: 1\nrecipes: [broken.yaml]\naxes: {seed: [1, 2]}\n")
    r = run_cli("check", "good.yaml", cwd=tmp_path)                 # a valid catalog of a broken recipe
    assert r.returncode == 1 and "unknown key 'sede'" in r.stderr, r.stdout + r.stderr
    assert r.stderr.startswith(f"{tmp_path / 'broken.yaml'}:"), r.stderr


def test_a_renders_dependency_file_lists_the_modules_it_uses_and_not_the_matcher(tmp_path):
    """Run in one process, so that sys.modules can be looked at beside the .d file."""
    code = ("import sys; from iriscompile import cli; "
            f"rc = cli.main(['compile', {str(RECIPES / 'minimal.yaml')!r}, '-o', 'm.pov', '--deps', 'm.d']); "
            "print(rc, 'iriscompile.compiler.labelscene' in sys.modules)")
    done = subprocess.run([sys.executable, "-c", code], cwd=tmp_path, capture_output=True, text=True,
                          env=dict(os.environ, PYTHONPATH=str(ROOT)), timeout=300)
    assert done.stdout.split() == ["0", "False"], done.stdout + done.stderr
    from iriscompile.files.deps import read_deps

    package = ROOT / "iriscompile"
    deps = {os.path.relpath(d, package) for d in read_deps(str(tmp_path / "m.d")) if d.startswith(str(package))}
    assert {"compiler/sdl.py", "eye/geometry.py", "commands/compile.py", "files/places.py", "__init__.py",
            "eye/kernel.c"} <= deps
    # imported lazily by a module this build ran (pipeline.label_scene), though not loaded: it counts
    assert "compiler/labelscene.py" in deps
    assert not [d for d in deps if d.startswith(("match/", "catalog/")) or d in ("commands/match.py", "commands/render.py")]
