"""How a built catalog's NIR items compare with real NIR iris images: the ISO/IEC 29794-6 quality
measures (iriscompile/catalog/quality.py, one implementation for both), the iris's grey-level
histogram, the power spectrum of the unwrapped iris, and the test-side recogniser's genuine and
impostor Hamming distances (tests/recogniser.py, with the rubber sheet RADIAL_SAMPLING samples
radially: elastic unless --radial says linear), raw and with Daugman's score normalisation (the
distance's departure from 0.5 scaled by the square root of the bits compared over
recogniser.REFERENCE_BITS, so that pairs that compare few bits are not taken for close ones),
over a rotation search of +-ROTATION_SEARCH samples, printed side by side; then the comparison's
levers (fragile bits masked, the rotation search) on both sides, the rotations genuine pairs take,
and the normalisation's levers (the rubber sheet's radial sampling, linear or elastic, and a minimum
of bits compared), raw and normalised.

    python bench/realism.py CATALOG_DIR [--real DIR ...] [--reference-bits N] [--max-shift N] [--radial SAMPLING]
                                [--reference-ratio R]

CATALOG_DIR is a folder `catalog build` made with `nir: true` (recipes/catalogs/realism.yaml is a
small one with four images of each eye). The real images are read from the --real folders (default
/work/shared/realeyes and /work/realphotos): every NIR image there (names starting casia-, warsaw-,
openiris-, openeds-, mmu-) with pupil and iris circles in a NAME.json beside it, with the corrected
circles of bench/truth-fixes.json. Their licences are research-only: they are read, never copied.

Like with like: both sides are scored from circles (not the synthetic ellipses), as 8-bit grey. The
usable iris is the annulus less specular pixels, and less what the image's own masks exclude where it
has them (OpenEDS: lids; a catalog item: its mask's iris class less its highlight mask). A real image
without a mask keeps its lids and lashes in the "usable" iris, so its usable area is an upper bound.
"""
from __future__ import annotations

import argparse
import itertools
import json
import os
import re
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "tests"))

from iriscompile.catalog import quality  # noqa: E402
from iriscompile.files.images import read_image  # noqa: E402

REAL_DIRS = ("/work/shared/realeyes", "/work/realphotos")
NIR_PREFIXES = ("casia-", "warsaw-", "openiris-", "openeds-", "mmu-")
# Frames of one eye share an identity: warsaw-44_L_1_001/_002, the three openeds-val frames, mmu-aevalN.
SAME_EYE = re.compile(r"^(warsaw-\d+_[LR])_|^(openeds-val)-\d+$|^(mmu-[a-z]+)\d+$")
MEASURES = ("usable_iris_area", "iris_sclera_contrast", "iris_pupil_contrast", "pupil_boundary_circularity",
            "pupil_boundary_circularity_seen", "grey_level_spread", "sharpness", "margin_adequacy",
            "iris_pupil_concentricity", "iris_pupil_ratio", "iris_diameter_px")
# The circularity twice: as each side's truth gives the pupil (a catalog item's mask, a real image's
# pupil mask where it has one, else its dark pixels), and from the picture alone on both sides
# (quality.pupil_region: the dark pixels, as most real images are measured), like with like.
LABELS = {"pupil_boundary_circularity": "pupil boundary circularity (truth's pupil where there is one)",
          "pupil_boundary_circularity_seen": "pupil boundary circularity (the picture's dark pupil, both)"}


def identity_of(name: str) -> str:
    m = SAME_EYE.match(name)
    return next(g for g in m.groups() if g) if m else name


def lateral(shape, iris) -> np.ndarray:
    """Within 45 degrees of the horizontal through the iris centre: where sclera shows beside the
    iris in a real image without a sclera mask (above and below are lids)."""
    h, w = shape
    yy, xx = np.mgrid[0:h, 0:w] + 0.5
    cx, cy = iris["center"]
    return np.abs(yy - cy) <= np.abs(xx - cx)


