"""FE runs under misuse: interruption by real signals, concurrent writers, a killed run,
failed runs beside good results, runs refused up front by their estimate."""
import json
import signal
import subprocess
import sys
import time
import tracemalloc

import meshio
import pytest

from base.errors import InputError
from fem import run
from fem.cli import main
from fem.cost import BYTES_PER_ELEMENT
from fem.model import build_model
from fem.plan import estimate
from fem.settings import load_scene
from fem.solver import integrate
from helpers import ROOT
from lumped.solver import solve as lumped_solve

SMALL = {"fem.elements_powder": 20, "fem.elements_shell": 3}
SMALL_ARGS = ["--set", "fem.elements_powder=20", "--set", "fem.elements_shell=3"]


def _start(args):
    """A ``python -m fem`` subprocess that prints 'go' once imported and compiled (a small run
    first: a signal during numba's compilation is numba's business, not the run's)."""
    code = ("import sys, fem, fem.cli as c; from fem.settings import load_scene; "
            "fem.run(load_scene('scenes/default.toml', {'fem.elements_powder': 10, 'fem.elements_shell': 2, "
            "'fem.t_max': 2e-6})); "
            f"print('go', flush=True); sys.exit(c.main({list(args)!r}))")
    p = subprocess.Popen([sys.executable, "-c", code], cwd=ROOT, stdout=subprocess.PIPE,
                         stderr=subprocess.PIPE, text=True)
    assert p.stdout.readline().strip() == "go"
    return p


def _readable(d):
    """The result in ``d`` is whole: the XDMF series has every frame summary.json lists, and its
    last frame is at ``t_end``."""
    summary = json.loads((d / "summary.json").read_text())
    with meshio.xdmf.TimeSeriesReader(str(d / "result.xdmf")) as rd:
        pts, _ = rd.read_points_cells()
        assert rd.num_steps == len(summary["times"]) >= 1
        t, pd, cd = rd.read_data(rd.num_steps - 1)
    assert t == pytest.approx(summary["t_end"])
    assert pts[:, 0].min() > 0 and cd["rho"][0].min() > 0 and (pd["u"] != 0).any()
    return summary


def _wait_for_frames(d_partial_glob, parent, timeout=60):
    t0 = time.monotonic()
    while time.monotonic() - t0 < timeout:
        hits = list(parent.glob(d_partial_glob))
        if hits and (hits[0] / "result.h5").exists() and (hits[0] / "result.h5").stat().st_size > 50_000:
            return hits[0]
        time.sleep(0.1)
    raise AssertionError("the run wrote no frames")


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM])
def test_ctrl_c_and_sigterm_leave_a_readable_interrupted_result(tmp_path, sig):
    """Ctrl-C, and SIGTERM the same way (it used to end the run at once: exit 143, no message, the
    frames left in a hidden partial directory)."""
    d = tmp_path / "res"
    p = _start(["run", "scenes/default.toml", "--out", str(d), "--set", "fem.output_every=50"])
    try:
        _wait_for_frames(".res.partial-*", tmp_path)
        p.send_signal(sig)
        _, err = p.communicate(timeout=60)
    finally:
        if p.poll() is None:
            p.kill()
    assert p.returncode == 130 and "Traceback" not in err and err.count("\n") == 1, err
    assert err.startswith("interrupted") and str(d) in err
    summary = _readable(d)
    assert summary["ended_by"] == "interrupted" and 0 < summary["t_end"] < 580e-6
    assert 1675.0 < summary["rho_end"] < 3660.0
    assert not list(tmp_path.glob(".res.partial-*"))


def test_second_run_into_the_same_directory_is_refused_and_the_first_survives(tmp_path, capsys):
    d = tmp_path / "res"
    p = _start(["run", "scenes/default.toml", "--out", str(d), *SMALL_ARGS, "--set",
                "fem.elements_powder=100", "--set", "fem.output_every=50"])
    try:
        _wait_for_frames(".res.partial-*", tmp_path)
        assert main(["run", "scenes/default.toml", "--out", str(d), *SMALL_ARGS, "--force"]) == 2
        err = capsys.readouterr().err
        assert "another run is writing" in err and err.count("\n") == 1
        p.communicate(timeout=120)
    finally:
        if p.poll() is None:
            p.kill()
    assert p.returncode == 0
    assert _readable(d)["ended_by"] == "rest"


