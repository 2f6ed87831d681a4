"""The validity atlas's plots: maps of each cause with their 1 % and 5 % contours
(:func:`comparisons.sweeps.plot.plot_map`), of the FE porosity spread and of the dominant cause,
with the held-out points marked, from a run's store or from the atlas's table (the shipped data:
``atlas --report-only``); the collapse of each cause on its groups with the fitted boundary."""
import math
from pathlib import Path

import numpy as np

from base import outputs
from lumped.groups import VANISHING, features, score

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


def store_source(store_path, amplitudes, case_keys):
    """The maps' points from the sweep store of a run: ``source(powder, panel, z)`` gives
    ``[((T, y), z, status)]`` (:func:`comparisons.sweeps.plot.points`; SI, ``y`` the panel's axis:
    rod or shell radius, amplitude)."""
    from ..sweeps.plot import points

    def source(powder, panel, z):
        _, ykey, fixed = panel
        where = {"powder.name": powder, **_where(fixed, amplitudes[powder])}
        return points(store_path, ("pulse.period", AXIS[ykey]), z, at.POINT, where, case_keys)

    return source


def row_coords(row, R0=at.R0):
    """``(T, {axis key: value})`` of an atlas row (its columns, strings or numbers; SI)."""
    return float(row["T"]), {"geometry.rod_radius": float(row["r_m_R0"]) * R0,
                             "geometry.shell_radius": float(row["R_c0_R0"]) * R0,
                             "pulse.amplitude": float(row["p_m"])}


def table_source(rows, R0=at.R0):
    """The maps' points from atlas rows (the shipped ``atlas.csv`` read by
    :func:`lumped.atlas_data.read`, or a run's table): a row belongs to the panels its column
    ``panels`` names; ``dominant_code`` from ``dominant_cause``. The same ``source`` as
    :func:`store_source`."""
    from base.checks import is_number

    def value(row, z):
        if z == "dominant_code":
            d = row.get("dominant_cause")
            return float(at.DOMINANT.index(d)) if d in at.DOMINANT else math.nan
        v = row.get(z)
        try:
            v = float(v) if not is_number(v) else v
        except (TypeError, ValueError):
            return math.nan
        return float(v) if math.isfinite(v) else math.nan

    def source(powder, panel, z):
        from ..errors import BadInput

        name, ykey, _ = panel
        out = []
        for r in rows:
            if r["powder"] != powder or name not in str(r.get("panels", "")).split(";"):
                continue
            T, y = row_coords(r, R0)
            out.append(((T, y[AXIS[ykey]]), value(r, z), r.get("status", "ok")))
        if not out:
            raise BadInput(f"the atlas holds no point of the panel '{name}' of {powder}")
        return out

    return source


def marks_of(rows, powders, amplitudes, R0=at.R0, sample=None):
    """What the maps mark, per ``(powder, panel name)``: the atlas's own held-out points
    (:func:`comparisons.atlas.criterion.held_out`, never used for a fit) and, given a ``sample``
    (:func:`comparisons.atlas.heldout.sample`), the held-out scenes off the grid. Returns
    ``{(powder, name): [(label, marker style, [(T, y), ...])]}`` (SI)."""
    from .criterion import held_out

    out = {}
    for p in powders:
        for name, ykey, _ in at.PANELS:
            mine = [row_coords(r, R0) for r in rows
                    if r["powder"] == p and name in str(r.get("panels", "")).split(";") and held_out(r)]
            marks = [("the atlas's held-out points", dict(marker="o", mfc="none", mec="k", ms=6, ls="none"),
                      [(T, y[AXIS[ykey]]) for T, y in mine])]
            if sample is not None:
                coords = [(h.T, {"r_m_R0": h.r_m_R0 * R0, "R_c0_R0": h.R_c0_R0 * R0,
                                 "fraction": h.fraction * amplitudes[p]}[ykey])
                          for h in sample if h.powder == p and h.panel == name]
                marks.append(("held-out scenes off the grid", dict(marker="x", color="m", ms=6, ls="none"),
                              coords))
            out[(p, name)] = marks
    return out


def _mark(ax, y, marks):
    from ..sweeps.plot import human

    for label, style, pts in marks:
        if pts:
            T, v = zip(*pts, strict=True)
            ax.plot(human("pulse.period", np.array(T)), human(y, np.array(v)), label=label, **style)