def _circle(c):
    return {"center": [float(v) for v in c["center"]], "radius": float(c["radius"])}


def real_images(dirs):
    """(entries, skipped): one entry per real NIR image with circles."""
    fixes = json.loads((ROOT / "bench" / "truth-fixes.json").read_text(encoding="utf-8"))
    entries, skipped = [], []
    for d in dirs:
        if not os.path.isdir(d):
            skipped.append(f"{d} (no such folder)")
            continue
        for f in sorted(os.listdir(d)):
            name, ext = os.path.splitext(f)
            if not name.startswith(NIR_PREFIXES) or ext.lower() not in (".png", ".jpg", ".bmp") or name.endswith("mask"):
                continue
            js = os.path.join(d, name + ".json")
            truth = json.loads(Path(js).read_text(encoding="utf-8")) if os.path.isfile(js) else {}
            truth.update({k: v for k, v in fixes.get(name, {}).items() if k in ("pupil", "iris")})
            if "pupil" not in truth or "iris" not in truth:
                skipped.append(f"{name} (no pupil and iris circles)")
                continue
            grey = quality.to_grey8(read_image(os.path.join(d, f))[0])
            pupil, iris = _circle(truth["pupil"]), _circle(truth["iris"])
            masks = {k: read_image(os.path.join(d, v))[0][..., 0] > 0.5 for k, v in truth.get("masks", {}).items()}
            ring = quality.annulus(grey.shape, pupil, iris)
            usable = ring & ~quality.specular(grey)
            if "iris" in masks:
                usable &= masks["iris"]
            entries.append({"name": name, "identity": identity_of(name), "grey": grey, "pupil": pupil, "iris": iris,
                            "usable": usable, "sclera": masks.get("sclera", lateral(grey.shape, iris)),
                            "pupil_mask": None if "pupil" not in masks else masks["pupil"] | quality.specular(grey)})
    return entries, skipped


def catalog_images(folder):
    from iriscompile.catalog.gallery import load_catalog_json

    entries = []
    for it in load_catalog_json(folder)["items"]:
        sc_path = os.path.join(folder, it["sidecar"])
        if not it.get("nir"):
            raise SystemExit(f"{folder}: item {it['name']} has no NIR render (build the catalog with nir: true)")
        if not os.path.isfile(sc_path):
            continue
        sc = json.loads(Path(sc_path).read_text(encoding="utf-8"))
        grey = quality.to_grey8(read_image(os.path.join(folder, it["nir"]))[0])
        base = os.path.dirname(sc_path)
        classes = np.round(read_image(os.path.join(base, sc["mask"]["file"]))[0][..., 0] * 255)
        values = sc["mask"]["values"]
        usable = classes == values["iris"]
        if "highlight" in sc:
            usable &= ~(read_image(os.path.join(base, sc["highlight"]["file"]))[0][..., 0] > 0.5)
        pupil, iris = _circle(sc["pupil"]), _circle(sc["iris"])
        entries.append({"name": it["name"], "identity": f"{os.path.basename(it['base'])}#{sc['seed']}", "grey": grey,
                        "pupil": pupil, "iris": iris, "usable": usable & quality.annulus(grey.shape, pupil, iris),
                        "sclera": classes == values["sclera"], "pupil_mask": classes == values["pupil"]})
    return entries


def describe(entries):
    for e in entries:
        e["measures"] = quality.measures(e["grey"], e["pupil"], e["iris"], e["usable"], sclera=e["sclera"],
                                         pupil_mask=e["pupil_mask"])
        dark = quality.pupil_region(e["grey"], e["pupil"], e["iris"])
        seen = quality.circularity(quality.boundary_radii(dark, e["pupil"]))
        e["measures"]["pupil_boundary_circularity_seen"] = None if seen is None else round(seen, 3)
        e["histogram"] = quality.iris_histogram(e["grey"], e["usable"])
        e["spectrum"] = quality.angular_spectrum(e["grey"], e["pupil"], e["iris"], e["usable"])
        e["iris_grey"] = (float(e["grey"][e["usable"]].mean()), float(e["grey"][e["usable"]].std()))


