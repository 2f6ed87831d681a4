"""Speed of the FE model ; run ``python benchmarks/bench_fem.py``.

Prints (wall-clock; the first call loads numba's cache and is excluded):

1. the default scene (``scenes/default.toml``: AM, r_m 1 mm, R0 10 mm, R_c0 11 mm, p_m 0.5 GPa,
   T 29 us, 200 + 20 elements) run to its end (target < 10 s);
2. the explicit cost per element-step at 1000 elements (900 powder + 100 shell), during the
   compaction (every point plastic) and during the elastic ringing after it (target <= 1 us);
3. the lumped model's time for the same scene.

``--baseline REV`` (a git revision, e.g. ``main``) also runs item 2 with the ``fem/`` package of
that revision (exported to a temporary directory as ``fem_base``; same process, same ``lumped``)
and prints the ratio of the costs per element-step, alternating the two to share the machine's load.
"""
import argparse
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from baseline import baseline_package  # noqa: E402  (benchmarks/baseline.py)

from fem import prepare, run  # noqa: E402
from fem.settings import load_scene  # noqa: E402
from lumped.solver import solve  # noqa: E402


def element_step_cost(run_fn, scene, ne, repeats=3):
    """Best of ``repeats``: seconds per element-step of ``run_fn(scene)``."""
    best = None
    for _ in range(repeats):
        t0 = time.perf_counter()
        r = run_fn(scene)
        w = time.perf_counter() - t0
        c = w / (r.steps * ne)
        best = c if best is None else min(best, c)
    return best, r.steps


def compare(rev):
    base = baseline_package(rev, "fem")
    default = ROOT / "scenes" / "default.toml"
    small = load_scene(default, {"fem.elements_powder": 10, "fem.elements_shell": 2, "fem.t_max": 1e-6})
    base.run(small), run(small)  # JIT/cache
    for label, tmax in (("compaction, 0..10 us", 10e-6), ("compaction + ringing, 0..30 us", 30e-6)):
        big = load_scene(default, {"fem.elements_powder": 900, "fem.elements_shell": 100, "fem.t_max": tmax,
                                   "fem.integrator": "explicit", "fem.output_every": 10 ** 6})
        c_base, n_base = element_step_cost(base.run, big, 1000)
        c_new, n_new = element_step_cost(run, big, 1000)
        print(f"1000 elements, {label}: {rev} {c_base * 1e6:.3f} us ({n_base} steps), this tree "
              f"{c_new * 1e6:.3f} us ({n_new} steps) per element-step: ratio {c_new / c_base:.3f}")


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--baseline", metavar="REV",
                    help="also compare the cost per element-step with fem/ of REV")
    args = ap.parse_args()
    if args.baseline:
        compare(args.baseline)
        return
    default = ROOT / "scenes" / "default.toml"
    # JIT/cache
    run(load_scene(default, {"fem.elements_powder": 10, "fem.elements_shell": 2, "fem.t_max": 1e-6}))

    sc = load_scene(default)
    plan = prepare(sc)
    t0 = time.perf_counter()
    r = run(plan)
    wall = time.perf_counter() - t0
    ne = plan.model.n_elements  # the automatic mesh
    print(f"default scene ({sc.title}), {ne} elements, explicit:")
    print(f"  {wall:.2f} s wall to its end: ended by {r.ended_by} at {r.t_end * 1e6:.1f} us, {r.steps} "
          f"steps, {wall / (r.steps * ne) * 1e6:.3f} us per element-step; rho_end {r.rho_end / 1e3:.4f} "
          "g/cm^3")

    for label, tmax in (("compaction, 0..10 us", 10e-6), ("compaction + ringing, 0..30 us", 30e-6)):
        big = load_scene(default, {"fem.elements_powder": 900, "fem.elements_shell": 100, "fem.t_max": tmax,
                                   "fem.integrator": "explicit", "fem.output_every": 10 ** 6})
        t0 = time.perf_counter()
        rb = run(big)
        w = time.perf_counter() - t0
        print(f"1000 elements, {label}: {rb.steps} steps in {w:.2f} s = "
              f"{w / (rb.steps * 1000) * 1e6:.3f} us per element-step")

    solve(sc)
    t0 = time.perf_counter()
    L = solve(sc)
    print(f"lumped model, same scene: {time.perf_counter() - t0:.3f} s (ended by {L.ended_by} at "
          f"{L.t_end * 1e6:.1f} us, rho_end {L.rho_end / 1e3:.4f} g/cm^3)")


if __name__ == "__main__":
    main()
