"""The automatic integrator choice by cost at equal error: run ``python benchmarks/bench_auto.py
[--quick] [--steps N,N,...] [--json FILE]``.

Scene: the default geometry, AM, p_m 0.5 GPa, one sin^2 pulse of period T (``cycles = 1``). For each
T and powder mesh (automatic shell): the explicit run (converged in time at its CFL step: the
reference of its mesh) and the implicit at ``T/N`` for several N (``--steps``), and, where "auto"
picks the implicit integrator, the implicit at the step it picks (marked "(auto)"). Printed per
case: steps, wall seconds, ``rho_end`` and ``theta_min``; for the implicit runs the error against
the explicit of the same mesh (relative in ``rho_end``, absolute in ``theta_min``) and whether it
is within the tolerances of "equal error" (:data:`fem.auto.RHO_TOL`, :data:`fem.auto.THETA_TOL`). Then:

- the cost model of :mod:`fem.cost` against the measured seconds (the implicit step's cost in
  explicit element-steps: its fixed part and its part per element, fitted here; the constants in
  :mod:`fem.cost` are what this prints, on the machine it ran on);
- per case, the cheaper integrator at equal error as measured (the explicit, or the cheapest
  implicit step within the tolerances) against the one ``fem.integrator = "auto"`` picks.

Wall times are of this machine (shared: compare the ratios, the step counts are exact).
"""
import argparse
import json
import math
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from fem import prepare, run  # noqa: E402
from fem.auto import RHO_TOL, THETA_TOL  # noqa: E402
from fem.settings import scene_from_dict  # noqa: E402

GEOM = {"rod_radius": 1e-3, "powder_radius": 10e-3, "shell_radius": 11e-3}
#: per period the powder meshes; the implicit steps per period
FULL = {"grid": {29e-6: [25, 200, 800], 120e-6: [25, 200], 500e-6: [25, 200, 800], 10e-3: [25]},
        "steps": [100, 200, 400, 1600]}
QUICK = {"grid": {29e-6: [25, 200], 500e-6: [25, 200], 10e-3: [25]}, "steps": [200, 400, 1600]}
UNLIMITED = {"max_steps": math.inf, "max_work": math.inf}  # the benchmark's own limit below
#: explicit runs above this many element-steps are skipped (minutes each)
MAX_ELEMENT_STEPS = 4e8


def scene(T, n, **fem):
    return scene_from_dict({"geometry": GEOM, "powder": {"name": "AM"},
                            "pulse": {"amplitude": 0.5e9, "period": T, "cycles": 1},
                            "fem": {"output_every": 10 ** 7, "elements_powder": n, **fem}})


def timed(plan):
    t0 = time.perf_counter()
    r = run(plan)
    return r, time.perf_counter() - t0


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--json", default=None, help="write the measurements to this file")
    ap.add_argument("--steps", default=None, help="implicit steps per period, separated by commas")
    args = ap.parse_args()
    grid = dict(QUICK if args.quick else FULL)
    if args.steps:
        grid["steps"] = [int(s) for s in args.steps.split(",")]
    for integ in ("explicit", "implicit"):  # load the compiled kernels
        run(scene(29e-6, 10, integrator=integ, t_max=1e-6))
    rows = []
    print(f"{'T us':>6} {'n':>5} {'integrator':>10} {'N':>6} {'steps':>8} {'s':>8} {'rho_end':>9} "
          f"{'theta_min':>9} {'d rho':>9} {'d theta':>8} ok")
    for T, meshes in grid["grid"].items():
        for n in meshes:
            pe = prepare(scene(T, n, integrator="explicit"), **UNLIMITED)
            if pe.estimate.work > MAX_ELEMENT_STEPS:
                print(f"{T * 1e6:6.0f} {n:5d} explicit skipped (~{pe.estimate.work:.2g} element-steps)")
                continue
            ex, w = timed(pe)
            pa = prepare(scene(T, n), **UNLIMITED)
            auto = pa.integrator
            rows.append({"T": T, "n": n, "integrator": "explicit", "N": None, "steps": ex.steps, "s": w,
                         "elements": pe.model.n_elements, "rho_end": ex.rho_end, "theta_min": ex.theta_min,
                         "auto": auto})
            print(f"{T * 1e6:6.0f} {n:5d} {'explicit':>10} {'':>6} {ex.steps:8d} {w:8.2f} {ex.rho_end:9.2f} "
                  f"{ex.theta_min:9.4f}", flush=True)
            steps = [(N, prepare(scene(T, n, integrator="implicit", dt=T / N), **UNLIMITED))
                     for N in grid["steps"]]
            if auto == "implicit":  # the step "auto" chose, measured too
                steps.append((round(T / pa.dt), pa))
            for N, pi in steps:
                im, wi = timed(pi)
                d_rho = im.rho_end / ex.rho_end - 1.0
                d_th = im.theta_min - ex.theta_min
                ok = abs(d_rho) <= RHO_TOL and abs(d_th) <= THETA_TOL
                rows.append({"T": T, "n": n, "integrator": "implicit", "N": N, "steps": im.steps, "s": wi,
                             "elements": pi.model.n_elements, "rho_end": im.rho_end,
                             "theta_min": im.theta_min, "d_rho": d_rho, "d_theta": d_th, "ok": ok,
                             "auto": auto, "auto_step": pi is pa})
                print(f"{T * 1e6:6.0f} {n:5d} {'implicit':>10} {N:6d} {im.steps:8d} {wi:8.2f} "
                      f"{im.rho_end:9.2f} {im.theta_min:9.4f} {d_rho:+9.1e} {d_th:+8.4f} "
                      f"{'yes' if ok else 'no'}{' (auto)' if pi is pa else ''}", flush=True)
    ex = [r for r in rows if r["integrator"] == "explicit"]
    im = [r for r in rows if r["integrator"] == "implicit"]
    per_el_step = np.median([r["s"] / (r["steps"] * r["elements"]) for r in ex])
    A = np.array([[1.0, r["elements"]] for r in im])
    b = np.array([r["s"] / r["steps"] / per_el_step for r in im])
    fixed, per_el = np.linalg.lstsq(A, b, rcond=None)[0]
    print(f"\ncost model: explicit {per_el_step * 1e9:.0f} ns per element-step (median); an implicit step "
          f"costs {fixed:.3g} + {per_el:.3g} x elements explicit element-steps (least squares)")
    print(f"\n{'T us':>6} {'n':>5} | cheaper at equal error (measured) | auto picks")
    agree = 0
    for e in ex:
        cands = [("explicit", e["s"])] + [(f"implicit T/{r['N']}", r["s"]) for r in im
                                          if r["T"] == e["T"] and r["n"] == e["n"] and r["ok"]]
        best = min(cands, key=lambda c: c[1])
        agree += best[0].split()[0] == e["auto"]
        print(f"{e['T'] * 1e6:6.0f} {e['n']:5d} | {best[0]:>14s} ({best[1]:.2f} s) | {e['auto']}")
    print(f"auto agrees with the measured cheaper in {agree} of {len(ex)} cases")
    if args.json:
        out = {"rows": rows, "explicit_s_per_element_step": per_el_step, "implicit_step_fixed": fixed,
               "implicit_step_per_element": per_el}
        Path(args.json).write_text(json.dumps(out, indent=1, default=float))


if __name__ == "__main__":
    main()
