"""The real-photo finder (match/findeye.py) on the hard cases real photographs showed, drawn at run
time with numpy (no render needed): a sclera shaded on one side, an NIR eye whose skin is brighter
than its sclera, a collarette of another colour, a photo of several thousand pixels, an off-axis eye,
and pictures that hold no eye. The figures on real photographs come from bench/realphotos.py."""
from __future__ import annotations

import math

import numpy as np
import pytest

from iriscompile.match import findeye


def _smooth(d, width):
    """0 inside, 1 outside an edge at d = 0, over `width` pixels."""
    return np.clip(d / width + 0.5, 0, 1)


def draw_eye(w=640, h=420, cx=320.0, cy=215.0, r=80.0, pupil=0.3, iris=(0.12, 0.18, 0.26),
             sclera=(0.78, 0.76, 0.72), skin=(0.55, 0.36, 0.27), shade_right=1.0, collarette=None,
             squash=1.0, grey=False, opening=(2.4, 1.1), seed=0):
    """A linear-light eye: skin, an almond opening with sclera, an iris with radial fibres (an
    ellipse `squash` wide when off-axis), a pupil, a catch-light. shade_right darkens the sclera
    on the right (a lid's or the nose's shadow); collarette = (share of r, colour) paints the
    pupillary zone another colour (central heterochromia)."""
    rng = np.random.default_rng(seed)
    yy, xx = np.mgrid[0:h, 0:w] + 0.5
    img = np.empty((h, w, 3), np.float32)
    img[:] = np.asarray(skin, np.float32) * (1 + rng.normal(0, 0.02, (h, w, 1))).astype(np.float32)
    # the opening: an ellipse `opening` times r wide each side and high above and below
    u, v = (xx - cx) / (opening[0] * r), (yy - cy) / (opening[1] * r)
    opening = 1 - _smooth((u ** 2 + v ** 2 - 1) * opening[0] * r / 2, 2.0)
    scl = np.asarray(sclera, np.float32) * np.where(xx > cx + r, shade_right, 1.0)[..., None]
    img = img * (1 - opening[..., None]) + scl * opening[..., None]
    dx, dy = (xx - cx) / squash, yy - cy
    rho, theta = np.hypot(dx, dy), np.arctan2(dy, dx)
    fibres = 1 + 0.18 * np.sin(48 * theta + 3 * np.sin(rho / 9)) * (rho > pupil * r)
    col = np.asarray(iris, np.float32)[None, None, :] * fibres[..., None]
    if collarette is not None:
        share, c2 = collarette
        inner = 1 - _smooth(rho - share * r, 3.0)
        col = col * (1 - inner[..., None]) + np.asarray(c2, np.float32) * fibres[..., None] * inner[..., None]
    in_iris = (1 - _smooth(rho - r, 2.0)) * opening
    img = img * (1 - in_iris[..., None]) + col * in_iris[..., None]
    in_pupil = (1 - _smooth(rho - pupil * r, 1.5)) * opening
    img = img * (1 - in_pupil[..., None]) + 0.012 * in_pupil[..., None]
    glint = np.hypot(xx - cx - 0.25 * r, yy - cy + 0.25 * r) < 0.07 * r
    img[glint] = 1.0
    img = np.clip(img, 0, 1)
    return img.mean(axis=2) if grey else img


def _error(found, cx, cy, r, pupil):
    """Largest of the iris and pupil centre and radius errors, in shares of r."""
    e = found.iris
    p = found.pupil
    return max(math.hypot(e.x - cx, e.y - cy) / r, abs(e.radius - r) / r,
               math.hypot(p.x - cx, p.y - cy) / r, abs(p.radius - pupil * r) / r)


def test_a_clean_eye_is_found_within_5_percent():
    found = findeye.find_eye(draw_eye())
    assert _error(found, 320, 215, 80, 0.3) <= 0.05, found


def test_a_sclera_shaded_on_one_side_is_still_an_eye():
    """Real photos (a lid's shadow, light from one side) have one side of the sclera well below the
    brightest neutral level: the finder needs one bright side and the other not dark."""
    img = draw_eye(shade_right=0.45)
    found = findeye.find_eye(img)
    assert _error(found, 320, 215, 80, 0.3) <= 0.05, found
    shaded = found.checks["final: sclera right vs brightest"][0]
    assert shaded < findeye.SCLERA_SHADED[1], "the drawing should shade the right side below the old limit"


