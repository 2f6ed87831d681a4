"""The lumped model from Python: load a scene, solve it, read the named fields of its result.

Shows: ``lumped.scene.load_scene`` (a validated, immutable scene, SI inside), ``lumped.solver.solve``
(a ``LumpedResult`` with named fields, like scipy's ``OdeResult``), ``with_overrides`` (the same
scene with another pulse) and ``summary()`` (the JSON dict of ``python -m lumped run --json``).
Explained in docs/lumped.md ("From Python", "The end of a run"); the equations in docs/model.md.

    python examples/ex01_lumped_run.py [OUT]     # from the repository root; writes OUT/lumped_run.json

``main(OUT)`` returns the scene and both results (the tests import it and assert on them).
"""
import json
import sys
from pathlib import Path

from lumped.scene import load_scene, with_overrides
from lumped.solver import solve


def main(out):
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)

    scene = load_scene("scenes/default.toml")
    r = solve(scene)
    print(scene.title)
    print(f"  rho_end = {r.rho_end / 1e3:.4f} g/cm^3 (theta_end = {r.theta_end:.4f}; "
          f"loose {scene.powder.rho0 / 1e3:.4f}, full {scene.powder.rho_max / 1e3:.4f} g/cm^3)")
    print(f"  ended_by = {r.ended_by} at t_end = {r.t_end * 1e6:.2f} us after {r.stops} stop(s); "
          f"t_compacted = {r.t_compacted * 1e6:.2f} us")
    print(f"  trajectory: {len(r.t)} points, R from {r.R[0] * 1e3:.3f} to {r.R[-1] * 1e3:.3f} mm, "
          f"peak speed {abs(r.v).max():.1f} m/s")

    # a scene is immutable: an override makes a new, validated one (here a pulse above the threshold)
    hard = solve(with_overrides(scene, {"pulse.amplitude": 2e9}))
    print(f"  at p_m = 2 GPa: rho_end = {hard.rho_end / 1e3:.4f} g/cm^3, ended_by = {hard.ended_by}, "
          f"impact_speed = {hard.impact_speed:.1f} m/s")

    (out / "lumped_run.json").write_text(json.dumps(r.summary(), indent=1))
    print(f"  written: {out / 'lumped_run.json'}")
    return scene, r, hard


if __name__ == "__main__":
    main(Path(sys.argv[1] if len(sys.argv) > 1 else "out/examples"))
