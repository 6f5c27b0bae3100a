"""bench/realism.py's impostor figures per band of the bits each pair compared (by_bits): the table
that shows how much of a set's degrees of freedom is its lids rather than its patterns."""
from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "bench"))

import realism  # noqa: E402


def test_impostors_fall_in_the_band_of_their_bits_and_each_band_has_its_own_spread():
    rng = np.random.default_rng(3)
    few = 0.47 + 0.03 * rng.standard_normal(400)      # pairs of few bits spread wider
    many = 0.47 + 0.01 * rng.standard_normal(400)
    rows = realism.by_bits(np.r_[few, many], np.r_[np.full(400, 4000), np.full(400, 14000)])
    assert [r[:3] for r in rows] == [(0, 6000, 400), (6000, 9000, 0), (9000, 12000, 0), (12000, 16385, 400)]
    # mu (1 - mu) / sigma^2: about 277 for a spread of 0.03, 2,491 for 0.01
    assert 220 < rows[0][4] < 340 and 2000 < rows[3][4] < 3000, rows
    assert rows[0][5] == few.min() and rows[3][5] == many.min()
    assert rows[1][3:] == (None, None, None)
    # a band's edge belongs to the band above it; a lone pair has no spread to give a figure
    lone = realism.by_bits([0.45, 0.5], [6000, 12000])
    assert [r[2] for r in lone] == [0, 1, 0, 1] and lone[1][4] is None and lone[1][3] == 0.45
