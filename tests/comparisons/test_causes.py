"""The split of the FE-lumped difference by cause: the parts add up, vanish where they must, and name
the cause that the physics of the scene says (a slow pulse: none; no shell: uniformity; a thin layer
under an endless short train: recompaction); the stiff limit is shown to be reached."""
import math

import pytest

from comparisons.crosscheck import causes
from helpers import make_fem_scene as make_scene


def parts_sum(sp):
    return sum(v for v, _ in sp.parts().values())


def test_one_pulse_split_adds_up_with_no_recompaction_and_matches_runs_by_hand():
    import fem
    from fem.refine import richardson
    from lumped.scene import with_overrides
    from lumped.solver import solve

    scene = make_scene(cycles=1)
    sp = causes.split(scene, levels=2, finest=16)
    assert sp.one is sp.train and sp.lumped_one is sp.lumped  # one pulse: no runs of its own
    parts = sp.parts()
    assert parts["recompaction"] == (0.0, 0.0)
    assert parts_sum(sp) == pytest.approx(sp.rel_diff, abs=1e-15)
    # the uniformity part is the stiff FE (extrapolated over its meshes) against the lumped model
    lum = solve(scene).rho_end
    vals = [fem.run(with_overrides(scene, {"fem.elements_powder": n, "fem.integrator": "explicit",
                                           "fem.elastic_scale": sp.stiff_limit.scale})).rho_end
            for n in [r["elements_powder"] for r in sp.stiff.rows]]
    assert parts["uniformity"][0] == pytest.approx((richardson(vals).value - lum) / lum, rel=1e-9)
    # the stiff limit is shown: the next scale changes rho_end within the tolerance
    lim = sp.stiff_limit
    assert lim.converged and lim.compared == (lim.scale, 10 * lim.scale) and lim.change <= lim.tolerance
    assert sp.summary()["rel_diff_recompaction"] == 0.0


def test_slow_pulse_without_rod_and_shell_has_all_three_causes_small():
    # T = 100 us, 200 times the compaction wave's transit of the 10 mm powder cylinder
    sp = causes.split(make_scene(T=100e-6, r_m=0.0, R_c0=10e-3), levels=2, finest=16)
    assert not sp.notes, sp.notes
    assert parts_sum(sp) == pytest.approx(sp.rel_diff, abs=1e-15)
    for c, (v, err) in sp.parts().items():
        assert abs(v) < 5e-3, (c, v)
        assert err < 5e-3, (c, err)


def test_no_shell_at_29_us_is_uniformity():
    # the pressure on the powder itself drives a compaction front through the layer
    sp = causes.split(make_scene(R_c0=10e-3), levels=2, finest=16)
    u, err = sp.parts()["uniformity"]
    assert sp.dominant_cause == "uniformity"
    assert abs(u) > 0.02 and abs(u) > 5 * err
    assert parts_sum(sp) == pytest.approx(sp.rel_diff, abs=1e-15)


def test_thin_layer_under_an_endless_short_train_is_recompaction():
    # Fig. 4's thinnest layer (alpha-AM, r_m/R0 = 0.99, shell 1.1, 0.3 GPa, 3.8 us)
    scene = make_scene(powder="alpha-AM", p_m=0.3e9, T=3.8e-6, r_m=9.9e-3, R_c0=11e-3)
    sp = causes.split(scene, levels=2, finest=4)
    r, err = sp.parts()["recompaction"]
    assert sp.dominant_cause == "recompaction"
    assert r > 0.02 and r > 5 * err  # the later humps press the springing-back compact denser
    # one pulse alone agrees with the lumped model far better than the train
    assert abs(sp.one_pulse_rel_diff) < 0.3 * abs(sp.rel_diff)
    assert parts_sum(sp) == pytest.approx(sp.rel_diff, abs=1e-15)