def test_a_sclera_dark_on_one_side_is_refused():
    """...but a 'sclera' as dark as the iris on one side is not an eye seen frontally."""
    with pytest.raises(findeye.NoEye):
        findeye.find_eye(draw_eye(shade_right=0.18))


def test_nir_skin_brighter_than_the_sclera_is_not_the_limbus():
    """In NIR the skin round the eye can be brighter than the sclera: the limbus is the ring that
    opens onto the sclera, not the eye opening's edge."""
    img = draw_eye(iris=(0.22, 0.22, 0.22), sclera=(0.5, 0.5, 0.5), skin=(0.65, 0.65, 0.65), grey=True,
                   opening=(1.6, 1.05))
    found = findeye.find_eye(img)
    assert _error(found, 320, 215, 80, 0.3) <= 0.05, found


def test_a_collarette_of_another_colour_is_not_the_limbus():
    """Central heterochromia: an amber pupillary zone in a blue-grey iris."""
    img = draw_eye(iris=(0.16, 0.22, 0.30), collarette=(0.55, (0.45, 0.25, 0.06)))
    found = findeye.find_eye(img)
    assert _error(found, 320, 215, 80, 0.3) <= 0.05, found


def test_a_photo_of_several_thousand_pixels():
    img = draw_eye(w=2400, h=1600, cx=1150, cy=830, r=280, seed=2)
    found = findeye.find_eye(img)
    assert _error(found, 1150, 830, 280, 0.3) <= 0.05, found


@pytest.mark.parametrize("squash", [0.9, 0.8, 0.7])
def test_an_off_axis_eye_is_an_ellipse(squash):
    """An eye turned sideways: pupil and limbus foreshortened alike, the limbus an ellipse 80 px
    tall and 80 * squash wide."""
    found = findeye.find_eye(draw_eye(squash=squash))
    assert found.off_axis
    e = found.iris
    assert abs(e.ratio - squash) <= 0.05, e
    assert abs(max(e.a, e.b) - 80) <= 0.05 * 80, e
    assert math.hypot(e.x - 320, e.y - 215) <= 0.05 * 80, e
    # the long axis is vertical
    assert abs(math.cos(e.angle if e.a >= e.b else e.angle + math.pi / 2)) < 0.2, e


def test_a_frontal_eye_is_not_called_off_axis():
    found = findeye.find_eye(draw_eye())
    assert not found.off_axis and found.iris.a == found.iris.b


def test_a_pupil_bent_by_a_catch_light_does_not_make_the_eye_off_axis():
    """A catch-light on the pupil's rim flattens its outline; the limbus is still a circle, so the
    ellipse must sit on the limbus better than the circle before the eye is called turned."""
    img = draw_eye()
    yy, xx = np.mgrid[0:img.shape[0], 0:img.shape[1]] + 0.5
    img[np.hypot(xx - 320, yy - 215 + 24) < 9] = 1.0      # on the pupil's upper rim
    found = findeye.find_eye(img)
    assert not found.off_axis, found
    assert _error(found, 320, 215, 80, 0.3) <= 0.05, found


def test_an_off_axis_eye_is_read_on_its_ellipse():
    """match reports the ellipse and unwraps the iris between ellipses of its shape: the rubber
    sheet's outer row lies on the limbus, not in the sclera beside it."""
    from iriscompile.match import detect, rubbersheet

    d = detect.detect(draw_eye(squash=0.8))
    assert d.iris_axes is not None
    a, b, angle = d.iris_axes
    x, y = rubbersheet.unwrap_coordinates(d.pupil, d.iris, axes=d.iris_axes)
    lo, hi = rubbersheet.RHO_RANGE
    # the outermost sample row sits at rho hi of the way out; scaled back to the limbus, its
    # points lie on an ellipse 64 x 80 about the centre
    px, py = d.pupil.x, d.pupil.y
    ox, oy = (x[-1] - (1 - hi) * px) / hi, (y[-1] - (1 - hi) * py) / hi
    u, v = (ox - 320) / 64, (oy - 215) / 80
    assert np.all(np.abs(np.hypot(u, v) - 1) < 0.08), np.hypot(u, v)


