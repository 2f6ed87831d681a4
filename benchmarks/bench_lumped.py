"""Speed of the lumped model against the same equations integrated with scipy's solve_ivp
(DOP853, rtol 1e-9), in the same process and at equal accuracy (best of repeated timings) (the target: >= 50x
per trajectory and per threshold point; all of Fig. 1 in under 10 s on 2 cores).

The reference reuses everything but the integrator: the same compiled right-hand side (eq. (1)),
the same restart times, the same low-porosity hand-over (10) and creep rule, driven from Python
with solve_ivp and its event location. Accuracy of both is measured against the compiled kernel
at rtol 1e-13. Run: python benchmarks/bench_lumped.py

``--baseline REV`` (a git revision, e.g. ``e9e3d52``, main before the pulse bundle) instead times
the short runs of this tree against ``lumped/`` of that revision (exported to a temporary
directory as ``lumped_base``; same process, interleaved rounds, CPU time of the process, best
of): the default scene's run under its own pulse, a run at another amplitude (through
``Prepared.at``), its summary and result, and a threshold search; the ratios are the measure.
"""
import argparse
import importlib
import inspect
import math
import subprocess
import sys
import time
from pathlib import Path

from scipy.integrate import solve_ivp

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from baseline import baseline_package  # noqa: E402  (benchmarks/baseline.py)

from lumped import kernel, path  # noqa: E402
from lumped.pulse import endless, next_start  # noqa: E402
from lumped.scene import scene_from_dict  # noqa: E402
from lumped.solver import Prepared  # noqa: E402
from lumped.threshold import p_m0  # noqa: E402
from lumped.zero_porosity import finish  # noqa: E402

kernel.load_compiled()  # every run here compiled (a process's first attempts would run interpreted)


class SolveIvpReference(Prepared):
    """:class:`Prepared` whose motion phases are integrated by solve_ivp (DOP853, rtol 1e-9)."""

    RTOL = 1e-9

    def run(self, pulse):
        par = self.par
        p_m = pulse.p_m
        rho = self.scene.powder.rho0
        v_scale = math.sqrt(p_m / rho)
        t_cap = self.time_cap(pulse)
        R_min, R_sw = par.R_min, par.R_sw

        def end(code, t, R, impact, stops):
            return kernel.End(code, t, R, impact, stops, 0)

        def f(t, y):
            if y[0] <= R_min:  # trial stages beyond zero porosity: push back, the step is rejected
                return [y[1], 1e30]
            return [y[1], path.accel(t, y[0], y[1], pulse, par)]

        def stop(t, y):
            return y[1]

        def switch(t, y):
            return y[0] - R_sw

        stop.terminal, stop.direction = True, 1
        switch.terminal, switch.direction = True, -1
        t, R, stops, R_prev = 0.0, par.R0, 0, par.R0
        while True:
            t_r = next_start(t, path.resistance(R, par), pulse)
            if t_r == math.inf:
                return end(kernel.END_REST, t, R, 0.0, stops)
            if t_r >= t_cap:
                return end(kernel.END_CAP, t_cap, R, 0.0, stops)
            sol = solve_ivp(f, (t_r, t_cap), [R, 0.0], method="DOP853", rtol=self.RTOL,
                            atol=[self.RTOL * R, self.RTOL * v_scale], events=[stop, switch])
            if sol.status != 1:
                return end(kernel.END_CAP, sol.t[-1], sol.y[0, -1], 0.0, stops)
            if sol.t_events[1].size:
                t, (R, v) = sol.t_events[1][0], sol.y_events[1][0]
                a = path.accel(t, R, v, pulse, par) - par.gamma / par.alpha / math.sqrt(R - R_min)
                reached, R, impact, dt = finish(R, v, R_min, par.alpha, par.gamma, a)
                t += dt
                if reached:
                    return end(kernel.END_ZERO, t, R, impact, stops)
            else:
                t, R = sol.t_events[0][0], sol.y_events[0][0][0]
            stops += 1
            if endless(pulse) and path.resistance(R, par) < p_m:
                R_qs = path.quasi_static_radius(R, p_m, par)
                if R_prev - R <= self.creep_fraction * (R - R_qs):
                    return end(kernel.END_CREEP, t, R_qs, 0.0, stops)
            R_prev = R


