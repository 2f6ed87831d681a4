"""``atlas --refine``: the centre of every cell of a panel's grid with a corner the atlas does not
resolve (its leave-one-out miss beyond lumped.validity.RESOLVED) becomes a point; a resolved cell,
or one with a failed corner, stays as it is."""
import math

from comparisons.atlas import refine
from comparisons.atlas import study as at
from helpers import call
from lumped.atlas_data import read
from lumped.validity import RESOLVED


def _grid_loo(miss=0.0, decrement=1.0):
    """A leave-one-out miss of ``miss`` at every grid point of every panel (AM; the layer of the
    train's ``decrement``)."""
    axes = {"r_m_R0": at.RODS, "R_c0_R0": at.SHELLS, "fraction": at.FRACTIONS}
    out = {}
    for name, ykey, fixed in at.PANELS:
        for T in at.panel_periods(name, decrement):
            for y in axes[ykey]:
                pt = {**fixed, ykey: y}
                out[refine.point_key("AM", T, pt["r_m_R0"], pt["R_c0_R0"], pt["fraction"], decrement)] = miss
    return out


def test_a_resolved_atlas_is_not_refined():
    assert refine.cell_centres(["AM"], _grid_loo(0.5 * RESOLVED)) == []


def test_an_unresolved_corner_refines_the_cells_around_it():
    loo = _grid_loo(0.0)
    name, ykey, fixed = at.PANELS[2]  # (T, R_c0/R0), rod 0.1
    Ts, y = at.panel_periods(name), at.SHELLS
    # a shell of 1.5: a point of this panel only (1.1 is also on the rod and amplitude panels)
    corner = refine.point_key("AM", Ts[3], fixed["r_m_R0"], y[4], fixed["fraction"])
    loo[corner] = 2 * RESOLVED
    got = refine.cell_centres(["AM"], loo)
    # the four cells the point is a corner of: centres at the geometric mean of the periods and the
    # mean of the shells
    want = {(float(f"{math.sqrt(a * b):.6g}"), 0.5 * (c + d)) for a, b in ((Ts[2], Ts[3]), (Ts[3], Ts[4]))
            for c, d in ((y[3], y[4]), (y[4], y[5]))}
    assert {(p[1], p[3]) for p in got} == want
    assert all(p[0] == "AM" and p[2] == fixed["r_m_R0"] and p[4] == fixed["fraction"]
               and p[5] == ("refined " + name,) for p in got)
    del loo[refine.point_key("AM", Ts[4], fixed["r_m_R0"], y[5], fixed["fraction"])]  # a failed point
    assert len(refine.cell_centres(["AM"], loo)) == 3


def test_a_refined_cell_is_refined_again_in_its_quadrants():
    loo = _grid_loo(0.0)
    name, ykey, fixed = at.PANELS[2]
    Ts, y = at.panel_periods(name), at.SHELLS
    T0, T1, y0, y1 = Ts[3], Ts[4], y[4], y[5]
    Tc, yc = float(f"{math.sqrt(T0 * T1):.6g}"), 0.5 * (y0 + y1)  # the cell's centre, as refined before
    # refined before, and not resolved
    loo[refine.point_key("AM", Tc, fixed["r_m_R0"], yc, fixed["fraction"])] = 2 * RESOLVED
    got = {(p[1], p[3]) for p in refine.cell_centres(["AM"], loo)}
    # its four quadrants, each between a corner and the centre, get their centres; nothing else
    assert got == {(float(f"{math.sqrt(T * Tc):.6g}"), 0.5 * (v + yc)) for T in (T0, T1) for v in (y0, y1)}


def test_a_damped_layer_is_refined_on_its_own_misses():
    """``--refine-damped``: a damped layer's cells are judged by its own points' misses, not the
    endless train's at the same coordinates, and its centres are damped points of that decrement."""
    loo = {**_grid_loo(0.0), **_grid_loo(0.0, 0.6), **_grid_loo(0.0, 0.9)}
    name, ykey, fixed = at.PANELS[2]
    Ts, y = at.panel_periods(name), at.SHELLS
    loo[refine.point_key("AM", Ts[3], fixed["r_m_R0"], y[4], fixed["fraction"], 0.6)] = 2 * RESOLVED
    assert refine.cell_centres(["AM"], loo) == [] and refine.cell_centres(["AM"], loo, decrement=0.9) == []
    got = refine.cell_centres(["AM"], loo, decrement=0.6)
    assert len(got) == 4 and all(p[6] == 0.6 and p[5] == ("refined damped " + name,) for p in got)
    # as sweep cases: damped trains of that decrement, keyed apart from the endless train's
    cases = at.cases(got, {"AM": 1.11e9}, 8)
    assert all(c.axes["pulse.decrement"] == 0.6 and c.scene.pulse.decrement == 0.6 for c in cases)
    # the same cell not resolved in the endless layer: refined there only
    loo[refine.point_key("AM", Ts[3], fixed["r_m_R0"], y[4], fixed["fraction"], 0.6)] = 0.0
    loo[refine.point_key("AM", Ts[3], fixed["r_m_R0"], y[4], fixed["fraction"])] = 2 * RESOLVED
    assert refine.cell_centres(["AM"], loo, decrement=0.6) == []
    assert len(refine.cell_centres(["AM"], loo)) == 4


def test_the_shipped_atlas_leave_one_out_is_what_the_validity_reads():
    d = read(at.__file__.rsplit("/", 3)[0] + "/lumped/data")
    loo = refine.loo_by_point(d.provenance, d.rows, d.criterion)
    assert len(loo) == len(d.rows)
    resolved = sum(m <= RESOLVED for m in loo.values())
    assert 0 < resolved < len(loo)  # the atlas resolves itself in places, not everywhere


def test_refine_needs_the_atlas(tmp_path, capsys):
    code, _, err = call(capsys, ["comparisons", "uniformity", "--refine", "1", "--out", str(tmp_path / "o")])
    assert code == 2 and err.startswith("error: ") and "--refine refines the atlas's own grid" in err, err
    code, _, err = call(capsys, ["comparisons", "atlas", "--refine", "4", "--out", str(tmp_path / "o")])
    assert code == 2 and err.startswith("error: argument --refine") and not (tmp_path / "o").exists(), err
    code, _, err = call(capsys, ["comparisons", "uniformity", "--refine-damped", "1", "--out",
                                 str(tmp_path / "o")])
    assert code == 2 and "--refine-damped refines the atlas's own grid" in err and err.count("\n") == 1, err
    code, _, err = call(capsys, ["comparisons", "atlas", "--refine-damped", "3", "--out",
                                 str(tmp_path / "o")])
    assert code == 2 and err.startswith("error: argument --refine-damped") and not (tmp_path / "o").exists()