# The rotation search of this comparison, in the recogniser's angular samples (1.41 degrees each),
# the same for both sides: +-6, +-8.4 degrees, where the recogniser's own default (MAX_SHIFT) is +-17.
# Why, from a measurement this script prints ("best rotation"): at the widest search the genuine
# pairs of the real images take 0-2 samples and those of an iris-camera catalog -1..1 (the catalog
# has no head roll or cyclotorsion; its gaze turns the eye by yaw and pitch only, whose false
# torsion is under 1 degree at 15 x 8 degrees). Every shift searched beyond what genuine pairs need
# is one more chance for two different eyes to agree; +-6 covers three times the largest rotation
# measured on either side. The levers table prints the other searches beside it.
ROTATION_SEARCH = 6
# The rubber sheet's radial sampling of this comparison, the same for both sides: the elastic one
# (recogniser.elastic_shares: Lame's linear-elastic annulus, the model of Tomeo-Reyes, Ross, Clark and
# Chandran 2015), where the recogniser's own default is Daugman's linear sheet. Why, from the
# normalisation table this script prints: on two draws of the iris-camera catalog the genuine pairs
# across pupil sizes are closer with it, and the real images' figures are no worse (README "Data sets
# like an iris camera's", "The elastic rubber sheet"). --radial linear prints the linear sheet's.
RADIAL_SAMPLING = "elastic"
# The levers table: shares of fragile bits masked (recogniser.fragile_bits; Hollingsworth et al.
# 2009) and rotation searches (samples), each pair scored once per share at the widest search.
FRAGILE_SHARES = (0.0, 0.1, 0.25)
SEARCHES = (12, 8, 6, 4, 2)
# The normalisation table: each radial sampling of the rubber sheet (recogniser.RADIAL_SAMPLINGS),
# raw and score-normalised, without and with a minimum of bits compared (a rotation comparing fewer
# is not a comparison; pairs with none are left out). MIN_BITS is a lever measured, not a rule this
# bench applies to its main table: 6,000 of 16,384 is where the impostors' spread was seen to widen
# (README "Data sets like an iris camera's", "A minimum of bits compared").
MIN_BITS = 6000
# A finer phase code, measured beside the rest: one more log-Gabor scale, at half the finest
# wavelength (8 angular samples; recogniser.WAVELENGTHS is 16 and 32), so 6 planes of bits where the
# recogniser has 4. More scales read more independent detail of each iris, so its impostors should
# spread less (more degrees of freedom). Its normalised distances are normalised to the reference
# count scaled with the code (6/4 of it): the same share of the code's bits.
FINER_WAVELENGTHS = (8.0, 16.0, 32.0)


def _codes(entries, fragile=None, radial=None, ratio=None, wavelengths=None):
    import recogniser

    codes = []
    for e in entries:
        rgb = np.repeat((e["grey"] / 255.0)[..., None], 3, axis=2)
        try:
            codes.append(recogniser.template(rgb, e["pupil"], e["iris"], ~e["usable"], fragile=fragile, radial=radial,
                                             reference_ratio=ratio, wavelengths=wavelengths))
        except ValueError as err:      # a pupil the elastic sampling cannot follow
            raise SystemExit(f"{e['name']}: {err}")
    return codes


