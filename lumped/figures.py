"""The paper's Figs. 1-6 (docs/model.md, "Figures of the paper"): data as CSV, plots as PNG.

Each figure is a list of curves; a curve is a base scene (``R0 = 10 mm`` throughout), a label and
the values of the swept key. Fig. 1 sweeps the threshold ``p_m0(T)`` (with the step limit
``T -> 0`` as a dashed reference); Figs. 2-6 sweep ``rho_end``. CSV columns are SI with the unit
in the name, the provenance as the first line (:func:`base.provenance.write_csv`); the plots use
GPa, us, mm and g/cm^3.
"""
from pathlib import Path

import numpy as np

from base import outputs
from base import provenance as prov
from base.checks import Number
from base.errors import InputError
from base.progress import progress_bar

from .scene import scene_from_dict, with_overrides
from .solver import Prepared
from .threshold import p_m0

R0 = 10e-3
US = 1e-6


def base(powder, p_m, T, r_m=1e-3, R_c0=11e-3, shape="sin2"):
    """A figure's scene: ``R0 = 10 mm``, endless ``sin^2`` pulse unless told otherwise."""
    return scene_from_dict({"geometry": {"rod_radius": r_m, "powder_radius": R0, "shell_radius": R_c0},
                            "powder": {"name": powder},
                            "pulse": {"amplitude": p_m, "period": T, "shape": shape}})


def figure_curves(n):
    """``[(label, scene, key, values), ...]`` of figure ``n``."""
    T_fine = np.logspace(0, np.log10(500), 140) * US
    if n == 1:
        T = np.linspace(1, 100, 100) * US
        return [(p, base(p, 1e9, 29 * US), "pulse.period", T) for p in ("AM", "alpha-AM")]
    if n == 2:
        return [("AM, T = 29 us", base("AM", 1e9, 29 * US), "pulse.amplitude",
                 np.linspace(0.02, 1.3, 130) * 1e9),
                ("alpha-AM, T = 21 us", base("alpha-AM", 1e9, 21 * US), "pulse.amplitude",
                 np.linspace(0.02, 2.4, 130) * 1e9)]
    if n == 3:
        r_m = np.r_[np.linspace(0.0, 0.95, 96), 0.97, 0.98, 0.99] * R0
        return [(f"{p}, p_m = {pm:g} GPa, T = {T:g} us", base(p, pm * 1e9, T * US), "geometry.rod_radius",
                 r_m)
                for p, pm, T in (("AM", 0.2, 20), ("AM", 0.2, 200), ("alpha-AM", 0.3, 15),
                                 ("alpha-AM", 0.3, 100))]
    if n == 4:
        return [(f"r_m/R0 = {x:g}", base("alpha-AM", 0.3e9, 29 * US, r_m=x * R0), "pulse.period", T_fine)
                for x in (0, 0.4, 0.6, 0.8, 0.95, 0.99)]
    if n == 5:
        return [(f"R_c0/R0 = {x:g}" + (" (no shell)" if x == 1 else ""),
                 base("alpha-AM", 0.3e9, 29 * US, r_m=0.1 * R0, R_c0=x * R0), "pulse.period", T_fine)
                for x in (1, 1.1, 1.5, 3, 10, 30)]
    if n == 6:
        delta = np.linspace(0.0, 10.0, 101) * 1e-3
        return [(f"{p}, p_m = {pm:g} GPa, T = {T:g} us", base(p, pm * 1e9, T * US, r_m=0.1 * R0),
                 "geometry.shell_radius", R0 + delta)
                for p, pm, T in (("AM", 0.2, 34.4), ("AM", 0.2, 150), ("alpha-AM", 0.3, 27.6),
                                 ("alpha-AM", 0.3, 70))]
    raise InputError(f"figure must be 1..6 (got {n!r})")


#: A figure's number, as every way of giving it reads it (``lumped figure N``, :func:`make_figure`).
FIGURE = Number("figure", 1, 6, integer=True)
FIGURES = {1: "threshold amplitude p_m0(T)", 2: "rho_end(p_m)", 3: "rho_end(r_m)", 4: "rho_end(T), rods",
           5: "rho_end(T), shells", 6: "rho_end(Delta0)"}

