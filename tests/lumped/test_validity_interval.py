"""The validity's ``spread`` is an interval of stated coverage (90 %): calibrated on the atlas's
held-out quarter (split conformal, :func:`comparisons.atlas.criterion.conformal_factor`), shipped in
the checksummed criterion, and checked here on scenes the atlas never saw: the 120 seeded held-out
scenes off its grid (``comparisons.atlas.heldout``), whose FE-lumped parts are shipped as test data
(``benchmarks/data/heldout_points.csv``, made by ``benchmarks/heldout_points.py``). Reads shipped
data only: no FE run."""
import csv
import math

import numpy as np
import pytest

from comparisons.atlas.criterion import conformal_factor
from comparisons.atlas.heldout import sample
from comparisons.atlas.study import row_scene
from helpers import ROOT
from lumped.validity import CAUSES, load, validity

HELD_OUT = ROOT / "benchmarks" / "data" / "heldout_points.csv"


def test_conformal_factor_is_the_finite_sample_quantile():
    # ratios 1..19: the ceil(20 * 0.9) = 18th smallest; a new exchangeable ratio is within it with
    # probability 18/20 = 0.9
    assert conformal_factor(np.arange(1.0, 20.0), 0.9) == 18.0
    assert conformal_factor(np.arange(1.0, 20.0)[::-1], 0.9) == 18.0  # order does not matter
    assert conformal_factor(np.arange(1.0, 9.0), 0.9) == math.inf  # 8 points cannot promise 90 %


def test_the_shipped_spread_is_a_calibrated_90_percent_interval():
    at = load()
    interval = at.criterion["interpolation"]["interval"]
    assert at.spread_level == interval["level"] == 0.9
    assert at.spread_factor == interval["factor"] > 0
    assert interval["calibration_points"] >= 0.9 * at.criterion["interpolation"]["held_out"]


@pytest.fixture(scope="module")
def off_grid():
    """``[(validity, measured parts)]`` of the shipped held-out scenes off the grid (status ok)."""
    with open(HELD_OUT, newline="") as f:
        rows = [r for r in csv.DictReader(f) if r["status"] == "ok"]
    drawn = sample(len(rows))
    assert len(rows) >= 100
    out = []
    for r, h in zip(rows, drawn, strict=True):
        # the shipped data are the seeded sample's scenes (the sampler is frozen against the atlas)
        assert r["powder"] == h.powder and float(r["T"]) == pytest.approx(h.T, rel=1e-12)
        out.append((validity(row_scene(r)), {c: float(r[f"rel_diff_{c}"]) for c in CAUSES}))
    return out


def test_the_spread_covers_90_percent_of_the_held_out_scenes_off_the_grid(off_grid):
    covered, n_in, resolved = 0, 0, []
    for v, parts in off_grid:
        if not v.in_domain:
            continue
        n_in += 1
        measured = sum(parts.values())
        covered += abs(measured - v.expected_rel_error) <= v.spread
        if v.resolved:
            resolved.append(abs(measured - v.expected_rel_error))
    assert n_in >= 0.95 * len(off_grid)
    assert covered / n_in >= 0.9, f"the spread covers {covered} of {n_in}"
    # where the atlas says it resolves itself (lumped.validity.RESOLVED), the estimate meets the issue's
    # marks: 90th percentile within 0.7 %, none off by 1 % (docs/results.md)
    assert len(resolved) >= 20
    assert np.percentile(resolved, 90) <= 0.007 and max(resolved) < 0.01


def test_the_estimate_off_the_grid_meets_the_issue_marks(off_grid):
    """Issue 28's marks on every scene off the grid in the domain: the 90th percentile of
    ``|expected_rel_error - measured|`` (the total) at most 0.7 %, at most 5 % of the scenes on the
    wrong side of 1 % (the largest part against the largest measured part, as the criterion
    classifies). Measured on the shipped atlas: 0.60 % and 4.2 % (docs/results.md)."""
    inside = [(v, p) for v, p in off_grid if v.in_domain]
    miss = np.array([abs(v.expected_rel_error - sum(p.values())) for v, p in inside])
    wrong = [(max(map(abs, v.by_cause.values())) > 0.01) != (max(map(abs, p.values())) > 0.01)
             for v, p in inside]
    assert np.percentile(miss, 90) <= 0.007, f"p90 {100 * np.percentile(miss, 90):.2f} %"
    assert np.mean(wrong) <= 0.05
