"""The design chart: for each target end density, the amplitude it needs against the period.

Iso-density lines on Fig. 1's axes (log ``T`` in us, ``p_m`` in GPa) with the threshold ``p_m0(T)``
drawn: above it the compact reaches zero porosity with an elastic impact. Each line's least amplitude
(:func:`lumped.design.optimal_pulse`) is marked. One :class:`lumped.solver.Prepared` serves the whole
chart (only amplitude and period change); the threshold is found once per period.

CSV (:func:`base.provenance.write_csv`: SI, one row per point, the provenance as the first line:
the scene's file, hash, title and data, package versions, commit, date): ``kind`` (``line`` |
``optimum`` | ``threshold``), ``rho_target_kg_m3``, ``T_s``, ``p_m_Pa``, ``rho_end_kg_m3``,
``p_m0_Pa``, ``margin``, ``reachable``, ``ended_by``, ``note`` (why a point has no answer). Points
without an answer (unreachable, or a run the design refused) keep their row with an empty
``p_m_Pa`` and the reason in ``note``.
"""
import math
from pathlib import Path

import numpy as np

from base import outputs
from base import provenance as prov
from base.errors import InputError
from base.progress import progress_bar

from .amplitude import (
    P_M0_RTOL,
    P_MAX,
    CountedRuns,
    DesignError,
    check_period,
    check_target,
    search_amplitude,
)
from .cost import run_weight
from .design import MAX_RUNS, MAX_RUNS_OPTION, check_runs, optimal_pulse, optimum_runs, search_runs
from .sections import AMPLITUDE_MAX

US = 1e-6
COLUMNS = ("kind", "rho_target_kg_m3", "T_s", "p_m_Pa", "rho_end_kg_m3", "p_m0_Pa", "margin", "reachable",
           "ended_by", "note")


def provenance(scene):
    """The CSV's provenance: the scene (file, hash, title, data), package versions, commit, date."""
    return prov.provenance("design chart", {"file": scene.source, "sha256": scene.hash(),
                                            "title": scene.title, "scene": scene.to_dict()})


def estimated_runs(n_periods, n_densities, rtol, period_range=(1e-6, 1e-3), scene=None):
    """An upper estimate of a chart's lumped runs: at each period the threshold (to
    :data:`lumped.amplitude.P_M0_RTOL`) and one amplitude per density (to ``rtol``), and per density
    the least amplitude over the period (:func:`lumped.design.optimum_runs`). With ``scene``, each run
    counts by its cost in typical runs (:func:`lumped.cost.run_weight`: the periods far from the
    motion's inertial time cost more)."""
    periods = np.geomspace(period_range[0], period_range[1], int(n_periods))
    weights = [1.0] * len(periods) if scene is None else [run_weight(scene, T) for T in periods]
    per_period = search_runs(P_M0_RTOL) + n_densities * search_runs(rtol)
    return int(sum(weights) * per_period + n_densities * optimum_runs(scene, period_range, rtol))


def check_cost(n_periods, n_densities, rtol, max_runs=MAX_RUNS, period_range=(1e-6, 1e-3), scene=None):
    """Refuse (:class:`InputError`) a chart estimated above ``max_runs`` lumped runs, naming the
    estimate and what sets it; returns the estimate."""
    max_runs = MAX_RUNS_OPTION(max_runs)
    n = estimated_runs(n_periods, n_densities, rtol, period_range, scene)
    return check_runs(n, max_runs, "the design chart",
                      f"{n_periods} periods (--points) in {period_range[0] * 1e6:g} - "
                      f"{period_range[1] * 1e6:g} us (--periods) x {n_densities + 1} searches: the "
                      f"threshold and {n_densities} densities (--densities), to --rtol {rtol:g}")


def check_periods(scene, periods):
    """The chart's periods (s): at least two, increasing, each checked as the scene's
    ``pulse.period`` is (:func:`lumped.amplitude.check_period`); returns them as an array."""
    try:
        periods = [float(T) if isinstance(T, np.floating) else T for T in np.ravel(periods).tolist()]
    except (TypeError, ValueError):
        raise InputError(f"periods must be a list of periods (got {periods!r})") from None
    periods = np.array([check_period(scene, T, "periods") for T in periods])
    if periods.size < 2 or not np.all(np.diff(periods) > 0):
        raise InputError("periods must be at least two increasing positive periods")
    return periods


