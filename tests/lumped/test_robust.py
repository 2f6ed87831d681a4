"""Lumped model under misuse: very short periods, caps, absurd inputs, Ctrl-C."""
import math
import signal
import subprocess
import sys
import time

import pytest
from scipy.integrate import quad

from base.errors import InputError, RunFailed
from helpers import ROOT
from lumped.hardening import N_MAX, TAU0_MIN, SaturatingHardening
from lumped.powders import AM
from lumped.scene import SceneError, load_scene, scene_from_dict, with_overrides
from lumped.sections import AMPLITUDE_MAX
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
    end = capped.run(capped.pulse)
    assert end.code == 3 and capped.steps == 5 == end.attempts  # END_CAP by the step limit
    assert end.impact_speed == 0.0 and end.t_end > 0.0
    with pytest.raises(RunFailed, match="time cap"):
        p_m0(sc, prepared=capped)


def test_capped_result_has_no_negative_speed():
    r = solve(make_scene(), max_steps=5)
    assert r.ended_by == "time_cap" and r.impact_speed == 0.0 and r.t_end > 0.0


def test_absurd_amplitude_is_refused_and_the_largest_gives_no_negative_time_or_speed():
    """1e100 Pa was the solver's own range from Python (everything within ~1e-28 s): the Python API
    is as strict as a scene now, so it is refused naming the argument; at the largest amplitude a
    scene may give the step floor follows the run's own time scale (it was 1e-15 T, far above it:
    a run 'capped' while moving at -2e23 m/s)."""
    sc = make_scene()
    with pytest.raises(InputError, match="p_m must be at most 1e"):
        Prepared(sc).result(sc.pulse.load(1e100))
    r = Prepared(sc).result(sc.pulse.load(AMPLITUDE_MAX))
    assert r.reached_zero and r.impact_speed > 0.0 and 0.0 < r.t_end < 1e-5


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
    """The softest powder a scene may give (tau0_max at the floor, 1 kPa; 1e-6 of the pulse)."""
    raw = {"geometry": {"rod_radius": 1e-3, "powder_radius": 10e-3, "shell_radius": 11e-3},
           "powder": {"name": "soft", "rho_max": 3660.0, "theta0": 0.5,
                      "hardening": {"kind": "saturating", "tau0_max": TAU0_MIN, "Gamma_s": 0.3, "n": 0.87}},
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


@pytest.mark.parametrize("sig, command, background", [
    (signal.SIGINT, "run", False), (signal.SIGTERM, "run", False), (signal.SIGTERM, "threshold", False),
    (signal.SIGTERM, "run", True)])
def test_ctrl_c_and_sigterm_stop_a_long_run_promptly(sig, command, background):
    """A real SIGINT or SIGTERM (what timeout, batch schedulers and systemd send) to a long run
    (T = 2e-11 s, near the shortest period a scene may have: ~4e6 steps) or threshold search: exit
    130 with one line, within seconds (the compiled loop returns every 20k steps); SIGTERM also where
    SIGINT is ignored (a script's background job). Ctrl-C used to end 36 s later in a SystemError,
    SIGTERM at once with 143 and no message."""
    # load_compiled: the warm-up run loads the compiled kernel (a fresh process would run a short
    # run interpreted, lumped.kernel.INTERPRETED_STEPS), so that the signal meets the compiled loop
    code = ("import sys, lumped.cli as c, lumped.kernel as k; k.load_compiled(); "
            "c.main(['run', 'scenes/default.toml']); print('go', flush=True); "
            f"sys.exit(c.main([{command!r}, 'scenes/default.toml', '--set', 'pulse.period=2e-11']))")
    def ignore_sigint():
        signal.signal(signal.SIGINT, signal.SIG_IGN)
    p = subprocess.Popen([sys.executable, "-c", code], cwd=ROOT, stdout=subprocess.PIPE,
                         stderr=subprocess.PIPE, text=True, preexec_fn=ignore_sigint if background else None)
    try:
        while p.stdout.readline().strip() != "go":  # the warm-up run's summary first (compiled)
            assert p.poll() is None
        time.sleep(1.0)  # into the compiled loop
        assert p.poll() is None
        t0 = time.monotonic()
        p.send_signal(sig)
        _, err = p.communicate(timeout=30)
        waited = time.monotonic() - t0
    finally:
        if p.poll() is None:
            p.kill()
    assert p.returncode == 130 and err.strip() == "interrupted", err
    assert waited < 10.0


def test_hardening_laws_below_the_strength_floor_are_refused_with_the_reason():
    """A saturation strength below 1 kPa (TAU0_MIN) is no powder (and overflowed the low-porosity
    limit: impact_speed inf, t_end NaN at 1e-300 Pa): every way of giving one is refused, naming it."""
    base = {"name": "soft", "rho_max": 3660.0, "theta0": 0.5}
    for h, what in (({"kind": "table", "Gamma0": [0, 0.5, 1], "tau0": [1e-300, 2e-300, 3e-300]}, "last tau0"),
                    ({"kind": "saturating", "tau0_max": 999.0, "Gamma_s": 0.3, "n": 0.87}, "tau0_max"),
                    ({"kind": "compaction_curve", "rho": [2000.0, 2500.0], "p": [1e-3, 2e-3]}, "last tau0")):
        raw = {"geometry": {"powder_radius": 0.01}, "powder": {**base, "hardening": h},
               "pulse": {"amplitude": 0.5e9, "period": 29e-6}}
        with pytest.raises(SceneError, match=f"{what}.*at least 1000 Pa.*fluid"):
            scene_from_dict(raw)
    with pytest.raises(SceneError, match="tau0_max' must be at least 1000 Pa"):
        with_overrides(make_scene(), {"powder.hardening.tau0_max": 1.0})
    assert solve(with_overrides(make_scene(), {"powder.hardening.tau0_max": TAU0_MIN})).reached_zero


def test_steep_saturating_laws_are_refused_or_computed_without_overflow():
    """n = 1e6 printed numpy overflow warnings and gave the FE a non-finite stress: refused above
    N_MAX (a step, which the sampled laws do not follow); up to it the law and its slope are
    evaluated without a warning anywhere (warnings are errors here), far beyond Gamma_s too."""
    import warnings

    import numpy as np

    for n in (1e6, N_MAX * 1.01):
        with pytest.raises(SceneError, match=f"hardening.n' must be at most {N_MAX:g}"):
            with_overrides(make_scene(), {"powder.hardening.n": n})
    G = np.array([0.0, 1e-12, 0.3, 1.0, 50.0, 1e6, 1e300])
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        for n in (0.1, 0.87, 1.0, 2.0, N_MAX):
            law = SaturatingHardening(1e9, 0.3, n)
            t, d = law.tau0(G), law.dtau0(G)
            assert np.all(np.diff(t) >= 0) and t[-1] == 1e9 and d[-1] == 0.0 and np.all(d[1:] >= 0)
            assert np.isfinite(d[0]) == (n >= 1.0)  # the infinite slope at 0 of n < 1 (docs/powders.md)
        r = solve(with_overrides(make_scene(), {"powder.hardening.n": N_MAX}))
    assert r.ended_by == "rest" and 1675.0 < r.rho_end < 3660.0


@pytest.mark.parametrize("give", ["scene", "set", "spec"])
def test_amplitudes_beyond_1_tpa_are_refused_as_the_radii_are(give, tmp_path):
    """pulse.amplitude = 1e300 was accepted (impact speeds of 4e75 m/s): above AMPLITUDE_MAX (the
    searches' ceiling) it is refused with the reason, however it is given; the bound itself runs."""
    from comparisons.sweeps.spec import load_spec

    match = r"pulse\.amplitude.*at most 1e\+12 Pa"
    if give == "scene":
        with pytest.raises(SceneError, match=match):
            make_scene(p_m=1e300)
    elif give == "set":
        with pytest.raises(SceneError, match=match):
            with_overrides(make_scene(), {"pulse.amplitude": 2e12})
    else:
        spec = tmp_path / "s.toml"
        spec.write_text(f'base = "{ROOT / "scenes" / "default.toml"}"\n[axes]\n'
                        '"pulse.amplitude" = {values = [0.5, 2000], unit = "GPa"}\n')
        cases = list(load_spec(spec).iter_cases())
        assert cases[0].error is None and "at most 1e+12 Pa" in cases[1].error  # a case, refused
    r = solve(make_scene(p_m=AMPLITUDE_MAX))
    assert r.reached_zero and 0.0 < r.impact_speed < 1e5


def test_periods_beyond_the_time_resolution_are_refused_as_the_amplitudes_are():
    """T = 1e12 s on the default scene (5e16 inertial times) 'rested' at 3e10 s with nothing
    compacted: a scene's period beyond PERIOD_RATIO_MAX inertial times is refused, however it is
    given; within it long periods reach the quasi-static end density (the same from 1e5 to 1.6e7 s)."""
    from lumped.sections import PERIOD_RATIO_MAX, inertial_time

    sc = make_scene()
    t_in = inertial_time(sc.geometry.powder_radius, sc.powder.rho0, sc.pulse.amplitude)
    with pytest.raises(SceneError, match=r"pulse\.period.*inertial time"):
        make_scene(T=1e12)
    with pytest.raises(SceneError, match=r"pulse\.period.*inertial time"):
        with_overrides(sc, {"pulse.period": 2 * PERIOD_RATIO_MAX * t_in})
    ends = [solve(make_scene(T=T)).rho_end for T in (1e5, 1e7, 0.9 * PERIOD_RATIO_MAX * t_in)]
    assert ends == pytest.approx([ends[0]] * 3, rel=1e-9) and 1675.0 < ends[0] < 3660.0
    assert solve(with_overrides(sc, {"pulse.shape": "step", "pulse.period": 1e300})).ended_by == "rest"
