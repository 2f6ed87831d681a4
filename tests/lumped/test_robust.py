"""Lumped model under misuse: very short periods, caps, absurd inputs, Ctrl-C."""
import math
import signal
import subprocess
import sys
import time

import pytest
from scipy.integrate import quad

from helpers import ROOT
from lumped.cliutil import InputError, RunFailed
from lumped.hardening import SaturatingHardening
from lumped.powders import AM
from lumped.scene import SceneError, load_scene, scene_from_dict, with_overrides
from lumped.solver import Prepared, solve
from lumped.threshold import p_m0
from lumped.zero_porosity import finish


def make_scene(p_m=0.5e9, T=29e-6):
    """The default scene (AM, rod 1 mm, powder 10 mm, shell 11 mm) at amplitude and period."""
    return scene_from_dict({"geometry": {"rod_radius": 1e-3, "powder_radius": 10e-3, "shell_radius": 11e-3},
                            "powder": {"name": "AM"}, "pulse": {"amplitude": p_m, "period": T}})


@pytest.mark.parametrize("p_m,reached", [(2.0e9, True), (1.88e9, False)])
def test_very_short_period_behaves_as_the_step_limit(p_m, reached):
    """T = 1e-10 s is 1e5 times shorter than the inertial time: the run must follow the motion to
    its end (it was cut by a cap of 1e5 periods, ended by "time_cap" with a negative speed) and
    agree with the step limit's threshold (1.936 GPa) on either side of it."""
    r = solve(make_scene(p_m=p_m, T=1e-10))
    assert r.ended_by != "time_cap"
    assert r.reached_zero is reached
    assert r.impact_speed >= 0.0 and r.t_end > 0.0


def test_time_capped_run_never_answers_a_threshold_search():
    sc = make_scene()
    capped = Prepared(sc, max_steps=5)
    code, t_end, _, impact, *_ = capped.run(sc.pulse.amplitude, sc.pulse.period)
    assert code == 3 and capped.steps == 5  # END_CAP by the step limit
    assert impact == 0.0 and t_end > 0.0
    with pytest.raises(RunFailed, match="time cap"):
        p_m0(sc, prepared=capped)


def test_capped_result_has_no_negative_speed():
    r = solve(make_scene(), max_steps=5)
    assert r.ended_by == "time_cap" and r.impact_speed == 0.0 and r.t_end > 0.0


def test_absurd_amplitude_gives_no_negative_time_or_speed():
    """1e100 Pa: everything happens within ~1e-28 s; the step floor follows the run's own time scale
    (it was 1e-15 T, 1e-20 s, far above it: the run 'capped' while moving at -2e23 m/s)."""
    r = solve(make_scene(p_m=1e100))
    assert r.reached_zero and r.impact_speed > 0.0 and 0.0 < r.t_end < 1e-20


@pytest.mark.parametrize("v", [-1.0, -30.0, -3000.0])
@pytest.mark.parametrize("gamma", [1e-12, 1e-3, 1.0])
def test_low_porosity_time_against_quadrature(v, gamma):
    """Eq. (10)'s time to zero porosity (or to the stop), against direct quadrature of
    dt = dR / |R'| with R'^2 = L^2 (E + 4 sqrt(y)) (f = 0). A nearly free fast approach (tiny gamma)
    has E >> 4 sqrt(y): the closed form used to cancel to garbage (t_end 406 s, or negative)."""
    R_min, alpha, R = 5e-3, 5e-3, 5e-3 + 1e-6
    reached, R_end, impact, dt = finish(R, v, R_min, alpha, gamma)
    L = (gamma / alpha) ** (2.0 / 3.0)
    E = (v / L) ** 2 - 4.0 * math.sqrt((R - R_min) / L)

    def speed(Rx):
        return L * math.sqrt(max(E + 4.0 * math.sqrt((Rx - R_min) / L), 0.0))

    lo = R_min if reached else R_end
    # R = lo + s^2 takes the square-root end points (the stop, sqrt(y) at R_min) out of the integrand
    ref = quad(lambda s: 2.0 * s / speed(lo + s * s), 0.0, math.sqrt(R - lo), limit=200, epsabs=0.0)[0]
    assert dt > 0.0
    assert dt == pytest.approx(ref, rel=1e-6)
    if gamma == 1e-12:
        assert reached and dt == pytest.approx((R - R_min) / -v, rel=1e-6)


