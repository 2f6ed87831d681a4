"""The atlas's damped trains (comparisons.atlas.study.damped_points): its grid again at each of
DECREMENTS, as sweep cases of their own beside the endless train's, whose identities (and stored
results) they leave alone; the held-out quarter of an endless train's row is what it was before the
atlas had a decrement column."""
from comparisons.atlas import criterion, refine
from comparisons.atlas import study as at
from lumped.atlas_data import read
from lumped.validity import DATA

AMP = {"AM": 1.11e9}


def test_the_damped_points_are_the_grid_at_each_decrement():
    grid = at.points(("AM",))
    damped = at.damped_points(("AM",))
    # the damped layers' grid: the endless train's points on the sparse periods (the two dense panels
    # thinned to the other panels' periods), every one once at every decrement, a damped train each
    layer = at.points(("AM",), decrement=0.6)
    assert {p[:5] for p in layer} < {g[:5] for g in grid}
    assert {p[1] for p in layer} == set(at.panel_periods(at.PANELS[2][0])) < set(at.PERIODS_US)
    assert len(layer) < 0.75 * len(grid)
    assert sorted((p[:5], p[6]) for p in damped) == sorted((g[:5], d) for g in layer for d in at.DECREMENTS)
    assert all(0.0 < p[6] < 1.0 for p in damped)
    assert all(n.startswith(at.DAMPED) for p in damped for n in p[5])


def test_the_endless_trains_cases_keep_their_keys():
    grid = at.points(("AM",))[:40]
    endless = at.cases(grid, AMP, 8)
    assert all("pulse.decrement" not in c.axes and "decrement" not in c.raw["pulse"] for c in endless)
    damped = at.cases([(*p, 0.6) for p in grid], AMP, 8)
    for a, b in zip(endless, damped, strict=True):
        assert b.axes == {**a.axes, "pulse.decrement": 0.6} and b.key != a.key
        assert b.scene.pulse.decrement == 0.6 and a.scene.pulse.decrement == 1.0


def test_a_decrement_column_of_one_keeps_the_held_out_quarter():
    rows = [r for r in read(DATA).rows if r["decrement"] in ("1.0", "1")][:400]
    assert len(rows) == 400
    for r in rows:
        bare = {k: v for k, v in r.items() if k != "decrement"}
        assert criterion.held_out(r) == criterion.held_out(bare)
    damped = [r for r in read(DATA).rows if r["decrement"] == "0.6"]
    share = sum(map(criterion.held_out, damped)) / len(damped)
    assert 0.2 < share < 0.3  # a quarter of the damped points too, by their own hash


def test_the_refinement_keys_tell_the_trains_apart():
    d = read(DATA)
    loo = refine.loo_by_point(d.provenance, d.rows, d.criterion)
    assert len(loo) == len(d.rows)  # one key per point: a damped point is not its endless twin
