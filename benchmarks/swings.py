"""The uniformity part's swings with the period (issue 28): a scan of the cross-check's uniformity
part (:func:`comparisons.crosscheck.causes.split` on one pulse: the FE in the stiff limit against the
lumped model) over the period at one point of the atlas's first panel, against the atlas's
interpolation (:func:`lumped.validity.validity`) and its grid points there: the interpolation
recorded with the scan (the atlas of its day) and the shipped atlas's, drawn again from the
shipped data by ``--plot-only``.

The point: AM, no shell, ``r_m/R0 = 0.023``, ``p_m = 0.45 p_m0*`` (``p_m0*`` the shipped
criterion's), ``R0 = 10 mm``, ``--periods`` periods log-spaced over ``--span`` us, the atlas's mesh
(:func:`comparisons.atlas.study.raw_scene`: ``--elements`` powder elements on the finer of two
levels, explicit). ``--check T1,T2,...``: those periods again on a mesh twice as fine.

Two more points (:data:`POINTS`: another amplitude, a thicker rod) over the same span of
``period_wave`` tell apart the time scales that could set the swings' spacing. Beside the parts,
each row records the lumped model's stops in the pulse (``stops``), the stiff FE run's phases of
inward motion of the powder's outer radius, both models' ``t_compacted`` and the groups of
:mod:`lumped.groups`: what the write-up in docs/results.md ("The uniformity part's swings with the
period") explains the swings with. Last (printed), the lumped model's cusps (the minima of its
one-pulse ``rho_end(T)``) at each point over 50-400 us, 400 periods (:func:`lumped_cusps`: the
lumped model alone, about a second), and their spacing in compaction-wave transit times.

The cost is estimated before anything runs (the FE's estimates, :mod:`fem.cost`, of every run the
split may need: the one-pulse ladder and, as an upper bound, the stiff ladder at every elastic
scale; seconds per element-step measured on one small run) and the scan refused above
``--max-minutes``. Results go to ``--csv`` (default benchmarks/data/swings.csv, written at the
end); the figure (``--png``, default docs/figures/swings.png) is drawn from it, ``--plot-only``
redraws it without running anything.

Run: nice python benchmarks/swings.py [--periods 40] [--check 110,128,150] [--plot-only]
"""
import argparse
import csv
import math
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from comparisons.atlas import study as at  # noqa: E402
from comparisons.crosscheck import causes, runs  # noqa: E402
from fem.settings import scene_from_dict  # noqa: E402
from lumped.groups import groups  # noqa: E402
from lumped.powders import POWDERS  # noqa: E402
from lumped.scene import with_overrides  # noqa: E402
from lumped.validity import load, validity  # noqa: E402

POWDER, SHELL = "AM", 1.0
#: The scan's point (the issue's) and two more that tell the groups apart: another amplitude (the
#: inertial time moves) and a thicker rod (the layer's thickness h0 moves, R0 does not).
POINTS = {"main": (0.023, 0.45), "amplitude": (0.023, 0.3), "rod": (0.3, 0.45)}
FIGURES = ROOT / "docs" / "figures"
COLUMNS = ("point", "r_m_R0", "fraction", "T_us", "elements", "uniformity", "uniformity_err", "elastic",
           "one_pulse", "stiff_scale", "stiff_converged", "lumped_rho_one", "lumped_t_compacted_us",
           "fem_t_compacted_us", "fem_theta_spread", "lumped_stops", "fem_phases", "period_wave",
           "period_elastic", "t_inertial_us", "atlas_uniformity", "atlas_total", "fem_steps", "cpu_s")


def p_m0_star():
    return load().criterion["p_m0_star"][POWDER]


def scene_at(T, elements, rod=0.023, fraction=0.45, cycles=1):
    """The scene of the scan at period ``T`` (s) on the atlas's mesh of ``elements`` (one pulse;
    ``cycles=None``: the atlas's endless train)."""
    raw = at.raw_scene(POWDER, T, rod, SHELL, fraction * p_m0_star(), elements)
    if cycles is not None:
        raw["pulse"]["cycles"] = cycles
    return scene_from_dict(raw, source="swings")


def upper_work(scene, levels=2):
    """An upper estimate of the split's FE work (element-steps to the expected ends): the one-pulse
    ladder, and the stiff ladder at every elastic scale (the search stops at the first that agrees
    with the next; here all are counted)."""
    lum = runs.lumped(scene)
    one = runs.plans_of(scene, levels, lum, max_work=math.inf)
    work = sum(p.estimate.work for p in one)
    top = one[-1]
    for s in causes.STIFF_SCALES:
        stiff = with_overrides(top.scene, {"fem.elastic_scale": s, "fem.integrator": top.integrator})
        work += sum(p.estimate.work for p in runs.plans_of(stiff, levels, lum, max_work=math.inf))
    return work