def distances(entries, reference=None, max_shift=ROTATION_SEARCH, radial=None, min_bits=0, ratio=None,
              wavelengths=None):
    """Every pair of images scored by the recogniser: for genuine ("g") and impostor ("i") pairs the
    raw and normalised fractional Hamming distances (recogniser.compare: Daugman's score
    normalisation to recogniser.REFERENCE_BITS, the same for both sides), the bits each compared,
    and for each pair the smaller usable iris area of its two images (29794-6's measure, describe()). `reference`: normalise to this many bits instead of recogniser.REFERENCE_BITS;
    `max_shift`: the rotation search (ROTATION_SEARCH); `radial`: the rubber sheet's radial sampling
    (recogniser.RADIAL unless given) and `ratio` the elastic one's reference (recogniser.REFERENCE_RATIO
    unless given); `wavelengths`: the phase code's (recogniser.WAVELENGTHS unless given); `min_bits`: rotations that compare fewer bits are not
    comparisons (recogniser.compare), and a pair with none is left out ("left", the count per side)."""
    import recogniser

    codes = _codes(entries, radial=radial, ratio=ratio, wavelengths=wavelengths)
    out = {k: [] for k in ("g_raw", "g_norm", "g_bits", "g_usable", "i_raw", "i_norm", "i_bits", "i_usable")}
    out.update(g_left=0, i_left=0)
    for (a, ca), (b, cb) in itertools.combinations(zip(entries, codes), 2):
        raw, bits, norm, _ = recogniser.compare(ca, cb, reference, max_shift, min_bits)
        side = "g" if a["identity"] == b["identity"] else "i"
        if not bits:
            out[side + "_left"] += 1
            continue
        out[side + "_raw"].append(raw)
        out[side + "_norm"].append(norm)
        out[side + "_bits"].append(bits)
        out[side + "_usable"].append(min(a["measures"]["usable_iris_area"], b["measures"]["usable_iris_area"]))
    return {k: np.array(v) if isinstance(v, list) else v for k, v in out.items()}


# The impostors' degrees of freedom per band of the bits each pair compared (of the code's 16,384): a
# pair that compares few bits (a lid over much of one iris) agrees by chance over a wider spread, so a
# set's single figure depends on how much of its irises lids hide as well as on the patterns (README
# "Data sets like an iris camera's", "What limits the impostor minimum").
BIT_BANDS = ((0, 6000), (6000, 9000), (9000, 12000), (12000, 16385))


def by_bits(i, bits) -> list:
    """[(low, high, pairs, mean, dof, min)] of the impostor distances i in each band of BIT_BANDS of
    the bits their pairs compared (mean, dof and min None where the band has too few pairs)."""
    i, bits = np.asarray(i, dtype=np.float64), np.asarray(bits)
    out = []
    for low, high in BIT_BANDS:
        v = i[(bits >= low) & (bits < high)]
        dof = v.mean() * (1 - v.mean()) / v.var() if len(v) > 1 and v.var() > 0 else None
        out.append((low, high, len(v), v.mean() if len(v) else None, dof, v.min() if len(v) else None))
    return out


# Issue 27's identity targets: genuine pairs whose two images have at least GENUINE_USABLE % usable
# iris within GENUINE_HD for at least 95% of them; impostors no closer than IMPOSTOR_MIN.
GENUINE_USABLE, GENUINE_HD, IMPOSTOR_MIN = 50.0, 0.32, 0.40


def targets(g, i, usable, i_usable) -> str:
    """One line: how a set's distances stand against issue 27's identity targets, and, beside them
    (not a target), the impostor minimum over the pairs that pass the genuine target's gate of
    usable iris in both images."""
    kept = g[usable >= GENUINE_USABLE]
    within = int((kept <= GENUINE_HD).sum())
    share = f"{within} of {len(kept)} ({within / len(kept):.1%})" if len(kept) else "none"
    low = f"{i.min():.3f}" if len(i) else "—"
    gated = i[i_usable >= GENUINE_USABLE]
    low_gated = f"{gated.min():.3f} over {len(gated)} of {len(i)} pairs" if len(gated) else "—"
    return (f"genuine pairs with at least {GENUINE_USABLE:g}% usable iris in both images within {GENUINE_HD:g}: "
            f"{share} (issue 27: at least 95%); impostor minimum {low} (issue 27: at least {IMPOSTOR_MIN:g}); "
            f"the impostor pairs with at least {GENUINE_USABLE:g}% usable iris in both images (the same gate; "
            f"not the issue's target): minimum {low_gated}")


