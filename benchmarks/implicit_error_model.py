"""The implicit integrator's error model (docs/results.md, section 5, "The implicit integrator's
accuracy", the table "The error model"): run ``python benchmarks/implicit_error_model.py [--quick]
[--json FILE]``.

Scene: ``scenes/default.toml`` (default geometry, AM, p_m 0.5 GPa, endless sin^2 train) with
``pulse.period`` 29 us (the default), 500 us and 10 ms, on 25, 50, 100 and 200 powder elements
(automatic shell; ``--quick``: 25 and 50). Per period and mesh the implicit integrator at the steps
T/100 .. T/1600, each run to its end (rest), measured against a limit on the same mesh:

- 29 us: the explicit run (converged in time at its CFL step);
- 500 us and 10 ms: Richardson extrapolation, order 1, from the implicit runs at T/1600 and T/3200.

Printed per run: steps, Newton iterations, ``rho_end``, ``theta_min``, energy residual, the
relative error of ``rho_end`` and the absolute error of ``theta_min``; then the table in
results.md's layout (``error (theta error) steps/iterations``; for the long pulses one row over
the meshes, the errors as their mean, the steps as their range) and, for the long pulses, the
spread of the error over the meshes. Step counts are the cost measure (the machine is shared).

The Newton iterations are not a field of :class:`fem.result.FemResult`: they are read from the
stepper (``fem.implicit.HHTStepper.iterations``, every iteration done, those of attempts cut or
retried included), which this script captures by wrapping ``HHTStepper.start``.
"""
import argparse
import json
import math
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

import fem  # noqa: E402
from fem.implicit import HHTStepper  # noqa: E402
from fem.settings import load_scene  # noqa: E402

PERIODS = {29e-6: "29 us", 500e-6: "500 us", 10e-3: "10 ms"}
MESHES, QUICK_MESHES = [25, 50, 100, 200], [25, 50]
STEPS = [100, 200, 400, 800, 1600]
RICHARDSON = (1600, 3200)  # the long pulses' limit: order 1 from these two steps
UNLIMITED = {"max_steps": math.inf, "max_work": math.inf}

_steppers = []  # the implicit stepper of the current run (its Newton iterations)
_start = HHTStepper.start


def _recording_start(self, state):
    _steppers.append(self)
    return _start(self, state)


HHTStepper.start = _recording_start


def measure(T, n, integrator, N=None):
    over = {"pulse.period": T, "fem.elements_powder": n, "fem.integrator": integrator,
            "fem.output_every": 10 ** 7}
    if N is not None:
        over["fem.dt"] = T / N
    plan = fem.prepare(load_scene(ROOT / "scenes" / "default.toml", over), **UNLIMITED)
    _steppers.clear()
    r = fem.run(plan)
    return {"T": T, "n": n, "integrator": integrator, "N": N, "elements": plan.model.n_elements,
            "steps": r.steps, "newton": _steppers[-1].iterations if _steppers else None, "rho_end": r.rho_end,
            "theta_min": r.theta_min, "energy_residual": r.energy_residual, "ended_by": r.ended_by}


def sci(x):
    """``-7.6e-4`` (two digits, no padded exponent)."""
    m, e = f"{x:+.1e}".split("e")
    return f"{m}e{int(e)}"


def label(r):
    return "explicit" if r["N"] is None else f"T/{r['N']}"