@pytest.mark.parametrize("what", ["skin", "wall"])
def test_no_eye_is_refused(what):
    rng = np.random.default_rng(5)
    if what == "skin":
        img = np.clip(np.array([0.55, 0.33, 0.24], np.float32) * (1 + rng.normal(0, 0.03, (300, 480, 1))), 0, 1)
    else:
        img = np.clip(0.45 + rng.normal(0, 0.01, (300, 480, 3)), 0, 1).astype(np.float32)
    with pytest.raises(findeye.NoEye):
        findeye.find_eye(img.astype(np.float32))


def test_a_dark_iris_with_little_pupil_contrast_is_found():
    """A dark brown iris in visible light: the pupil is only a little darker."""
    found = findeye.find_eye(draw_eye(iris=(0.02, 0.014, 0.010)))
    assert _error(found, 320, 215, 80, 0.3) <= 0.05, found


def test_a_pupil_that_cannot_be_seen_is_refused_with_the_iris_to_pass():
    """Darker still, the pupil cannot be told from the iris: in an iris too small to be taken by
    its limbus alone, refused, and the message gives the iris circle that passed its checks,
    ready to pass with --pupil."""
    from iriscompile.diagnostics import UserError
    from iriscompile.match import detect

    with pytest.raises(UserError) as refused:
        detect.detect(draw_eye(w=320, h=210, cx=160.0, cy=105.0, r=40.0, iris=(0.016, 0.012, 0.010)))
    hint = refused.value.hint
    assert "--iris " in hint and "--pupil X,Y,R" in hint, hint
    x, y, r = (float(v) for v in hint.split("--iris ")[1].split()[0].split(","))
    assert math.hypot(x - 160, y - 105) <= 2 and abs(r - 40) <= 2, hint


def _window_over_the_pupil(img, cx, cy, r, pupil=0.3):
    """A window's reflection on the cornea, bluish and brighter than the iris, over the whole pupil
    (real portraits show this: the pupil's checks can then see no dark disc)."""
    yy, xx = np.mgrid[0:img.shape[0], 0:img.shape[1]] + 0.5
    box = (np.abs(xx - cx) < 0.8 * pupil * r) & (np.abs(yy - cy) < 0.9 * pupil * r)
    out = img.copy()
    out[box] = (0.35, 0.55, 0.75)
    return out


def test_a_large_iris_whose_pupil_cannot_be_seen_is_found_by_its_limbus_alone():
    """A window's reflection over the pupil, or a pupil lost in a dark iris: in an iris of 120 px
    the limbus alone is taken (every check of the final gate), and the pupil is assumed and said
    so, and from IRIS_ALONE_MIN_RADIUS (60 px); in one of 40 px, whose centre no pupil holds, it
    is refused with the iris to pass."""
    from iriscompile.diagnostics import UserError
    from iriscompile.match import detect

    big = dict(w=960, h=630, cx=480.0, cy=320.0, r=120.0)
    middle = dict(w=480, h=315, cx=240.0, cy=160.0, r=60.0)
    for img, (cx, cy, r) in ((_window_over_the_pupil(draw_eye(**big), 480, 320, 120), (480, 320, 120)),
                             (draw_eye(**big, iris=(0.016, 0.012, 0.010)), (480, 320, 120)),
                             (_window_over_the_pupil(draw_eye(**middle), 240, 160, 60), (240, 160, 60))):
        d = detect.detect(img)
        assert d.how == "found by the limbus alone, the pupil not seen" and d.pupil_assumed, d
        assert math.hypot(d.iris.x - cx, d.iris.y - cy) <= 0.03 * r and abs(d.iris.r - r) <= 0.03 * r, d
        assert (d.pupil.x, d.pupil.y) == (d.iris.x, d.iris.y), d
    small = dict(w=320, h=210, cx=160.0, cy=105.0, r=40.0)
    assert small["r"] < findeye.IRIS_ALONE_MIN_RADIUS
    with pytest.raises(UserError) as refused:
        detect.detect(_window_over_the_pupil(draw_eye(**small), 160, 105, 40))
    assert "--iris " in refused.value.hint, refused.value.hint