def seconds_per_element_step():
    """Measured on one small run of the scan's kind (the kernels compiled first)."""
    import fem

    s = with_overrides(scene_at(128e-6, 8), {"fem.elastic_scale": 100.0})
    plan = fem.prepare(s, max_work=math.inf)
    fem.run(plan, progress=False)  # compile / load the kernels
    c0 = time.process_time()
    r = fem.run(plan, progress=False)
    return (time.process_time() - c0) / (r.steps * plan.estimate.elements)


def motion_phases(t, R):
    """The phases of inward motion of the outer radius ``R(t)``: runs of samples moving inwards at
    more than 2 % of the peak speed, separated by (near) rest."""
    t, R = np.asarray(t, dtype=float), np.asarray(R, dtype=float)
    v = np.diff(R) / np.maximum(np.diff(t), 1e-300)
    moving = v < -0.02 * max(-v.min(), 1e-300)
    return int(np.count_nonzero(moving[1:] & ~moving[:-1]) + bool(moving[0]))


def point(name, T, elements):
    """One row of the scan (:data:`COLUMNS`) at the point ``name`` of :data:`POINTS`."""
    from lumped.sections import inertial_time
    from lumped.solver import solve

    rod, fraction = POINTS[name]
    scene = scene_at(T, elements, rod, fraction)
    c0 = time.process_time()
    sp = causes.split(scene, levels=2)
    cpu = time.process_time() - c0
    parts = sp.parts()
    stiff = sp.stiff.results[-1]
    pw = POWDERS[POWDER]
    p_m = scene.pulse.amplitude
    g = groups(rod * at.R0, at.R0, SHELL * at.R0, pw, p_m, T, p_m0_star())
    lum = solve(scene)
    v = validity(scene_at(T, elements, rod, fraction, cycles=None))  # the atlas's: of the endless train
    runs_ = [sp.one, sp.stiff]
    return {"point": name, "r_m_R0": rod, "fraction": fraction, "T_us": T * 1e6, "elements": elements,
            "uniformity": parts["uniformity"][0], "uniformity_err": parts["uniformity"][1],
            "elastic": parts["elastic"][0], "one_pulse": sp.one_pulse_rel_diff,
            "stiff_scale": sp.stiff_limit.scale, "stiff_converged": sp.stiff_limit.converged,
            "lumped_rho_one": sp.lumped_one.rho_end, "lumped_t_compacted_us": lum.t_compacted * 1e6,
            "fem_t_compacted_us": stiff.t_compacted * 1e6,
            "fem_theta_spread": stiff.theta_max - stiff.theta_min, "lumped_stops": lum.stops,
            "fem_phases": motion_phases(stiff.history["t"], stiff.history["R"]),
            "period_wave": g["period_wave"], "period_elastic": g["period_elastic"],
            "t_inertial_us": inertial_time(at.R0, pw.rho0, p_m) * 1e6,
            "atlas_uniformity": v.by_cause["uniformity"], "atlas_total": v.expected_rel_error,
            "fem_steps": sum(r["steps"] for lad in runs_ for r in lad.rows), "cpu_s": cpu}


def read_rows(path):
    with open(path, newline="") as f:
        rows = list(csv.DictReader(f))
    for r in rows:
        for k, v in r.items():
            try:
                r[k] = float(v)
            except (TypeError, ValueError):
                pass
    return rows


def atlas_grid_points():
    """The shipped atlas's own points of the panel (no shell, 0.45 p_m0*) at its two rods nearest 0.023
    and periods within the scan's reach: ``[(r_m/R0, T us, uniformity)]``."""
    from lumped.atlas_data import read

    out = []
    for r in read(ROOT / "lumped" / "data").rows:
        if (r["powder"] == POWDER and float(r["R_c0_R0"]) == 1.0 and float(r["fraction"]) == 0.45
                and float(r["r_m_R0"]) in (0.0, 0.1) and 50e-6 < float(r["T"]) < 400e-6):
            out.append((float(r["r_m_R0"]), float(r["T"]) * 1e6, float(r["rel_diff_uniformity"])))
    return out


def _sorted(rows, key="T_us"):
    return sorted(rows, key=lambda r: r[key])


def _col(rows, key, scale=1.0):
    return np.array([scale * float(r[key]) for r in rows])


def stop_changes(rows, key):
    """``[(x, stops after)]`` where the lumped model's number of stops changes along ``rows``."""
    return [(0.5 * (a[key] + b[key]), int(b["lumped_stops"]))
            for a, b in zip(rows[:-1], rows[1:], strict=True) if a["lumped_stops"] != b["lumped_stops"]]


