"""The validity's bound per cause (``bound_by_cause``, :mod:`lumped.envelope`): the largest
magnitude of a cause's part that the atlas measured at points at least as favourable in the
cause's governing groups, checked against an independent brute-force reading, and on points the
atlas never saw: its held-out quarter (the envelope of the other three, in ``criterion.json``) and
the 120 seeded scenes off its grid (``benchmarks/data/heldout_points.csv``, the FE-lumped parts
measured by ``benchmarks/heldout_points.py``): at most 10 % of them above their bound (the issue's
mark). Reads shipped data only: no FE run."""
import csv
import itertools

import numpy as np
import pytest

from comparisons.atlas.study import row_scene
from helpers import ROOT
from lumped.envelope import envelope
from lumped.scene import scene_from_dict
from lumped.validity import CAUSES, load, validity

HELD_OUT = ROOT / "benchmarks" / "data" / "heldout_points.csv"
#: The share of unseen points allowed above their bound.
MARK = 0.1


def test_the_bound_is_the_largest_magnitude_in_the_favourable_corner():
    rng = np.random.default_rng(3)
    P, m = rng.random((300, 3)), rng.normal(size=300)
    for dirs in itertools.product((1, -1), repeat=3):
        env, few = envelope(("a", "b", "c"), dirs, P, m), envelope(("a", "b", "c"), dirs, P, m, reduced=True)
        assert few.magnitudes.size < env.magnitudes.size / 2  # the staircase: fewer points, the same bounds
        for q in rng.random((40, 3)):
            mine = [abs(mi) for p, mi in zip(P, m, strict=True)
                    if all(d * pk >= d * qk for d, pk, qk in zip(dirs, p, q, strict=True))]
            assert env.at(q) == few.at(q) == (max(mine) if mine else None)
        Q = rng.random((40, 3)) * 1.2  # some beyond every point
        each = [env.at(q) for q in Q]
        assert np.array_equal(env.at_each(Q), [np.nan if b is None else b for b in each], equal_nan=True)
        assert any(b is None for b in each) and not all(b is None for b in each)
    env = envelope(("a", "b"), (1, -1), [[0.0, 1.0], [1.0, 0.0]], [0.02, -0.05])
    assert env.at([1.0, 0.0]) == 0.05  # on a point: its own magnitude
    assert env.at([0.0, 1.0]) == 0.05  # both points at least as favourable
    assert env.at([0.5, 0.5]) == 0.05 and env.at([1.5, 0.5]) is None  # beyond every point: no evidence
    assert env.at([1.0 + 1e-12, 0.0]) == 0.05  # a rounding error beyond a point still counts it


def test_bad_directions_are_refused():
    with pytest.raises(ValueError, match="directions"):
        envelope(("a", "b"), (1, 0), np.zeros((2, 2)), np.zeros(2))
    with pytest.raises(ValueError, match="directions"):
        envelope(("a", "b"), (1,), np.zeros((2, 2)), np.zeros(2))


def test_the_shipped_envelopes_hold_on_the_atlas_held_out_quarter():
    crit = load().criterion
    for c in CAUSES:
        e = crit["envelopes"][c]
        assert e["cv_above"] <= e["level"] <= MARK / 2  # chosen at half the mark (off the grid: below)
        assert e["test_above"] <= MARK and e["test_unbounded"] < 0.05 and e["test_points"] > 500
        # wrongly trusted within 1 % by the bound: a handful of the 544 (the logistic criterion's
        # misclassification of the same points is beside it in docs/results.md)
        assert e["test_false_trust"] <= 0.01 * e["test_points"]


def _scenes():
    with open(HELD_OUT, newline="") as f:
        rows = [r for r in csv.DictReader(f) if r["status"] == "ok"]
    for r in rows:
        s = row_scene(r)
        yield r, validity(s)


def test_at_most_10_percent_of_the_scenes_off_the_grid_lie_above_their_bound():
    above, bounded, n = dict.fromkeys(CAUSES, 0), dict.fromkeys(CAUSES, 0), 0
    for r, v in _scenes():
        if not v.in_domain:
            continue
        n += 1
        for c in CAUSES:
            b = v.bound_by_cause[c]
            if b is not None:
                bounded[c] += 1
                above[c] += abs(float(r[f"rel_diff_{c}"])) > b
    assert n >= 110
    for c in CAUSES:  # measured 5.0, 3.0, 3.3 % (docs/results.md, "A bound per cause")
        assert bounded[c] >= 0.8 * n, (c, bounded[c])
        assert above[c] <= MARK * bounded[c], (c, above[c], bounded[c])


def test_one_pulse_has_no_recompaction_to_bound():
    s = scene_from_dict({"geometry": {"rod_radius": 1e-3, "powder_radius": 10e-3, "shell_radius": 11e-3},
                         "powder": {"name": "AM"}, "pulse": {"amplitude": 5e8, "period": 29e-6, "cycles": 1}})
    v = validity(s)
    assert v.bound_by_cause["recompaction"] == 0.0 and v.by_cause["recompaction"] == 0.0
    assert v.bound_by_cause["uniformity"] > abs(v.by_cause["uniformity"])
