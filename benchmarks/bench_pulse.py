"""The cost of pulses as presses make them against the paper's sin^2, in one process (ratios: the
machine is shared): the lumped run and the FE run of the default scene under a damped train
(decrement 0.5 and 0.9) and under a 10^4-point pressure table and a 10^4-point current trace
(sin^2 sampled over two periods), each against the endless sin^2 train (the target: at most 1.2x).
Step counts, which do not depend on the machine, beside the times; the times are this process's
CPU time (another process on the machine does not count), the best of interleaved rounds (a slow
moment hits every case alike).

Run: python benchmarks/bench_pulse.py [--repeat N] [--lumped]
"""
import argparse
import sys
import time
from pathlib import Path

import numpy as np
from scipy.constants import mu_0

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

import fem  # noqa: E402
from fem.settings import load_scene, scene_from_dict  # noqa: E402
from lumped.solver import Prepared  # noqa: E402

POINTS = 10_000
K = 2000.0  # field per ampere of the current trace, 1/m


def scenes():
    """The default scene under each pulse."""
    base = load_scene(ROOT / "scenes" / "default.toml")
    T, p_m = base.pulse.period, base.pulse.amplitude
    t = np.linspace(0.0, 2 * T, POINTS)
    p = p_m * np.sin(np.pi * t / T) ** 2
    d = base.to_dict()
    table = {**d, "pulse": {"shape": "table", "time": t.tolist(), "pressure": p.tolist()}}
    current = {**d, "pulse": {"shape": "current", "time": t.tolist(),
                              "current": (np.sqrt(2 * p / mu_0) / K).tolist(), "field_per_ampere": K}}
    return {"sin2": base,
            "damped 0.9": load_scene(ROOT / "scenes" / "default.toml", {"pulse.decrement": 0.9}),
            "damped 0.5": load_scene(ROOT / "scenes" / "default.toml", {"pulse.decrement": 0.5}),
            f"table ({POINTS} points)": scene_from_dict(table),
            f"current ({POINTS} points)": scene_from_dict(current)}


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--repeat", type=int, default=3, help="FE timings per case, best taken (default 3)")
    ap.add_argument("--lumped", action="store_true", help="the lumped model only")
    args = ap.parse_args(argv)
    cases = scenes()
    prepared = {k: Prepared(s) for k, s in cases.items()}
    for P in prepared.values():  # compile (or load the numba cache) outside the timing
        P.run(P.pulse)
    if not args.lumped:
        fem.run(cases["sin2"])

    print("lumped model (default scene), best of 40 interleaved rounds of 50 runs:")
    times = dict.fromkeys(cases, float("inf"))
    for _ in range(40):
        for k, P in prepared.items():
            t0 = time.process_time()
            for _ in range(50):
                P.run(P.pulse)
            times[k] = min(times[k], (time.process_time() - t0) / 50)
    for k, P in prepared.items():
        r = P.result()
        print(f"  {k:22s} {times[k] * 1e6:8.1f} us  ratio {times[k] / times['sin2']:5.2f}  "
              f"{P.steps:4d} steps  rho_end {r.rho_end:.6f} kg/m^3 ({r.ended_by})")

    if args.lumped:
        return
    print(f"FE model (default scene; fem.run, its automatic integrator), best of {args.repeat} "
          "interleaved rounds:")
    plans, results = {k: fem.prepare(s) for k, s in cases.items()}, {}  # prepared outside the timing
    fe = dict.fromkeys(cases, float("inf"))
    for _ in range(args.repeat):
        for k, plan in plans.items():
            t0 = time.process_time()
            results[k] = fem.run(plan)
            fe[k] = min(fe[k], time.process_time() - t0)
    ref = None
    for k, r in results.items():
        dt = fe[k]
        ref = ref or (dt, r.steps)
        print(f"  {k:22s} {dt:8.2f} s   ratio {dt / ref[0]:5.2f}  {r.steps:6d} steps (ratio "
              f"{r.steps / ref[1]:4.2f}), per step {dt / r.steps / (ref[0] / ref[1]):4.2f}  rho_end "
              f"{r.rho_end:.4f} kg/m^3 ({r.integrator}, {r.ended_by}, t_end "
              f"{r.t_end * 1e6:.4g} us)")


if __name__ == "__main__":
    main()
