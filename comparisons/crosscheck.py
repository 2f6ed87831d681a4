"""``python -m comparisons crosscheck [SCENE] --out DIR [--json]``: both models on one scene.

The lumped model once; the FE at ``levels`` meshes refined by 2 (finest: the scene's own mesh;
the implicit step refined with it), its ``rho_end`` (the unloaded density, docs/fem.md) extrapolated
by :func:`fem.refine.richardson` with the observed order and an estimated error; the verdict:
the signed relative difference ``(fem - lumped) / lumped`` with its numerical uncertainty
(``fem_rho_err / lumped``) and the FE's porosity spread against the uniform value.

Where the lumped run ends by creep (an endless train, docs/model.md) the FE cannot follow it: both are
then run on a finite train of ``cycles`` periods (:data:`CREEP_CYCLES` at most), as the report says.
"""
import json
import math
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from . import report as rep
from .fem_view import FEM_COLUMNS, density_history, fem_row, theta_profile

DEFAULT_SCENE = Path(__file__).resolve().parents[1] / "scenes" / "default.toml"
JSON_KEYS = ("lumped_rho_end", "fem_rho_end", "fem_rho_err", "rel_diff", "fem_theta_min", "fem_theta_max",
             "fem_theta_std", "lumped_runtime_s", "fem_runtime_s")
CREEP_CYCLES = 5  # at most this many periods when the endless train creeps


@dataclass
class CrossCheck:
    scene: object  # the scene compared (with ``cycles`` set if the endless train crept)
    lumped: object  # LumpedResult
    lumped_runtime_s: float
    fem_rows: list  # one dict per mesh level, coarsest first (fem_view.fem_row)
    fem_results: list  # FemResult per level
    extrapolation: object  # fem.refine.Extrapolation of rho_end
    creep_note: str | None = None  # set when the comparison uses a finite train instead
    extra: dict = field(default_factory=dict)

    @property
    def rel_diff(self):
        return (self.extrapolation.value - self.lumped.rho_end) / self.lumped.rho_end

    @property
    def rel_err(self):
        return self.extrapolation.error / self.lumped.rho_end

    def summary(self):
        fin = self.fem_rows[-1]
        return {"lumped_rho_end": float(self.lumped.rho_end), "fem_rho_end": float(self.extrapolation.value),
                "fem_rho_err": float(self.extrapolation.error), "rel_diff": float(self.rel_diff),
                "fem_theta_min": fin["theta_min"], "fem_theta_max": fin["theta_max"],
                "fem_theta_std": fin["theta_std"], "lumped_runtime_s": float(self.lumped_runtime_s),
                "fem_runtime_s": float(sum(r["runtime_s"] for r in self.fem_rows))}


def run_lumped(scene):
    from lumped.solver import solve

    solve(scene)  # the first call in a process loads the compiled kernels: not the model's cost
    t0 = time.perf_counter()
    r = solve(scene)
    return r, time.perf_counter() - t0


def crosscheck(scene, levels=3, finest=None, progress=False):
    """Run the comparison (see the module docstring); returns a :class:`CrossCheck`."""
    from tqdm import tqdm

    import fem
    from fem.refine import refined_plans, richardson
    from lumped.scene import with_overrides

    lum, t_lum = run_lumped(scene)
    note = None
    if lum.ended_by == "creep":
        n = int(min(CREEP_CYCLES, max(1, math.ceil(lum.t_end / scene.pulse.period))))
        crept = lum
        scene = with_overrides(scene, {"pulse.cycles": n})
        lum, t_lum = run_lumped(scene)
        note = (f"The lumped model on the endless train ends by creep (rho_end {crept.rho_end:.1f} kg/m^3, "
                "the quasi-static limit of infinitely many periods), which a field model cannot follow: "
                f"both models are compared on a finite train of {n} period(s) (pulse.cycles = {n}).")
    rows, results = [], []
    top = scene if finest is None else with_overrides(scene, {"fem.elements_powder": int(finest)})
    plans = refined_plans(top, levels, finest=True, lumped=lum, command="crosscheck")
    bar = tqdm(plans, desc="FE levels", unit="mesh", disable=not progress, file=sys.stderr, leave=False)
    for plan in bar:
        bar.set_postfix(powder_elements=plan.elements_powder)
        r = fem.run(plan, progress=False)
        results.append(r)
        rows.append(fem_row(r, plan))
    ex = richardson([r["rho_end"] for r in rows])
    return CrossCheck(scene, lum, t_lum, rows, results, ex, note)


