"""The threshold amplitude ``p_m0(T)`` over a few periods, and its plot (the paper's Fig. 1).

From ``p_m0`` on the compact reaches zero porosity, with an elastic impact that can crack it; the
curve has a minimum (the period at which the least amplitude densifies fully) and rises towards
the quasi-static limit. Shows ``lumped.threshold.p_m0`` (bisection to ``rtol``) reusing one
``lumped.solver.Prepared`` for all periods. Explained in docs/model.md ("The threshold amplitude
p_m0(T)", the published numbers under "Figures of the paper"); the command: docs/lumped.md
(``python -m lumped threshold``, ``python -m lumped figure 1`` for the whole figure).

    python examples/ex02_threshold_curve.py [OUT]   # writes OUT/threshold_curve.png

``main(OUT)`` returns the periods and their thresholds (Pa) (the tests import it and assert on them).
"""
import sys
from pathlib import Path

from matplotlib.figure import Figure  # no pyplot: drawn on the Agg canvas, no display needed

from lumped.scene import load_scene
from lumped.solver import Prepared
from lumped.threshold import p_m0


def main(out):
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)

    scene = load_scene("scenes/default.toml")
    prepared = Prepared(scene)  # what all runs of one geometry and powder share
    periods = [10e-6, 20e-6, 29e-6, 40e-6, 80e-6]
    thresholds = [p_m0(scene, T=T, rtol=1e-3, prepared=prepared) for T in periods]

    print(f"{scene.powder.name}: threshold amplitude p_m0(T)")
    for T, p in zip(periods, thresholds, strict=True):
        print(f"  T = {T * 1e6:5.1f} us: p_m0 = {p / 1e9:.3f} GPa")
    T_best, p_best = min(zip(periods, thresholds, strict=True), key=lambda tp: tp[1])
    print(f"  lowest: p_m0 = {p_best / 1e9:.3f} GPa at T = {T_best * 1e6:.1f} us")

    fig = Figure(figsize=(6, 4))
    ax = fig.subplots()
    ax.plot([T * 1e6 for T in periods], [p / 1e9 for p in thresholds], "o-")
    ax.set_xscale("log")
    ax.set_xlabel("pulse period T [us]")
    ax.set_ylabel("threshold amplitude p_m0 [GPa]")
    ax.set_title(f"{scene.title}\nabove the curve: zero porosity and an elastic impact", fontsize=8)
    ax.grid(alpha=0.3)
    fig.savefig(out / "threshold_curve.png", dpi=100, bbox_inches="tight")
    print(f"  written: {out / 'threshold_curve.png'}")
    return periods, thresholds


if __name__ == "__main__":
    main(Path(sys.argv[1] if len(sys.argv) > 1 else "out/examples"))
