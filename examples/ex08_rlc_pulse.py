"""A press's own pulse through the studies: the synthetic capacitor-bank discharge of
scenes/rlc.toml (its coil-current trace written by ex07_rlc_trace.py) cross-checked and designed for.

Shows a ``"current"`` trace scene (docs/scenes.md: the pressure ``mu0 (k I)^2 / 2`` of the coil
current, ``pulse.amplitude`` its peak pressure, ``pulse.period`` its first hump's duration) in
``comparisons.crosscheck.crosscheck`` (the split by cause: the one pulse is the trace cut at the
end of its first hump, the recompaction what the later, decaying humps add; docs/comparisons.md)
and in ``comparisons.design.fe_design`` (the peak pressure, and the ``scale`` on the trace as
measured, that gives a target density, lumped then FE-corrected). Coarse here, as ex04 and ex06;
the measured numbers are in docs/results.md ("Real pulses").

    python examples/ex08_rlc_pulse.py [OUT]   # writes OUT/rlc_crosscheck/ and OUT/rlc_design.sqlite
"""
import sys
from pathlib import Path

import fem
from comparisons.crosscheck import crosscheck, write
from comparisons.design import fe_design


def main(out):
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    scene = fem.load_scene("scenes/rlc.toml")
    print(scene.title)

    cc = crosscheck(scene, levels=2, finest=50)
    parts = {cause: value for cause, (value, _) in cc.split.parts().items()}
    print(f"  crosscheck: rel_diff {100 * cc.rel_diff:+.3f} % +- {100 * cc.rel_err:.3f} %, of which "
          + ", ".join(f"{c} {100 * v:+.3f} %" for c, v in parts.items()))
    one = cc.split.one.scene.pulse  # the trace up to the end of its first hump
    print(f"  one pulse: the trace cut at {one.period * 1e6:.2f} us ({one.trace.time.size} of "
          f"{scene.pulse.trace.time.size} points); the later humps add {100 * parts['recompaction']:+.3f} %")
    write(cc, out / "rlc_crosscheck")

    coarse = fem.load_scene("scenes/rlc.toml", {"fem.refinement": 0.25})
    target = 2800.0  # kg/m^3
    d = fe_design(coarse, target, tol=1e-3, store_path=out / "rlc_design.sqlite", workers=2)
    print(f"  design for {target / 1e3:g} g/cm^3: lumped peak {d.p_m_lumped / 1e9:.4f} GPa (scale "
          f"{d.scale_lumped:.4f}), FE peak {d.p_m_fem / 1e9:.4f} GPa (scale {d.scale_fem:.4f} on the "
          f"trace as measured): FE density {d.rho_fem / 1e3:.4f} +- {d.rho_fem_err / 1e3:.4f} g/cm^3")
    print(f"  {d.message}")
    return {"cc": cc, "d": d, "scene": scene, "coarse": coarse, "target": target}


if __name__ == "__main__":
    main(Path(sys.argv[1] if len(sys.argv) > 1 else "out/examples"))