def test_the_limbus_alone_must_be_sure_of_itself():
    """No pupil confirms a circle found by its limbus alone: one whose limbus confidence is under
    IRIS_ALONE_CONFIDENCE is not taken, whatever else it passed (mirrored, a portrait's brow and its
    shadow had passed everything at 0.90)."""
    img = _window_over_the_pupil(draw_eye(w=960, h=630, cx=480.0, cy=320.0, r=120.0), 480, 320, 120)
    rgb, grey = findeye._as_rgb(img)
    iris = findeye.Ellipse(480.0, 320.0, 120.0, 120.0, 0.0)
    unseen = findeye.Ellipse(480.0, 320.0, 30.0, 30.0, 0.0)

    def candidate(sure):
        checks = {"pupil darker than iris (log)": (0.0, False), findeye.IRIS_CONFIDENCE: (sure, True)}
        return (0.3, findeye.Found(unseen, iris, 0.3, checks))

    assert findeye._iris_alone(rgb, grey, [candidate(findeye.IRIS_ALONE_CONFIDENCE - 0.05)]) is None
    taken = findeye._iris_alone(rgb, grey, [candidate(1.0)])
    assert taken is not None and abs(taken.iris.radius - 120) <= 0.03 * 120, taken


def test_the_iris_alone_given_finds_the_pupil_inside_it_or_says_it_is_assumed():
    """--iris without --pupil: a pupil that shows is found inside that iris; one that cannot be
    told from a dark iris is assumed (concentric, the model's 4 mm) and the detection says so."""
    from iriscompile.match import detect, photograph

    seen = detect.detect(draw_eye(pupil=0.45), iris=photograph.Circle(320, 215, 80))
    assert not seen.pupil_assumed and seen.how == "pupil found in the given iris", seen
    p = seen.pupil
    assert math.hypot(p.x - 320, p.y - 215) <= 0.03 * 80 and abs(p.r - 0.45 * 80) <= 0.03 * 80, p
    hidden = detect.detect(draw_eye(iris=(0.016, 0.012, 0.010)), iris=photograph.Circle(320, 215, 80))
    assert hidden.pupil_assumed and hidden.how == "pupil assumed", hidden
    p = hidden.pupil
    assert (p.x, p.y) == (320, 215) and photograph.pupil_mm(p.r / 80) == pytest.approx(4.0), p
    assert any(not ok for _, _, ok in hidden.checks), hidden.checks


@pytest.mark.parametrize("iris, mm, size", [((0.014, 0.014, 0.014), "4.00", "the model's size"),
                                             ((0.016, 0.012, 0.010), "3.00", "3 mm, a pupil in visible light")])
def test_an_assumed_pupil_is_reported_and_is_a_daylight_pupil_in_a_colour_photo(tmp_path, iris, mm, size):
    """match with only --iris on a photo whose pupil cannot be seen: exit 0, the report and --json
    say the pupil is assumed; in a grey (NIR) frame the recipe keeps the model's 4 mm pupil, in a
    colour photo, taken in visible light, it is a pupil in daylight (measure.DAYLIGHT_PUPIL_MM)."""
    import json

    from conftest import run_cli
    from iriscompile.colour import srgb
    from iriscompile.files import store

    photo, recipe, report = tmp_path / "dark.png", tmp_path / "dark.yaml", tmp_path / "dark.json"
    dark = draw_eye(w=320, h=210, cx=160, cy=107, r=40, iris=iris)
    store.write_png(photo, srgb.linear_to_srgb(dark))
    done = run_cli("match", photo, "-o", recipe, "--iris", "160,107,40", "--rounds", "1", "--json", report,
                   timeout=300)
    assert done.returncode == 0, done.stderr
    assert "pupil: centre 160.0,107.0" in done.stdout and "(assumed: " in done.stdout, done.stdout
    assert f"a concentric pupil of {size}," in done.stdout, done.stdout
    assert json.loads(report.read_text())["circles"]["pupil_assumed"] is True
    assert f"pupil_diameter: {mm}" in recipe.read_text()