def plot(rows, path):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axs = plt.subplots(1, 3, figsize=(20, 5.2))
    ax = axs[0]
    main = [r for r in rows if r["point"] == "main"]
    n0 = min(r["elements"] for r in main)
    base = _sorted([r for r in main if r["elements"] == n0])
    checks = [r for r in main if r["elements"] != n0]
    T, u, e = _col(base, "T_us"), _col(base, "uniformity", 100), _col(base, "uniformity_err", 100)
    ax.fill_between(T, u - e, u + e, color="C0", alpha=0.2, lw=0)
    ax.plot(T, u, "o-", ms=3, color="C0", label=f"FE stiff limit vs lumped, one pulse ({int(n0)} powder "
                                                f"elements and half, extrapolated)")
    if checks:
        ax.errorbar(_col(checks, "T_us"), _col(checks, "uniformity", 100),
                    _col(checks, "uniformity_err", 100), fmt="s", color="C3", ms=6, capsize=3, mfc="none",
                    label=f"the same on a mesh twice as fine ({int(checks[0]['elements'])} and half)")
    ax.plot(T, _col(base, "atlas_uniformity", 100), "--", color="0.45", lw=1.2,
            label="the 2026-12 atlas's interpolation, 10 periods (recorded with the scan)")
    now = [validity(scene_at(t * 1e-6, int(n0), *POINTS["main"])) for t in T]
    u_now = np.array([100 * v.by_cause["uniformity"] for v in now])
    ax.plot(T, u_now, "-", color="k", lw=1.5,
            label=f"the shipped atlas's interpolation ({len(at.PERIODS_US)} periods; validity's "
                  "uniformity part)")
    grid = atlas_grid_points()
    for rod, mk in ((0.0, "^"), (0.1, "v")):
        pts = [(t, v * 100) for r, t, v in grid if r == rod and T.min() * 0.8 < t < T.max() * 1.2]
        if pts:
            ax.plot(*zip(*pts, strict=True), mk, color="0.35", ms=9, mfc="none",
                    label=f"the atlas's grid points at r_m/R0 = {rod:g}")
    for x, n in stop_changes(base, "T_us"):
        ax.axvline(x, color="0.5", ls="--", lw=0.8)
        ax.text(x, 1.9, f" {n}", fontsize=7, va="top", color="0.4")
    ax.axhline(0, color="0.6", lw=0.8)
    for y in (-1, 1):
        ax.axhline(y, color="0.6", lw=0.8, ls=":")
    rod, fraction = POINTS["main"]
    ax.set_xlabel("pulse period T (us)")
    ax.set_ylabel("uniformity part of (FE - lumped) / lumped (%)")
    ax.set_title(f"{POWDER}, no shell, r_m/R0 = {rod:g}, p_m = {fraction:g} p_m0*; dashed: the lumped\n"
                 "model's number of stops in the pulse changes", fontsize=9)
    ax.legend(fontsize=7, loc="lower right")
    ax.grid(alpha=0.3)
    ax = axs[1]
    L = _col(base, "lumped_rho_one")
    ax.plot(T, L, "-", color="k", label="lumped, one pulse")
    ax.plot(T, L * (1 + _col(base, "uniformity")), "o-", ms=3, color="C0",
            label="FE in the stiff limit, one pulse")
    for x, _ in stop_changes(base, "T_us"):
        ax.axvline(x, color="0.5", ls="--", lw=0.8)
    ax.set_xlabel("pulse period T (us)")
    ax.set_ylabel("rho_end (kg/m^3)")
    ax.set_title("the two densities behind the part: the lumped model's swings with T, the FE's less",
                 fontsize=9)
    ax.legend(fontsize=7)
    ax.grid(alpha=0.3)
    ax = axs[2]
    for k, name in enumerate(POINTS):
        mine = _sorted([r for r in rows if r["point"] == name and r["elements"] == n0], "period_wave")
        if not mine:
            continue
        rod, fraction = POINTS[name]
        ax.plot(_col(mine, "period_wave"), _col(mine, "uniformity", 100), "o-", ms=2.5, color=f"C{k}",
                label=f"r_m/R0 = {rod:g}, p_m = {fraction:g} p_m0*")
        for x, _ in stop_changes(mine, "period_wave"):
            ax.axvline(x, color=f"C{k}", ls="--", lw=0.8)
    ax.axhline(0, color="0.6", lw=0.8)
    ax.set_xlabel("period_wave = T / (h0 sqrt(rho0 / p_m))")
    ax.set_ylabel("uniformity part (%)")
    ax.set_title("the three scans against the period over the compaction wave's transit time;\n"
                 "dashed: the lumped model's number of stops changes", fontsize=9)
    ax.legend(fontsize=7)
    ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)


