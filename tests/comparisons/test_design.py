"""``python -m comparisons design``: the FE-verified inverse design.

The answer is checked by an independent ``fem run`` at the returned amplitude (its unloaded
``rho_end`` within ``--tol`` of the target), on the default scene and on one without a shell,
where the lumped design is several percent off; ``--below-threshold`` never returns a pulse at
which ``fem run`` reaches zero porosity; unreachable targets are refused naming why (exit 2 for
bad input, 1 for a search that fails). The search itself on synthetic ``rho_end(p_m)`` curves.
"""
import json
import math
import subprocess
import sys
from pathlib import Path
from types import SimpleNamespace

import pytest

from comparisons import report as rep
from comparisons.design import FeDesign
from comparisons.design.search import closest, secant
from helpers import ROOT

SCENE = str(ROOT / "scenes" / "default.toml")
NO_SHELL = "geometry.shell_radius=0.01"  # = powder_radius: no shell
KEYS = ["p_m_lumped", "p_m_fem", "period", "rho_target", "rho_fem", "rho_fem_err", "rho_lumped_at_p_m_fem",
        "fem_evaluations", "converged", "reachable", "theta_min", "theta_max", "max_tension", "scale_lumped",
        "scale_fem"]


def cli(*args, timeout=600):
    return subprocess.run([sys.executable, "-m", "comparisons", *map(str, args)], cwd=ROOT,
                          capture_output=True, text=True, timeout=timeout)


