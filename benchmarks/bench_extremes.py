"""The extreme scenes (short and long pulses, a thin layer, zero porosity, thick shells, stiff) with
the default settings (automatic integrator and mesh); run
``python benchmarks/bench_extremes.py [NAME ...]``.

Prints per scene: elements (powder + shell), the integrator "auto" chose and ``T / tau_min``
(fem.auto), how the run ended, ``t_end``, steps, wall time (this machine), ``rho_end`` against the
lumped model's. Each must end by rest, zero porosity or (an endless train that keeps recompacting
the elastic compact) "recompacting", not by the time cap.
"""
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from fem import build_model, run  # noqa: E402
from fem.auto import element_transit_time  # noqa: E402
from fem.settings import load_scene  # noqa: E402
from lumped.scene import SceneError  # noqa: E402
from lumped.solver import solve as lumped_solve  # noqa: E402

CASES = {
    "default": {},
    "period 0.5 us": {"pulse.period": 0.5e-6},
    "period 10 ms": {"pulse.period": 10e-3},
    "rod 9.99 mm": {"geometry.rod_radius": 9.99e-3},
    "alpha-AM 5 GPa": {"powder.name": "alpha-AM", "pulse.amplitude": 5e9},
    "shell 0.3 m": {"geometry.shell_radius": 0.3},
    "shell 1.0 m": {"geometry.shell_radius": 1.0},
    "shell 0.3 m, 1 pulse": {"geometry.shell_radius": 0.3, "pulse.cycles": 1},
    "shell 1.0 m, 1 pulse": {"geometry.shell_radius": 1.0, "pulse.cycles": 1},
    "elastic_scale 100": {"fem.elastic_scale": 100.0},
}


def main(names):
    default = ROOT / "scenes" / "default.toml"
    run(load_scene(default, {"fem.elements_powder": 10, "fem.t_max": 1e-6}))  # numba cache
    print(f"{'scene':20s} {'elements':>9s} {'T/tau':>8s} {'integrator':>10s} {'ended by':>13s} "
          f"{'t_end us':>9s} {'steps':>8s} {'s':>7s} {'rho_end':>8s} {'lumped':>8s}")
    for name in names or CASES:
        sc = load_scene(default, {"fem.output_every": 10 ** 7, **CASES[name]})
        m = build_model(sc)
        L = lumped_solve(sc)
        t0 = time.perf_counter()
        try:
            r = run(sc)
        except SceneError as err:
            print(f"{name:20s} refused: {err}", flush=True)
            continue
        w = time.perf_counter() - t0
        npw = int(m.powder.sum())
        ratio = m.T / element_transit_time(m)
        print(f"{name:20s} {npw:4d}+{m.n_elements - npw:<4d} {ratio:8.0f} {r.integrator:>10s} "
              f"{r.ended_by:>13s} "
              f"{r.t_end * 1e6:9.1f} {r.steps:8d} {w:7.2f} {r.rho_end:8.1f} {L.rho_end:8.1f}", flush=True)


if __name__ == "__main__":
    main(sys.argv[1:])
