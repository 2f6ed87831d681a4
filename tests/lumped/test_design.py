"""Inverse design (lumped.design, lumped.design_chart): the pulse for a target end density."""
import json
import math
import subprocess
import sys

import numpy as np
import pytest

from helpers import ROOT
from lumped import path
from lumped.cli import main
from lumped.design import (
    MONOTONE_RTOL,
    CountedRuns,
    DesignError,
    amplitude_for,
    optimal_pulse,
    parse_density,
    parse_period,
)
from lumped.design_chart import make_chart, read_csv
from lumped.scene import load_scene, with_overrides
from lumped.solver import Prepared, solve
from lumped.threshold import p_m0
from lumped.uniform import R_of_theta

US = 1e-6


@pytest.fixture(scope="module")
def scene():
    return load_scene(ROOT / "scenes" / "default.toml")


@pytest.fixture(scope="module")
def prepared(scene):
    return Prepared(scene)


def test_design_inverts_solve(scene, prepared):
    """Design at the default scene's own rho_end gives back its 0.5 GPa, to the density tolerance
    divided by the local slope d ln rho_end / d ln p_m (measured here from two solves)."""
    rho = solve(scene).rho_end
    up = solve(with_overrides(scene, {"pulse.amplitude": 0.505e9})).rho_end
    down = solve(with_overrides(scene, {"pulse.amplitude": 0.495e9})).rho_end
    slope = math.log(up / down) / math.log(0.505 / 0.495)
    assert 0.1 < slope < 1.0
    for rtol in (1e-6, 1e-3):
        d = amplitude_for(scene, rho, rtol=rtol, prepared=prepared)
        assert d.reachable and d.ended_by == "rest" and d.period == scene.pulse.period
        assert abs(d.rho_end / rho - 1.0) <= rtol
        assert abs(d.p_m / 0.5e9 - 1.0) <= 1.05 * rtol / slope
        assert d.p_m0 == pytest.approx(1.11e9, rel=0.01) and d.margin == pytest.approx(d.p_m0 / d.p_m - 1.0)
    # and solve at the designed amplitude gives the target
    again = solve(with_overrides(scene, {"pulse.amplitude": d.p_m})).rho_end
    assert abs(again / rho - 1.0) <= 1e-3


@pytest.mark.parametrize("overrides", [
    {"powder.name": "alpha-AM", "pulse.amplitude": 1.2e9, "pulse.period": 21e-6},
    {"geometry.rod_radius": 0.0, "geometry.shell_radius": 0.01},  # nothing resists at the start
    {"pulse.cycles": 1, "pulse.amplitude": 0.8e9},
    {"pulse.shape": "step", "pulse.amplitude": 1.2e9},
])
def test_design_inverts_solve_on_other_scenes(scene, overrides):
    s = with_overrides(scene, overrides)
    rho = solve(s).rho_end
    assert s.powder.rho0 * 1.01 < rho < s.powder.rho_max * 0.999
    d = amplitude_for(s, rho)
    assert d.reachable and abs(d.rho_end / rho - 1) <= 1e-6 and d.margin > 0
    assert d.p_m == pytest.approx(s.pulse.amplitude, rel=1e-4)


def test_rho_end_monotone_in_amplitude_up_to_the_threshold(scene, prepared):
    """What the root search relies on: at fixed T, rho_end rises monotonically from the loose density
    (below the start resistance nothing moves) to rho_max, continuously at p_m0 from below; above it,
    rho_max. Periods with one stop (29 us), many periods before the stop (3 us) and several stops (200 us)."""
    runs = CountedRuns(scene, prepared)
    pw = scene.powder
    for T in (3 * US, 29 * US, 200 * US):
        p0 = p_m0(scene, T=T, rtol=1e-7, prepared=prepared)
        ps = np.geomspace(0.5 * runs.p_start, p0 * (1 - 1e-6), 300)
        rho = np.array([runs.end(p, T)[0] for p in ps])
        assert rho[0] == pytest.approx(pw.rho0, rel=1e-12)
        assert np.all(np.diff(rho) >= -MONOTONE_RTOL * rho[1:]), T
        assert rho[-1] > pw.rho_max * (1 - 1e-6) and rho[-1] < pw.rho_max
        assert runs.end(p0 * 1.001, T) == (pw.rho_max, "zero_porosity")