_COLUMN = {"pulse.period": "T_s", "pulse.amplitude": "p_m_Pa", "geometry.rod_radius": "r_m_m",
           "geometry.shell_radius": "R_c0_m"}


def figure_data(n, progress=False):
    """Rows (dicts, SI) of figure ``n``."""
    n = FIGURE(n)
    curves = figure_curves(n)
    rows = []
    bar = progress_bar(total=sum(len(c[3]) for c in curves), desc=f"figure {n}", unit="pt", enabled=progress)
    for label, scene, key, values in curves:
        if n == 1:
            prepared = Prepared(scene)
            guess = p_m0(with_overrides(scene, {"pulse.shape": "step"}), rtol=1e-5)
            rows.append({"curve": label, "shape": "step", "T_s": 0.0, "p_m0_Pa": guess})
            for T in values:
                guess = p_m0(scene, T=T, rtol=1e-4, guess=guess, prepared=prepared)
                rows.append({"curve": label, "shape": "sin2", "T_s": T, "p_m0_Pa": guess})
                bar.update()
            continue
        # amplitude and period change no per-scene table: one Prepared serves the whole curve
        shared = Prepared(scene) if key in ("pulse.amplitude", "pulse.period") else None
        for x in values:
            s = with_overrides(scene, {key: float(x)})
            r = (shared or Prepared(s)).result(s.pulse.load())
            rows.append({"curve": label, _COLUMN[key]: float(x), "p_m_Pa": s.pulse.amplitude,
                         "T_s": s.pulse.period, "r_m_m": s.geometry.rod_radius,
                         "R_c0_m": s.geometry.shell_radius, "rho_end_kg_m3": r.rho_end,
                         "ended_by": r.ended_by, "impact_speed_m_s": r.impact_speed})
            bar.update()
    bar.close()
    return rows


def plot(n, rows, path):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6.4, 4.6), dpi=120)
    labels = list(dict.fromkeys(r["curve"] for r in rows))
    for i, label in enumerate(labels):
        pts = [r for r in rows if r["curve"] == label]
        color = f"C{i}"
        if n == 1:
            sin2 = [r for r in pts if r["shape"] == "sin2"]
            ax.plot([r["T_s"] / US for r in sin2], [r["p_m0_Pa"] / 1e9 for r in sin2], color=color,
                    label=label)
            step = [r for r in pts if r["shape"] == "step"][0]["p_m0_Pa"] / 1e9
            ax.axhline(step, color=color, ls="--", lw=0.8,
                       label=f"{label}, step limit T -> 0 ({step:.3f} GPa)")
            k = int(np.argmin([r["p_m0_Pa"] for r in sin2]))
            ax.plot(sin2[k]["T_s"] / US, sin2[k]["p_m0_Pa"] / 1e9, "o", color=color, ms=4)
            continue
        key = {2: "p_m_Pa", 3: "r_m_m", 4: "T_s", 5: "T_s", 6: "R_c0_m"}[n]
        x = np.array([r[key] for r in pts])
        if n == 2:
            x = x / 1e9
        elif n == 3:
            x = x / R0
        elif n in (4, 5):
            x = x / US
        else:
            x = (x - R0) / 1e-3
        ax.plot(x, [r["rho_end_kg_m3"] / 1e3 for r in pts], color=color, label=label)
    ax.set_xlabel({1: "T, us", 2: "p_m, GPa", 3: "r_m / R0", 4: "T, us", 5: "T, us",
                   6: "Delta0 = R_c0 - R0, mm"}[n])
    ax.set_ylabel("p_m0, GPa" if n == 1 else "rho_end, g/cm^3")
    if n in (4, 5):
        ax.set_xscale("log")
    ax.set_title(f"Fig. {n}: {FIGURES[n]}")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7)
    fig.tight_layout()
    outputs.save_figure(fig, path)
    plt.close(fig)


def make_figure(n, out, progress=False):
    """Compute figure ``n`` and write ``fig{n}.csv`` and ``fig{n}.png`` into ``out``."""
    n = FIGURE(n)
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    rows = figure_data(n, progress=progress)
    csv_path, png_path = out / f"fig{n}.csv", out / f"fig{n}.png"
    prov.write_csv(csv_path, rows, prov.provenance(f"figure {n}", f"lumped.figures: Fig. {n}, {FIGURES[n]}"))
    plot(n, rows, png_path)
    return csv_path, png_path