# -- output --------------------------------------------------------------------------------------
def lumped_row(cc):
    lum = cc.lumped
    return {"model": "lumped", "rho_end": lum.rho_end, "theta_min": lum.theta_end, "theta_max": lum.theta_end,
            "theta_std": 0.0, "t_compacted": lum.t_compacted, "t_end": lum.t_end, "ended_by": lum.ended_by,
            "steps": int(len(lum.t)), "runtime_s": cc.lumped_runtime_s, "reached_zero": lum.reached_zero,
            "impact_speed": lum.impact_speed}


def csv_rows(cc):
    rows = [lumped_row(cc)]
    for r in cc.fem_rows:
        rows.append({"model": "fem", **r})
    ex = cc.extrapolation
    rows.append({"model": "fem_extrapolated", "rho_end": ex.value, "rho_err": ex.error, "order": ex.order,
                 "extrapolation": ex.kind})
    return rows


CSV_COLUMNS = ("model",) + FEM_COLUMNS + ("impact_speed", "rho_err", "order", "extrapolation")


def plot(cc, directory):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    lum, sc = cc.lumped, cc.scene
    fr = cc.fem_results[-1]
    row = cc.fem_rows[-1]
    label_fe = f"FE {row['elements_powder']}+{row['elements_shell']} el."
    t_fe, rho_u, rho_l = density_history(fr)
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(11, 4.2))
    # time range: the compaction and a little after (the FE's ringing goes on to its end)
    tc = max(lum.t_compacted, row["t_compacted"])
    t_hi = min(max(lum.t_end, fr.t_end), max(3.0 * tc, 2.0 * sc.pulse.period, lum.t_end * 1.2))
    t_l = np.append(lum.t, max(t_hi, lum.t_end))  # the lumped model rests after t_end
    a1.plot(t_l * 1e6, np.append(lum.R, lum.R[-1]) * 1e3, "k-", lw=2, label="lumped")
    a1.plot(np.asarray(fr.history["t"]) * 1e6, np.asarray(fr.history["R"]) * 1e3, "C0-", lw=1, label=label_fe)
    a1.set_xlabel("t (us)")
    a1.set_ylabel("interface radius R (mm)")
    a1.legend()
    a1.grid(alpha=0.3)
    rho_lum = sc.powder.rho_max * (1.0 - np.append(lum.theta, lum.theta_end))
    a2.plot(t_l * 1e6, rho_lum / 1e3, "k-", lw=2, label="lumped")
    a2.plot(t_fe * 1e6, rho_u / 1e3, "C0-", lw=1.2, label=label_fe + ", unloaded")
    a2.plot(t_fe * 1e6, rho_l / 1e3, "C1-", lw=0.8, alpha=0.8, label=label_fe + ", under load")
    label = ("FE extrapolated rho_end" if cc.extrapolation.kind in ("richardson", "assumed_order")
             else "FE rho_end (finest mesh)")
    a2.axhline(cc.extrapolation.value / 1e3, color="C0", ls="--", lw=1, label=label)
    a2.set_xlabel("t (us)")
    a2.set_ylabel("mean powder density (g/cm^3)")
    a2.legend(fontsize=8)
    a2.grid(alpha=0.3)
    for a in (a1, a2):
        a.set_xlim(0, t_hi * 1e6)
    fig.suptitle(sc.title, fontsize=10)
    fig.tight_layout()
    fig.savefig(Path(directory) / "crosscheck_history.png", dpi=120)
    plt.close(fig)

    fig, ax = plt.subplots(figsize=(6.5, 4.2))
    for k, (r, rw) in enumerate(zip(cc.fem_results, cc.fem_rows, strict=True)):
        xm, th = theta_profile(r)
        ax.plot(xm * 1e3, th, "-", color=f"C{k}", lw=1 + 0.5 * k,
                label=f"FE {rw['elements_powder']}+{rw['elements_shell']} el.")
    ax.axhline(lum.theta_end, color="k", ls="--", lw=2, label="lumped (uniform)")
    ax.set_xlabel("current radius r (mm)")
    ax.set_ylabel("final porosity theta")
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    ax.set_title(sc.title, fontsize=9)
    fig.tight_layout()
    fig.savefig(Path(directory) / "crosscheck_theta.png", dpi=120)
    plt.close(fig)


