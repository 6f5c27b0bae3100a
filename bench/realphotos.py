"""`match` on real photographs: is the eye found (or honestly refused), and does the fitted recipe
render like the photo?

    python bench/realphotos.py DIR [DIR ...] [--fit] [--given] [--rounds N] [--mirror] [--out FOLDER]

Every image in DIR with a NAME.json beside it is a case. The json gives the truth, as in the
project's shared folder of real eyes: {"pupil": {"center": [x, y], "radius": r}, "iris": {...}},
or ellipses ("iris_ellipse": {"center", "axes": [a, b], "angle_deg"}), or {"masks": {"pupil":
PNG, "iris": PNG}} (white = region; the iris mask without the pupil), or {"no_eye": true} for a
photo that must be refused. A key that is missing is not scored.

Per photo it prints: the detection's error in % of the true iris radius (centre and radius, of the
pupil and the iris), `match`'s confidence and how it decided, the verdict (OK within 5%, MISSED =
refused an eye, WRONG = a wrong answer or a no-eye photo not refused) and the seconds.

With --fit it also runs the whole `match` and renders the recipe it wrote (256 px), and measures,
apart from the fitter's own report, as tests/test_match.py measures its cases: the mean colour of
the inner, middle and outer thirds of the iris between pupil and limbus (measure.read_iris: eyelids,
lashes and catch-lights masked), in the photo through the true circles where the json has them
(with the ellipse's shape match found for an off-axis eye) and in the render through the circles of
its own label render, its catch-lights taken from the same render with every paint black, as
CIEDE2000; each one's pattern statistics (measure.py: the fibre ratio, radial against tangential
correlation length, and the radial energy share and frequency centroid of the unwrapped iris's
power spectrum); and the CIEDE2000 of the sclera
beside the limbus (measure.sclera_colour) in photo and render. --given passes the true circles
to `match`, so the colour fit is measured apart from the detection.

--mirror runs the detection on every photo flipped left-right, its truth with it: the same eyes
as a selfie camera shows them, where a finder without a bias gives the mirrored answer.

The photos are never copied into the project: their licences allow research use only.
"""
from __future__ import annotations

import argparse
import json
import math
import os
import re
import statistics
import subprocess
import sys
import tempfile
import time

import numpy as np

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, ROOT)

from iriscompile.colour import mixing                      # noqa: E402
from iriscompile.diagnostics import UserError              # noqa: E402
from iriscompile.catalog import groundtruth               # noqa: E402
from iriscompile.match import detect, measure, photograph  # noqa: E402

TOLERANCE = 0.05
SEEN_WHOLE = 0.75   # an iris with this share of its disc seen is "the whole iris, lids over its edge"
EXTENSIONS = (".jpg", ".jpeg", ".png", ".tif", ".tiff", ".bmp")


# ---------------------------------------------------------------------------------------------
# Truth


def _mask(path):
    from iriscompile.files.images import read_image

    px, _ = read_image(path)
    return px[..., 0] > 0.5


def _circle_of_region(region):
    ys, xs = np.nonzero(region)
    if len(xs) < 20:
        return None
    return photograph.Circle(float(xs.mean() + 0.5), float(ys.mean() + 0.5), math.sqrt(len(xs) / math.pi))


LID_CUT = 0.03   # boundary points this share of r inside the circle are taken as a lid's edge


def _lid_trimmed_circle(region):
    """The circle of a hand-painted visible-iris region that the lids cut: least squares on its
    boundary points, leaving out the top 100 degrees (the upper lid) and every point more than
    LID_CUT of the radius inside the circle (a lid's edge cuts the disc, it never bulges out of
    it), refitted until the kept points do not change."""
    pts = groundtruth.boundary_points(region)
    if len(pts) < 20:
        return None
    x, y = pts[:, 0], pts[:, 1]
    keep = np.ones(len(x), bool)
    for _ in range(10):
        a = np.stack([x[keep], y[keep], np.ones(int(keep.sum()))], axis=1)
        (a1, a2, a3), *_ = np.linalg.lstsq(a, x[keep] ** 2 + y[keep] ** 2, rcond=None)
        cx, cy = a1 / 2, a2 / 2
        r = math.sqrt(a3 + cx * cx + cy * cy)
        angle = np.degrees(np.arctan2(y - cy, x - cx))      # image y down: -90 is up
        new = (np.hypot(x - cx, y - cy) >= r * (1 - LID_CUT)) & ~((angle > -140) & (angle < -40))
        if new.sum() < 20 or (new == keep).all():
            break
        keep = new
    return photograph.Circle(float(cx), float(cy), float(r))


