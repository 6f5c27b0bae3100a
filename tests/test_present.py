"""The patient's page (`iriscompile present`, issue 28) and the gaze it moves the eye by.

The page is loaded in headless Chromium: the URL's hash sets the sliders (read back from the DOM
after the page's script ran), and screenshots at two hashes differ where they should: a pupil
change moves the living eye's frame only (the prosthesis's pupil is painted), a gaze change both.
"""
import re
import shutil
import subprocess
from concurrent.futures import ThreadPoolExecutor
from dataclasses import replace

import numpy as np
import pytest

from iriscompile.files import images

from conftest import ROOT, run_cli

CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")
PHOTO = ROOT / "docs" / "match-photo.jpg"
WORKED = ROOT / "docs" / "match-fellow-eye.yaml"
SMALL = ["--white", "19,19", "--frame-size", "64", "--quality", "preview"]


def _present(out, *extra, recipe=WORKED):
    r = run_cli("present", PHOTO, recipe, "-o", out, *SMALL, *extra)
    assert r.returncode == 0, r.stderr
    return r


@pytest.fixture(scope="module")
def presented(tmp_path_factory):
    """The worked example presented as it is and as the other (left) eye, side by side: each run
    waits much of its time on POV-Ray's start-up. {"right"/"left": (folder, process)}."""
    folder = tmp_path_factory.mktemp("present")
    runs = {"right": (folder / "page", ()), "left": (folder / "left", ("--eye", "left"))}
    with ThreadPoolExecutor(len(runs)) as pool:
        done = {k: pool.submit(_present, out, *extra) for k, (out, extra) in runs.items()}
        return {k: (runs[k][0], d.result()) for k, d in done.items()}


@pytest.fixture(scope="module")
def worked(presented):
    return presented["right"]