def check_inputs(scene, densities, rtol):
    """Refuse (:class:`InputError`) a chart of a scene without a period or of targets out of reach;
    returns the densities as floats."""
    if scene.pulse.shape != "sin2":
        raise InputError("a design chart needs a periodic pulse (shape 'sin2'); a step has no period")
    if isinstance(densities, (str, bytes)) or not hasattr(densities, "__iter__"):
        raise InputError(f"densities must be a list of target densities (got {densities!r})")
    densities = [check_target(scene, r, rtol) for r in densities]
    if not densities:
        raise InputError("give at least one target density")
    return densities


def chart_data(scene, densities, periods, *, rtol=1e-6, below_threshold=False, p_max=AMPLITUDE_MAX,
               progress=False, prepared=None):
    """Rows (dicts, SI) of the chart for target ``densities`` (kg/m^3) at ``periods`` (s); ``prepared``: a
    :class:`lumped.solver.Prepared` of ``scene`` to use."""
    densities = check_inputs(scene, densities, rtol)
    periods = check_periods(scene, periods)
    p_max = P_MAX(p_max)
    runs = CountedRuns(scene, prepared)
    rows = []
    bar = progress_bar(total=len(periods) * (len(densities) + 1) + len(densities), desc="design chart",
                       unit="pt", enabled=progress)
    guess = {r: None for r in densities}
    p0_guess = None
    for T in periods:
        try:
            p0 = runs.threshold(float(T), p_max, guess=p0_guess)
            note = "" if p0 is not None else f"no amplitude up to {p_max:.3g} Pa reaches zero porosity"
        except DesignError as err:
            p0, note = None, str(err)
        p0_guess = p0 or p0_guess
        rows.append({"kind": "threshold", "T_s": float(T), "p_m0_Pa": p0, "note": note})
        bar.update()
        for r in densities:
            row = {"kind": "line", "rho_target_kg_m3": r, "T_s": float(T), "p_m0_Pa": p0}
            try:
                res = search_amplitude(runs, r, float(T), rtol, below_threshold, p_max, guess=guess[r],
                                 threshold=False)
            except DesignError as err:  # a time-capped run: skipped, with the reason
                row.update(reachable=False, note=str(err))
            else:
                guess[r] = res.p_m
                row.update(rho_end_kg_m3=res.rho_end, reachable=res.reachable, ended_by=res.ended_by)
                if res.reachable:
                    row.update(p_m_Pa=res.p_m, margin=None if p0 is None else p0 / res.p_m - 1.0)
                else:
                    row.update(note=res.message)
            rows.append(row)
            bar.update()
    for r in densities:
        row = {"kind": "optimum", "rho_target_kg_m3": r}
        try:
            res = optimal_pulse(scene, r, period_range=(periods[0], periods[-1]), rtol=rtol,
                                below_threshold=below_threshold, prepared=runs.prepared, p_max=p_max,
                                max_runs=math.inf)  # the chart's estimate counted these
        except DesignError as err:
            row.update(reachable=False, note=str(err))
        else:
            row.update(T_s=res.period, rho_end_kg_m3=res.rho_end, p_m0_Pa=res.p_m0, margin=res.margin,
                       reachable=res.reachable, ended_by=res.ended_by,
                       note="" if res.reachable else res.message)
            if res.reachable:
                row.update(p_m_Pa=res.p_m)
        rows.append(row)
        bar.update()
    bar.close()
    return rows


def read_csv(path):
    """Rows of a chart CSV (:func:`base.provenance.read_csv`), numbers as floats, empty cells as
    ``None``."""
    rows = []
    for row in prov.read_csv(path)[1]:
        out = {}
        for k, v in row.items():
            if v == "":
                out[k] = None
            elif k in ("kind", "ended_by", "note"):
                out[k] = v
            elif k == "reachable":
                out[k] = v == "true"
            else:
                out[k] = float(v)
        rows.append(out)
    return rows


