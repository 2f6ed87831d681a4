"""The paper's curves (subsets of Figs. 2-6, :mod:`lumped.figures`) with FE points of the atlas's point
model on them (``python -m comparisons atlas --figures``, ``uniformity --figures``)."""
import math
from pathlib import Path

import numpy as np

from base import outputs

from . import study as at

#: (figure, curve index, key, values SI) of the FE points.
FIG_POINTS = (
    (2, 0, "pulse.amplitude", (0.3e9, 0.6e9, 0.9e9)),
    (3, 0, "geometry.rod_radius", (0.0, 5e-3, 9e-3)),
    (4, 1, "pulse.period", (10e-6, 30e-6, 100e-6)),
    (5, 0, "pulse.period", (10e-6, 30e-6, 100e-6)),
    (5, 3, "pulse.period", (10e-6, 30e-6, 100e-6)),
    (6, 0, "geometry.shell_radius", (10.5e-3, 12e-3, 15e-3)),
)


def points(amplitudes):
    """The figures' FE points as atlas points ``(powder, T us, r_m/R0, R_c0/R0, p_m/p_m0*, names)``
    (names ``fig<n>:<curve>``); ``amplitudes``: ``{powder: p_m0*}``."""
    from lumped.figures import figure_curves
    from lumped.scene import apply_overrides

    out = {}
    for n, i, key, values in FIG_POINTS:
        _, scene, _, _ = figure_curves(n)[i]
        for v in values:
            d = apply_overrides(scene.raw, {key: v})
            g, p = d["geometry"], d["powder"]["name"]
            if abs(g["powder_radius"] - at.R0) > 1e-12:
                raise ValueError("the figures' points need R0 = 10 mm")
            k = (p, round(d["pulse"]["period"] * 1e6, 9), g["rod_radius"] / at.R0, g["shell_radius"] / at.R0,
                 d["pulse"]["amplitude"] / amplitudes[p])
            out.setdefault(k, []).append(f"fig{n}:{i}")
    return [(*k, tuple(v)) for k, v in out.items()]


def plot(rows, directory):
    """Each figure's lumped curves with the FE points (extrapolated, error bars: the estimated error)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from lumped.figures import figure_curves, figure_data

    from ..sweeps.plot import unit_of

    figs = sorted({n for n, *_ in FIG_POINTS})
    ncol = 3
    nrow = math.ceil(len(figs) / ncol)
    fig, axs = plt.subplots(nrow, ncol, figsize=(4.6 * ncol, 3.9 * nrow), squeeze=False)
    for ax in axs.flat[len(figs):]:
        ax.set_visible(False)
    col = {"pulse.amplitude": "p_m_Pa", "geometry.rod_radius": "r_m_m", "pulse.period": "T_s",
           "geometry.shell_radius": "R_c0_m"}
    value = {"pulse.amplitude": lambda r: float(r["p_m"]), "pulse.period": lambda r: float(r["T"]),
             "geometry.rod_radius": lambda r: float(r["r_m_R0"]) * at.R0,
             "geometry.shell_radius": lambda r: float(r["R_c0_R0"]) * at.R0}
    for ax, n in zip(axs.flat, figs, strict=False):
        data = figure_data(n)
        curves = figure_curves(n)
        for k, (_fig, i, key, _values) in enumerate([fp for fp in FIG_POINTS if fp[0] == n]):
            lab = curves[i][0]
            xs = np.array([r[col[key]] for r in data if r["curve"] == lab])
            ys = np.array([r["rho_end_kg_m3"] for r in data if r["curve"] == lab])
            unit, f = unit_of(key)
            off = at.R0 if key == "geometry.shell_radius" else 0.0  # Fig. 6: Delta0 = R_c0 - R0
            ax.plot((xs - off) / f, ys / 1e3, "-", color=f"C{k}", label=f"lumped, {lab}")
            pts = [r for r in rows if f"fig{n}:{i}" in r["panels"].split(";") and r["status"] == "ok"]
            if pts:
                px = np.array([value[key](r) for r in pts])
                ax.plot((px - off) / f, np.array([float(r["lumped_rho_end"]) for r in pts]) / 1e3, "s",
                        mfc="none", color=f"C{k}", ms=7, label="lumped, same train as the FE")
                ax.errorbar((px - off) / f, np.array([float(r["fem_rho_end"]) for r in pts]) / 1e3,
                            yerr=np.array([float(r["rel_err"]) * float(r["lumped_rho_end"])
                                           for r in pts]) / 1e3,
                            fmt="o", color=f"C{k}", ms=5, capsize=3, label="FE (extrapolated)")
            ax.set_xlabel("Delta0 (mm)" if off else f"{key.split('.')[-1]} ({unit})")
            if key == "pulse.period":
                ax.set_xscale("log")
        ax.set_ylabel("rho_end (g/cm^3)")
        ax.set_title(f"Fig. {n}", fontsize=9)
        ax.legend(fontsize=6)
        ax.grid(alpha=0.3)
    fig.tight_layout()
    outputs.save_figure(fig, Path(directory) / "atlas_figures.png", dpi=110)
    plt.close(fig)
    return "atlas_figures.png"
