"""Shared test fixtures. `pytest --update-goldens` (make goldens) rewrites tests/golden/*.png."""
from __future__ import annotations

import os
import shutil
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
RECIPES = ROOT / "recipes"


def pytest_addoption(parser):
    parser.addoption("--update-goldens", action="store_true",
                     help="rewrite the golden images from fresh renders (then look at them)")


@pytest.fixture(scope="session")
def update_goldens(request) -> bool:
    return bool(request.config.getoption("--update-goldens"))


@pytest.fixture(scope="session", autouse=True)
def _need_povray():
    # A missing povray is an error, never a skip (`make test` installs it); so no test needs a
    # "povray is not installed" skip of its own.
    if shutil.which(os.environ.get("IRISCOMPILE_POVRAY", "povray")) is None:
        pytest.exit("povray is not installed: run `make test`, which installs it", returncode=3)


@pytest.hookimpl(hookwrapper=True)
def pytest_runtest_makereport(item, call):
    """In CI (CI=true) a skipped test is a failure: everything it needs is installed by `make test`."""
    outcome = yield
    report = outcome.get_result()
    if os.environ.get("CI") and report.skipped and not hasattr(report, "wasxfail"):
        report.outcome = "failed"
        report.longrepr = f"skipped in CI, where nothing may be skipped: {report.longrepr}"


@pytest.fixture(scope="module")
def textures(tmp_path_factory):
    """A private copy of the texture library, used through IRISCOMPILE_TEXTURES: nothing a module
    does to it disturbs another build."""
    from iriscompile.catalog.runner import ensure_library
    from iriscompile.files.places import library_dir

    ensure_library()
    copy = tmp_path_factory.mktemp("textures") / "lib"
    shutil.copytree(library_dir(), copy)          # copy2: keeps the times, so nothing regenerates
    old = os.environ.get("IRISCOMPILE_TEXTURES")
    os.environ["IRISCOMPILE_TEXTURES"] = str(copy)
    yield copy
    if old is None:
        os.environ.pop("IRISCOMPILE_TEXTURES", None)
    else:
        os.environ["IRISCOMPILE_TEXTURES"] = old


def run_cli(*args, cwd=None, env=None, timeout=600):
    """Run `python -m iriscompile ARGS` as a user would, from any folder (this checkout's package
    first on the path); returns the CompletedProcess, its output as text (undecodable bytes
    replaced: a hostile case may print a file name that is not UTF-8). The one CLI runner of the
    tests."""
    import subprocess

    e = dict(os.environ, PYTHONPATH=str(ROOT))
    if env:
        e.update(env)
    return subprocess.run([sys.executable, "-m", "iriscompile", *map(str, args)], cwd=cwd or ROOT, env=e,
                          capture_output=True, text=True, errors="replace", timeout=timeout)


def compile_recipe(path, options=None):
    """(recipe, scene, SDL text) of a recipe file, through the pipeline's three public stages."""
    from iriscompile import pipeline
    from iriscompile.model import Options

    recipe = pipeline.load(str(path))
    scene = pipeline.resolve(recipe, options or Options())
    return recipe, scene, pipeline.emit(scene)