def verdict(cc):
    s = cc.summary()
    rd, re = 100 * cc.rel_diff, 100 * cc.rel_err
    agree = abs(cc.rel_diff) <= 2 * cc.rel_err
    fin = cc.fem_rows[-1]
    how = {"richardson": f"Richardson-extrapolated, observed order {cc.extrapolation.order or 0:.2f}",
           "assumed_order": f"extrapolated at order {cc.extrapolation.order or 0:g} from two meshes",
           "non_monotone": "finest mesh: the levels do not converge monotonically, so no extrapolation; "
                           "error: the largest change between levels",
           "single": "one mesh, no error estimate"}[cc.extrapolation.kind]
    out = (f"FE rho_end {s['fem_rho_end']:.1f} +- {s['fem_rho_err']:.2g} kg/m^3 ({how}) against lumped "
           f"{s['lumped_rho_end']:.1f} kg/m^3: relative difference {rd:+.3f} % +- {re:.3f} % ")
    out += ("(the two agree within the FE's numerical uncertainty). " if agree else
            "(a difference beyond the FE's numerical uncertainty). ")
    spread = fin["theta_max"] - fin["theta_min"]
    out += (f"Porosity: uniform {cc.lumped.theta_end:.4f} in the lumped model; the FE field runs from "
            f"{fin['theta_min']:.4f} to {fin['theta_max']:.4f} (mass-weighted std {fin['theta_std']:.4f}): "
            f"the FE's compaction is "
            + ("far from uniform" if spread > 0.05 else "close to uniform" if spread < 0.01
               else "not uniform")
            + (f", while its mean density is within {abs(rd):.2g} % of the lumped one." if abs(rd) < 1
               else "."))
    return out