def _limbus_ellipse_circle(iris_region, sclera_region):
    """The iris/sclera boundary (iris boundary points within 2 px of the sclera) as an ellipse,
    given as the circle of its centre and the same area: off-axis eyes are ellipses, and the
    lids' edges are not the limbus."""
    pts = groundtruth.boundary_points(iris_region)
    h, w = sclera_region.shape
    padded = np.pad(sclera_region, 2)
    near = np.zeros_like(sclera_region)
    for d in range(-2, 3):             # within 2 px along a row or a column, not round the frame
        near |= padded[2 + d:2 + d + h, 2:2 + w] | padded[2:2 + h, 2 + d:2 + d + w]
    on = near[np.clip(pts[:, 1].astype(int), 0, h - 1), np.clip(pts[:, 0].astype(int), 0, w - 1)]
    conic = groundtruth.fit_conic(pts[on]) if on.sum() >= 20 else None
    e = groundtruth.conic_to_ellipse(conic) if conic is not None else None
    if e is None:
        return None
    cx, cy, a, b, _ = e
    return photograph.Circle(cx, cy, math.sqrt(a * b))


def truth_of(json_path):
    """(kind, pupil Circle or None, iris Circle or None); kind is 'no_eye', 'circles' (the json's
    own), 'mask fit' (the iris circle refitted to a mask: see TRUTH in the module doc), or None.
    """
    with open(json_path, encoding="utf-8") as f:
        t = json.load(f)
    if t.get("no_eye"):
        return "no_eye", None, None
    folder = os.path.dirname(json_path)

    def circle(key):
        if key in t:
            c = t[key]
            return photograph.Circle(float(c["center"][0]), float(c["center"][1]), float(c["radius"]))
        e = t.get(f"{key}_ellipse")
        if e:
            return photograph.Circle(float(e["center"][0]), float(e["center"][1]), math.sqrt(e["axes"][0] * e["axes"][1]))
        return None

    pupil, iris = circle("pupil"), circle("iris")
    m = t.get("masks", {})
    read = lambda key: _mask(os.path.join(folder, m[key]))  # noqa: E731
    if "iris_with_pupil" in m:
        # a painted visible iris, cut by the lids: its lid-trimmed circle, not a fit to fixed arcs
        return "mask fit", pupil, _lid_trimmed_circle(read("iris_with_pupil"))
    if iris is None and "iris" in m:
        p = read("pupil") if "pupil" in m else None
        whole = read("iris") | (p if p is not None else False)
        pupil = pupil or (_circle_of_region(p) if p is not None else None)
        fitted = _limbus_ellipse_circle(whole, read("sclera")) if "sclera" in m else None
        return "mask fit", pupil, fitted or _circle_of_region(whole)
    return ("circles" if iris is not None else None), pupil, iris


def visible_share(json_path, iris, mirror=False):
    """The share of the true iris disc that the truth's masks mark as iris or pupil (lids, lashes
    and catch-lights over it are not), or nan when the truth has no mask: how much of the iris a
    person sees in the photo."""
    with open(json_path, encoding="utf-8") as f:
        m = json.load(f).get("masks", {})
    keys = [k for k in ("iris_with_pupil", "iris", "pupil") if k in m]
    if iris is None or not keys:
        return float("nan")
    folder = os.path.dirname(json_path)
    region = np.logical_or.reduce([_mask(os.path.join(folder, m[k])) for k in keys])
    region = region[:, ::-1] if mirror else region
    ys, xs = np.mgrid[0:region.shape[0], 0:region.shape[1]]
    disc = np.hypot(xs + 0.5 - iris.x, ys + 0.5 - iris.y) <= iris.r
    return float(region[disc].sum() / max(1, math.pi * iris.r ** 2))


def errors(found, true_pupil, true_iris):
    """Centre and radius errors in % of the true iris radius (NaN where nothing is known)."""
    R = true_iris.r
    out = [math.hypot(found.iris.x - true_iris.x, found.iris.y - true_iris.y) / R, abs(found.iris.r - R) / R]
    if true_pupil is not None:
        out += [math.hypot(found.pupil.x - true_pupil.x, found.pupil.y - true_pupil.y) / R,
                abs(found.pupil.r - true_pupil.r) / R]
    else:
        out += [float("nan")] * 2
    return [100 * e for e in out]


