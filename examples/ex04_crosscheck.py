"""The cross-check: the FE against the lumped model on one scene, the difference split by cause.

Shows ``comparisons.crosscheck.crosscheck`` (the lumped model once; the FE on ``levels`` meshes
refined by 2, extrapolated; both models also on one pulse and the FE in the stiff limit, which split
``rel_diff = (fem - lumped) / lumped`` into uniformity, elastic and recompaction parts) and
``comparisons.crosscheck.write`` (report.md, crosscheck.csv and the plots). Coarse here (2 levels,
the finest 50 powder elements) so that it takes seconds; ``python -m comparisons crosscheck`` runs 3
levels on the scene's own mesh. Explained in docs/comparisons.md ("crosscheck: the main job"); what
each cause means: docs/fem.md ("Recompaction under a pulse train"); the measured numbers:
docs/results.md ("FE against lumped").

    python examples/ex04_crosscheck.py [OUT]   # writes OUT/crosscheck/ (report.md, crosscheck.csv, PNGs)

``main(OUT)`` returns the :class:`CrossCheck` (the tests import it and assert on it).
"""
import sys
from pathlib import Path

import fem
from comparisons.crosscheck import crosscheck, write


def main(out):
    out = Path(out)

    scene = fem.load_scene("scenes/default.toml")
    cc = crosscheck(scene, levels=2, finest=50)
    print(scene.title)
    print(f"  lumped rho_end = {cc.lumped.rho_end / 1e3:.5f} g/cm^3, FE rho_end = "
          f"{cc.extrapolation.value / 1e3:.5f} +- {cc.extrapolation.error / 1e3:.5f} g/cm^3 "
          f"({cc.extrapolation.kind}, meshes of {', '.join(str(r['elements_powder']) for r in cc.fem_rows)} "
          f"powder elements)")
    print(f"  rel_diff = {100 * cc.rel_diff:+.3f} % +- {100 * cc.rel_err:.3f} %, of which:")
    for cause, (value, error) in cc.split.parts().items():
        print(f"    {cause:12s} {100 * value:+.3f} % +- {100 * error:.3f} %")
    print(f"  dominant_cause = {cc.split.dominant_cause}")

    write(cc, out / "crosscheck")  # made if new; the provenance: the scene as run, the levels
    print(f"  written: {out / 'crosscheck'}/report.md, crosscheck.csv, crosscheck_causes.png, "
          "crosscheck_history.png, crosscheck_theta.png")
    return cc


if __name__ == "__main__":
    main(Path(sys.argv[1] if len(sys.argv) > 1 else "out/examples"))