@pytest.mark.parametrize("parts, expected", [
    ({"uniformity": (5e-4, 1e-5), "elastic": (-8e-4, 1e-5), "recompaction": (0.0, 0.0)}, "none"),  # < 0.1 %
    ({"uniformity": (0.02, 0.03), "elastic": (0.0, 0.0), "recompaction": (0.0, 0.0)}, "none"),  # within error
    ({"uniformity": (0.02, 0.001), "elastic": (-0.03, 0.001), "recompaction": (0.01, 0.0)}, "elastic"),
    ({"uniformity": (0.05, 0.1), "elastic": (-0.003, 0.001), "recompaction": (0.002, 0.0)}, "elastic"),
    ({"uniformity": (None, None), "elastic": (None, None), "recompaction": (0.07, 0.001)}, None),
])
def test_dominant_cause_is_the_largest_part_beyond_its_error_and_0_1_percent(parts, expected):
    assert causes.dominant_cause(parts) == expected


def test_stiff_limit_that_keeps_moving_is_reported_not_converged():
    # a tolerance no scale pair can meet: the search climbs the scales and says it did not converge
    from comparisons.crosscheck import runs as cause_runs
    from lumped.solver import solve

    one = make_scene(cycles=1)
    lum = solve(one)
    lad_one = cause_runs.ladder(cause_runs.plans_of(one, 2, lum, finest=8), "one pulse")
    lad, lim = cause_runs.stiff_ladder(lad_one, lum, tol=1e-12, scales=(10.0, 100.0))
    assert not lim.converged and lim.scale == 100.0 and lim.compared == (10.0, 100.0)
    assert lim.change > 0 and "no elastic scale beyond 100" in lim.describe()
    assert lad.scene.fem.elastic_scale == 100.0 and len(lad.rows) == 2
    assert math.isfinite(lad.value)


def test_crosscheck_prepares_each_scene_once_per_level_and_solves_the_lumped_model_once(monkeypatch):
    # one crosscheck of 3 levels: at most 3 FE models built per distinct scene (the train, one pulse and
    # each stiff scale are scenes of their own), the lumped model solved at most once per distinct scene
    import collections
    import json

    import fem.plan
    import lumped.solver
    from comparisons.crosscheck import crosscheck

    builds, solves = collections.Counter(), collections.Counter()

    def key(scene, mesh=True):  # a distinct scene: its physics and FE settings; a level's mesh apart
        d = scene.to_dict()
        if not mesh:
            return json.dumps({k: v for k, v in d.items() if k != "fem"}, sort_keys=True, default=str)
        level = ("elements_powder", "elements_shell", "refinement", "dt", "integrator")
        fs = {k: v for k, v in d["fem"].items() if k not in level}
        return json.dumps({**d, "fem": fs}, sort_keys=True, default=str)

    real_build, real_solve = fem.plan.build_model, lumped.solver.solve

    def build(scene):
        builds[key(scene)] += 1
        return real_build(scene)

    def solve(scene, **kw):
        solves[key(scene, mesh=False)] += 1
        return real_solve(scene, **kw)

    monkeypatch.setattr(fem.plan, "build_model", build)
    monkeypatch.setattr(lumped.solver, "solve", solve)
    cc = crosscheck(make_scene(), levels=3, finest=16)
    assert len(cc.fem_rows) == 3 and cc.split.stiff is not None
    assert solves and max(solves.values()) == 1, solves
    assert len(solves) == 2  # the train and one pulse (the stiff limit shares the one pulse's lumped run)
    assert builds and max(builds.values()) <= 3, builds
    assert sorted(builds.values())[-3:] == [3, 3, 3]  # train, one pulse, the stiff scale: a model per level


def test_quick_split_leaves_out_the_stiff_limit_and_says_so():
    sp = causes.split(make_scene(), levels=2, finest=8, quick=True)
    assert sp.stiff is None and sp.stiff_limit is None
    s = sp.summary()
    assert s["rel_diff_uniformity"] is None and s["rel_diff_elastic"] is None and s["dominant_cause"] is None
    # what is left is exact: the recompaction part and the one-pulse difference add up to the total
    assert s["rel_diff_recompaction"] + sp.one_pulse_rel_diff == pytest.approx(sp.rel_diff, abs=1e-15)
    assert any("stiff limit was not run" in n for n in sp.notes)
    assert "quick run" in causes.verdict(sp)