def levers(entries, radial=RADIAL_SAMPLING, ratio=None) -> dict:
    """The comparison's levers on one side: for each share of fragile bits masked and each rotation
    search, the raw distances of the genuine and impostor pairs (the smallest over the search, as
    recogniser.compare takes it) and the genuine pairs' smaller usable areas; and at the widest
    search without fragile masking, each genuine pair's best rotation (recogniser.best_shift)."""
    import recogniser

    genuine = [a["identity"] == b["identity"] for a, b in itertools.combinations(entries, 2)]
    usable = np.array([min(a["measures"]["usable_iris_area"], b["measures"]["usable_iris_area"])
                       for (a, b), g in zip(itertools.combinations(entries, 2), genuine) if g])
    out = {"usable": usable, "shifts": []}
    for share in FRAGILE_SHARES:
        found = {n: [] for n in SEARCHES}
        for (ca, cb), g in zip(itertools.combinations(_codes(entries, share, radial, ratio), 2), genuine):
            rots = list(recogniser.rotations(ca, cb, max(SEARCHES)))
            for n in SEARCHES:
                found[n].append(min(((hd, k) for shift, hd, k in rots if abs(shift) <= n), default=(1.0, 0))[0])
            if share == 0 and g:
                out["shifts"].append(recogniser.best_shift(ca, cb, max(SEARCHES)))
        g = np.array(genuine, bool)
        for n in SEARCHES:
            d = np.array(found[n])
            out[(share, n)] = (d[g], d[~g])
    return out


def _lever_cells(g, i, usable) -> str:
    kept = g[usable >= GENUINE_USABLE]
    within = f"{int((kept <= GENUINE_HD).sum())}/{len(kept)}" if len(kept) else "—"
    mean = f"{g.mean():.3f}" if len(g) else "—"
    dof = f"{i.mean() * (1 - i.mean()) / i.var():.0f}" if len(i) > 1 and i.std() > 0 else "—"
    low = f"{i.min():.3f}" if len(i) else "—"
    return f"{within} | {mean} | {low} | {dof}"


def normalisation_rows(real, synth, max_shift=ROTATION_SEARCH, ratio=None, reference=None) -> list:
    """The normalisation table's rows: per radial sampling and minimum of bits compared, and for the
    elastic sheet with the finer code (FINER_WAVELENGTHS), raw and
    normalised, the genuine pairs within GENUINE_HD (of those with GENUINE_USABLE usable iris), the
    genuine mean, the impostor minimum and degrees of freedom, on both sides, the pairs left out, and
    the synthetic impostors' minimum over the pairs with GENUINE_USABLE usable iris in both images."""
    import recogniser

    ref = recogniser.REFERENCE_BITS if reference is None else reference
    default = recogniser.WAVELENGTHS
    configs = [(radial, min_bits, default) for radial in recogniser.RADIAL_SAMPLINGS for min_bits in (0, MIN_BITS)]
    configs.append(("elastic", 0, FINER_WAVELENGTHS))
    rows = []
    for radial, min_bits, wavelengths in configs:
        scaled = ref * len(wavelengths) / len(default)
        sides = [distances(es, scaled, max_shift, radial, min_bits, ratio, wavelengths) for es in (real, synth)]
        waves = "/".join(f"{w:g}" for w in wavelengths)
        for kind, name in (("raw", "raw"), ("norm", "normalised")):
            cells = " | ".join(_lever_cells(d["g_" + kind], d["i_" + kind], d["g_usable"]) for d in sides)
            left = " / ".join(f"{d['g_left']}, {d['i_left']}" for d in sides)
            gated = sides[1]["i_" + kind][sides[1]["i_usable"] >= GENUINE_USABLE]
            rows.append(f"| {radial} | {waves} | {min_bits or '—'} | {name} | {cells} | {left} | "
                        + (f"{gated.min():.3f}" if len(gated) else "—") + " |")
    return rows


