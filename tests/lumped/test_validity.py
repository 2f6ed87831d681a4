"""The lumped model's own validity (lumped.validity, from the shipped atlas): reported by ``run
--json`` and ``solve``, exact at the atlas's points, invariant under the scale law of the groups,
no recompaction for one pulse, outside the atlas said so with the reason."""
import json
import subprocess
import sys

import pytest

from helpers import ROOT, make_scene
from lumped.atlas_data import decrement_of
from lumped.validity import CAUSES, load, validity


def lumped_json(*args):
    p = subprocess.run([sys.executable, "-m", "lumped", *args, "--json"], capture_output=True, text=True,
                       cwd=ROOT, check=False)
    assert p.returncode == 0, p.stderr
    return json.loads(p.stdout)


def test_the_atlas_ships_with_the_package():
    at = load()
    assert at is not None, "lumped/data/{atlas.csv,criterion.json}: python -m comparisons atlas"
    assert set(at.powders) == {"AM", "alpha-AM"}
    for p in at.powders:
        assert at.values[p].shape[0] == len(CAUSES) and at.values[p].shape[1] >= 300
    # some 7 MB at most, as package data (14011 points, some 430 bytes each: the grid's 2128, a period
    # axis 4x denser than the first atlas's 720 where the uniformity part swings, 5803 centres of the
    # cells and quadrants the atlas did not resolve, atlas --refine 2, and the grid again at four
    # decrements on its sparser periods, 6080 points of damped trains: 6.1 MB); the limit was 1.2 MB
    # for the grid alone, 3.6 MB before the damped trains
    assert (ROOT / "lumped" / "data" / "atlas.csv").stat().st_size < 7_500_000


def test_run_json_has_validity_for_a_built_in_powder():
    out = lumped_json("run", "scenes/default.toml")
    v = out["validity"]
    assert list(v) == ["expected_rel_error", "spread", "spread_level", "resolved", "by_cause",
                       "bound_by_cause", "in_domain", "basis"]
    # a bound per cause (test_validity_bounds.py): finite, and above the scene's own estimate (at the default
    # scene 4 %, 0.66 %, 2.8 % against +0.21, -0.18, +0.15 %: loose where a corner holds a fast-changing
    # part)
    assert list(v["bound_by_cause"]) == list(v["by_cause"])
    assert all(abs(v["by_cause"][c]) < b < 0.5 for c, b in v["bound_by_cause"].items())
    assert v["spread_level"] == 0.9 and v["spread"] > 0  # a 90 % interval (test_validity_interval.py)
    assert list(v["by_cause"]) == ["uniformity", "elastic", "recompaction"]
    assert v["in_domain"] is True and "atlas" in v["basis"]
    assert v["expected_rel_error"] == pytest.approx(sum(v["by_cause"].values()), abs=1e-15)
    # the default scene's FE difference is a few tenths of a per cent (docs/results.md): so is its estimate
    assert abs(v["expected_rel_error"]) < 0.02


@pytest.mark.parametrize("sets, why", [
    (["pulse.shape=step"], "sin^2"),
    # a train damped below the atlas's decrements (0.3: comparisons.atlas.study.DECREMENTS)
    (["pulse.decrement=0.1"], "period_damping"),
    (["pulse.decrement=0.2", "pulse.cycles=1"], "period_damping"),
    (["pulse.shape=table", "pulse.time=[0, 1e-5, 3e-5]", "pulse.pressure=[0, 5e8, 0]"], "'table' pulse"),
    (["powder.theta0=0.5"], "powder"),
    (["geometry.shell_radius=0.3"], "outside the atlas"),
])
def test_run_json_outside_the_atlas_says_why(sets, why):
    args = ["run", "scenes/default.toml"]
    for s in sets:
        args += ["--set", s]
    v = lumped_json(*args)["validity"]
    assert v["in_domain"] is False and why in v["basis"]
    assert v["expected_rel_error"] is None and all(x is None for x in v["by_cause"].values())
    assert v["spread"] is None and v["spread_level"] is None and v["resolved"] is None
    assert all(x is None for x in v["bound_by_cause"].values())


def test_validity_is_the_atlas_at_its_own_points_and_solve_carries_it():
    from lumped.solver import solve
    from lumped.validity import read_table

    prov, rows = read_table(ROOT / "lumped" / "data" / "atlas.csv")
    r = next(x for x in rows if x["status"] == "ok" and x["powder"] == "alpha-AM"
             and float(x["r_m_R0"]) == 0.3 and float(x["R_c0_R0"]) == 1.1 and decrement_of(x) == 1.0)
    s = make_scene(powder="alpha-AM", p_m=float(r["p_m"]), T=float(r["T"]), r_m=0.3 * 10e-3, R_c0=11e-3)
    v = solve(s).validity
    assert v.in_domain
    for c in CAUSES:
        assert v.by_cause[c] == pytest.approx(float(r[f"rel_diff_{c}"]), rel=1e-9, abs=1e-15)


def test_validity_follows_the_scale_law_and_one_pulse_has_no_recompaction():
    # scale law 1 (docs/model.md): all radii and the period times k leave the groups, and so the
    # validity, unchanged
    a = validity(make_scene())
    b = validity(make_scene(r_m=2e-3, R0=20e-3, R_c0=22e-3, T=58e-6))
    assert a.in_domain and b.in_domain
    for c in CAUSES:
        assert b.by_cause[c] == pytest.approx(a.by_cause[c], rel=1e-9, abs=1e-15)
    one = validity(make_scene(cycles=1))
    assert one.by_cause["recompaction"] == 0.0 and "One pulse" in one.basis
    assert one.by_cause["uniformity"] == a.by_cause["uniformity"]


def test_design_says_the_validity_of_its_answer():
    from lumped.scene import load_scene, with_overrides

    out = lumped_json("design", "scenes/default.toml", "--density", "3.0g/cm3")
    v = out["validity"]
    assert v["in_domain"] is True
    # the same as the validity of a run at the pulse the design found
    s = with_overrides(load_scene(ROOT / "scenes" / "default.toml"), {"pulse.amplitude": out["p_m"]})
    assert v == validity(s).to_dict()


def test_the_spread_brackets_the_measured_difference_of_the_default_scene():
    """The default scene lies between atlas periods where the difference changes by per cents: its
    estimate is rough, and says so. The cross-check's measured difference (FE extrapolated from 50,
    100 and 200 powder elements against lumped: +0.157 % +- 0.004 %, docs/results.md) lies within
    the estimate's spread, as a user reading the spread would assume; one pulse drops recompaction
    from the spread as from the estimate."""
    measured = 0.00157
    v = validity(make_scene())
    assert v.in_domain and v.spread > 0.0
    assert abs(measured - v.expected_rel_error) <= v.spread
    one = validity(make_scene(cycles=1))
    assert one.spread is not None and one.spread >= 0.0
    assert one.spread != v.spread
