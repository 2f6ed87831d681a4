"""An FE run written to a result directory, and its radial porosity profile drawn off-screen.

Shows ``fem.load_scene`` (the scene with its ``[fem]`` section; here a coarse mesh, a quarter of
the automatic element counts, so that the run takes about a second, and a frame written every
100 steps), ``fem.prepare`` (the run plan:
mesh, integrator, step, time cap, cost estimate, and the lumped run the cap came from),
``fem.run(plan, out=...)`` (result.xdmf + summary.json) and ``fem.render.render`` (the cross-section
with pyvista and the radial profiles with the lumped model's uniform value, no display needed).
Explained in docs/fem-usage.md ("From Python", "Output", "Pictures"); the model in docs/fem.md.

    python examples/ex03_fem_profile.py [OUT]   # writes OUT/fem_run/, OUT/fem_run.png, *_profiles.png

``main(OUT)`` returns the plan, the FE result and the pictures (the tests import it and assert on them).
"""
import sys
from pathlib import Path

import fem
from fem.render import render


def main(out):
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)

    scene = fem.load_scene("scenes/default.toml", {"fem.refinement": 0.25, "fem.output_every": 100})
    plan = fem.prepare(scene)
    print(scene.title)
    print(f"  plan: {plan.integrator}, {plan.elements_powder} powder + {plan.elements_shell} shell elements; "
          f"{plan.estimate.describe()}")
    r = fem.run(plan, out=out / "fem_run", force=True)  # force: replace the result of an earlier run
    print(f"  FE rho_end = {r.rho_end / 1e3:.4f} g/cm^3 (unloaded) against lumped "
          f"{plan.lumped.rho_end / 1e3:.4f} g/cm^3")
    print(f"  FE theta from {r.theta_min:.4f} to {r.theta_max:.4f} "
          f"(lumped, uniform: {plan.lumped.theta_end:.4f})")
    print(f"  ended_by = {r.ended_by} at t_end = {r.t_end * 1e6:.1f} us after {r.steps} steps; "
          f"energy_residual = {r.energy_residual:.1e}")

    pictures = render(out / "fem_run", out / "fem_run.png", field="theta", times_us=[5, 15, 30])
    print("  drawn: the written frames nearest 5, 15, 30 us: "
          + ", ".join(f"{t * 1e6:.2f}" for t in pictures.times) + " us")
    print(f"  written: {out / 'fem_run'}/, {pictures.out}, {pictures.profiles}")
    return plan, r, pictures


if __name__ == "__main__":
    main(Path(sys.argv[1] if len(sys.argv) > 1 else "out/examples"))
