"""How low a built catalog's closest impostor pair is against what chance gives with the same pictures:
the impostor distances of bench/realism.py's comparison as built, beside two nulls that keep every
picture's lids, lashes, highlights, pupil, gaze and faults but pair each with another piece of iris.

    python bench/impostor_chance.py CATALOG_DIR [--draws N]

1. *Mirrored*: every impostor pair scored again with one of its two pictures flipped left-right (its
   usable mask and circles with it). The lids, the two LEDs' highlights, the pupil's horizontal
   ellipse and a turned eye's foreshortening are all close to mirror-symmetric, so the bits two
   pictures have in common are about as many as before, where any pattern the two eyes share at the
   same place in the picture (a map, a lid edge, shading) no longer lines up. Twice: the later
   picture of each pair mirrored, then the earlier. A synthetic cause of close impostors shows as
   the pairs as built being closer than the mirrored ones; chance as the two being alike.
2. *By the bits compared*: the impostors in bench/realism.py's bands of bits (BIT_BANDS), each band
   drawn again N times (--draws, default 2000) as that many independent normal distances with the
   band's mean and spread; the smallest over all bands, its median and 5-95% range, and the share of
   draws at or above issue 27's 0.40 (realism.IMPOSTOR_MIN). Pairs that share a picture are not
   independent, so this is an estimate of the minimum chance gives to these pictures, not a bound.

Both use realism.py's recogniser settings (tests/recogniser.py, the elastic rubber sheet, raw
distances over +-ROTATION_SEARCH samples); nothing here changes what realism.py prints.
"""
from __future__ import annotations

import argparse
import itertools
import os
import sys
from math import erf, sqrt
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "bench"))
sys.path.insert(0, str(ROOT / "tests"))
sys.path.insert(0, str(ROOT))

import realism  # noqa: E402


def mirrored(entry: dict) -> dict:
    """The picture flipped left-right, with its usable mask and its circles (x measured from the
    image's left edge, pixel i spanning [i, i + 1): x becomes width - x)."""
    width = entry["grey"].shape[1]

    def flip(c):
        return {"center": [width - c["center"][0], c["center"][1]], "radius": c["radius"]}

    return dict(entry, grey=entry["grey"][:, ::-1].copy(), usable=entry["usable"][:, ::-1].copy(),
                pupil=flip(entry["pupil"]), iris=flip(entry["iris"]))


def impostors(entries, codes_a, codes_b, max_shift=realism.ROTATION_SEARCH):
    """(distances, bits) of every impostor pair (i < j): code i of codes_a against code j of codes_b."""
    import recogniser

    hd, bits = [], []
    for i, j in itertools.combinations(range(len(entries)), 2):
        if entries[i]["identity"] == entries[j]["identity"]:
            continue
        raw, n, _, _ = recogniser.compare(codes_a[i], codes_b[j], max_shift=max_shift)
        if n:
            hd.append(raw)
            bits.append(n)
    return np.array(hd), np.array(bits)


def summary(label, hd, bits) -> str:
    dof = hd.mean() * (1 - hd.mean()) / hd.var()
    bands = []
    for low, high, n, mean, band_dof, least in realism.by_bits(hd, bits):
        if n > 1:
            bands.append(f"{low}–{high - 1}: {n}, {mean:.4f} ± {hd[(bits >= low) & (bits < high)].std():.4f}, "
                         f"min {least:.4f}")
    return (f"| {label} | {len(hd)} | {hd.mean():.4f} ± {hd.std():.4f} | {dof:.0f} | {hd.min():.4f} | "
            + "; ".join(bands) + " |")


def chance_minimum(hd, bits, draws: int, seed: int = 0):
    """(median, 5th, 95th percentile of the simulated minimum, share of draws >= IMPOSTOR_MIN, the
    same share computed from the normal distribution)."""
    rng = np.random.default_rng(seed)
    least = np.full(draws, np.inf)
    p = 1.0
    for low, high, n, mean, _, _ in realism.by_bits(hd, bits):
        if n < 2:
            continue
        v = hd[(bits >= low) & (bits < high)]
        least = np.minimum(least, rng.normal(v.mean(), v.std(), (draws, n)).min(axis=1))
        p *= (0.5 * (1 + erf((v.mean() - realism.IMPOSTOR_MIN) / (v.std() * sqrt(2))))) ** n
    return (float(np.median(least)), float(np.percentile(least, 5)), float(np.percentile(least, 95)),
            float(np.mean(least >= realism.IMPOSTOR_MIN)), p)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("folder", metavar="CATALOG_DIR")
    ap.add_argument("--draws", type=int, default=2000, help="simulated draws of the bands (default 2000)")
    a = ap.parse_args(argv)
    if not os.path.isfile(os.path.join(a.folder, "catalog.json")):
        ap.error(f"{a.folder}: not a built catalog folder (no catalog.json)")
    if a.draws < 1:
        ap.error("--draws: must be at least 1")
    entries = realism.catalog_images(a.folder)
    codes = realism._codes(entries, radial=realism.RADIAL_SAMPLING)
    flipped = realism._codes([mirrored(e) for e in entries], radial=realism.RADIAL_SAMPLING)
    built = impostors(entries, codes, codes)
    later = impostors(entries, codes, flipped)
    earlier = impostors(entries, flipped, codes)
    print(f"{a.folder}: {len(entries)} NIR items; impostor pairs (raw, the {realism.RADIAL_SAMPLING} rubber sheet, "
          f"±{realism.ROTATION_SEARCH} samples): n, mean ± sd, degrees of freedom, minimum, and by the bits compared "
          f"(pairs, mean ± sd, minimum):")
    print()
    print("| pairs | n | mean ± sd | dof | minimum | by bits compared |")
    print("|---|---|---|---|---|---|")
    print(summary("as built", *built))
    print(summary("later picture mirrored", *later))
    print(summary("earlier picture mirrored", *earlier))
    print()
    median, lo, hi, share, p = chance_minimum(*built, a.draws)
    print(f"Chance minimum from the bands as built ({a.draws} draws of independent normal distances per band): "
          f"median {median:.4f}, 5–95% {lo:.4f}–{hi:.4f}; draws at or above {realism.IMPOSTOR_MIN:g}: {share:.1%} "
          f"(normal distribution: {p:.1%}). As built: {built[0].min():.4f}.")
    return 0


if __name__ == "__main__":
    sys.exit(main())