def test_optimal_pulse_is_a_minimum(scene, prepared):
    o = optimal_pulse(scene, 3200.0, prepared=prepared)
    assert o.reachable and not o.at_bound and o.monotone
    lo, hi = o.period_bracket
    assert lo <= o.period <= hi and hi / lo - 1 <= 1.001e-3
    assert 30 * US < o.period < 50 * US and o.p_m < o.p_m0
    for f in (0.98, 1.02):  # neighbours in T need more amplitude
        assert amplitude_for(scene, 3200.0, period=o.period * f, prepared=prepared).p_m > o.p_m
    # and nothing on a fine scan of the basin needs less (a global, not only local, check there)
    scan = [amplitude_for(scene, 3200.0, period=T, rtol=1e-9, prepared=prepared).p_m
            for T in np.geomspace(10 * US, 150 * US, 80)]
    assert min(scan) >= o.p_m * (1 - 1e-7)


def test_optimum_near_full_density_is_the_minimum_of_the_threshold(scene, prepared):
    """As the target approaches rho_max, the least amplitude approaches the minimum of p_m0(T) of
    Fig. 1 (published: ~1.11 GPa at ~29 us for AM), from below."""
    o = optimal_pulse(scene, 3659.99, prepared=prepared)  # 2.7e-6 below rho_max
    assert o.reachable and 0 < o.margin < 0.01
    assert o.period == pytest.approx(29 * US, abs=2 * US) and o.p_m0 == pytest.approx(1.11e9, rel=0.01)


def test_below_threshold_never_at_or_above_p_m0(scene, prepared):
    pw = scene.powder
    for T in (3 * US, 29 * US, 200 * US):
        for rho in (2600.0, 3500.0, 3659.9, 3659.9999):
            d = amplitude_for(scene, rho, period=T, below_threshold=True, prepared=prepared)
            assert d.p_m < d.p_m0 and d.margin > 0 and d.ended_by != "zero_porosity", (T, rho)
            assert not prepared.result(prepared.at(d.p_m, T)).reached_zero
    o = optimal_pulse(scene, 3659.99, below_threshold=True, prepared=prepared)
    assert o.reachable and o.p_m < o.p_m0 and o.rho_end < pw.rho_max


def test_below_threshold_unreachable_reports_the_densest_below(scene, prepared):
    """A target between the densest end state below the threshold and rho_max, asked to a tolerance
    finer than that gap: not reachable below the threshold; the densest below it is reported."""
    T = scene.pulse.period
    p0 = p_m0(scene, rtol=1e-7, prepared=prepared)
    runs = CountedRuns(scene, prepared)
    densest = runs.end(p0 / (1 + 1e-7), T)[0]
    gap = scene.powder.rho_max - densest
    assert 0 < gap < 1e-6 * scene.powder.rho_max
    target, rtol = densest + gap / 2, gap / 8 / scene.powder.rho_max
    d = amplitude_for(scene, target, below_threshold=True, rtol=rtol, prepared=prepared)
    assert not d.reachable and d.p_m < d.p_m0 and d.rho_end < target
    assert d.rho_end >= densest * (1 - 1e-12) and "below the threshold" in d.message
    free = amplitude_for(scene, target, rtol=rtol, prepared=prepared)  # in the jump at p_m0 either way
    assert not free.reachable


def test_unreachable_within_p_max_is_reported(scene):
    """A single 1 us hump cannot compact to 3.2 g/cm^3 with 5 GPa (it needs ~12.6 GPa)."""
    short = with_overrides(scene, {"pulse.cycles": 1, "pulse.period": 1e-6})
    d = amplitude_for(short, 3200.0, p_max=5e9)
    assert not d.reachable and d.p_m == 5e9 and d.rho_end < 3200.0 and d.p_m0 is None and d.margin is None
    assert d.rho_end == solve(with_overrides(short, {"pulse.amplitude": 5e9})).rho_end
    assert "up to" in d.message


def test_creep_answers_are_the_quasi_static_amplitude(scene, prepared):
    """An endless train never ends below the quasi-static density at p_m, so the amplitude needed at
    any period is at most the resistance p_el + p_c,el at the target; short periods at low targets
    end by creep, exactly there."""
    g, pw = scene.geometry, scene.powder
    for rho in (1800.0, 3200.0):
        R = R_of_theta(1.0 - rho / pw.rho_max, g.rod_radius, g.powder_radius, pw.theta0)
        p_qs = path.path_resistance(R, prepared.par)
        for T in (1 * US, 29 * US, 1000 * US):
            d = amplitude_for(scene, rho, period=T, prepared=prepared)
            assert d.p_m <= p_qs * (1 + 1e-6), (rho, T)
            if d.ended_by == "creep":
                assert d.p_m == pytest.approx(p_qs, rel=1e-6)
    assert amplitude_for(scene, 1800.0, period=1 * US, prepared=prepared).ended_by == "creep"