def todo_list(args):
    """``[(point, T s, elements)]``: the main scan over ``--span``, the other points over the same
    span of ``period_wave``, the checked periods on the scan's mesh and on the one twice as fine."""
    from lumped.powders import POWDERS as P

    lo, hi = (float(x) * 1e-6 for x in args.span.split(","))
    pw = P[POWDER]

    def transit(rod, fraction):
        return (1 - rod) * at.R0 * math.sqrt(pw.rho0 / (fraction * p_m0_star()))

    t0 = transit(*POINTS["main"])
    out = []
    for name in args.points.split(","):
        f = transit(*POINTS[name]) / t0
        out += [(name, float(T) * f, args.elements) for T in np.geomspace(lo, hi, args.periods)]
    checks = [float(x) * 1e-6 for x in args.check.split(",") if x.strip()]
    # the checked periods on both meshes: the finer is compared with the scan's at the same period
    out += [("main", T, n) for T in checks for n in (args.elements, 2 * args.elements)]
    return out


def lumped_cusps(name, lo=50e-6, hi=400e-6, n=400):
    """The periods (us) of the lumped model's one-pulse ``rho_end(T)`` minima (its cusps) at the
    point ``name``, from ``n`` periods log-spaced over ``[lo, hi]`` (the lumped model alone: about
    a second), and the compaction wave's transit time ``h0 sqrt(rho0 / p_m)`` (us)."""
    from lumped.solver import solve

    rod, fraction = POINTS[name]
    Ts = np.geomspace(lo, hi, n)
    rho = np.array([solve(scene_at(T, at.ELEMENTS_POWDER, rod, fraction)).rho_end for T in Ts])
    i = [k for k in range(1, n - 1) if rho[k] < rho[k - 1] and rho[k] <= rho[k + 1]]
    pw = POWDERS[POWDER]
    transit = (1 - rod) * at.R0 * math.sqrt(pw.rho0 / (fraction * p_m0_star()))
    return Ts[i] * 1e6, transit * 1e6


def print_cusps():
    for name in POINTS:
        T, tr = lumped_cusps(name)
        d = np.diff(T)
        print(f"{name}: the lumped model's cusps at T = {', '.join(f'{x:.1f}' for x in T)} us, "
              f"{', '.join(f'{x:.1f}' for x in d)} us apart ({', '.join(f'{x / tr:.2f}' for x in d)} "
              f"transit times h0 sqrt(rho0/p_m) = {tr:.2f} us)")


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--periods", type=int, default=40, help="periods per point (default %(default)s)")
    ap.add_argument("--span", default="90,260", help="first,last period in us of the main point (default "
                                                     "%(default)s; the others: the same span of period_wave)")
    ap.add_argument("--points", default=",".join(POINTS), help="points of POINTS (default %(default)s)")
    ap.add_argument("--elements", type=int, default=at.ELEMENTS_POWDER)
    ap.add_argument("--check", default="",
                    help="periods (us) of the main point again on a mesh twice as fine")
    ap.add_argument("--max-minutes", type=float, default=60.0,
                    help="refuse a scan estimated above this CPU time (default %(default)s)")
    ap.add_argument("--csv", default=str(ROOT / "benchmarks" / "data" / "swings.csv"))
    ap.add_argument("--png", default=str(FIGURES / "swings.png"))
    ap.add_argument("--plot-only", action="store_true")
    ap.add_argument("--estimate-only", action="store_true")
    args = ap.parse_args(argv)
    if not args.plot_only:
        todo = todo_list(args)
        rate = seconds_per_element_step()
        work = [upper_work(scene_at(T, n, *POINTS[name])) for name, T, n in todo]
        est = sum(work) * rate / 60
        print(f"{len(todo)} splits, <= {sum(work):.3g} element-steps (every elastic scale counted), "
              f"{rate * 1e9:.1f} ns CPU per element-step: <= {est:.1f} CPU min")
        if args.estimate_only:
            return 0
        if est > args.max_minutes:
            print(f"refused: more than --max-minutes {args.max_minutes:g}")
            return 2
        rows, c0 = [], time.process_time()
        for k, (name, T, n) in enumerate(todo):
            r = point(name, T, n)
            rows.append(r)
            print(f"{k + 1}/{len(todo)} {name} T = {T * 1e6:7.2f} us, {n} elements: uniformity "
                  f"{100 * r['uniformity']:+.3f} % +- {100 * r['uniformity_err']:.3f} % (atlas "
                  f"{100 * r['atlas_uniformity']:+.3f} %), lumped stops {r['lumped_stops']}, FE phases "
                  f"{r['fem_phases']}, {r['cpu_s']:.2f} s", flush=True)
        print(f"the scan: {time.process_time() - c0:.1f} s CPU")
        with open(args.csv, "w", newline="") as f:
            w = csv.DictWriter(f, COLUMNS)
            w.writeheader()
            w.writerows(rows)
    rows = read_rows(args.csv)
    plot(rows, args.png)
    print(f"written: {args.png} ({len(rows)} rows of {args.csv})")
    print_cusps()
    return 0


if __name__ == "__main__":
    sys.exit(main())
