"""Inverse design: the pulse amplitude for a target end density, by the lumped model, then
corrected by the FE.

Shows ``lumped.design.amplitude_for`` (the amplitude at the scene's period whose lumped end density
is the target, with the threshold ``p_m0`` and the margin below it) and
``comparisons.design.fe_design``, the Python entry point of ``python -m comparisons design``: the FE's
mesh error at the lumped answer, a secant search on a coarse mesh, the check on the scene's own mesh;
its FE runs are kept in a SQLite store (a second run reuses them). Coarse here: the scene's mesh is
a quarter of the automatic one (``fem.refinement = 0.25``). Explained in docs/lumped.md ("Inverse
design") and docs/comparisons.md ("design: the FE-verified inverse design").

    python examples/ex06_design.py [OUT]   # writes OUT/design.sqlite

``main(OUT)`` returns the lumped and the FE design (the tests import it and assert on them).
"""
import sys
from pathlib import Path

import fem
from comparisons.design import fe_design
from lumped.design import amplitude_for


def main(out):
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)

    scene = fem.load_scene("scenes/default.toml", {"fem.refinement": 0.25})
    target = 3000.0  # kg/m^3

    lum = amplitude_for(scene, target)
    print(scene.title)
    print(f"  target {target / 1e3:.4f} g/cm^3")
    print(f"  lumped: p_m = {lum.p_m / 1e9:.4f} GPa gives rho_end = {lum.rho_end / 1e3:.4f} g/cm^3; "
          f"threshold p_m0 = {lum.p_m0 / 1e9:.4f} GPa, margin = {100 * lum.margin:.1f} %")

    d = fe_design(scene, target, tol=1e-3, store_path=out / "design.sqlite", workers=2)
    print(f"  FE: p_m = {d.p_m_fem / 1e9:.4f} GPa gives rho_fem = {d.rho_fem / 1e3:.4f} +- "
          f"{d.rho_fem_err / 1e3:.4f} g/cm^3 ({d.fem_evaluations} FE runs); converged = {d.converged}, "
          f"reachable = {d.reachable}")
    print(f"  {d.message}")
    return lum, d


if __name__ == "__main__":
    main(Path(sys.argv[1] if len(sys.argv) > 1 else "out/examples"))