def test_kill_9_keeps_the_older_result_and_leaves_no_truncated_file(tmp_path):
    d = tmp_path / "res"
    sc = load_scene(ROOT / "scenes/default.toml", {**SMALL, "fem.t_max": 20e-6})
    run(sc, out=d)
    before = (d / "summary.json").read_bytes()
    p = _start(["run", "scenes/default.toml", "--out", str(d), "--force", "--set", "fem.output_every=50"])
    try:
        _wait_for_frames(".res.partial-*", tmp_path)
        p.kill()
        p.wait(timeout=30)
    finally:
        if p.poll() is None:
            p.kill()
    assert (d / "summary.json").read_bytes() == before
    _readable(d)
    # the next run takes the lock the dead one held and removes its partial files
    run(sc, out=d, force=True)
    assert not list(tmp_path.glob(".res.partial-*"))
    _readable(d)


def test_failed_run_never_replaces_a_good_result(tmp_path, capsys):
    d = tmp_path / "res"
    run(load_scene(ROOT / "scenes/default.toml", {**SMALL, "fem.t_max": 20e-6}), out=d)
    good = (d / "summary.json").read_bytes()
    soft = ["--set", "fem.elastic_scale=1e-6", "--set", "pulse.cycles=1"]  # endless: refused (shell echoes)
    assert main(["run", "scenes/default.toml", "--out", str(d), *SMALL_ARGS, *soft]) == 2
    assert "--force" in capsys.readouterr().err  # refused: the directory holds a result
    # (on the default mesh the soft shell inverts an element within 6 us)
    assert main(["run", "scenes/default.toml", "--out", str(d), *soft, "--force"]) == 1
    assert (d / "summary.json").read_bytes() == good
    bad = json.loads((tmp_path / "res.incomplete" / "summary.json").read_text())
    assert bad["ended_by"] == "error" and "element" in bad["error"]


@pytest.mark.parametrize("override", [
    {"fem.elements_powder": 10 ** 7},  # the memory, known from the counts before anything is built
    {"fem.cfl": 1e-9},
    {"fem.viscosity_linear": 10.0, "fem.elements_powder": 2000},  # the viscosity's share of the stable step
    {"fem.elastic_scale": 1e4, "fem.integrator": "explicit"},  # wave speeds x 100
    {"fem.elements_powder": 30000},  # the work (element-steps), not the step count, is what is long
    {"fem.integrator": "implicit", "fem.dt": 29e-6 / 5e6},  # the implicit step
    {"fem.t_max": 1.0, "fem.integrator": "explicit"},  # the cap
    {"fem.refinement": 64},
])
def test_runs_beyond_the_limits_are_refused_up_front(override, tmp_path):
    """Every setting that drives the cost is in the estimate: the run is refused before it writes
    anything (no output directory), fast, with the estimate and the limit it exceeds."""
    sc = load_scene(ROOT / "scenes/default.toml", override)
    t0 = time.perf_counter()
    with pytest.raises(InputError, match=r"fem run refused: (~[\d.e+]+ (explicit|implicit) steps|"
                                         r"\d+ elements, [\d.]+ MB of arrays).*--max-(steps|memory|work)"):
        run(sc, out=tmp_path / "out")
    assert time.perf_counter() - t0 < 5.0
    assert not (tmp_path / "out").exists() and list(tmp_path.iterdir()) == []