# ---------------------------------------------------------------------------------------------
# Colours, measured apart from the fitter


def thirds(reading):
    """CIELAB of the three radial thirds of a reading (measure.py's, as tests/test_match.py reads them)."""
    return [mixing.linear_to_lab(reading.measurement.thirds[z]) for z in ("inner third", "middle third", "outer third")]


def label_circles(recipe_path, width, folder):
    from iriscompile import pipeline
    from iriscompile.catalog import groundtruth
    from iriscompile.model import Options

    scene = pipeline.label_scene(pipeline.load(recipe_path), Options(width=width, height=width, quality="preview"))
    png = os.path.join(folder, "label.png")
    pipeline.render_scene(scene, pipeline.emit(scene), png)
    t = groundtruth.truth_from_label(groundtruth.classify(groundtruth.read_rgb(png)))
    c = lambda d: photograph.Circle(d["center"][0], d["center"][1], d["radius"])  # noqa: E731
    return c(t["pupil"]), c(t["iris"])


def black_render(recipe_path, size, folder):
    """The render of the recipe with every paint black: the cornea's reflections alone, which a
    render's reading leaves out (measure.read_render)."""
    import yaml

    data = yaml.safe_load(open(recipe_path))
    data.setdefault("palette", {})["bench_black"] = "#000000"
    data["base"]["colour"] = "bench_black"
    for layer in data.get("layers") or []:
        layer["colour"] = "bench_black"
    black = os.path.join(folder, "black.yaml")
    with open(black, "w") as f:
        yaml.safe_dump(data, f)
    png = os.path.join(folder, "black.png")
    subprocess.run([sys.executable, "-m", "iriscompile", "render", black, "-o", png, "--width", str(size),
                    "--height", str(size), "--quality", "preview"], capture_output=True, text=True, check=True)
    return photograph.read_photo(png)


def fit_case(photo, pupil, iris, args, folder):
    """Run `match` and render its recipe: (report or error text, zone dE00 list, pattern statistics
    of photo and render and the sclera's dE00)."""
    recipe = os.path.join(folder, "fitted.yaml")
    report = os.path.join(folder, "match.json")
    cmd = [sys.executable, "-m", "iriscompile", "match", photo, "-o", recipe, "--json", report, "--force",
           "--rounds", str(args.rounds)]
    if args.given and pupil is not None and iris is not None:
        cmd += ["--pupil", f"{pupil.x:.1f},{pupil.y:.1f},{pupil.r:.1f}", "--iris", f"{iris.x:.1f},{iris.y:.1f},{iris.r:.1f}"]
    done = subprocess.run(cmd, capture_output=True, text=True)
    if done.returncode != 0:
        return done.stderr.strip().splitlines()[-1] if done.stderr.strip() else f"exit {done.returncode}", None, None
    data = json.load(open(report))
    p = photograph.Circle(*data["circles"]["pupil"])
    i = photograph.Circle(*data["circles"]["iris"])
    photo_img = photograph.read_photo(photo)
    if pupil is not None and iris is not None:
        p, i = pupil, iris                      # the photo is read through its true circles
    size = 256
    render = os.path.join(folder, "render.png")
    r = subprocess.run([sys.executable, "-m", "iriscompile", "render", recipe, "-o", render, "--width", str(size),
                        "--height", str(size), "--quality", "preview"], capture_output=True, text=True)
    if r.returncode != 0:
        return r.stderr.strip()[-200:], None, None
    rp, ri = label_circles(recipe, size, folder)
    render_img = photograph.read_photo(render)
    # read as the tests read photo and render: the photo through its (true) circles, with the
    # off-axis shape match found; the render through its label render's circles, its
    # catch-lights (from the black render) left out
    photo_reading = measure.read_iris(photo_img, p, i, minimum=0.0, axes=data["detection"].get("iris_ellipse"))
    render_reading = measure.read_render(render_img, detect.Detection(rp, ri, float("nan"), float("nan"), ("pupil", "iris")),
                                         black_render(recipe, size, folder))
    des = [float(mixing.delta_e(a, b)) for a, b in zip(thirds(photo_reading), thirds(render_reading))]
    pm, rm = photo_reading.measurement, render_reading.measurement
    fibre = [pm.fibre_ratio, rm.fibre_ratio, pm.radial_share, rm.radial_share, pm.frequency, rm.frequency]
    scleras = [measure.sclera_colour(photo_img, i), measure.sclera_colour(render_img, ri)]
    sclera_de = (float(mixing.delta_e(*(mixing.linear_to_lab(np.asarray(c)) for c in scleras)))
                 if None not in scleras else float("nan"))
    return "ok", des, fibre + [sclera_de, pm.alignment, rm.alignment]


