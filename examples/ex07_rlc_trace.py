"""A synthetic coil-current trace of a capacitor bank's discharge, written as a trace file.

Shows the damped current of docs/model.md ("Pulses as presses make them"): a bank ``C`` charged to
``U0`` discharging through the coil (``L``, ``R``) gives ``I(t) = U0 / (omega L) exp(-beta t)
sin(omega t)``, ``beta = R / 2L``, ``omega^2 = 1/(LC) - beta^2``; the magnetic pressure
``mu0 (k I)^2 / 2`` (``k`` the coil's turns per metre) is the damped sin^2 train of period
``T = pi / omega`` whose humps decay by ``decrement = exp(-2 beta T)``. The file is a trace as
docs/scenes.md ("Trace files") describes it, sampled as a scope would (25 ns), and says in its
header comment that it is SYNTHETIC, not a measurement. scenes/rlc_trace.csv is this script's
output (scenes/rlc.toml runs it: ``python -m comparisons crosscheck scenes/rlc.toml``).

    python examples/ex07_rlc_trace.py [OUT]   # writes OUT/rlc_trace.csv (OUT = scenes: the shipped one)
"""
import math
import sys
from pathlib import Path

import numpy as np


def main(out):
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    # the stated circuit (SI): a 100 uF bank at 13 kV into a 0.85 uH coil, 20 mOhm in all
    C, U0, L, R = 100e-6, 13e3, 0.85e-6, 20e-3
    turns_per_metre = 200.0  # the coil's N / l: its field per ampere at the shell, H / I (1/m)
    beta = R / (2 * L)
    omega = math.sqrt(1 / (L * C) - beta ** 2)
    T = math.pi / omega  # the current's half-period: the pressure's period
    decrement = math.exp(-2 * beta * T)  # each hump's envelope over the previous one's
    dt, humps = 25e-9, 7  # a scope's sampling, over seven half-periods
    t = np.arange(round(humps * T / dt) + 1) * dt
    current = U0 / (omega * L) * np.exp(-beta * t) * np.sin(omega * t)

    header = (f"# SYNTHETIC coil-current trace, NOT a measurement: written by examples/ex07_rlc_trace.py\n"
              f"# I(t) = U0/(omega L) exp(-beta t) sin(omega t) of a capacitor bank C = {C * 1e6:g} uF "
              f"charged to U0 = {U0 / 1e3:g} kV\n# discharging through L = {L * 1e6:g} uH, "
              f"R = {R * 1e3:g} mOhm: "
              f"beta = {beta:.6g} 1/s, omega = {omega:.6g} rad/s, half-period T = {T * 1e6:.6g} us,\n"
              f"# pressure decrement exp(-2 beta T) = {decrement:.6g}; the coil: {turns_per_metre:g} "
              f"turns per metre (pulse.field_per_ampere = {turns_per_metre:g})\nt [us], I [kA]\n")
    rows = "".join(f"{a * 1e6:.3f}, {b / 1e3:.6f}\n" for a, b in zip(t, current, strict=True))
    (out / "rlc_trace.csv").write_text(header + rows)

    print(f"RLC discharge: C = {C * 1e6:g} uF, U0 = {U0 / 1e3:g} kV, L = {L * 1e6:g} uH, "
          f"R = {R * 1e3:g} mOhm")
    print(f"  T = {T * 1e6:.4f} us (pi / omega), decrement = {decrement:.4f} (exp(-2 beta T)), peak current "
          f"{np.abs(current).max() / 1e3:.1f} kA, {t.size} points of {dt * 1e9:g} ns")
    print(f"  written: {out / 'rlc_trace.csv'}")
    return {"C": C, "U0": U0, "L": L, "R": R, "turns_per_metre": turns_per_metre, "beta": beta,
            "omega": omega, "T": T, "decrement": decrement, "dt": dt, "t": t, "current": current}


if __name__ == "__main__":
    main(Path(sys.argv[1] if len(sys.argv) > 1 else "out/examples"))