def test_the_estimate_follows_the_settings_that_drive_the_cost():
    """Explicit steps: ~1/cfl, ~sqrt(elastic_scale) (wave speed), ~element count, up with the
    linear viscosity; implicit: ~1/dt; work: steps times the elements (an implicit step costing
    more per element than an explicit one)."""
    def est(**over):
        return estimate(load_scene(ROOT / "scenes/default.toml", {**SMALL, "fem.integrator": "explicit",
                                                                   "fem.t_max": 100e-6, **over}))

    base = est()
    assert est(**{"fem.cfl": 0.45}).steps == pytest.approx(2 * base.steps, rel=1e-3)
    # (the viscosity's quadratic share, at the compaction's speed, does not scale with the wave speed)
    assert est(**{"fem.elastic_scale": 100.0}).steps == pytest.approx(10 * base.steps, rel=0.05)
    assert est(**{"fem.elements_powder": 40, "fem.elements_shell": 6}).steps == pytest.approx(2 * base.steps,
                                                                                              rel=0.05)
    assert est(**{"fem.viscosity_linear": 1.0}).steps > 1.5 * base.steps
    imp = est(**{"fem.integrator": "implicit", "fem.dt": 29e-6 / 400})
    imp2 = est(**{"fem.integrator": "implicit", "fem.dt": 29e-6 / 800})
    assert imp.steps == pytest.approx(100e-6 / (29e-6 / 400), abs=1) and imp2.steps == pytest.approx(
        2 * imp.steps, abs=1)
    assert base.work == pytest.approx(base.steps_expected * base.elements)
    assert imp.work / imp.steps_expected > 10 * imp.elements


@pytest.mark.parametrize("args, what", [
    (["--levels", "30"], "--max-memory"),  # the finest level: 2^29 times the default mesh
    (["--set", "fem.elements_powder=30000", "--levels", "2"], "--max-work"),
    (["--levels", "6"], "--max-work"),  # the finest: 32 x 200 powder elements
])
def test_refine_estimates_every_level_before_running_any(args, what, capsys):
    t0 = time.perf_counter()
    assert main(["refine", "scenes/default.toml", *args]) == 2
    err = capsys.readouterr().err
    assert err.startswith("error: fem refine") and err.count("\n") == 1 and what in err
    assert time.perf_counter() - t0 < 10.0


def test_a_29_s_pulse_is_quasi_static_and_cheap_with_the_auto_integrator():
    """The unit slip of the issue (29 s for 29 us) ran for minutes explicitly; "auto" takes the
    implicit integrator (3200 steps) and ends at rest near the quasi-static lumped density."""
    sc = load_scene(ROOT / "scenes/default.toml", {"pulse.period": 29.0})
    assert estimate(sc).integrator == "implicit" and estimate(sc).steps < 1e5
    r = run(sc)
    assert r.ended_by == "rest" and r.integrator == "implicit"
    assert abs(r.rho_end / lumped_solve(sc).rho_end - 1.0) < 3e-3  # measured -0.11 %


@pytest.mark.parametrize("override, key", [
    ({"fem.elastic_scale": 1e12}, "fem.elastic_scale"),
    ({"powder.nu_s": 0.4999999}, "powder.nu_s"),
])
def test_settings_whose_runs_do_not_finish_are_refused_naming_the_key(override, key):
    """Measured: elastic_scale 1e12 and nu_s 0.4999999 ran over 5 minutes (the implicit Newton
    iteration at round-off; the bulk wave of a near-incompressible matrix)."""
    t0 = time.perf_counter()
    with pytest.raises(InputError, match=key.replace(".", r"\.")):
        run(load_scene(ROOT / "scenes/default.toml", override))
    assert time.perf_counter() - t0 < 5.0