# ---------------------------------------------------------------------------------------------


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("dirs", nargs="+", metavar="DIR")
    ap.add_argument("--fit", action="store_true", help="also run the whole match and measure the render's colours")
    ap.add_argument("--given", action="store_true", help="with --fit: pass the true circles to match")
    ap.add_argument("--rounds", type=int, default=6, help="match's povray renders per fit (default 6)")
    ap.add_argument("--legacy", action="store_true",
                    help="the baseline: the integro-differential search alone, unverified (match before the real-photo finder)")
    ap.add_argument("--mirror", action="store_true",
                    help="every photo flipped left-right, its truth with it (a selfie camera's picture; the "
                         "finder should give the mirrored answer); detection only")
    ap.add_argument("--fixes", metavar="FILE.json",
                    help="corrections to truth files ({NAME: {\"pupil\"/\"iris\": circle, \"reason\": ...}}), each shown")
    args = ap.parse_args()
    if args.mirror and (args.fit or args.legacy):
        ap.error("--mirror measures the detection only (not with --fit or --legacy)")
    rows, hints, fits = [], [], []
    fixes = json.load(open(args.fixes)) if args.fixes else {}
    print(f"{'photo':36s} {'size':>10s} {'truth':7s} {'result':66s} {'iris c%':>7s} {'iris r%':>7s} "
          f"{'pup c%':>7s} {'pup r%':>7s} {'conf':>5s} {'s':>5s} {'seen%':>5s} verdict")
    for d in args.dirs:
        for name in sorted(os.listdir(d)):
            stem, ext = os.path.splitext(name)
            json_path = os.path.join(d, stem + ".json")
            if ext.lower() not in EXTENSIONS or "mask" in stem or not os.path.exists(json_path):
                continue
            path = os.path.join(d, name)
            kind, tp, ti = truth_of(json_path)
            fix = fixes.get(stem)
            if fix:
                c = lambda k, old: photograph.Circle(*fix[k]["center"], fix[k]["radius"]) if k in fix else old  # noqa: E731
                tp, ti, kind = c("pupil", tp), c("iris", ti), "fixed"
                print(f"    truth corrected for {name}: {fix.get('reason', '')[:150]}")
            start = time.monotonic()
            found, result, hint = None, "", ""
            try:
                image = photograph.read_photo(path)
                if args.mirror:
                    image = np.ascontiguousarray(image[:, ::-1])
                    flip = lambda c: c and photograph.Circle(image.shape[1] - c.x, c.y, c.r)  # noqa: E731
                    tp, ti = flip(tp), flip(ti)
                found = detect.detect_legacy(image) if args.legacy else detect.detect(image)
                result = "found, unverified" if args.legacy else found.how
            except UserError as e:
                result = "refused"
                why, hint = e.message, e.hint or ""
            seconds = time.monotonic() - start
            h, w = image.shape[:2] if found is not None or result == "refused" else (0, 0)
            # a pupil that could not be seen is assumed, not found: it is not scored
            scored_pupil = None if found is not None and found.pupil_assumed else tp
            errs = errors(found, scored_pupil, ti) if found is not None and ti is not None else [float("nan")] * 4
            if kind == "no_eye":
                verdict = "OK" if found is None else "WRONG"
            elif kind is None:
                verdict = "-"
            elif found is None:
                verdict = "MISSED"
            else:
                verdict = "OK" if all(e <= 100 * TOLERANCE for e in errs if e == e) else "WRONG"
            conf = found.confidence if found is not None and found.confidence is not None else float("nan")
            fmt = lambda v: f"{v:7.1f}" if v == v else f"{'-':>7s}"  # noqa: E731
            seen = visible_share(json_path, ti, args.mirror) if kind != "no_eye" else float("nan")
            seen_text = f"{100 * seen:5.0f}" if seen == seen else f"{'-':>5s}"
            print(f"{name[:36]:36s} {f'{w}x{h}':>10s} {kind or '-':7s} {result[:66]:66s} "
                  f"{''.join(fmt(e) + ' ' for e in errs)}{conf:5.2f} {seconds:5.1f} {seen_text} {verdict}", flush=True)
            if verdict in ("MISSED", "WRONG") and result == "refused":
                print(f"    why: {why[:160]}")
            pasted = re.search(r"--iris (\d+),(\d+),(\d+)", hint) if result == "refused" else None
            if pasted and kind not in ("no_eye", None):
                # what a user who pastes the refusal's --iris gets: the pupil looked for inside it
                given = photograph.Circle(*(float(v) for v in pasted.groups()))
                pasted_eye = detect.detect(image, iris=given)
                assumed = pasted_eye.pupil_assumed
                e = errors(pasted_eye, None if assumed else tp, ti)
                ok = all(v <= 100 * TOLERANCE for v in e if v == v)
                print(f"    the refusal's --iris {','.join(pasted.groups())}: iris c% {e[0]:.1f} r% {e[1]:.1f}; pupil "
                      + ("assumed" if assumed else f"found, c% {e[2]:.1f} r% {e[3]:.1f}")
                      + f" ({'within' if ok else 'not within'} {TOLERANCE:.0%})")
                hints.append((ok, assumed))
            rows.append((kind, verdict, seen))
            if args.fit and kind not in ("no_eye", None) and (found is not None or args.given):
                with tempfile.TemporaryDirectory() as folder:
                    start = time.monotonic()
                    status, des, fibre = fit_case(path, tp, ti, args, folder)
                    if des is None:
                        print(f"    fit: {status}")
                    else:
                        print(f"    fit: thirds dE00 {des[0]:.1f} {des[1]:.1f} {des[2]:.1f} (within 3: "
                              f"{'yes' if max(des) <= 3 else 'no'}); fibre ratio photo {fibre[0]:.2f} "
                              f"render {fibre[1]:.2f}; radial energy share photo {fibre[2]:.2f} render "
                              f"{fibre[3]:.2f}; frequency photo {fibre[4]:.1f} render {fibre[5]:.1f} /R; "
                              f"aligned photo {fibre[7]:.2f} render {fibre[8]:.2f}; sclera dE00 {fibre[6]:.1f}; "
                              f"{time.monotonic() - start:.0f} s", flush=True)
                        fits.append((max(des) <= 3, fibre))
    eyes = [v for k, v, _ in rows if k not in ("no_eye", None)]
    none = [v for k, v, _ in rows if k == "no_eye"]
    print(f"\neyes: {eyes.count('OK')} found within {TOLERANCE:.0%} of the iris radius, {eyes.count('MISSED')} refused, "
          f"{eyes.count('WRONG')} wrong, of {len(eyes)}; photos without an eye: {none.count('OK')} refused, "
          f"{none.count('WRONG')} not, of {len(none)}")
    seen = sorted(round(100 * sh) for k, v, sh in rows if k not in ("no_eye", None) and v == "MISSED" and sh == sh)
    print(f"refused eyes whose truth has a mask, the share of the iris disc seen (%): {seen or 'none'}; "
          f"{sum(s >= 100 * SEEN_WHOLE for s in seen)} of {len(seen)} show at least {SEEN_WHOLE:.0%}")
    print(f"refused eyes whose message gives an --iris to paste: {len(hints)}; pasted, within {TOLERANCE:.0%}: "
          f"{sum(ok for ok, _ in hints)} (the pupil then found in {sum(ok and not a for ok, a in hints)}, "
          f"assumed in {sum(ok and a for ok, a in hints)})")
    if fits:
        distances = [measure.pattern_distance(measure.Pattern(f[3], f[5], f[8]), measure.Pattern(f[2], f[4], f[7]))
                     for _, f in fits]
        shares = [abs(f[3] - f[2]) for _, f in fits]
        octaves = [abs(math.log2(f[5] / f[4])) for _, f in fits if f[4] > 0 and f[5] > 0]
        aligned = [abs(f[8] - f[7]) for _, f in fits]
        print(f"fits: {sum(ok for ok, _ in fits)} of {len(fits)} within dE00 3 in every third; pattern, render "
              f"against photo: distance median {statistics.median(distances):.2f} (measure.pattern_distance), "
              f"radial share |difference| median {statistics.median(shares):.2f}, frequency |octaves| median "
              f"{statistics.median(octaves):.2f}, alignment |difference| median {statistics.median(aligned):.2f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