def test_time_capped_runs_are_never_an_answer(scene):
    """A run stopped by the time cap raises (one T) or is skipped with the reason (period search)."""
    capped = Prepared(scene, max_periods=10)  # 1 us periods: the first motion lasts longer than 10 of them
    with pytest.raises(DesignError, match="time cap"):
        amplitude_for(scene, 3200.0, period=1 * US, prepared=capped)
    o = optimal_pulse(scene, 3200.0, prepared=capped)
    assert o.reachable and "skipped (time cap)" in o.message and o.period > 10 * US


def test_bad_targets_are_refused(scene):
    pw = scene.powder
    for rho in (pw.rho0, 0.99 * pw.rho0, pw.rho_max, 4000.0, math.nan, math.inf):
        with pytest.raises(ValueError):
            amplitude_for(scene, rho)
        with pytest.raises(ValueError):
            optimal_pulse(scene, rho)
    with pytest.raises(ValueError, match="step"):
        optimal_pulse(with_overrides(scene, {"pulse.shape": "step"}), 3200.0)
    assert parse_density("3.2g/cm3") == pytest.approx(3200.0) and parse_density(" 3.2 g/cm^3 ") == 3200.0
    assert parse_density("3200") == 3200.0 and parse_density("3200kg/m^3") == 3200.0
    assert parse_period("29us") == pytest.approx(29e-6) and parse_period("2.9e-5") == 2.9e-5
    for text in ("abc", "3.2 g/l", "", "-3", "0", "nan", "3.2g/cm3/s", "1e999"):
        with pytest.raises(ValueError):
            parse_density(text)


@pytest.mark.parametrize("args", [
    ["--density", "3.2"],  # kg/m^3: below the loose density (with a hint)
    ["--density", "1.5g/cm3"],
    ["--density", "3.66g/cm3"],  # rho_max
    ["--density", "4g/cm3"],
    ["--density", "three"],
    ["--density", "3.2g/l"],
    ["--density", "3200", "--period", "29xs"],
    ["--density", "3200", "--period", "auto", "--period-range", "1ms,1us"],
    ["--density", "3200", "--period", "auto", "--set", "pulse.shape=step"],
    ["--density", "3200", "--rtol", "0"],  # argparse's own check
])
def test_cli_refuses_bad_input_with_one_error_line(args, capsys):
    try:
        code = main(["design", str(ROOT / "scenes" / "default.toml"), *args])
    except SystemExit as exit_:  # argparse errors exit from the parser
        code = exit_.code
    assert code == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("error: ")