def test_an_unseen_pupil_is_read_as_a_daylight_pupil_in_colour_and_the_model_s_in_grey():
    """The photo is read (its annulus unwrapped) from the assumed pupil's edge: in a colour photo a
    pupil in visible light, 3 mm, not the model's 4 mm, so that an iris whose real pupil is small
    is not read from a third of the way out (p3-A020015: a 2.2 mm pupil under a window's
    reflection, read from 4 mm out: its inner third dE00 4.3 from the photo's)."""
    from iriscompile.match import measure, photograph

    iris = photograph.Circle(320, 215, 80)
    for colour, mm in (((0.016, 0.012, 0.010), measure.DAYLIGHT_PUPIL_MM), ((0.014, 0.014, 0.014), 4.0)):
        reading = measure.read_iris(draw_eye(iris=colour), iris=iris)
        d = reading.detection
        assert d.pupil_assumed and (d.pupil.x, d.pupil.y) == (320, 215), d
        assert photograph.pupil_mm(d.pupil.r / 80) == pytest.approx(mm), (colour, d.pupil)


def test_the_sclera_colour_beside_the_limbus():
    """match reports the sclera's colour: the brighter half of the samples beside the limbus, so
    that lashes and shadow do not pull it; the drawn sclera is read back."""
    from iriscompile.match import measure
    from iriscompile.match.photograph import Circle

    img = draw_eye(sclera=(0.70, 0.62, 0.55))
    for x in np.random.default_rng(4).integers(180, 460, 60):   # lashes across the sclera's ring
        img[150:240, x:x + 2] = 0.02
    got = measure.sclera_colour(img, Circle(320, 215, 80))
    assert np.allclose(got, (0.70, 0.62, 0.55), atol=0.02), got


def test_a_grey_photo_is_matched_with_a_note(tmp_path):
    """An NIR or greyscale photo has no colour to match: match says so, and still writes the recipe
    of its greys."""
    from conftest import run_cli
    from iriscompile.colour import srgb
    from iriscompile.files import store

    photo = tmp_path / "nir.png"
    grey = draw_eye(w=320, h=210, cx=160, cy=107, r=40, iris=(0.2,) * 3, sclera=(0.6,) * 3, skin=(0.4,) * 3, grey=True)
    store.write_png(photo, srgb.linear_to_srgb(np.repeat(grey[..., None], 3, axis=2)))
    done = run_cli("match", photo, "-o", tmp_path / "r.yaml", "--rounds", "1", timeout=300)
    assert done.returncode == 0, done.stderr
    assert "the iris shows no colour" in done.stdout, done.stdout


def test_running_min_and_max_are_their_definition():
    """findeye._rank1d (short windows by shifted copies, long ones by van Herk / Gil-Werman):
    every output is the min or max of its centred window of k samples, the edges replicated."""
    rng = np.random.default_rng(0)
    for shape in [(37, 53), (50, 60, 3), (5, 7), (1, 9)]:
        a = rng.random(shape).astype(np.float32)
        for k in (2, 3, findeye.RANK_DIRECT_K, findeye.RANK_DIRECT_K + 1, 11, 40):
            for axis in (0, 1):
                moved = np.moveaxis(a, axis, -1)
                n, p0 = moved.shape[-1], (k - 1) // 2
                window = np.clip(np.arange(n)[:, None] + np.arange(-p0, k - p0)[None, :], 0, n - 1)
                for fn in (np.minimum, np.maximum):
                    want = np.moveaxis(fn.reduce(moved[..., window], axis=-1), -1, axis)
                    assert np.array_equal(findeye._rank1d(a, k, axis, fn), want), (shape, k, axis, fn)


@pytest.mark.parametrize("r, cx, cy", [(50, 200.3, 150.6), (60, 241.7, 170.2), (130, 330.4, 230.9)])
def test_the_circles_are_where_the_eye_is_not_moved_by_the_cleaning(r, cx, cy):
    """The maps' openings and closings with an even window move them a pixel up and left per
    pair; the answers are moved back. Before, a small iris came out 2 px up and left (4% of the
    radius at r 50) and its pupil 1-2 px."""
    found = findeye.find_eye(draw_eye(w=int(8 * r), h=int(5.5 * r), cx=cx, cy=cy, r=r))
    for e in (found.iris, found.pupil):
        assert abs(e.x - cx) <= 0.5 and abs(e.y - cy) <= 0.5, (r, e)


