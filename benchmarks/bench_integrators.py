"""The crossover of the automatic integrator choice; run
``python benchmarks/bench_integrators.py [--quick]``.

Scene: the default geometry (rod 1 mm, powder 10 mm, shell 11 mm), AM, p_m 0.5 GPa, one sin^2 pulse
of period T (``cycles = 1``), the default mesh; both integrators run to the end rule. For each T:

- explicit (central differences at the CFL step): steps, wall time, ``rho_end``;
- implicit (HHT, Newton) at T/400 (the default), T/800, T/1600: steps, wall time, ``rho_end``.

Error: relative to the explicit run, which is converged in time at its CFL step (halving the step
changes ``rho_end`` by the number printed first) and shares the mesh; "at equal error" means within
``TOL`` = 1e-3 of it (the 0.1 % the comparison with the lumped model asks for). The faster integrator
at equal error is the explicit one, or the cheapest implicit step within ``TOL``. Printed per T: the
ratio ``T / tau_min`` that :func:`fem.auto.choose_integrator` uses (``tau_min``: the smallest elastic
transit time of an element, :func:`fem.auto.element_transit_time`), and the winner. Wall times are
of this machine; the step counts are not. The crossover (geometric mean of the last explicit win and
the first implicit win) is :data:`fem.auto.CROSSOVER`.
"""
import argparse
import math
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from fem import build_model, run  # noqa: E402
from fem.auto import CROSSOVER, element_transit_time  # noqa: E402
from fem.settings import scene_from_dict  # noqa: E402

TOL = 1e-3
GEOM = {"rod_radius": 1e-3, "powder_radius": 10e-3, "shell_radius": 11e-3}


def scene(T, **fem):
    return scene_from_dict({"geometry": GEOM, "powder": {"name": "AM"},
                            "pulse": {"amplitude": 0.5e9, "period": T, "cycles": 1},
                            "fem": {"output_every": 10 ** 7, **fem}})


def timed(sc):
    t0 = time.perf_counter()
    r = run(sc)
    return r, time.perf_counter() - t0


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--quick", action="store_true", help="three periods only")
    args = ap.parse_args()
    periods = [29e-6, 120e-6, 500e-6] if args.quick else [10e-6, 29e-6, 60e-6, 120e-6, 250e-6, 500e-6]
    run(scene(29e-6, elements_powder=10, elements_shell=2, t_max=1e-6, integrator="explicit"))  # JIT
    run(scene(29e-6, elements_powder=10, elements_shell=2, t_max=1e-6, integrator="implicit"))
    r1, _ = timed(scene(29e-6, integrator="explicit"))
    r2, _ = timed(scene(29e-6, integrator="explicit", cfl=0.45))
    print(f"explicit time error at T = 29 us (CFL 0.9 against 0.45): {abs(r1.rho_end / r2.rho_end - 1):.1e}")
    tau = element_transit_time(build_model(scene(29e-6)))
    print(f"smallest element transit time tau_min = {tau * 1e9:.3f} ns; crossover in the code: T / tau_min = "
          f"{CROSSOVER:g}")
    print(f"{'T us':>6} {'T/tau':>8} | {'explicit steps':>14} {'s':>7} | "
          "implicit N: steps, s, error | winner")
    last_ex, first_im = None, None
    for T in periods:
        ex, w_ex = timed(scene(T, integrator="explicit"))
        cells, best = [], None
        for N in (400, 800, 1600):
            im, w_im = timed(scene(T, integrator="implicit", dt=T / N))
            err = im.rho_end / ex.rho_end - 1.0
            cells.append(f"T/{N}: {im.steps}, {w_im:.2f}, {err:+.1e}")
            if abs(err) <= TOL and best is None:
                best = (N, w_im)
        win = "implicit" if best is not None and best[1] < w_ex else "explicit"
        if win == "explicit":
            last_ex = T / tau
        elif first_im is None:
            first_im = T / tau
        print(f"{T * 1e6:6.0f} {T / tau:8.0f} | {ex.steps:14d} {w_ex:7.2f} | " + "; ".join(cells)
              + f" | {win}"
              + (f" (T/{best[0]})" if win == "implicit" else ""), flush=True)
    if last_ex is not None and first_im is not None:
        print(f"measured crossover T / tau_min ~ {math.sqrt(last_ex * first_im):.0f} "
              f"(between {last_ex:.0f} and {first_im:.0f})")


if __name__ == "__main__":
    main()