def test_cli_design_json_keys_and_unreachable_exit_0(capsys):
    run = [sys.executable, "-m", "lumped", "design", "scenes/default.toml", "--json"]
    p = subprocess.run([*run, "--density", "3.2g/cm3"], capture_output=True, text=True, cwd=ROOT)
    assert p.returncode == 0, p.stderr
    out = json.loads(p.stdout)
    assert list(out) == ["p_m", "period", "rho_end", "p_m0", "margin", "reachable", "evaluations", "scale",
                         "validity"]  # docs
    assert out["scale"] is None  # a sin2 pulse has no trace to scale
    assert out["reachable"] is True and out["period"] == 29e-6
    assert abs(out["rho_end"] / 3200 - 1) <= 1e-6
    assert out["margin"] == pytest.approx(out["p_m0"] / out["p_m"] - 1)
    # within 1e-9 of rho_max, asked to 1e-11: below the threshold the end density stops ~3e-9 short
    assert main(["design", str(ROOT / "scenes" / "default.toml"), "--json", "--density", "3659.999995",
                 "--rtol", "1e-11", "--below-threshold"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["reachable"] is False and out["p_m"] < out["p_m0"] and out["rho_end"] < 3659.999995


def test_chart_csv_reproduces_solve(scene, tmp_path):
    periods = np.geomspace(10 * US, 100 * US, 5)
    csv_path, png_path = make_chart(scene, [2600.0, 3200.0], tmp_path, periods=periods)
    prov = json.loads(csv_path.read_text().splitlines()[0].removeprefix("# provenance: "))
    assert prov["what"] == "design chart" and prov["source"]["file"].endswith("default.toml")
    assert prov["source"]["sha256"] == scene.hash() and prov["source"]["scene"] == scene.to_dict()
    assert all(prov["versions"][k] for k in ("numpy", "scipy", "pulsecompact")) and prov["date"].endswith("Z")
    rows = read_csv(csv_path)
    lines = [r for r in rows if r["kind"] == "line"]
    assert len(lines) == 10 and all(r["reachable"] for r in lines)
    assert len([r for r in rows if r["kind"] == "threshold"]) == 5
    for r in lines[::3]:
        s = with_overrides(scene, {"pulse.amplitude": r["p_m_Pa"], "pulse.period": r["T_s"]})
        assert abs(solve(s).rho_end / r["rho_target_kg_m3"] - 1) <= 1e-6
        assert r["p_m0_Pa"] == pytest.approx(p_m0(scene, T=r["T_s"], rtol=1e-7), rel=1e-6)
    for r in (r for r in rows if r["kind"] == "optimum"):  # the optimum lies below its line's points
        same = [x["p_m_Pa"] for x in lines if x["rho_target_kg_m3"] == r["rho_target_kg_m3"]]
        assert r["p_m_Pa"] <= min(same)
    png = png_path.read_bytes()
    assert png[:8] == b"\x89PNG\r\n\x1a\n" and len(png) > 20000


def test_chart_skips_time_capped_points_with_the_reason(scene):
    from lumped.design_chart import chart_data

    rows = chart_data(scene, [3200.0], [1 * US, 29 * US], prepared=Prepared(scene, max_periods=10))
    line = {r["T_s"]: r for r in rows if r["kind"] == "line"}
    assert line[1 * US]["reachable"] is False and "time cap" in line[1 * US]["note"]
    assert "p_m_Pa" not in line[1 * US]
    assert line[29 * US]["reachable"] and line[29 * US]["p_m_Pa"] > 0


def test_cli_time_capped_run_is_a_failed_run(monkeypatch, capsys):
    """Exit 1 with one ``error:`` line (a failed run), not an answer."""
    import lumped.amplitude

    monkeypatch.setattr(lumped.amplitude, "Prepared", lambda s: Prepared(s, max_periods=10))
    scene_file = str(ROOT / "scenes" / "default.toml")
    assert main(["design", scene_file, "--density", "3200", "--period", "1us"]) == 1
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("error: ") and "time cap" in err[0]


@pytest.mark.parametrize("args", [["--densities", "2.6,2.9"], ["--densities", "3200,x"],
                                  ["--densities", "3200", "--periods", "1us"],
                                  ["--densities", "3200", "--points", "1"]])
def test_cli_chart_refuses_bad_input_with_one_error_line(args, tmp_path, capsys):
    try:
        code = main(["design-chart", str(ROOT / "scenes" / "default.toml"), "--out", str(tmp_path), *args])
    except SystemExit as exit_:  # refused by the argument's type (argparse)
        code = exit_.code
    assert code == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("error: ")
    assert not list(tmp_path.iterdir())  # nothing written


@pytest.mark.parametrize("args", [["--densities", "3200", "--points", "100000"],
                                  ["--densities", ",".join(str(2000 + 10 * k) for k in range(150)),
                                   "--points", "61"],
                                  ["--densities", "3200", "--points", "5000", "--rtol", "1e-12"]])
def test_cli_chart_estimates_its_runs_and_refuses_beyond_the_limit_before_writing(args, tmp_path, capsys):
    """--points 100000 ran for hours: the chart's lumped runs are estimated from every option that
    drives them (periods, densities, --rtol) and refused above --max-runs, before --out exists."""
    out = tmp_path / "chart"
    assert main(["design-chart", str(ROOT / "scenes" / "default.toml"), "--out", str(out), *args]) == 2
    err = capsys.readouterr().err
    assert err.startswith("error: the design chart is estimated at") and "--max-runs" in err, err
    assert err.count("\n") == 1 and not out.exists()


def test_chart_run_estimate_bounds_the_runs_made(monkeypatch):
    """estimated_runs is an upper estimate: the runs a chart makes (counted) stay below it."""
    import lumped.amplitude
    from lumped.design_chart import chart_data, estimated_runs

    made = []
    real = lumped.amplitude.CountedRuns.__init__

    def counting(self, *a, **k):
        real(self, *a, **k)
        made.append(self)
    monkeypatch.setattr(lumped.amplitude.CountedRuns, "__init__", counting)
    scene = load_scene(ROOT / "scenes" / "default.toml")
    for n, dens, rtol in ((6, [2500.0], 1e-6), (8, [2500.0, 3000.0, 3400.0], 1e-8)):
        made.clear()
        chart_data(scene, dens, np.geomspace(1e-6, 1e-3, n), rtol=rtol)
        runs = sum(r.count for r in made)
        assert 0 < runs <= estimated_runs(n, len(dens), rtol), (n, runs)