def _chromium(tmp_path, *args):
    flags = ["--headless", "--no-sandbox", "--disable-gpu", "--hide-scrollbars", "--no-first-run",
             "--disable-background-networking", "--disable-component-update", "--disable-sync",
             f"--user-data-dir={tmp_path / 'profile'}"]
    r = subprocess.run([CHROMIUM, *flags, *args], capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr
    return r


def _screenshot(tmp_path, page, hash_, name):
    png = tmp_path / name
    _chromium(tmp_path, f"--screenshot={png}", "--window-size=900,1000", page.as_uri() + hash_)
    return images.read_image(png)[0][..., :3]


def test_the_worked_example_is_presented_with_its_zones(worked):
    out, r = worked
    page = (out / "index.html").read_text()
    for src in re.findall(r'src="([^"]+)"', page):
        assert (out / src).is_file(), src
    assert len(list((out / "frames").glob("eye-*.png"))) == 20 and len(list((out / "frames").glob("prosthesis-*.png"))) == 5
    # the three pictures are one size: the photo's iris (radius 91 px) cut 1.3 radii either side
    sizes = {images.read_image(out / n)[0].shape[:2] for n in ("photo.png", "eye.png", "prosthesis.png")}
    assert sizes == {(237, 237)}, sizes
    # zone dE00 under both renders; the worked example's recipe was fitted to this photo, so its
    # living-eye render is close to it in every zone
    lines = dict(re.findall(r"^the (living eye|prosthesis) \(render\): dE00 from the photo (.*)$", r.stdout, re.M))
    assert set(lines) == {"living eye", "prosthesis"}, r.stdout
    eye = [float(v) for v in re.findall(r"(\d+\.\d)", lines["living eye"])]
    assert len(eye) == 4 and max(eye) < 3.0, lines
    assert page.count("&Delta;E00") == 8
    # the renders' iris is where the photo's is: the same share of each picture is iris-dark-rimmed
    # (the cut follows each picture's own circles), so their pupils are centred alike
    for name in ("eye.png", "prosthesis.png"):
        grey = images.read_image(out / name)[0][..., :3].mean(axis=2)
        ys, xs = np.nonzero(grey < 0.08)
        assert abs(xs.mean() - 118) < 6 and abs(ys.mean() - 118) < 6, (name, xs.mean(), ys.mean())


@pytest.mark.skipif(CHROMIUM is None, reason="chromium is not installed (make test installs it)")
def test_the_sliders_follow_the_hash_and_change_the_frames(worked, tmp_path):
    out, _ = worked
    page = out / "index.html"
    dom = _chromium(tmp_path, "--dump-dom", page.as_uri() + "#pupil=7&gaze=20").stdout
    assert 'id="eye"' in dom and 'src="frames/eye-pupil070-gaze+20.png"' in dom, dom[-3000:]
    assert 'src="frames/prosthesis-gaze+20.png"' in dom
    assert re.search(r'id="pupil-value"[^>]*>7\.0 mm<', dom) and re.search(r'id="gaze-value"[^>]*>20° right<', dom)
    # a value between the steps goes to the nearest frame
    dom = _chromium(tmp_path, "--dump-dom", page.as_uri() + "#pupil=3&gaze=-12").stdout
    assert 'src="frames/eye-pupil025-gaze-10.png"' in dom

    a = _screenshot(tmp_path, page, "#pupil=2.5&gaze=0", "a.png")
    b = _screenshot(tmp_path, page, "#pupil=7&gaze=0", "b.png")
    c = _screenshot(tmp_path, page, "#pupil=7&gaze=20", "c.png")
    assert a.shape == b.shape == c.shape
    changed_pupil = np.abs(a - b).max(axis=2) > 0.02
    changed_gaze = np.abs(b - c).max(axis=2) > 0.02
    # the frames: the tallest run of rows a gaze change touches (the slider labels are one text line)
    rows = np.flatnonzero(changed_gaze.any(axis=1))
    runs = np.split(rows, np.flatnonzero(np.diff(rows) > 1) + 1)
    frames = max(runs, key=len)
    assert len(frames) >= 200, [len(r) for r in runs]
    cols = np.flatnonzero(changed_gaze[frames].any(axis=0))
    assert cols[-1] - cols[0] > 2 * 200, (cols[0], cols[-1])      # both frames moved with the gaze
    middle = (cols[0] + cols[-1]) / 2
    pupil_cols = np.flatnonzero(changed_pupil[frames].any(axis=0))
    assert pupil_cols.size > 50 and pupil_cols[-1] < middle, (pupil_cols[0], pupil_cols[-1], middle)


def test_a_photo_of_the_other_eye_mirrors_the_renders_and_the_gaze(presented):
    plain, _ = presented["right"]
    out, r = presented["left"]                  # the worked example's recipe is a right eye
    assert "mirrored" in r.stderr and "mirrored left-right" in (out / "index.html").read_text()
    read = lambda folder, name: images.read_image(folder / name)[0][..., :3]
    assert np.array_equal(read(out, "photo.png"), read(plain, "photo.png"))          # the photo is as taken
    assert np.array_equal(read(out, "eye.png"), read(plain, "eye.png")[:, ::-1])
    assert not np.array_equal(read(out, "eye.png"), read(plain, "eye.png"))
    # gaze 10 degrees to the right as seen, mirrored, is the unmirrored eye looking 10 degrees left
    assert np.array_equal(read(out, "frames/eye-pupil040-gaze+10.png"),
                          read(plain, "frames/eye-pupil040-gaze-10.png")[:, ::-1])


def test_present_refuses_bad_input_with_one_line(tmp_path):
    minimal = ROOT / "recipes" / "minimal.yaml"
    not_a_photo = tmp_path / "photo.jpg"
    not_a_photo.write_text("not an image")
    r = run_cli("present", not_a_photo, minimal, "-o", tmp_path / "out")
    assert r.returncode == 1 and "Traceback" not in r.stderr and len(r.stderr.strip().splitlines()) <= 2, r.stderr
    folder = tmp_path / "d"
    folder.mkdir()
    photo = folder / "photo.png"                 # the photo named as one of the page's files
    shutil.copy(PHOTO, folder / "photo.png")
    before = photo.read_bytes()
    r = run_cli("present", photo, minimal, "-o", folder)
    assert r.returncode == 1 and "Traceback" not in r.stderr, r.stderr
    assert photo.read_bytes() == before and sorted(p.name for p in folder.iterdir()) == ["photo.png"]
    r = run_cli("present", PHOTO, minimal, "-o", minimal)
    assert r.returncode == 1 and "is a file" in r.stderr, r.stderr
    for bad in (["--pupil", "1,2"], ["--iris", "1,2,0"], ["--eye", "middle"], ["--frame-size", "8"], ["--white", "x"],
                ["--limbus", "10,10,20,20,30,30"], ["--iris", "100,100,40", "--limbus", "60,100,140,100,100,140"]):
        r = run_cli("present", PHOTO, minimal, "-o", tmp_path / "x", *bad)
        assert r.returncode == 2 and "Traceback" not in r.stderr, (bad, r.stderr)
    r = run_cli("render", minimal, "-o", tmp_path / "x.png", "--gaze", "40")
    assert r.returncode == 2 and "out of range (-35 to 35)" in r.stderr, r.stderr
    assert not (tmp_path / "x").exists()


def test_the_gaze_turns_the_eye_and_leaves_the_views_as_they_were(tmp_path):
    from iriscompile import pipeline
    from iriscompile.diagnostics import UserError
    from iriscompile.model import Options

    recipe = pipeline.load(str(ROOT / "recipes" / "minimal.yaml"))
    still = Options(width=64, height=64, quality="preview")
    for view in ("front", "oblique"):
        text = pipeline.emit(pipeline.resolve(recipe, replace(still, view=view)))
        assert " sky " not in text and text == pipeline.emit(pipeline.resolve(recipe, replace(still, view=view, gaze=(0.0, -0.0))))
    turned = pipeline.resolve(recipe, replace(still, gaze=(0.0, 15.0)))
    assert "  sky <" in pipeline.emit(turned)
    with pytest.raises(UserError):
        pipeline.resolve(recipe, replace(still, gaze=(36.0, 0.0)))

    def pupil_centre(gaze, as_="eye"):
        scene = pipeline.resolve(recipe, replace(still, gaze=gaze, as_=as_))
        out = tmp_path / f"{as_}-{gaze[0]:+.0f}-{gaze[1]:+.0f}.png"
        pipeline.render_scene(scene, pipeline.emit(scene), str(out))
        grey = images.read_image(out)[0][..., :3].mean(axis=2)
        ys, xs = np.nonzero(grey < 0.05)
        return xs.mean(), ys.mean()

    x0, y0 = pupil_centre((0.0, 0.0))
    assert pupil_centre((20.0, 0.0))[0] > x0 + 5 > x0 - 5 > pupil_centre((-20.0, 0.0))[0]
    assert pupil_centre((0.0, 20.0))[1] < y0 - 5            # up: rows count downwards
    assert pupil_centre((20.0, 0.0), "prosthesis")[0] > x0 + 5
