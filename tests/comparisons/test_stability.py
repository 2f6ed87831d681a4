"""``python -m comparisons stability`` (a few cases): outcomes, refusals up front, the time limit."""
import os
import time

import pytest

from comparisons import report as rep
from comparisons.cli import main
from comparisons.stability import study as stability
from comparisons.stability.time_limit import call_limited


def _sleep(seconds):
    time.sleep(seconds)
    return "woke"


def _raise(_):
    raise RuntimeError("bad thing")


def _die(_):
    os._exit(3)


def test_time_limit_kills_a_hanging_call_and_failures_come_back():
    t0 = time.perf_counter()
    status, value, wall = call_limited(_sleep, 30.0, 0.5)
    assert status == "time_limit" and wall < 5 and time.perf_counter() - t0 < 5
    assert call_limited(_sleep, 0.0, 10)[:2] == ("ok", "woke")
    status, value, _ = call_limited(_raise, None, 10)
    assert status == "failed" and "RuntimeError: bad thing" in value
    status, value, _ = call_limited(_die, None, 10)
    assert status == "died" and "exit code 3" in value


def test_model_name_carries_the_limit():
    from comparisons.sweeps.registry import load

    f = load(stability.model_target(12.5))
    assert f.__name__ == "limit_12p5"


def test_small_table(tmp_path, capsys):
    out = tmp_path / "s"
    code = main(["stability", "--out", str(out), "--powders", "AM", "--cases",
                 "p_m=10GPa,T=10ms explicit,step 1GPa", "--time-limit", "60", "--workers", "1",
                 "--no-progress"])
    err = capsys.readouterr().err
    assert code == 0, err
    prov, rows = rep.read_csv(out / "stability.csv")
    assert prov["time_limit_s"] == 60.0
    by = {r["case"]: r for r in rows}
    hard = by["p_m=10GPa"]
    # a 10 GPa pulse: both models reach zero porosity, the lumped one with an elastic impact; the FE's
    # unloaded density is then within 1e-3 of rho_max (docs/fem.md) and its energy balance closes
    assert hard["lumped_outcome"] == "zero_porosity" and float(hard["lumped_impact_speed"]) > 100
    assert hard["fem_outcome"] == "zero_porosity"
    assert float(hard["fem_rho_end"]) >= 3660.0 * (1 - 1e-3) - 1e-9
    assert abs(float(hard["fem_energy_residual"])) < 1e-2
    assert hard["lumped_finite"] == "true" and hard["fem_finite"] == "true"
    # a 10 ms pulse is refused for the explicit FE up front, with the reason; the lumped model runs
    slow = by["T=10ms explicit"]
    assert slow["fem_outcome"] == "refused" and "steps" in slow["fem_reason"]
    assert slow["lumped_outcome"] in ("rest", "creep") and "fem_steps" not in slow or not slow["fem_steps"]
    # a step pulse never returns to zero: the FE ends when motion has ceased, not by its cap
    assert by["step 1GPa"]["fem_outcome"] in ("rest", "zero_porosity")
    text = (out / "report.md").read_text()
    assert "refused: the FE run would need" in text and "60 s" in text


@pytest.mark.parametrize("args, what", [
    (["--time-limit", "0"], "--time-limit"), (["--cases", "nope"], "nope"), (["--powders", "XX"], "XX"),
])
def test_bad_input_is_one_error_line_and_exit_2(tmp_path, capsys, args, what):
    try:
        code = main(["stability", "--out", str(tmp_path / "s"), *args])
    except SystemExit as e:
        code = e.code
    err = capsys.readouterr().err
    lines = [ln for ln in err.splitlines() if ln.strip()]
    assert code == 2 and len(lines) == 1 and lines[0].startswith("error:") and what in lines[0], err


def test_the_trace_cases_sharp_rises_and_a_1ns_sampled_trace(tmp_path):
    """The study's traces (no run): the 1 ns sampled current trace of 10^5 points is written into
    the output directory once and read back whole; its noise does not count as a rise (its
    pressure's fastest rise by half the peak is its first hump's, ~T/6); a 1 ns rise under the
    implicit FE is refused up front, naming the rise; a 100 ns one gets a step of 12.5 ns."""
    from comparisons.stability.runs import fem_plan
    from lumped.pulse import rise_time

    names = ["table 1ns rise implicit", "table 100ns rise implicit", "current 1ns x 1e5"]
    cases, _ = stability.build_cases(["AM"], names, tmp_path)
    by = {c.axes["case"]: c for c in cases}
    path = tmp_path / stability.SAMPLED_FILE
    assert path.is_file() and by["current 1ns x 1e5"].scene is not None
    load = by["current 1ns x 1e5"].scene.pulse.load()
    assert load.tau.size == 100_000 and load.T * load.tau[1] == pytest.approx(1e-9, rel=1e-6)
    assert rise_time(load) == pytest.approx(load.T / 6, rel=0.15)
    stamp = path.stat().st_mtime_ns
    assert stability.trace_pulse("sampled", tmp_path)["file"] == str(path.resolve())
    assert path.stat().st_mtime_ns == stamp
    plan, why = fem_plan(by["table 1ns rise implicit"].scene)
    assert plan is None and "fastest rise" in why and "0.5 ns" in why
    plan, why = fem_plan(by["table 100ns rise implicit"].scene)
    assert why is None and plan.integrator == "implicit" and plan.estimate.dt == pytest.approx(12.5e-9)
