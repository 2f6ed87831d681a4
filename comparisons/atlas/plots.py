"""The validity atlas's plots: maps of each cause with their 1 % and 5 % contours
(:func:`comparisons.sweeps.plot.plot_map`), of the FE porosity spread and of the dominant cause; the
collapse of each cause on its groups with the fitted boundary."""
from pathlib import Path

import numpy as np

from base import outputs
from lumped.groups import features, score

from ..crosscheck.causes import CAUSES
from . import study as at
from .criterion import THRESHOLD, row_groups

COLOURS = ("0.85", "C2", "C3", "C4")


#: (panel name) -> (y axis key, where-keys of the store beyond the powder)
AXIS = {"r_m_R0": "geometry.rod_radius", "R_c0_R0": "geometry.shell_radius", "fraction": "pulse.amplitude"}


def _where(fixed, amplitude):
    w = {}
    if "R_c0_R0" in fixed:
        w["geometry.shell_radius"] = fixed["R_c0_R0"] * at.R0
    if "r_m_R0" in fixed:
        w["geometry.rod_radius"] = fixed["r_m_R0"] * at.R0
    if "fraction" in fixed:
        w["pulse.amplitude"] = fixed["fraction"] * amplitude
    return w


def plot_maps(store_path, powders, amplitudes, case_keys, directory, panels):
    """One figure per powder and panel: the three causes (1 % and 5 % contours), the FE porosity
    spread and the dominant cause. Returns the file names."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.colors import BoundaryNorm, ListedColormap

    from ..errors import BadInput
    from ..sweeps.plot import grid, human, label, plot_map, points

    files = []
    for p in powders:
        for k, (name, ykey, fixed) in enumerate(at.PANELS):
            if name not in panels:
                continue
            y = AXIS[ykey]
            where = {"powder.name": p, **_where(fixed, amplitudes[p])}
            fig, axs = plt.subplots(1, 5, figsize=(24, 4.4))
            try:
                for ax, c in zip(axs[:3], CAUSES, strict=True):
                    pts = points(store_path, ("pulse.period", y), f"rel_diff_{c}", at.POINT, where, case_keys)
                    cs = plot_map(ax, pts, "pulse.period", y, f"rel_diff_{c}",
                                  contours=[-0.05, -THRESHOLD, THRESHOLD, 0.05], center=0.0)
                    fig.colorbar(cs, ax=ax, label="part of (FE - lumped) / lumped")
                    ax.set_title(f"{p}, {name}: {c}", fontsize=9)
                pts = points(store_path, ("pulse.period", y), "theta_spread", at.POINT, where, case_keys)
                cs = plot_map(axs[3], pts, "pulse.period", y, "theta_spread", contours=[0.01, 0.05],
                              cmap="magma_r", percent=False)
                fig.colorbar(cs, ax=axs[3], label="FE theta_max - theta_min (train)")
                axs[3].set_title(f"{p}, {name}: FE porosity spread", fontsize=9)
                pts = points(store_path, ("pulse.period", y), "dominant_code", at.POINT, where, case_keys)
                xs, ys, Z = grid(pts)
                X, Y = human("pulse.period", xs), human(y, ys)
                cmap = ListedColormap(COLOURS)
                axs[4].pcolormesh(_edges(X, True), _edges(Y, at_log(Y)), np.ma.masked_invalid(Z), cmap=cmap,
                                  norm=BoundaryNorm(np.arange(-0.5, 4), 4))
                axs[4].set_xscale("log")
                if at_log(Y):
                    axs[4].set_yscale("log")
                axs[4].set_xlabel(label("pulse.period"))
                axs[4].set_ylabel(label(y))
                handles = [plt.Rectangle((0, 0), 1, 1, color=col) for col in COLOURS]
                axs[4].legend(handles, at.DOMINANT, fontsize=7, loc="best")
                axs[4].set_title(f"{p}, {name}: dominant cause", fontsize=9)
            except BadInput as err:
                axs[0].text(0.5, 0.5, str(err), ha="center", transform=axs[0].transAxes, wrap=True)
            fig.tight_layout()
            f = f"atlas_{k}_{p}.png"
            outputs.save_figure(fig, Path(directory) / f, dpi=100)
            plt.close(fig)
            files.append(f)
    return files


def at_log(v):
    v = np.asarray(v, dtype=float)
    return bool(v.size > 2 and v.min() > 0 and v.max() / v.min() > 20)


def _edges(v, log):
    v = np.asarray(v, dtype=float)
    if v.size == 1:
        return np.array([v[0] * 0.9, v[0] * 1.1])
    w = np.log(v) if log else v
    mid = 0.5 * (w[1:] + w[:-1])
    e = np.r_[w[0] - (mid[0] - w[0]), mid, w[-1] + (w[-1] - mid[-1])]
    return np.exp(e) if log else e


def plot_collapse(rows, crit, directory):
    """Per cause: the atlas's points in the cause's first two groups, coloured by the size of the
    part (red edge: beyond 1 %), with the fitted boundary (at the third group's median when there
    are three); below, the part against the criterion's score, the one combination of its groups
    the boundary is (> 0: beyond 1 %): the collapse."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.colors import LogNorm

    fig, axs = plt.subplots(2, 3, figsize=(16, 9))
    feats = [features(row_groups(r, crit["p_m0_star"])) for r in rows]
    for j, c in enumerate(CAUSES):
        b = crit["causes"][c]
        gs = b["groups"]
        X = [np.array([f[g] for f in feats]) for g in gs]
        v = np.array([abs(float(r[f"rel_diff_{c}"])) for r in rows])
        ax = axs[0, j]
        sc = ax.scatter(X[0], X[1], c=np.maximum(v, 1e-5), norm=LogNorm(1e-4, max(0.2, v.max())),
                        cmap="viridis", s=14, edgecolors=np.where(v > THRESHOLD, "r", "none"), linewidths=0.6)
        fig.colorbar(sc, ax=ax, label=f"|{c} part|")
        A, B = np.meshgrid(np.linspace(X[0].min(), X[0].max(), 200), np.linspace(X[1].min(), X[1].max(), 200))
        rest = [np.full(A.size, float(np.median(x))) for x in X[2:]]
        S = score(b, A.ravel(), B.ravel(), *rest).reshape(A.shape)
        ax.contour(A, B, S, levels=[0.0], colors="k", linewidths=1.5)
        ax.set_xlabel(coord_name(gs[0]))
        ax.set_ylabel(coord_name(gs[1]))
        extra = f" (at the median {coord_name(gs[2])})" if len(gs) > 2 else ""
        ax.set_title(f"{c}: the 1 % boundary{extra}; held-out misclassified "
                     f"{100 * b['misclassified_test']:.1f} %", fontsize=8)
        ax = axs[1, j]
        s = score(b, *X)
        for k, p in enumerate(sorted({r["powder"] for r in rows})):
            sel = np.array([r["powder"] == p for r in rows])
            ax.scatter(s[sel], np.maximum(v[sel], 1e-5), s=10, color=f"C{k}", label=p, alpha=0.7)
        ax.axhline(THRESHOLD, color="k", ls="--", lw=1)
        ax.axvline(0.0, color="k", lw=1)
        ax.set_yscale("log")
        ax.set_xlabel(f"criterion score in ({', '.join(gs)})")
        ax.set_ylabel(f"|{c} part|")
        ax.legend(fontsize=7)
        ax.grid(alpha=0.3)
    fig.tight_layout()
    outputs.save_figure(fig, Path(directory) / "atlas_collapse.png", dpi=100)
    plt.close(fig)
    return "atlas_collapse.png"


def coord_name(g):
    return f"log10(1 + {g})" if g in ("shell_transit", "mass_ratio") else f"log10({g})"