def scene(powder="AM", r_m=1e-3, R_c0=11e-3):
    return scene_from_dict({"geometry": {"rod_radius": r_m, "powder_radius": 10e-3, "shell_radius": R_c0},
                            "powder": {"name": powder}, "pulse": {"amplitude": 0.5e9, "period": 29e-6}})


def rho_end(prepared, p_m, T):
    return prepared.rho_end(prepared.run(prepared.at(p_m, T)))


def timed(fn, *args, repeat=1):
    """Best of ``repeat`` calls (the machine is shared: the minimum is the least disturbed)."""
    best = math.inf
    for _ in range(repeat):
        t0 = time.perf_counter()
        out = fn(*args)
        best = min(best, time.perf_counter() - t0)
    return best, out


def short_runs(lum):
    """The short runs of the package ``lum`` (this tree's ``lumped`` or a baseline's), each a
    callable of no arguments: through the bundle where its ``Prepared`` takes one, else by
    ``(p_m, T)`` (the API before the bundle)."""
    solver = importlib.import_module(f"{lum.__name__}.solver")
    threshold = importlib.import_module(f"{lum.__name__}.threshold")
    sc = importlib.import_module(f"{lum.__name__}.scene").load_scene(ROOT / "scenes" / "default.toml")
    P = solver.Prepared(sc)
    old = "p_m" in inspect.signature(P.run).parameters
    T = sc.pulse.period

    def at(p):
        return (p, T) if old else (P.at(p, T),)

    def search():
        return [threshold.p_m0(sc, T=t, rtol=1e-6, prepared=P, guess=1e9) for t in (15e-6, 29e-6, 60e-6)]

    return {"run, the scene's own pulse": lambda: P.run(*((0.5e9, T) if old else ())),
            "run at 0.6 GPa (Prepared.at)": lambda: P.run(*at(0.6e9)),
            "summary at 0.6 GPa": lambda: P.summary(*at(0.6e9)),
            "result, the scene's own pulse": lambda: P.result(*((0.5e9, T) if old else ())),
            "threshold search, 3 periods": search}


