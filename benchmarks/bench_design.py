"""Cost of the FE-verified design (``python -m comparisons design``); run
``python benchmarks/bench_design.py [--workers N]``.

For each case (the default scene at 3000 kg/m^3, the same scene without a shell) it runs
:func:`comparisons.design.fe_design` in this process on a fresh store and prints: the FE runs used,
their steps (the machine-independent cost), the design's wall time, and the ratio of that time to
one ``fem run`` of the scene at the lumped pulse, measured in the same process just before (the
baseline: the design's cost in runs of the scene's own mesh). The first FE run in the process
loads numba's cache and is excluded from both. Goal: <= 10 FE runs, <= 20 s on 2 cores.
"""
import argparse
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

import fem  # noqa: E402
from comparisons.design import fe_design  # noqa: E402
from fem.settings import load_scene  # noqa: E402
from lumped.design import amplitude_for  # noqa: E402
from lumped.scene import with_overrides  # noqa: E402

CASES = (("default scene, 3000 kg/m^3", {}, 3000.0),
         ("no shell, 3000 kg/m^3", {"geometry.shell_radius": 10e-3}, 3000.0))


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--workers", type=int, default=None, help="runner processes (default: CPU count)")
    args = ap.parse_args(argv)
    default = ROOT / "scenes" / "default.toml"
    fem.run(load_scene(default, {"fem.elements_powder": 10, "fem.t_max": 1e-6}))  # load the kernels
    print(f"{'case':28s} {'FE runs':>7s} {'steps':>8s} {'design s':>9s} {'1 run s':>8s} {'ratio':>6s}  "
          "p_m lumped -> FE (GPa)")
    for name, over, rho in CASES:
        scene = load_scene(default, over or None)
        p_l = amplitude_for(scene, rho).p_m
        t0 = time.perf_counter()
        fem.run(with_overrides(scene, {"pulse.amplitude": p_l}))
        one = time.perf_counter() - t0
        with tempfile.TemporaryDirectory() as tmp:
            t0 = time.perf_counter()
            d = fe_design(scene, rho, store_path=Path(tmp) / "store.sqlite", workers=args.workers)
            wall = time.perf_counter() - t0
        print(f"{name:28s} {d.fem_evaluations:7d} {d.runs.steps:8d} {wall:9.2f} {one:8.2f} "
              f"{wall / one:6.2f}  "
              f"{d.p_m_lumped / 1e9:.6g} -> {d.p_m_fem / 1e9:.6g}" + ("" if d.ok else f"  ({d.message})"))


if __name__ == "__main__":
    main()