def fem_run(*sets):
    sets = [a for s in sets for a in ("--set", s)]
    r = subprocess.run([sys.executable, "-m", "fem", "run", SCENE, "--json", *sets], cwd=ROOT,
                       capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stderr
    return json.loads(r.stdout)


def design(tmp_path, *args):
    r = cli("design", SCENE, "--out", tmp_path, "--json", *args)
    out = json.loads(r.stdout) if r.stdout.strip() else None
    return r, out


# -- the search on synthetic curves (no FE) -------------------------------------------------------------
def _search(curve, target, *, slope, below=False, stop=2.5e-4, max_runs=12, p0=1.0e9, rho_max=3660.0):
    d = FeDesign(rho_target=target, period=None, tol=1e-3, lumped=None, below_threshold=below,
                 rho_max=rho_max)
    d.runs = SimpleNamespace(evaluations=1)

    def evaluate(p, k):
        d.runs.evaluations += 1
        rho, zero = curve(p)
        d.history.append(SimpleNamespace(p_m=p, rho=rho, zero=zero, mesh=k, point=None))

    evaluate(p0, 0)
    d.runs.evaluations -= 1  # the start is the design's first run
    return d, secant(d, evaluate, 0, slope, stop, max_runs)


def saturating(p, rho0=1675.0, rho_max=3660.0, p_s=0.6e9):
    return rho_max - (rho_max - rho0) * math.exp(-p / p_s), False


@pytest.mark.parametrize("slope_factor", [0.3, 1.0, 3.0])
def test_secant_reaches_the_target_from_a_wrong_first_slope(slope_factor):
    # the lumped model's slope may be off by a factor of a few: the secant recovers in a few runs
    target = 3000.0
    p0 = 0.5e9
    true_slope = (saturating(p0 * 1.001)[0] - saturating(p0 * 0.999)[0]) / (0.002 * p0)
    d, status = _search(saturating, target, slope=slope_factor * true_slope, p0=p0)
    assert status is None
    assert abs(d.history[-1].rho / target - 1) <= 2.5e-4
    assert d.runs.evaluations <= 6
    p_exact = -0.6e9 * math.log((3660.0 - target) / (3660.0 - 1675.0))
    assert d.history[-1].p_m == pytest.approx(p_exact, rel=2.5e-3)


def test_secant_below_threshold_never_answers_with_zero_porosity():
    # zero porosity from p_t on, where the curve is still below the target: unreachable below the threshold
    p_t = 1.2e9

    def curve(p):
        return (3660.0 * (1 - 1e-3), True) if p >= p_t else saturating(p)

    target = 3620.0  # saturating(p_t) = 3600.4 < target
    d, status = _search(curve, target, slope=1e-7, below=True, max_runs=40)
    assert status == "threshold"
    assert not closest(d, 0).zero and closest(d, 0).p_m < p_t
    assert any(h.zero for h in d.history)  # it did probe the threshold
    # without the flag the zero-porosity run is an answer like any other (within the band)
    d, status = _search(curve, 3657.0, slope=1e-7, below=False, max_runs=40)
    assert status is None and d.history[-1].zero


def test_secant_names_a_jump_and_running_out_of_runs():
    def step(p):
        return (2990.0 if p < 0.7e9 else 3010.0), False

    d, status = _search(step, 3000.0, slope=1e-7, p0=0.5e9, max_runs=60)
    assert status == "jump"
    lo = max(h.p_m for h in d.history if h.rho < 3000.0)
    hi = min(h.p_m for h in d.history if h.rho > 3000.0)
    assert lo < 0.7e9 <= hi and hi / lo - 1 <= 1e-4
    d, status = _search(saturating, 3000.0, slope=1e-9, p0=0.2e9, max_runs=3)  # a far start, 3 runs
    assert status == "runs" and d.runs.evaluations == 3


def test_target_in_the_mesh_offset_of_the_zero_porosity_band_is_refused_at_once():
    # the mesh's runs end at zero porosity at rho_max (1 - 1e-3) of their raw density: a target that
    # plus the mesh's offset reaches it cannot be met below the threshold on that mesh
    d = FeDesign(rho_target=3655.0, period=None, tol=1e-3, lumped=None, below_threshold=True, rho_max=3660.0)
    d.runs = SimpleNamespace(evaluations=1)
    d.history.append(SimpleNamespace(p_m=1e9, rho=3600.0, zero=False, mesh=0, point=None))
    assert secant(d, None, 0, 1e-7, 2.5e-4, 12, offset=2.0) == "threshold"


# -- the design against independent FE runs --------------------------------------------------------------
def test_default_scene_design_meets_the_target_in_fem_run(tmp_path):
    r, out = design(tmp_path, "--density", "3000")
    assert r.returncode == 0, r.stderr
    assert list(out) == KEYS
    assert out["converged"] and out["reachable"]
    assert out["fem_evaluations"] <= 8
    assert out["theta_min"] < out["theta_max"] and out["max_tension"] > 0
    fe = fem_run(f"pulse.amplitude={out['p_m_fem']!r}")  # an independent run of the scene at the answer
    assert abs(fe["rho_end"] / 3000.0 - 1) <= 1e-3
    assert fe["rho_end"] == pytest.approx(out["rho_fem"], abs=3 * out["rho_fem_err"] + 1e-9 * 3000)
    # the lumped pulse itself misses the target in the FE (the correction is real, if small here)
    fe_l = fem_run(f"pulse.amplitude={out['p_m_lumped']!r}")
    assert abs(fe_l["rho_end"] / 3000.0 - 1) > 1e-3
    prov, rows = rep.read_csv(tmp_path / "design.csv")
    assert prov["result"]["p_m_fem"] == out["p_m_fem"] and len(rows) == out["fem_evaluations"]
    assert (tmp_path / "report.md").exists() and (tmp_path / "design_rho_pm.png").exists()


def test_no_shell_design_corrects_a_lumped_design_several_percent_off(tmp_path):
    r, out = design(tmp_path, "--density", "3g/cm3", "--set", NO_SHELL)
    assert r.returncode == 0, r.stderr
    assert out["converged"] and out["fem_evaluations"] <= 8
    fe = fem_run(f"pulse.amplitude={out['p_m_fem']!r}", NO_SHELL)
    assert abs(fe["rho_end"] / 3000.0 - 1) <= 1e-3
    # the lumped model is several percent off at the FE's answer, and so was its own pulse in the FE
    assert out["rho_lumped_at_p_m_fem"] / 3000.0 - 1 > 0.03
    assert out["p_m_fem"] / out["p_m_lumped"] - 1 > 0.05


def test_below_threshold_never_a_pulse_at_which_fem_run_reaches_zero_porosity(tmp_path):
    mesh = "fem.elements_powder=80"  # a cheaper mesh (error still below the tolerance's quarter)
    r, out = design(tmp_path, "--density", "3.655g/cm3", "--below-threshold", "--set", mesh)
    assert r.returncode in (0, 1), r.stderr
    fe = fem_run(f"pulse.amplitude={out['p_m_fem']!r}", mesh)
    assert not fe["reached_zero"] and fe["ended_by"] != "zero_porosity"
    if r.returncode == 0:
        assert abs(fe["rho_end"] / 3655.0 - 1) <= 1e-3


# -- refusals ----------------------------------------------------------------------------------------------
@pytest.mark.parametrize("density, why", [("1000", "at or below the loose density"),
                                          ("1.6g/cm3", "at or below the loose density"),
                                          ("3.66g/cm3", "at or above the full density"),
                                          ("4000", "at or above the full density"),
                                          ("three", "must be a number"),
                                          ("3 furlongs", "unknown unit"),
                                          ("3g/cm3 --period auto --set pulse.shape=step", "step")])
def test_bad_targets_are_bad_input(tmp_path, density, why):
    density, *more = density.split(" --")
    more = [a for m in more for a in ("--" + m).split(" ", 1)]
    out = tmp_path / "out"
    r = cli("design", SCENE, "--density", density, "--out", out, *more)
    assert r.returncode == 2
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error:") and why in lines[0], lines
    assert not out.exists()  # refused before anything is written (its --out not even made)


@pytest.mark.parametrize("args, why", [
    (["--density", "3.6565g/cm3", "--below-threshold"], "zero-porosity band"),  # FE ends there: no runs
    (["--density", "3000", "--tol", "1e-5", "--set", "fem.elements_powder=16"], "mesh error"),
    (["--density", "3000", "--max-runs", "4", "--set", NO_SHELL, "--set", "fem.elements_powder=40",
      "--tol", "1e-2"], "--max-runs"),
])
def test_searches_that_fail_exit_1_naming_why(tmp_path, args, why):
    r, out = design(tmp_path, *args)
    assert r.returncode == 1
    lines = r.stderr.strip().splitlines()
    assert lines[-1].startswith("error:") and why in lines[-1]
    assert list(out) == KEYS and not (out["converged"] and out["reachable"])
    assert (tmp_path / "report.md").exists()


def test_period_auto_corrects_the_amplitude_at_the_lumped_optimum_and_scans_the_fe(tmp_path):
    mesh = "fem.elements_powder=40"
    r, out = design(tmp_path, "--density", "3000", "--period", "auto", "--tol", "5e-3", "--set", mesh)
    assert r.returncode == 0, r.stderr
    assert list(out) == KEYS + ["period_fem", "rho_fem_at_period_fem"]
    lum = subprocess.run([sys.executable, "-m", "lumped", "design", SCENE, "--density", "3000", "--period",
                          "auto", "--json"], cwd=ROOT, capture_output=True, text=True, timeout=300)
    assert out["period"] == pytest.approx(json.loads(lum.stdout)["period"], rel=1e-9)  # the lumped optimum
    fe = fem_run(f"pulse.amplitude={out['p_m_fem']!r}", f"pulse.period={out['period']!r}", mesh)
    assert abs(fe["rho_end"] / 3000.0 - 1) <= 5e-3
    # the line search brackets the FE's densest period, which is at least as dense as the lumped optimum
    assert 0.8 * out["period"] <= out["period_fem"] <= 1.25 * out["period"]
    assert out["rho_fem_at_period_fem"] >= out["rho_fem"] - out["rho_fem_err"]


def test_points_without_a_store_keep_a_temporary_one_of_their_own():
    """``fe_design(..., store_path=None)`` from Python: its FE points go to a temporary store that
    lives as long as the result and is removed with it (nothing left behind)."""
    import gc

    import fem
    from comparisons.design.runs import FemPoints, mesh

    scene = fem.load_scene(SCENE, {"fem.elements_powder": 8, "pulse.cycles": 1})
    runs = FemPoints(scene)
    pt = runs.one(0.5e9, None, mesh(scene, 1.0), "check")
    again = runs.one(0.5e9, None, mesh(scene, 1.0), "check")  # the same point: counted once
    assert 2000.0 < pt.rho_end < 3660.0 and again is pt and runs.ran == 1
    store = Path(runs.store_path)
    assert store.exists() and store.parent.name.startswith("pulsecompact-points-")
    del runs
    gc.collect()
    assert not store.parent.exists()