def plot_maps(source, powders, directory, panels, marks=None, dpi=100):
    """One figure per powder and panel (of ``panels``, names): the three causes (1 % and 5 %
    contours), the FE porosity spread and the dominant cause, from ``source`` (:func:`store_source`,
    :func:`table_source`); ``marks``: :func:`marks_of`, drawn on every map. Returns the file names."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.colors import BoundaryNorm, ListedColormap

    from ..errors import BadInput
    from ..sweeps.plot import grid, human, label, plot_map

    files = []
    for p in powders:
        for k, panel in enumerate(at.PANELS):
            name, ykey, _ = panel
            if name not in panels:
                continue
            y = AXIS[ykey]
            mine = (marks or {}).get((p, name), [])
            fig, axs = plt.subplots(1, 5, figsize=(24, 4.4))
            try:
                for ax, c in zip(axs[:3], CAUSES, strict=True):
                    cs = plot_map(ax, source(p, panel, f"rel_diff_{c}"), "pulse.period", y, f"rel_diff_{c}",
                                  contours=[-0.05, -THRESHOLD, THRESHOLD, 0.05], center=0.0)
                    fig.colorbar(cs, ax=ax, label="part of (FE - lumped) / lumped")
                    _mark(ax, y, mine)
                    ax.set_title(f"{p}, {name}: {c}", fontsize=9)
                cs = plot_map(axs[3], source(p, panel, "theta_spread"), "pulse.period", y, "theta_spread",
                              contours=[0.01, 0.05], cmap="magma_r", percent=False)
                fig.colorbar(cs, ax=axs[3], label="FE theta_max - theta_min (train)")
                axs[3].set_title(f"{p}, {name}: FE porosity spread", fontsize=9)
                xs, ys, Z = grid(source(p, panel, "dominant_code"))
                X, Y = human("pulse.period", xs), human(y, ys)
                cmap = ListedColormap(COLOURS)
                axs[4].pcolormesh(_edges(X, True), _edges(Y, at_log(Y)), np.ma.masked_invalid(Z), cmap=cmap,
                                  norm=BoundaryNorm(np.arange(-0.5, 4), 4))
                axs[4].set_xscale("log")
                if at_log(Y):
                    axs[4].set_yscale("log")
                axs[4].set_xlabel(label("pulse.period"))
                axs[4].set_ylabel(label(y))
                _mark(axs[4], y, mine)
                handles = [plt.Rectangle((0, 0), 1, 1, color=col) for col in COLOURS]
                extra, names = axs[4].get_legend_handles_labels()
                axs[4].legend(handles + extra, list(at.DOMINANT) + names, fontsize=7, loc="best")
                axs[4].set_title(f"{p}, {name}: dominant cause", fontsize=9)
            except BadInput as err:
                axs[0].text(0.5, 0.5, str(err), ha="center", transform=axs[0].transAxes, wrap=True)
            # fixed margins, not tight_layout (which doubled the time of a figure)
            fig.subplots_adjust(left=0.035, right=0.985, bottom=0.13, top=0.92, wspace=0.42)
            f = f"atlas_{k}_{p}.png"
            outputs.save_figure(fig, Path(directory) / f, dpi=dpi)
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
        ax.set_title(f"{c}: the 1 % boundary{extra};\nheld-out misclassified "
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
    fig.subplots_adjust(left=0.05, right=0.98, bottom=0.07, top=0.95, wspace=0.3, hspace=0.28)
    outputs.save_figure(fig, Path(directory) / "atlas_collapse.png", dpi=100)
    plt.close(fig)
    return "atlas_collapse.png"


def coord_name(g):
    return f"log10(1 + {g})" if g in VANISHING else f"log10({g})"


def held_out_bounds(rows, crit):
    """Per cause ``(bound, measured)`` arrays of the atlas's held-out quarter under the envelope
    of its other three quarters (:func:`comparisons.atlas.criterion.envelopes`; nan: no bound)."""
    from lumped.envelope import envelope

    from .criterion import held_out

    test = np.array([held_out(r) for r in rows])
    feats = [features(row_groups(r, crit["p_m0_star"])) for r in rows]
    out = {}
    for c in CAUSES:
        e = (crit.get("envelopes") or {}).get(c)
        if e is None:
            continue
        P = np.array([[f[g] for g in e["groups"]] for f in feats])
        v = np.array([abs(float(r[f"rel_diff_{c}"])) for r in rows])
        env = envelope(e["groups"], e["directions"], P[~test], v[~test])
        out[c] = (env.at_each(P[test]), v[test])
    return out


def plot_bounds(pairs, crit, directory, unseen=None, name="atlas_bounds.png"):
    """Per cause the measured magnitude of its part against its bound (:mod:`lumped.envelope`) at
    points the envelope did not see: ``pairs`` (:func:`held_out_bounds`, the atlas's held-out
    quarter) and ``unseen`` (the same shape, e.g. the scenes off the grid); above the diagonal: a
    point above its bound (the share in the title)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    sets = [("atlas held-out quarter", pairs, "C0", "o")]
    if unseen:
        sets.append(("off the grid", unseen, "C3", "s"))
    fig, axs = plt.subplots(1, len(CAUSES), figsize=(15, 4.8))
    for ax, c in zip(axs, CAUSES, strict=True):
        e = (crit.get("envelopes") or {}).get(c)
        gs = ", ".join(f"{g} {'up' if d > 0 else 'down'}"
                       for g, d in zip(e["groups"], e["directions"], strict=True)) if e else "none"
        title = [f"{c}: bound in {gs}"]
        for label, data, colour, marker in sets:
            if c not in data:
                continue
            b, v = data[c]
            has = ~np.isnan(b)
            above = float(np.mean(v[has] > b[has])) if has.any() else math.nan
            ax.scatter(np.maximum(b[has], 1e-5), np.maximum(v[has], 1e-5), s=12, color=colour, marker=marker,
                       alpha=0.6, label=f"{label}: {100 * above:.1f} % above, {int((~has).sum())} unbounded")
            title.append(f"{label} {100 * above:.1f} % above")
        ax.plot([1e-5, 1.0], [1e-5, 1.0], color="k", lw=1)
        ax.axhline(THRESHOLD, color="0.5", ls="--", lw=0.8)
        ax.axvline(THRESHOLD, color="0.5", ls="--", lw=0.8)
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xlim(1e-4, 0.5)
        ax.set_ylim(1e-5, 0.5)
        ax.set_xlabel(f"bound on |{c} part|")
        ax.set_ylabel(f"measured |{c} part|")
        ax.set_title("\n".join(title[:1]), fontsize=8)
        ax.legend(fontsize=7, loc="upper left")
        ax.grid(alpha=0.3)
    fig.subplots_adjust(left=0.05, right=0.98, bottom=0.12, top=0.9, wspace=0.28)
    outputs.save_figure(fig, Path(directory) / name, dpi=100)
    plt.close(fig)
    return name