def plot(rows, path, title):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import matplotlib.ticker

    fig, ax = plt.subplots(figsize=(7.0, 4.8), dpi=120)
    th = [r for r in rows if r["kind"] == "threshold" and r.get("p_m0_Pa") is not None]
    lines = [r for r in rows if r["kind"] == "line" and r.get("p_m_Pa") is not None]
    top = 1.25 * max([r["p_m_Pa"] for r in lines] or [r["p_m0_Pa"] for r in th] or [1e9]) / 1e9
    if th:
        T = np.array([r["T_s"] for r in th]) / US
        p0 = np.array([r["p_m0_Pa"] for r in th]) / 1e9
        ax.plot(T, p0, color="k", lw=1.6, label="threshold p_m0(T)")
        ax.fill_between(T, np.minimum(p0, top), top, color="tab:red", alpha=0.08, lw=0,
                        label="zero porosity, elastic impact")
    targets = list(dict.fromkeys(r["rho_target_kg_m3"] for r in rows if r["kind"] == "line"))
    for i, rho in enumerate(targets):
        pts = [r for r in lines if r["rho_target_kg_m3"] == rho]
        color = f"C{i}"
        opt = [r for r in rows if r["kind"] == "optimum" and r["rho_target_kg_m3"] == rho and r.get("p_m_Pa")]
        label = f"rho_end = {rho / 1e3:g} g/cm^3"
        for r in opt:
            ax.plot(r["T_s"] / US, r["p_m_Pa"] / 1e9, "o", color=color, ms=5)
            label += f" (least: {r['p_m_Pa'] / 1e9:.3f} GPa at {r['T_s'] / US:.1f} us)"
        ax.plot([r["T_s"] / US for r in pts], [r["p_m_Pa"] / 1e9 for r in pts], color=color, label=label)
    ax.set_xscale("log")
    ax.xaxis.set_major_formatter(matplotlib.ticker.FuncFormatter(lambda x, _: f"{x:g}"))
    ax.set_ylim(0.0, top)
    ax.set_xlabel("T, us")
    ax.set_ylabel("p_m, GPa")
    ax.set_title(title, fontsize=9)
    ax.grid(alpha=0.3, which="both")
    ax.legend(fontsize=7, loc="upper left")
    fig.tight_layout()
    outputs.save_figure(fig, path)
    plt.close(fig)


def make_chart(scene, densities, out, *, periods=None, rtol=1e-6, below_threshold=False, progress=False,
               max_runs=MAX_RUNS):
    """Compute the chart and write ``design_chart.csv`` and ``design_chart.png`` into ``out``.
    ``periods`` default: 61 log-spaced from 1 us to 1 ms (20 a decade). A chart estimated above
    ``max_runs`` lumped runs is refused before anything is written (:func:`check_cost`)."""
    periods = check_periods(scene, np.geomspace(1e-6, 1e-3, 61) if periods is None else periods)
    densities = check_inputs(scene, densities, rtol)
    check_cost(periods.size, len(densities), rtol, max_runs, (periods[0], periods[-1]), scene)
    out = Path(out)
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as err:
        raise InputError(f"cannot create output directory '{out}': {err}") from None
    rows = chart_data(scene, densities, periods, rtol=rtol, below_threshold=below_threshold,
                      progress=progress)
    csv_path, png_path = out / "design_chart.csv", out / "design_chart.png"
    try:
        prov.write_csv(csv_path, rows, provenance(scene), COLUMNS)
    except OSError as err:
        raise InputError(f"cannot write '{csv_path}': {err}") from None
    g, pw = scene.geometry, scene.powder
    cycles = "endless sin^2 train" if scene.pulse.cycles is None else f"{scene.pulse.cycles} sin^2 period(s)"
    title = (f"Pulse for a target end density: {pw.name}, rod {g.rod_radius * 1e3:g} mm, powder "
             f"{g.powder_radius * 1e3:g} mm, shell {g.shell_radius * 1e3:g} mm; {cycles}"
             + ("; below the threshold" if below_threshold else ""))
    plot(rows, png_path, title)
    return csv_path, png_path