def test_the_cleaning_s_shift_is_one_pixel_per_even_window():
    a = np.zeros((21, 23), np.float32)
    a[6:13, 8:15] = 1.0                                  # a 7 x 7 bright square, centre (9, 11)
    for k in (2, 3, 4, 5, 6):
        moved = np.argwhere(findeye._opening(a, k) > 0).mean(axis=0)
        assert np.allclose([9, 11] - moved, findeye._pair_shift(k)), k
        moved = np.argwhere(findeye._closing(1 - a, k) < 1).mean(axis=0)
        assert np.allclose([9, 11] - moved, findeye._pair_shift(k)), k


def test_the_eye_found_does_not_depend_on_which_way_the_photo_is_saved():
    """detect finds the eye in the photo and in its mirror image and answers their mean, so a
    selfie camera's flipped picture gets the mirror image of the same circles."""
    from iriscompile.match import detect

    img = draw_eye(cx=300, shade_right=0.75, seed=3)       # neither the eye nor its light is symmetric
    w = img.shape[1]
    d = detect.detect(img)
    m = detect.detect(np.ascontiguousarray(img[:, ::-1]))
    for a, b in ((d.iris, m.iris), (d.pupil, m.pupil)):
        assert abs(a.x - (w - b.x)) < 1e-6 and abs(a.y - b.y) < 1e-6 and abs(a.r - b.r) < 1e-6, (a, b)
    assert _error_circle(d.iris, 300, 215, 80) <= 0.05, d
    moved = dict((k, v) for k, v, _ in d.checks)["mirror image: iris moved (share of R)"]
    assert moved <= detect.MIRROR_AGREE


def _error_circle(c, x, y, r):
    return max(math.hypot(c.x - x, c.y - y), abs(c.r - r)) / r


def _detection(iris, pupil, how="found", assumed=False, axes=None):
    from iriscompile.match import detect
    from iriscompile.match.photograph import Circle

    return detect.Detection(Circle(*pupil), Circle(*iris), float("nan"), float("nan"), (), 0.9, how, axes,
                            (("limbus edge score", 0.1, True),), pupil_assumed=assumed)


def test_a_photo_and_its_mirror_image_that_disagree_are_refused_with_both_circles():
    from iriscompile.diagnostics import UserError
    from iriscompile.match import detect

    this = _detection((300, 200, 80), (300, 200, 30))
    that = _detection((300, 206, 80), (300, 206, 30))        # 7.5% of the radius lower
    with pytest.raises(UserError) as e:
        detect._mirror_agreed(this, that, 640, 420)
    assert "300.0,200.0,80.0" in e.value.message and "300.0,206.0,80.0" in e.value.message, e.value.message
    assert "--iris" in e.value.hint
    # within MIRROR_AGREE: the mean
    near = detect._mirror_agreed(this, _detection((302, 202, 82), (301, 201, 31)), 640, 420)
    assert (near.iris.x, near.iris.y, near.iris.r) == (301, 201, 81) and (near.pupil.x, near.pupil.r) == (300.5, 30.5)
    assert not near.pupil_assumed and near.how == "found"


def test_a_pupil_only_one_pass_saw_or_that_moves_is_assumed():
    from iriscompile.match import detect

    this = _detection((300, 200, 80), (300, 200, 30))
    unseen = _detection((301, 200, 80), (301, 200, 24), "found by the limbus alone, the pupil not seen", assumed=True)
    moved = _detection((301, 200, 80), (312, 200, 30))       # 14% of the iris radius away
    for that in (unseen, moved):
        d = detect._mirror_agreed(this, that, 640, 420)
        assert d.pupil_assumed and d.how == "found, the pupil not confirmed in the mirror image", d
        assert (d.pupil.x, d.pupil.y) == (d.iris.x, d.iris.y)
    # the photo's own pass saw none: said as it was
    d = detect._mirror_agreed(unseen, this, 640, 420)
    assert d.pupil_assumed and d.how == "found by the limbus alone, the pupil not seen", d