def _bits(d) -> str:
    """The bits compared by a set's pairs (at each pair's smallest raw distance): median (min–max)."""
    b = np.concatenate([d["g_bits"], d["i_bits"]])
    return f"{np.median(b):.0f} ({b.min()}–{b.max()})" if len(b) else "—"


def _range(values, fmt="{:.1f}"):
    v = [x for x in values if x is not None]
    if not v:
        return "—"
    return f"{fmt.format(min(v))}–{fmt.format(max(v))} ({fmt.format(float(np.median(v)))})"


def _inside(real, synth):
    r = [x for x in real if x is not None]
    s = [x for x in synth if x is not None]
    if not r or not s:
        return "—"
    n = sum(min(r) <= x <= max(r) for x in s)
    return f"{n}/{len(s)}"


def _stats(g, i):
    def one(v):
        return f"{len(v)}, {v.mean():.3f} ± {v.std():.3f} ({v.min():.3f}–{v.max():.3f})" if len(v) else "none"
    dprime = dof = "—"
    if len(g) and len(i) > 1:
        dprime = f"{abs(i.mean() - g.mean()) / np.sqrt((g.var() + i.var()) / 2):.2f}"
    if len(i) > 1 and i.std() > 0:
        dof = f"{i.mean() * (1 - i.mean()) / i.var():.0f}"
    return one(g), one(i), dprime, dof