def compare(rev, rounds=15):
    """This tree's short runs against the baseline's (see the module), as ratios."""
    import lumped

    base, ours = short_runs(baseline_package(rev, "lumped")), short_runs(lumped)
    for f in (*base.values(), *ours.values()):  # compile (the baseline: once) or load the cache
        f()
    print(f"the lumped model's short runs, this tree against {rev} (CPU time, best of {rounds} interleaved "
          f"rounds):")
    for k in ours:
        n = 3 if k.startswith("threshold") else 200
        best = {"base": math.inf, "ours": math.inf}
        for _ in range(rounds):
            for who, f in (("base", base[k]), ("ours", ours[k])):
                t0 = time.process_time()
                for _ in range(n):
                    f()
                best[who] = min(best[who], (time.process_time() - t0) / n)
        unit, scale = ("ms", 1e3) if n == 3 else ("us", 1e6)
        print(f"  {k:32s} {rev} {best['base'] * scale:8.2f} {unit}, this tree {best['ours'] * scale:8.2f} "
              f"{unit}: ratio {best['ours'] / best['base']:.3f}")


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--baseline", metavar="REV", help="time the short runs against lumped/ of REV instead")
    args = ap.parse_args()
    if args.baseline:
        compare(args.baseline)
        return
    cases = [(scene(), p, T) for p in (0.2e9, 0.5e9, 0.9e9, 1.3e9) for T in (15e-6, 29e-6, 60e-6)]
    cases += [(scene("alpha-AM", r_m=1e-3, R_c0=10e-3), 0.3e9, T) for T in (10e-6, 27.6e-6, 100e-6)]
    refs = {id(s): SolveIvpReference(s) for s, _, _ in cases}
    tight = {id(s): Prepared(s, rtol=1e-13) for s, _, _ in cases}
    exact = [rho_end(tight[id(s)], p, T) for s, p, T in cases]

    def max_error(prepared):
        return max(abs(rho_end(prepared[id(s)], p, T) / x - 1)
                   for (s, p, T), x in zip(cases, exact, strict=True))

    # equal accuracy: the loosest kernel tolerance (of 1e-9 * 2^k) whose largest error of rho_end
    # over the scenes is no larger than the reference's
    err_ref_max = max_error(refs)
    rtol = SolveIvpReference.RTOL
    while max_error({id(s): Prepared(s, rtol=2 * rtol) for s, _, _ in cases}) <= err_ref_max:
        rtol *= 2
    ours = {id(s): Prepared(s, rtol=rtol) for s, _, _ in cases}
    for s, p, T in cases[:2]:  # compile (or load the numba cache) outside the timing
        ours[id(s)].run(ours[id(s)].at(p, T))
        refs[id(s)].run(refs[id(s)].at(p, T))
    t_ours = t_ref = 0.0
    err_ours, err_ref = [], []
    for (s, p, T), x in zip(cases, exact, strict=True):
        dt, r = timed(rho_end, ours[id(s)], p, T, repeat=20)
        t_ours += dt
        err_ours.append(abs(r / x - 1))
        dt, r = timed(rho_end, refs[id(s)], p, T, repeat=3)
        t_ref += dt
        err_ref.append(abs(r / x - 1))
    print(f"per trajectory ({len(cases)} scenes): kernel {t_ours / len(cases) * 1e3:.3f} ms, "
          f"solve_ivp {t_ref / len(cases) * 1e3:.2f} ms, ratio {t_ref / t_ours:.0f}x")
    print(f"  equal accuracy: kernel at rtol {rtol:g}, solve_ivp at rtol {SolveIvpReference.RTOL:g}; largest "
          f"relative error of rho_end vs the kernel at rtol 1e-13: kernel {max(err_ours):.1e}, solve_ivp "
          f"{max(err_ref):.1e}")

    s = scene()
    Ts = (15e-6, 29e-6, 60e-6)
    P, Pref, Ptight = Prepared(s, rtol=rtol), SolveIvpReference(s), Prepared(s, rtol=1e-13)
    p_m0(s, T=Ts[0], prepared=P, guess=1e9)  # warm up both
    p_m0(s, T=Ts[0], prepared=Pref, guess=1e9)
    exact = [p_m0(s, T=T, rtol=1e-7, prepared=Ptight, guess=1e9) for T in Ts]
    dt_o, po = timed(lambda: [p_m0(s, T=T, rtol=1e-4, prepared=P, guess=1e9) for T in Ts], repeat=5)
    dt_r, pr = timed(lambda: [p_m0(s, T=T, rtol=1e-4, prepared=Pref, guess=1e9) for T in Ts], repeat=3)
    eo = max(abs(a / b - 1) for a, b in zip(po, exact, strict=True))
    er = max(abs(a / b - 1) for a, b in zip(pr, exact, strict=True))
    print(f"per threshold point (rtol 1e-4): kernel {dt_o / len(Ts) * 1e3:.2f} ms, solve_ivp "
          f"{dt_r / len(Ts) * 1e3:.1f} ms, ratio {dt_r / dt_o:.0f}x; error vs exact: kernel {eo:.1e}, "
          f"solve_ivp {er:.1e}")

    code = ("import time; t=time.perf_counter(); from lumped.figures import figure_data; "
            "figure_data(1); print(time.perf_counter()-t)")
    for label in ("first run (compiles or loads the numba cache)", "warm numba cache"):
        t0 = time.perf_counter()
        inner = float(subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True,
                                     check=True).stdout.split()[-1])
        print(f"Fig. 1 (2 powders x 100 periods + step limits), fresh process, {label}: "
              f"{time.perf_counter() - t0:.2f} s wall, {inner:.2f} s after import")


if __name__ == "__main__":
    main()