def dtheta(x):
    return "0.000" if round(x, 3) == 0 else f"{x:+.3f}"


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--quick", action="store_true", help="the meshes 25 and 50 only")
    ap.add_argument("--json", default=None, help="write the measurements to this file")
    args = ap.parse_args()
    meshes = QUICK_MESHES if args.quick else MESHES
    measure(29e-6, 10, "implicit", 50)  # load the compiled kernels
    measure(29e-6, 10, "explicit")
    runs, limits = [], {}
    print(f"{'T':>6} {'n':>4} {'run':>9} {'steps':>7} {'newton':>7} {'rho_end':>9} {'theta_min':>9} "
          f"{'energy':>9} {'d rho':>9} {'d theta':>8}")
    for T, name in PERIODS.items():
        for n in meshes:
            own = [measure(T, n, "implicit", N) for N in STEPS]
            if T == 29e-6:
                ref = measure(T, n, "explicit")
                limit = (ref["rho_end"], ref["theta_min"])
                extra = [ref]
            else:
                extra = [r for r in own if r["N"] in RICHARDSON]
                extra += [measure(T, n, "implicit", N) for N in RICHARDSON if N not in STEPS]
                a, b = sorted(extra, key=lambda r: r["N"])  # T/1600, T/3200
                limit = (2 * b["rho_end"] - a["rho_end"], 2 * b["theta_min"] - a["theta_min"])
            limits[f"{T}/{n}"] = limit
            for r in own + [r for r in extra if r not in own]:
                r["d_rho"] = r["rho_end"] / limit[0] - 1.0
                r["d_theta"] = r["theta_min"] - limit[1]
                runs.append(r)
                err = f"{sci(r['d_rho']):>9} {dtheta(r['d_theta']):>8}" if r["N"] else f"{'(limit)':>18}"
                print(f"{name:>6} {n:4d} {label(r):>9} {r['steps']:7d} {r['newton'] or '':>7} "
                      f"{r['rho_end']:9.3f} {r['theta_min']:9.4f} {r['energy_residual']:+9.1e} {err} "
                      f"{r['ended_by']}", flush=True)
            print(f"{name:>6} {n:4d} {'limit':>9} {'':>15} {limit[0]:9.3f} {limit[1]:9.4f}", flush=True)

    def at(T, n, N):
        return next(r for r in runs if r["T"] == T and r["n"] == n and r["N"] == N)

    print("\n| pulse | elements | " + " | ".join(f"T/{N}" for N in STEPS) + " |")
    print("|---|---|" + "---|" * len(STEPS))
    for T, name in PERIODS.items():
        if T == 29e-6:
            for i, n in enumerate(meshes):
                head = f"{name} (against explicit on the mesh)" if i == 0 else ""
                cells = [f"{sci(r['d_rho'])} ({dtheta(r['d_theta'])}) {r['steps']}/{r['newton']}"
                         for r in (at(T, n, N) for N in STEPS)]
                print(f"| {head} | {n} | ".replace("|  |", "| |") + " | ".join(cells) + " |")
            continue
        cells = []
        for N in STEPS:
            rs = [at(T, n, N) for n in meshes]
            d_rho = sum(r["d_rho"] for r in rs) / len(rs)
            d_th = sum(r["d_theta"] for r in rs) / len(rs)
            steps = [r["steps"] for r in rs]
            cells.append(f"{sci(d_rho)} ({dtheta(d_th)}) {min(steps)}-{max(steps)}")
        head = f"{name} (against Richardson from T/{RICHARDSON[0]}, T/{RICHARDSON[1]})" \
            if T == 500e-6 else f"{name} (the same)"
        print(f"| {head} | {meshes[0]} .. {meshes[-1]} | " + " | ".join(cells) + " |")
    print("\nlong pulses, the error of rho_end per mesh (spread: largest less smallest):")
    for T, name in PERIODS.items():
        if T == 29e-6:
            continue
        for N in STEPS:
            d = [at(T, n, N)["d_rho"] for n in meshes]
            per = " ".join(f"{n}: {sci(x):>8}" for n, x in zip(meshes, d, strict=True))
            print(f"{name:>6} T/{N:<5d} {per}  spread {max(d) - min(d):.1e}")
    worst = max(runs, key=lambda r: abs(r["energy_residual"]))
    print(f"\nlargest energy residual {worst['energy_residual']:+.1e} ({PERIODS[worst['T']]}, {worst['n']} "
          f"elements, {label(worst)}); "
          f"ended by {sorted({r['ended_by'] for r in runs})}")
    if args.json:
        Path(args.json).write_text(json.dumps({"runs": runs, "limits": limits}, indent=1))


if __name__ == "__main__":
    main()
