"""The validity of a damped train (the decrement axis of the real pulses, in the atlas of issue 28):
the atlas runs its grid again at the decrements of ``comparisons.atlas.study.DECREMENTS`` (0.3, 0.6,
0.9), the decrement is the group ``period_damping = -ln(decrement)`` (lumped.groups), and the
validity interpolates in it as in every other group; below the atlas's decrements a scene lies
outside its range and says so. Checked on the shipped data and on the 120 seeded damped scenes off
the grid (``benchmarks/data/heldout_damped.csv``, ``benchmarks/heldout_points.py --decrement``).
No FE run."""
import csv
import math

import numpy as np
import pytest

from comparisons.atlas.heldout import sample
from comparisons.atlas.study import DECREMENTS, row_scene
from helpers import ROOT
from lumped.atlas_data import decrement_of, read
from lumped.groups import features, groups
from lumped.powders import POWDERS
from lumped.scene import with_overrides
from lumped.validity import CAUSES, DATA, build, validity

HELD_OUT = ROOT / "benchmarks" / "data" / "heldout_damped.csv"


def test_period_damping_is_the_trains_log_decrement():
    pw = POWDERS["AM"]
    g = groups(1e-3, 10e-3, 11e-3, pw, 5e8, 29e-6, 1.11e9, decrement=0.6)
    assert g["period_damping"] == pytest.approx(-math.log(0.6), rel=1e-15)
    assert features(g)["period_damping"] == pytest.approx(math.log10(1.0 - math.log(0.6)), rel=1e-15)
    endless = groups(1e-3, 10e-3, 11e-3, pw, 5e8, 29e-6, 1.11e9)
    assert endless["period_damping"] == 0.0 and features(endless)["period_damping"] == 0.0
    # the decrement changes no other group
    assert {k: v for k, v in g.items() if k != "period_damping"} == {
        k: v for k, v in endless.items() if k != "period_damping"}


@pytest.fixture(scope="module")
def shipped():
    return read(DATA)


def test_the_atlas_holds_its_grid_at_each_decrement(shipped):
    """Each decrement's layer is the endless train's grid on the damped layers' periods: every one
    of its points, and no other."""
    grid = {(r["powder"], r["T"], r["r_m_R0"], r["R_c0_R0"], r["fraction"]) for r in shipped.rows
            if decrement_of(r) == 1.0 and not r["panels"].startswith("refined")}
    layer_periods = {float(T) for T in shipped.provenance["damped_panel_periods_us"]["rod, no shell"]}
    want = {k for k in grid if round(float(k[1]) * 1e6, 3) in layer_periods}
    assert 0.6 * len(grid) < len(want) < len(grid)
    for d in DECREMENTS:
        layer = [(r["powder"], r["T"], r["r_m_R0"], r["R_c0_R0"], r["fraction"]) for r in shipped.rows
                 if decrement_of(r) == d]
        assert len(layer) == len(set(layer)) and set(layer) == want
    assert shipped.provenance["decrements"] == list(DECREMENTS)


def test_the_validity_is_the_atlas_at_its_own_damped_points(shipped):
    rows = [r for r in shipped.rows if r["status"] == "ok" and decrement_of(r) == 0.6][::97]
    assert len(rows) > 10
    for r in rows:
        v = validity(row_scene(r))
        assert v.in_domain and "decrement (0.6)" in v.basis
        for c in CAUSES:
            assert v.by_cause[c] == pytest.approx(float(r[f"rel_diff_{c}"]), rel=1e-9, abs=1e-15)


def test_a_decrement_below_the_atlas_lies_outside_and_says_so(shipped):
    r = next(r for r in shipped.rows if decrement_of(r) == 0.3)
    s = row_scene(r)
    assert validity(s).in_domain
    v = validity(with_overrides(s, {"pulse.decrement": 0.1}))
    assert not v.in_domain and "period_damping" in v.basis and v.expected_rel_error is None


def test_an_atlas_without_damped_trains_refuses_them(shipped):
    atlas = build(shipped.provenance, [r for r in shipped.rows if decrement_of(r) == 1.0], shipped.criterion)
    r = next(r for r in shipped.rows if decrement_of(r) == 0.6)
    assert validity(row_scene(r)).in_domain
    v = validity(row_scene(r), atlas=atlas)
    assert not v.in_domain and "outside the atlas's range" in v.basis and "period_damping" in v.basis


def _held_out():
    with open(HELD_OUT, newline="") as f:
        rows = [r for r in csv.DictReader(f) if r["status"] == "ok"]
    drawn = sample(len(rows), decrement=True)
    out = []
    for r, h in zip(rows, drawn, strict=True):
        assert r["powder"] == h.powder and float(r["decrement"]) == pytest.approx(h.decrement, rel=1e-12)
        measured = sum(float(r[f"rel_diff_{c}"]) for c in CAUSES)
        out.append((float(r["decrement"]), validity(row_scene(r)), measured))
    return out


def test_the_damped_scenes_off_the_grid():
    got = _held_out()
    assert len(got) >= 100
    # in the domain: the scenes at the atlas's decrements and above (a 5 % margin of the range below 0.3)
    for d, v, _ in got:
        assert v.in_domain == (d >= 0.28) or 0.27 < d < 0.28
    inside = [(v, m) for _, v, m in got if v.in_domain]
    miss = np.array([abs(v.expected_rel_error - m) for v, m in inside])
    covered = np.mean([abs(v.expected_rel_error - m) <= v.spread for v, m in inside])
    # the interval's stated 90 % holds (91.4 % of the 81 in the domain measured); the estimate is
    # coarser than the endless train's (p90 1.40 % measured, against 0.63 %: four decrements, not
    # refined; issue 28's 0.7 % mark is not met on the damped trains; docs/results.md)
    assert covered >= 0.9, f"the spread covers {100 * covered:.1f} %"
    p90 = np.percentile(miss, 90)
    assert np.median(miss) <= 0.003 and p90 <= 0.02, f"p90 {100 * p90:.2f} %"
