"""Estimates that count what runs cost, not how many there are: a lumped run's steps grow as the
period leaves the motion's inertial time (lumped.cost), so the design's and the chart's estimates
weigh each run by it and refuse, before anything runs or is written, searches that would take
hours (``design --period-rtol 1e-300`` looped without end; ``design-chart --periods 1e-9s,1e6s``
ran past 120 s); an FE run's output is estimated from the frames it writes and refused above
--max-output (``fem.output_every = 1`` wrote 880 MB)."""
import time

import pytest

from helpers import ROOT, make_fem_scene, make_scene
from lumped.cost import run_steps
from lumped.sections import inertial_time
from lumped.solver import Prepared

SCENE = str(ROOT / "scenes" / "default.toml")


@pytest.mark.parametrize("ratio", [3e-5, 1e-2, 1.0, 30.0, 3e3])
@pytest.mark.parametrize("p_m, kw", [(0.3e9, {}), (2e9, {"r_m": 0.0, "R_c0": 20e-3})])
def test_the_run_cost_model_is_an_upper_estimate_of_the_steps_taken(ratio, p_m, kw):
    sc = make_scene(**kw)
    T = ratio * inertial_time(sc.geometry.powder_radius, sc.powder.rho0, p_m)
    P = Prepared(sc)
    P.run(P.at(p_m, T))
    assert 0 < P.steps <= run_steps(sc, p_m, T), (P.steps, run_steps(sc, p_m, T))
    assert P.steps >= run_steps(sc, p_m, T) / 30.0  # and not far above it


@pytest.mark.parametrize("args, words", [
    (["design", SCENE, "--density", "3g/cm3", "--period", "auto", "--period-rtol", "1e-300"],
     "argument --period-rtol: must be at least 1e-05"),
    (["design", SCENE, "--density", "3g/cm3", "--period", "auto", "--period-range", "1e-9s,1e3s"],
     "the period search is estimated at"),
    (["design-chart", SCENE, "--densities", "3g/cm3", "--periods", "1e-9s,1e6s", "--out", "OUT"],
     "the design chart is estimated at"),
    (["design-chart", SCENE, "--densities", "3g/cm3", "--periods", "1e-12s,1e-3s", "--out", "OUT"],
     "step limit"),
])
def test_design_searches_that_cost_hours_are_refused_before_they_start(args, words, tmp_path, capsys):
    from lumped.cli import main

    args = [str(tmp_path / "out") if a == "OUT" else a for a in args]
    t0 = time.perf_counter()
    try:
        code = main(args)
    except SystemExit as exit_:
        code = exit_.code
    err = capsys.readouterr().err
    assert code == 2 and err.count("\n") == 1 and words in err, err
    assert time.perf_counter() - t0 < 5.0 and not (tmp_path / "out").exists()


def test_the_default_chart_and_period_search_are_within_the_limit():
    from lumped.design import MAX_RUNS, optimum_runs
    from lumped.design_chart import estimated_runs

    sc = make_scene()
    assert estimated_runs(61, 1, 1e-6, scene=sc) < MAX_RUNS / 4
    assert optimum_runs(sc, (1e-6, 1e-3), 1e-6) < MAX_RUNS / 4


def test_the_fe_output_is_estimated_and_refused_above_the_limit(tmp_path):
    """The estimate of the bytes written bounds what a run writes (and is near it); above
    --max-output the run is refused before anything is written."""
    import fem
    from base.errors import InputError
    from fem.plan import estimate

    small = {"fem": {"elements_powder": 20, "elements_shell": 4, "output_every": 20}}
    sc = make_fem_scene()
    from lumped.scene import with_overrides

    sc = with_overrides(sc, {f"fem.{k}": v for k, v in small["fem"].items()})
    est = estimate(sc)
    fem.run(sc, out=tmp_path / "r")
    written = sum(f.stat().st_size for f in (tmp_path / "r").iterdir())
    assert 0.5 * est.output_expected < written < 1.5 * est.output_expected, (written, est)
    with pytest.raises(InputError, match=r"--max-output 0\.001 MB"):
        fem.run(sc, out=tmp_path / "s", max_output=1e3)
    assert not (tmp_path / "s").exists()