def report(real, synth, skipped, real_dirs, folder, reference=None, max_shift=ROTATION_SEARCH,
           radial=RADIAL_SAMPLING, ratio=None) -> list:
    L = [f"Real NIR: {len(real)} images from {', '.join(real_dirs)} "
         f"({', '.join(sorted({identity_of(e['name']) for e in real}))}); synthetic: {len(synth)} NIR items of {folder}."]
    if skipped:
        L.append("Left out: " + "; ".join(skipped) + ".")
    L += ["", "ISO/IEC 29794-6 measures, min–max (median); the last column counts the synthetic items "
          "inside the real images' range:", "",
          "| measure | real NIR | synthetic NIR | synthetic in real range |", "|---|---|---|---|"]
    for m in MEASURES:
        rv = [e["measures"][m] for e in real]
        sv = [e["measures"][m] for e in synth]
        L.append(f"| {LABELS.get(m, m.replace('_', ' '))} | {_range(rv)} | {_range(sv)} | {_inside(rv, sv)} |")
    L += ["", "Usable iris grey levels (8-bit): mean and spread, and the mean share of pixels per 32-level bin:", "",
          "| set | mean | std | " + " | ".join(f"{32 * k}–{32 * k + 31}" for k in range(8)) + " |",
          "|---|---|---|" + "---|" * 8]
    for label, es in (("real NIR", real), ("synthetic NIR", synth)):
        h = np.mean([e["histogram"] for e in es], axis=0)
        L.append(f"| {label} | {_range([e['iris_grey'][0] for e in es], '{:.0f}')} | "
                 f"{_range([e['iris_grey'][1] for e in es], '{:.0f}')} | " + " | ".join(f"{x:.2f}" for x in h) + " |")
    L += ["", "Power spectrum of the unwrapped iris along its angle: share of power per band (cycles per turn) "
          "and log-log slope over 2–128 cycles, min–max (median):", "",
          "| set | " + " | ".join(f"{lo}–{hi}" for lo, hi in quality.SPECTRUM_BANDS) + " | slope |",
          "|---|" + "---|" * (len(quality.SPECTRUM_BANDS) + 1)]
    for label, es in (("real NIR", real), ("synthetic NIR", synth)):
        sp = [e["spectrum"] for e in es if e["spectrum"]]
        L.append(f"| {label} | " + " | ".join(_range([s["bands"][f"{lo}-{hi}"] for s in sp], "{:.2f}")
                                             for lo, hi in quality.SPECTRUM_BANDS)
                 + f" | {_range([s['slope'] for s in sp], '{:.2f}')} |")
    import recogniser

    ref = recogniser.REFERENCE_BITS if reference is None else reference
    ratio = recogniser.REFERENCE_RATIO if ratio is None else ratio
    sheet = {"linear": "Daugman's linear rubber sheet",
             "elastic": f"the elastic rubber sheet, reference pupil/iris ratio {ratio:g}"}[radial]
    L += ["", f"Test-side recogniser (tests/recogniser.py, circles, {sheet}, unusable iris masked): Hamming distances as "
          "n, mean ± std (min–max); d′ between the two; degrees of freedom μ(1−μ)/σ² of the impostors; "
          "the bits each pair compared, median (min–max), of "
          f"{4 * recogniser.RINGS * recogniser.ANGLES}; the smallest over a rotation search of ±{max_shift} samples "
          f"(±{max_shift * 360 / recogniser.ANGLES:.1f}°). Raw, and with Daugman's score normalisation "
          f"HD_norm = 0.5 − (0.5 − HD)·√(n/{ref}) (n bits compared; the reference is "
          + ("recogniser.REFERENCE_BITS, the real pairs' median" if reference is None else "--reference-bits")
          + "):", "",
          "| set | distances | genuine | impostor | d′ | degrees of freedom | bits compared |",
          "|---|---|---|---|---|---|---|"]
    lines, bands = [], []
    for label, es in (("real NIR", real), ("synthetic NIR", synth)):
        d = distances(es, ref, max_shift, radial, 0, ratio)
        for kind in ("raw", "norm"):
            name = {"raw": "raw", "norm": "normalised"}[kind]
            L.append(f"| {label} | {name} | " + " | ".join(_stats(d["g_" + kind], d["i_" + kind])) + f" | {_bits(d)} |")
            lines.append(f"{label}, {name}: {targets(d['g_' + kind], d['i_' + kind], d['g_usable'], d['i_usable'])}.")
        for low, high, n, mean, dof, least in by_bits(d["i_raw"], d["i_bits"]):
            show = lambda v, f: "—" if v is None else f.format(v)  # noqa: E731
            bands.append(f"| {label} | {low}–{min(high, 4 * recogniser.RINGS * recogniser.ANGLES + 1) - 1} | {n} | "
                         f"{show(mean, '{:.3f}')} | {show(dof, '{:.0f}')} | {show(least, '{:.3f}')} |")
    L += [""] + lines
    L += ["", "The impostors (raw) by the bits each pair compared: pairs, mean, degrees of freedom and minimum "
          "(a pair comparing few bits, a lid over much of one iris, spreads wider):", "",
          "| set | bits compared | impostor pairs | mean | degrees of freedom | minimum |", "|---|---|---|---|---|---|"] + bands
    sides = (("real NIR", levers(real, radial, ratio)), ("synthetic NIR", levers(synth, radial, ratio)))
    L += ["", f"The comparison's levers, the same on both sides (raw distances, the {radial} rubber sheet): the share of each code's bits "
          f"masked as fragile (the smallest |response| in each plane, Hollingsworth, Bowyer and Flynn 2009) and the "
          f"rotation search (samples of {360 / recogniser.ANGLES:.2f}°); per side the genuine pairs with at least "
          f"{GENUINE_USABLE:g}% usable iris within {GENUINE_HD:g}, the genuine mean, the impostor minimum and the "
          f"impostors' degrees of freedom:", "",
          "| fragile bits | rotation search | " + " | ".join(f"{label}: {c}" for label, _ in sides
                                                       for c in ("genuine within", "genuine mean", "impostor min", "dof"))
          + " |", "|---|---|" + "---|" * 8]
    for share in FRAGILE_SHARES:
        for n in SEARCHES:
            L.append(f"| {share:.0%} | ±{n} | " + " | ".join(_lever_cells(*lv[(share, n)], lv["usable"]) for _, lv in sides) + " |")
    L += [""] + [f"{label}: the genuine pairs' best rotation at ±{max(SEARCHES)} (no fragile masking): "
                 + (f"{min(lv['shifts'])} to {max(lv['shifts'])} samples, {sum(s == 0 for s in lv['shifts'])} of "
                    f"{len(lv['shifts'])} at 0." if lv["shifts"] else "no genuine pairs.") for label, lv in sides]
    L += ["", f"The normalisation's levers, the same on both sides (rotation search ±{max_shift}): the rubber sheet's "
          f"radial sampling (linear: Daugman's; elastic: a linear-elastic iris's, Tomeo-Reyes et al. 2015, reference "
          f"pupil/iris ratio {ratio:g}), the phase code's log-Gabor wavelengths (angular samples; "
          f"{'/'.join(f'{w:g}' for w in FINER_WAVELENGTHS)} adds a finer scale, measured, not applied above), a "
          f"minimum of bits compared (rotations comparing fewer are not comparisons; measured, not applied above) and "
          f"the score (raw, or normalised to {ref} bits, to {ref} × planes / 4 for a code of other planes); per "
          f"side the genuine pairs with at least {GENUINE_USABLE:g}% usable iris within {GENUINE_HD:g}, the genuine "
          f"mean, the impostor minimum and the impostors' degrees of freedom, and the genuine and impostor pairs "
          f"left out (real / synthetic); last, the synthetic impostor minimum over the pairs with at least "
          f"{GENUINE_USABLE:g}% usable iris in both images (the genuine target's gate; not the issue's target):", "",
          "| radial sampling | wavelengths | bits compared at least | distances | "
          + " | ".join(f"{label}: {c}" for label, _ in sides for c in ("genuine within", "genuine mean", "impostor min", "dof"))
          + " | pairs left out | synthetic NIR: impostor min, gated |", "|---|---|---|---|" + "---|" * 10]
    L += normalisation_rows(real, synth, max_shift, ratio, reference)
    return L