def test_soft_custom_powder_t_end():
    raw = {"geometry": {"rod_radius": 1e-3, "powder_radius": 10e-3, "shell_radius": 11e-3},
           "powder": {"name": "soft", "rho_max": 3660.0, "theta0": 0.5,
                      "hardening": {"kind": "saturating", "tau0_max": 1e-3, "Gamma_s": 0.3, "n": 0.87}},
           "pulse": {"amplitude": 0.5e9, "period": 29e-6}}
    r = solve(scene_from_dict(raw))
    assert r.reached_zero and 0.0 < r.t_end < 29e-6
    assert r.t_end == pytest.approx(r.t_compacted, rel=1e-3)


def test_rtol_below_float_resolution_refused():
    with pytest.raises(InputError, match="rtol"):
        p_m0(make_scene(), rtol=1e-16)


@pytest.mark.parametrize("override,key", [
    ({"powder.theta0": 1e-300}, "powder.theta0"),
    ({"geometry.powder_radius": 1e300}, "geometry.powder_radius"),
    ({"geometry.shell_radius": 1e300}, "geometry.shell_radius"),
    ({"powder.hardening.n": "x"}, "powder.hardening.n"),
    ({"powder.hardening.n": [1, 2]}, "powder.hardening.n"),
    ({"powder.hardening.kind": "table", "powder.hardening.Gamma0": [0, "a"], "powder.hardening.tau0": [1, 2]},
     "powder.hardening.Gamma0"),
])
def test_bad_values_name_their_key(override, key):
    sc = load_scene(ROOT / "scenes/default.toml")
    if key.startswith("powder.hardening") and "powder.hardening.kind" in override:
        override = {"powder.name": "x", "powder.rho_max": 3660.0, "powder.theta0": 0.5, **override}
    with pytest.raises(SceneError, match=key.replace(".", r"\.")):
        with_overrides(sc, override)


def test_hardening_override_on_a_built_in_powder():
    """``--set powder.hardening.n=0.9`` (README): AM's law with n = 0.9, everything else AM's; a
    lower n (a steeper start) compacts less than AM under the same pulse."""
    base = load_scene(ROOT / "scenes/default.toml")
    sc = with_overrides(base, {"powder.hardening.n": 0.9})
    assert sc.powder.hardening == SaturatingHardening(AM.hardening.tau0_max, AM.hardening.Gamma_s, 0.9)
    assert (sc.powder.rho_max, sc.powder.theta0, sc.powder.E_s) == (AM.rho_max, AM.theta0, AM.E_s)
    assert scene_from_dict(sc.to_dict()).powder == sc.powder
    stiffer = with_overrides(base, {"powder.hardening.n": 0.5})
    assert solve(stiffer).rho_end < solve(base).rho_end


def test_ctrl_c_stops_a_long_run_promptly():
    """A real SIGINT to a long run (T = 1e-13 s: ~1e9 steps): exit 130 with one line, within
    seconds (the compiled loop returns every 20k steps); it used to end 36 s later in a SystemError."""
    code = ("import sys, lumped.cli as c; c.main(['run', 'scenes/default.toml']); print('go', flush=True); "
            "sys.exit(c.main(['run', 'scenes/default.toml', '--set', 'pulse.period=1e-13']))")
    p = subprocess.Popen([sys.executable, "-c", code], cwd=ROOT, stdout=subprocess.PIPE,
                         stderr=subprocess.PIPE, text=True)
    try:
        while p.stdout.readline().strip() != "go":  # the warm-up run's summary first (compiled)
            assert p.poll() is None
        time.sleep(1.0)  # into the compiled loop
        assert p.poll() is None
        t0 = time.monotonic()
        p.send_signal(signal.SIGINT)
        _, err = p.communicate(timeout=30)
        waited = time.monotonic() - t0
    finally:
        if p.poll() is None:
            p.kill()
    assert p.returncode == 130 and err.strip() == "interrupted", err
    assert waited < 10.0