def write(cc, directory, prov):
    rep.write_csv(Path(directory) / "crosscheck.csv", csv_rows(cc), prov, CSV_COLUMNS)
    plot(cc, directory)
    r = rep.Report("Cross-check: lumped uniform-compaction model against the radial FE", prov)
    r.para(f"Scene: {cc.scene.title}. The lumped model once; the FE at {len(cc.fem_rows)} meshes refined by "
           "2, its rho_end (the unloaded density M / sum(m_e / (rho_max (1 - theta_e))), docs/fem.md, the "
           f"quantity the lumped model predicts) extrapolated by Richardson with the observed order.")
    if cc.creep_note:
        r.para(cc.creep_note)
    r.heading("Verdict")
    r.para(verdict(cc))
    r.heading("Table")
    lum = cc.lumped
    hdr = ["model", "elements", "rho_end (g/cm^3)", "theta min", "theta max", "theta std", "t_compacted (us)",
           "ended by", "t_end (us)", "steps", "run time (s)", "max tension (GPa)", "gap rod / shell (um)",
           "energy resid.", "integrator"]
    rows = [["lumped", "-", f"{lum.rho_end / 1e3:.5f}", lum.theta_end, lum.theta_end, 0.0,
             f"{lum.t_compacted * 1e6:.2f}", lum.ended_by, f"{lum.t_end * 1e6:.1f}", len(lum.t),
             f"{cc.lumped_runtime_s:.3f}", "-", "-", "-", "DOP853"]]

    def um(v):
        return "-" if v is None else f"{v * 1e6:.2f}"

    for rw in cc.fem_rows:
        rows.append(["FE", f"{rw['elements_powder']}+{rw['elements_shell']}", f"{rw['rho_end'] / 1e3:.5f}",
                     rw["theta_min"], rw["theta_max"], rw["theta_std"], f"{rw['t_compacted'] * 1e6:.2f}",
                     rw["ended_by"], f"{rw['t_end'] * 1e6:.1f}", rw["steps"], f"{rw['runtime_s']:.2f}",
                     f"{rw['max_tension'] / 1e9:.3f}", f"{um(rw['gap_rod'])} / {um(rw['gap_shell'])}",
                     f"{rw['energy_residual']:.1e}", rw["integrator"]])
    ex = cc.extrapolation
    order = "-" if ex.order is None else f"{ex.order:.2f}"
    rows.append(["FE extrapolated", f"order {order}", f"{ex.value / 1e3:.5f} +- {ex.error / 1e3:.5f}"]
                + ["-"] * (len(hdr) - 3))
    r.table(hdr, rows)
    r.para("Loaded FE densities (M / V under the final load, elastic strain included): "
           + ", ".join(f"{rw['rho_loaded'] / 1e3:.5f}" for rw in cc.fem_rows) + " g/cm^3.")
    r.figure("crosscheck_history.png", "Interface radius R(t) and mean powder density of both models")
    r.figure("crosscheck_theta.png",
             "Final FE porosity theta(r) at each mesh against the lumped (uniform) value")
    r.write(directory)


def add_parser(sub):
    from lumped import cliutil

    p = sub.add_parser("crosscheck",
                       help="both models on one scene: FE refined x3, extrapolated, the verdict")
    p.add_argument("scene", nargs="?", default=str(DEFAULT_SCENE),
                   help="scene file (default scenes/default.toml)")
    p.add_argument("--out", default="out/crosscheck", help="output directory (default out/crosscheck)")
    p.add_argument("--levels", type=int, default=3, help="FE mesh levels, refined by 2 (>= 2, default 3)")
    p.add_argument("--elements", type=int, default=None,
                   help="powder elements of the finest FE mesh (default: the scene's)")
    cliutil.add_common(p)  # --set, --json, --quiet
    p.set_defaults(func=main)
    return p


def main(args):
    from fem.settings import load_scene
    from fem.solver import FemRunError
    from lumped.scene import parse_overrides

    from .errors import BadInput

    if args.levels < 2:
        raise BadInput(f"--levels must be >= 2 (got {args.levels})")
    if args.elements is not None and args.elements < 2 ** (args.levels - 1) * 2:
        raise BadInput(f"--elements must be >= {2 ** args.levels} for {args.levels} levels (got "
                       f"{args.elements})")
    scene = load_scene(args.scene, parse_overrides(args.set))
    directory = rep.out_dir(args.out)
    progress = not args.quiet and not args.json and sys.stderr.isatty()
    try:
        cc = crosscheck(scene, levels=args.levels, finest=args.elements, progress=progress)
    except (FemRunError, FloatingPointError) as err:
        print(f"error: {err}", file=sys.stderr)
        return 1
    prov = rep.provenance("crosscheck", {"file": str(args.scene), "overrides": args.set,
                                         "scene": cc.scene.to_dict()},
                          levels=args.levels)
    write(cc, directory, prov)
    if args.json:
        print(json.dumps(cc.summary()))
    else:
        print(cc.scene.title)
        if cc.creep_note:
            print("  " + cc.creep_note)
        print("  " + verdict(cc))
        print(f"  written: {directory}/report.md, crosscheck.csv, crosscheck_history.png, "
              "crosscheck_theta.png")
    return 0
