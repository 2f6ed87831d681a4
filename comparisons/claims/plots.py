"""The paper's Figs. 1 and 3-6 redrawn with the FE beside the lumped model (``claims_fig<N>.png``).

Two panels: the paper's endless train (left) and one pulse (right). Per curve (one colour): the
lumped model (solid line; ``x`` where it ends by creep), the FE (circles, the mesh error as error
bars; open squares where it ends by the time cap or recompacting; crosses at the bottom where it
refuses the train or failed). Units: us, mm, g/cm^3, GPa.
"""
from pathlib import Path

import numpy as np

from base import outputs

R0 = 10e-3
US = 1e-6
TITLES = {1: "threshold amplitude p_m0(T)", 3: "rho_end(r_m)", 4: "rho_end(T), rods", 5: "rho_end(T), shells",
          6: "rho_end(Delta0)"}
XLABEL = {1: "T, us", 3: "r_m / R0", 4: "T, us", 5: "T, us", 6: "Delta0 = R_c0 - R0, mm"}


def _x(n, x):
    x = np.asarray(x, dtype=float)
    return {1: x / US, 3: x / R0, 4: x / US, 5: x / US, 6: (x - R0) / 1e-3}[n]


def _y(n, y):
    return np.asarray(y, dtype=float) / (1e9 if n == 1 else 1e3)


def _panel(ax, n, data, lumped, fem, keys):
    for i, key in enumerate(keys):
        col = f"C{i}"
        pc, lum = data[lumped][key]
        x = _x(n, lum.x)
        ax.plot(x, _y(n, lum.y), "-", color=col, lw=1.6, label=f"{pc.label}: lumped")
        creep = np.array([f == "creep" for f in lum.flags])
        if creep.any():
            ax.plot(x[creep], _y(n, lum.y[creep]), "x", color=col, ms=5)
        c = data[fem][key][1]
        ok = np.isfinite(c.y)
        ax.errorbar(x[ok], _y(n, c.y[ok]), yerr=_y(n, c.err[ok]), fmt="o--", color=col, ms=4, lw=0.8,
                    capsize=2, label=f"{pc.label}: FE")
        odd = np.array([bool(f) and not f.startswith(("refused", "failed")) for f in c.flags]) & ok
        if odd.any():
            ax.plot(x[odd], _y(n, c.y[odd]), "s", color=col, mfc="none", ms=8, mew=0.8)
        if (~ok).any():
            ax.plot(x[~ok], np.full(int((~ok).sum()), 0.02), "x", color=col, ms=6,
                    transform=ax.get_xaxis_transform())
    ax.set_xlabel(XLABEL[n])
    ax.set_ylabel("p_m0, GPa" if n == 1 else "rho_end, g/cm^3")
    if n in (4, 5):
        ax.set_xscale("log")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=6, ncol=2)


def plot_figure(n, data, path):
    """Figure ``n`` from ``data`` (``{model: {(figure, index): (PaperCurve, Curve)}}``) into ``path``:
    the endless train (left) and one pulse (right)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axs = plt.subplots(1, 2, figsize=(13, 5.2), dpi=100, sharey=True)
    keys = sorted(k for k in data["lumped"] if k[0] == n)
    _panel(axs[0], n, data, "lumped", "fem", keys)
    _panel(axs[1], n, data, "lumped_one_pulse", "fem_one_pulse", keys)
    axs[0].set_title(f"Fig. {n}: {TITLES[n]}, endless train (squares: FE not at rest; x: lumped creep, "
                     "or at the bottom: FE refused)", fontsize=8)
    axs[1].set_title(f"Fig. {n}: {TITLES[n]}, one pulse", fontsize=8)
    fig.tight_layout()
    outputs.save_figure(fig, path)
    plt.close(fig)
    return path


def plot_all(data, directory):
    """Every figure of the claims into ``directory``; returns the file names."""
    figs = sorted({k[0] for k in data["lumped"]})
    return [Path(plot_figure(n, data, Path(directory) / f"claims_fig{n}.png")).name for n in figs]