def main(argv=None) -> int:
    import recogniser

    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("folder", metavar="CATALOG_DIR")
    ap.add_argument("--real", action="append", metavar="DIR", help=f"a folder of real NIR images (default {', '.join(REAL_DIRS)})")
    ap.add_argument("--reference-bits", type=int, metavar="N",
                    help="normalise the distances to N bits compared instead of the recogniser's reference "
                         "(to see how the normalised figures depend on it)")
    ap.add_argument("--max-shift", type=int, metavar="N", default=ROTATION_SEARCH,
                    help=f"the rotation search of the recogniser's table, in angular samples (default {ROTATION_SEARCH})")
    ap.add_argument("--radial", choices=recogniser.RADIAL_SAMPLINGS, default=RADIAL_SAMPLING,
                    help="the rubber sheet's radial sampling of the recogniser's and the levers' tables: linear "
                         f"(Daugman's) or elastic (Tomeo-Reyes et al. 2015); default {RADIAL_SAMPLING}")
    ap.add_argument("--reference-ratio", type=float, metavar="R",
                    help="the elastic sampling's reference pupil/iris radius ratio instead of the recogniser's "
                         f"({recogniser.REFERENCE_RATIO:g}; to see how the elastic figures depend on it)")
    a = ap.parse_args(argv)
    if a.reference_bits is not None and a.reference_bits < 1:
        ap.error("--reference-bits: must be at least 1")
    if a.max_shift < 0:
        ap.error("--max-shift: must be at least 0")
    if a.reference_ratio is not None and not 0 < a.reference_ratio < 1:
        ap.error("--reference-ratio: must be between 0 and 1")
    if not os.path.isfile(os.path.join(a.folder, "catalog.json")):
        ap.error(f"{a.folder}: not a built catalog folder (no catalog.json)")
    dirs = a.real or list(REAL_DIRS)
    real, skipped = real_images(dirs)
    if not real:
        ap.error("no real NIR image with circles in " + ", ".join(dirs))
    synth = catalog_images(a.folder)
    describe(real)
    describe(synth)
    print("\n".join(report(real, synth, skipped, dirs, a.folder, a.reference_bits, a.max_shift, a.radial,
                                 a.reference_ratio)))
    return 0


if __name__ == "__main__":
    sys.exit(main())
