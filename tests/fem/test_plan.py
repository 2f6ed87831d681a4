"""A run prepared once (fem.plan.prepare -> RunPlan) and the levels of a refinement study
(fem.refine.refined_plans): what a plan holds, what it costs to make, what it refuses."""
import dataclasses
import math
import time

import pytest

import fem.plan
from base.errors import InputError
from fem.plan import RunPlan, prepare
from fem.refine import refined_plans
from fem.settings import load_scene
from helpers import ROOT
from lumped.solver import solve as lumped_solve

SMALL = {"fem.elements_powder": 20, "fem.elements_shell": 3}


def scene(**over):
    return load_scene(ROOT / "scenes/default.toml", {**SMALL, **over})


class Counter:
    def __init__(self, fn):
        self.fn, self.calls = fn, 0

    def __call__(self, *a, **k):
        self.calls += 1
        return self.fn(*a, **k)


@pytest.fixture()
def counted(monkeypatch):
    """Counts of model builds and lumped solves made by fem.plan."""
    builds, solves = Counter(fem.plan.build_model), Counter(fem.plan.solve_lumped)
    monkeypatch.setattr(fem.plan, "build_model", builds)
    monkeypatch.setattr(fem.plan, "solve_lumped", solves)
    return builds, solves


def test_a_plan_is_frozen_and_resolved():
    plan = prepare(scene())
    assert isinstance(plan, RunPlan)
    with pytest.raises(dataclasses.FrozenInstanceError):
        plan.t_max = 1.0
    assert plan.integrator == "explicit" and plan.dt is None  # "auto" resolved
    assert plan.elements_powder == 20 and plan.elements_shell == 3
    assert plan.estimate.t_max == plan.t_max and plan.estimate.integrator == plan.integrator


def test_the_cap_comes_from_the_lumped_result_given_or_solved_once(counted):
    """The cap lies beyond the lumped model's rest time: from the result passed in (nothing solved
    here) or solved once in prepare; fem.t_max set is the cap."""
    builds, solves = counted
    sc = scene(**{"pulse.period": 0.5e-6})
    L = lumped_solve(sc)
    plan = prepare(sc, lumped=L)
    assert solves.calls == 0 and builds.calls == 1
    assert plan.lumped is L and plan.t_max >= 10 * L.t_end
    assert prepare(sc).t_max == plan.t_max and solves.calls == 1
    assert prepare(scene(**{"fem.t_max": 7e-6}), lumped=L).t_max == 7e-6 and solves.calls == 1


def test_a_study_of_three_levels_builds_three_models_and_solves_the_lumped_model_once(counted):
    builds, solves = counted
    plans = refined_plans(scene(), 3)
    assert builds.calls == 3 and solves.calls == 1
    assert all(p.lumped is plans[0].lumped for p in plans)
    assert [p.elements_powder for p in plans] == [20, 40, 80]
    assert [p.elements_shell for p in plans] == [3, 6, 12]
    builds.calls = 0
    plans = refined_plans(scene(), 3, finest=True, lumped=plans[0].lumped)  # the scene's mesh is the finest
    assert builds.calls == 3 and solves.calls == 1
    assert [p.elements_powder for p in plans] == [5, 10, 20]


def test_levels_of_the_automatic_mesh_refine_powder_and_shell():
    """The automatic mesh (no counts set): fem.refinement divides all its sizes, the shell's too."""
    sc = load_scene(ROOT / "scenes/default.toml", {"geometry.shell_radius": 0.3, "pulse.cycles": 1})
    plans = refined_plans(sc, 2, finest=True, max_steps=math.inf)
    (a, b) = plans
    assert b.elements_powder == 2 * a.elements_powder == 200
    h = [p.model.r0[p.model.left + 1] - p.model.r0[p.model.left] for p in plans]
    assert h[0].max() == pytest.approx(2 * h[1].max(), rel=0.1)


def test_implicit_levels_halve_the_step_with_the_elements_and_keep_the_integrator():
    """The integrator of the scene's own plan is pinned (auto could switch on another mesh); the
    implicit step halves with the element size."""
    sc = scene(**{"pulse.period": 10e-3})
    plans = refined_plans(sc, 3, max_steps=math.inf)
    assert {p.integrator for p in plans} == {"implicit"}
    assert [p.dt / plans[0].dt for p in plans] == pytest.approx([1.0, 0.5, 0.25])


@pytest.mark.parametrize("levels, over, what", [
    (30, {}, "more than --max-memory"),  # the finest level: 2^29 times the scene's elements
    (2, {"fem.elements_powder": 3_000_000}, "more than --max-memory"),
    (6, {}, "fewer than 2"),  # finest=True: the coarsest level would have 20 / 32 elements
])
def test_studies_the_mesh_cannot_support_are_refused_before_anything_is_built(levels, over, what):
    t0 = time.perf_counter()
    with pytest.raises(InputError, match=what):
        refined_plans(scene(**over), levels, finest="fewer" in what)
    assert time.perf_counter() - t0 < 5.0


def test_levels_whose_powder_mesh_does_not_double_are_refused(monkeypatch):
    """A report says 'refined by 2': a ladder on which a mesh stays at its fewest elements (an
    automatic mesh clamped) is refused naming the levels; one whose counts double within the
    rounding to whole elements (25 -> 12) is not."""
    import fem.refine as refine

    s25 = scene(**{"fem.elements_powder": 25})
    assert [c[0] for c in refine.check_levels(s25, 3)] == [25, 50, 100]
    assert [c[0] for c in refine.check_levels(s25, 2, finest=True)] == [12, 25]
    real = refine.element_counts
    monkeypatch.setattr(refine, "element_counts", lambda s: (max(real(s)[0], 6), real(s)[1]))
    with pytest.raises(InputError, match=r"cannot be refined by 2 from level 1 to 2 \(6 -> 6 powder"):
        refine.check_levels(scene(**{"fem.elements_powder": 8}), 3, finest=True, command="x")
