"""bench/impostor_chance.py: the mirrored null pairs a picture with the same picture seen in a mirror
(its rubber sheet the original's read at pi - theta), and the chance minimum from the bands of bits."""
from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "bench"))
sys.path.insert(0, str(ROOT / "tests"))

import impostor_chance  # noqa: E402
import recogniser  # noqa: E402


def _entry():
    rng = np.random.default_rng(5)
    grey = rng.uniform(40, 200, (120, 160))
    usable = rng.uniform(size=grey.shape) > 0.2
    return {"name": "x", "identity": "x#1", "grey": grey, "usable": usable,
            "pupil": {"center": [70.3, 58.6], "radius": 14.0}, "iris": {"center": [71.1, 60.2], "radius": 40.0}}


def test_a_mirrored_picture_is_the_same_iris_read_at_pi_minus_theta():
    e = _entry()
    m = impostor_chance.mirrored(e)
    assert np.array_equal(impostor_chance.mirrored(m)["grey"], e["grey"])
    assert impostor_chance.mirrored(m)["pupil"] == e["pupil"] and impostor_chance.mirrored(m)["iris"] == e["iris"]
    rgb = lambda g: np.repeat(g[..., None], 3, axis=2)  # noqa: E731
    sheet, _ = recogniser.normalise(rgb(e["grey"]), e["pupil"], e["iris"])
    flipped, _ = recogniser.normalise(rgb(m["grey"]), m["pupil"], m["iris"])
    k = np.arange(recogniser.ANGLES)
    assert np.allclose(flipped, sheet[:, (recogniser.ANGLES // 2 - k) % recogniser.ANGLES], atol=1e-9)


def test_the_chance_minimum_follows_each_band_of_bits():
    rng = np.random.default_rng(2)
    # 400 pairs of few bits at 0.47 +- 0.03 and 400 of many at 0.47 +- 0.01: the few-bit band sets the minimum
    hd = np.r_[0.47 + 0.03 * rng.standard_normal(400), 0.47 + 0.01 * rng.standard_normal(400)]
    bits = np.r_[np.full(400, 4000), np.full(400, 14000)]
    median, lo, hi, share, p = impostor_chance.chance_minimum(hd, bits, 4000)
    assert lo < median < hi
    # P(400 normal draws all >= 0.40) = Phi((0.47 - 0.40) / 0.03) ** 400, about 2% (the sample's own mean and sd)
    v = hd[:400]
    from math import erf, sqrt
    expected = (0.5 * (1 + erf((v.mean() - 0.40) / (v.std() * sqrt(2))))) ** 400
    assert abs(p - expected) < 1e-3 and abs(share - p) < 0.02, (share, p)
    # the same pairs all comparing many bits: the minimum well above 0.40
    assert impostor_chance.chance_minimum(hd[400:], bits[400:], 2000)[3] == 1.0