def test_refusal_at_the_cli_and_raising_the_limit(capsys, tmp_path):
    args = ["run", "scenes/default.toml", *SMALL_ARGS, "--set", "fem.t_max=20e-6"]
    assert main([*args, "--max-steps", "100"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("error: fem run refused") and err.count("\n") == 1 and "--max-steps" in err
    assert main([*args, "--max-steps", "1e5", "--json"]) == 0
    assert main([*args, "--max-memory", "1e-9"]) == 2


def test_step_estimate_bounds_the_steps_taken():
    """The estimate (fully dense powder) is an upper estimate of the explicit steps per unit time,
    and not a loose one."""
    sc = load_scene(ROOT / "scenes/default.toml", {**SMALL, "fem.elements_powder": 40, "fem.t_max": 150e-6})
    est = estimate(sc)
    r = run(sc)
    rate_est, rate = est.steps / est.t_max, r.steps / r.t_end
    assert rate <= rate_est <= 2.0 * rate


@pytest.mark.parametrize("integrator", ["explicit", "implicit"])
def test_memory_estimate_against_the_allocations(integrator):
    over = {"fem.t_max": 2e-9, "fem.integrator": integrator}
    sc = load_scene(ROOT / "scenes/default.toml", {"fem.elements_powder": 20000, "fem.elements_shell": 2000,
                                                    **over})
    small = load_scene(ROOT / "scenes/default.toml", {**SMALL, **over})
    integrate(build_model(small), small.fem)  # kernels loaded (numba's first call allocates too)
    tracemalloc.start()
    try:
        integrate(build_model(sc), sc.fem)
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    est = estimate(sc)
    assert est.memory == BYTES_PER_ELEMENT[integrator] * 22000
    assert 0.6 * est.memory <= peak <= est.memory


def test_custom_powder_without_elastic_data(tmp_path, capsys, monkeypatch):
    scene = tmp_path / "custom.toml"
    scene.write_text((ROOT / "scenes/default.toml").read_text().replace(
        'name = "AM"', 'name = "x"\nrho_max = 3660.0\ntheta0 = 0.5\n[powder.hardening]\n'
                       'tau0_max = 1e9\nGamma_s = 0.3\nn = 0.87'))
    monkeypatch.chdir(ROOT)
    assert main(["run", str(scene), *SMALL_ARGS]) == 2
    err = capsys.readouterr().err
    assert "powder.E_s" in err and err.count("\n") == 1


def test_ctrl_c_without_out_exits_130_with_one_line():
    p = _start(["run", "scenes/default.toml", "--set", "fem.elements_powder=800", "--set",
                "fem.elements_shell=80"])
    try:
        time.sleep(3.0)  # estimate, lumped reference for the cap, into the steps
        assert p.poll() is None
        p.send_signal(signal.SIGINT)
        _, err = p.communicate(timeout=60)
    finally:
        if p.poll() is None:
            p.kill()
    assert p.returncode == 130 and err == "interrupted\n", err


def test_a_strain_beyond_the_elastic_laws_range_is_flagged_in_the_result_and_the_cli(tmp_path, capsys):
    """At 3 GPa the powder's loaded density passes rho_max (4178 kg/m^3 against 3660 on a fine
    mesh): elastic_strain above ELASTIC_STRAIN_MAX puts a warning in the result, its JSON and the
    summary; the default scene stays within the range and has none."""
    from fem.result import ELASTIC_STRAIN_MAX

    over = {**SMALL, "pulse.cycles": 1, "fem.t_max": 40e-6}
    hard = run(load_scene(ROOT / "scenes/default.toml", {**over, "pulse.amplitude": 3e9}))
    assert hard.elastic_strain > ELASTIC_STRAIN_MAX and len(hard.warnings) == 1
    assert "elastic volume strain" in hard.warnings[0] and "rho_max" in hard.warnings[0]
    h = hard.history
    peak = max(1 - u / lo for u, lo in zip(h["rho_unloaded"], h["rho_loaded"], strict=True))
    assert hard.elastic_strain == pytest.approx(peak, rel=1e-12)  # the largest over the run's samples
    assert hard.summary()["warnings"] == hard.warnings
    soft = run(load_scene(ROOT / "scenes/default.toml", over))
    assert 0 < soft.elastic_strain < ELASTIC_STRAIN_MAX and soft.warnings == []
    args = ["run", "scenes/default.toml", *[f"--set={k}={v}" for k, v in over.items()],
            "--set", "pulse.amplitude=3e9"]
    assert main(args) == 0
    out = capsys.readouterr().out
    assert "WARNING" in out and "elastic volume strain" in out
    assert main([*args, "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["warnings"] == hard.warnings