def test_an_eye_found_in_one_picture_only_is_kept_and_said_so():
    from iriscompile.diagnostics import UserError
    from iriscompile.match import detect

    found = _detection((300, 200, 80), (300, 200, 30), axes=(90.0, 72.0, 30.0))
    refusal = UserError("found no eye that holds up: nothing like an iris", "pass --iris")
    assert detect._mirror_agreed(found, refusal, 640, 420).how == "found"
    mirrored = detect._mirror_agreed(refusal, found, 640, 420)
    assert mirrored.how == "found, in the mirror image" and mirrored.iris == found.iris
    with pytest.raises(UserError) as e:
        detect._mirror_agreed(refusal, UserError("another", ""), 640, 420)
    assert e.value is refusal
    # an off-axis limbus's angle, mirrored: 30 degrees becomes 150
    back = detect._unmirrored(found, 640)
    assert back.iris.x == 340 and back.iris_axes == (90.0, 72.0, 150.0)


def test_a_crop_of_the_reduced_picture_is_the_reduced_crop():
    """The finder reduces a large photo once per factor and crops it (crops start on whole
    blocks): that must give the very values a reduced crop has, ragged edges included."""
    rng = np.random.default_rng(1)
    for shape in ((283, 401, 3), (171, 300)):
        img = rng.random(shape, dtype=np.float32)
        for f in (2, 3, 5):
            whole = findeye._reduce(img, f)
            for x0, x1, y0, y1 in ((0, 40 * f, 0, 30 * f), (f * 7, shape[1], f * 3, shape[0]), (f, f * 2, 0, shape[0])):
                a = findeye._reduce(img[y0:y1, x0:x1], f)
                assert np.array_equal(a, whole[y0 // f:y1 // f, x0 // f:x1 // f]), (shape, f, x0, x1, y0, y1)


def test_a_window_s_reflection_is_left_out_and_a_lighter_patch_of_the_iris_is_not():
    """A window's reflection over a blue iris, L* ~72, far under a catch-light's L* 90: the light
    it adds is near neutral, so the reading leaves it out (as a highlight) and measures the iris
    under it; a patch as much lighter in the iris's own pigment (a crypt's edge, a collarette) is
    iris, and stays."""
    from iriscompile.colour import mixing
    from iriscompile.match import measure, photograph

    cx, cy, r = 320.0, 215.0, 80.0
    pupil, iris = photograph.Circle(cx, cy, 0.3 * r), photograph.Circle(cx, cy, r)
    yy, xx = np.mgrid[0:420, 0:640] + 0.5
    rho, theta = np.hypot(xx - cx, yy - cy) / r, np.degrees(np.arctan2(-(yy - cy), xx - cx)) % 360
    patch = ((rho > 0.35) & (rho < 0.6) & (theta > 200) & (theta < 250))[..., None]
    clean = draw_eye()
    want = mixing.linear_to_lab(np.array(measure.read_iris(clean, pupil, iris).measurement.thirds["inner third"]))
    window = clean + 0.25 * patch                                   # the light's colour, added
    lighter = clean * (1 + 1.5 * patch)                             # the iris's own pigment, lighter
    read = {name: measure.read_iris(np.clip(img, 0, 1).astype(np.float32), pupil, iris)
            for name, img in (("clean", clean), ("window", window), ("lighter", lighter))}
    assert mixing.linear_to_lab(np.array([0.12, 0.18, 0.26]) + 0.25)[0] < 80   # no catch-light's core
    assert read["window"].mask.highlight >= read["clean"].mask.highlight + 0.02, read["window"].mask
    got = mixing.linear_to_lab(np.array(read["window"].measurement.thirds["inner third"]))
    assert float(mixing.delta_e(want, got)) <= 1.0, (want, got)
    assert read["lighter"].mask.highlight <= read["clean"].mask.highlight + 0.002, read["lighter"].mask


def test_the_search_on_the_mirror_image_from_the_photo_s_maps_mirrored():
    """detect makes the search's per-pixel maps once: on the mirror image, the photo's maps
    mirrored give exactly what the search finds from the mirror image itself."""
    from iriscompile.match import detect

    img = draw_eye(w=643, cx=300, shade_right=0.75, seed=4)    # an odd width: a ragged edge on one side
    mirror = np.ascontiguousarray(img[:, ::-1])
    grey, value = detect.legacy_maps(img)
    own = detect.detect_legacy(mirror)
    shared = detect.detect_legacy(img[:, ::-1], maps=(grey[:, ::-1], value[:, ::-1]))
    assert own.pupil == shared.pupil and own.iris == shared.iris, (own, shared)
