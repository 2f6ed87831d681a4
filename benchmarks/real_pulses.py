"""Real pulses: the FE-lumped difference split by cause (``crosscheck``'s split: uniformity,
elastic, recompaction) against the decrement of a damped train, on three scenes, with a table and
a plot (docs/results.md, "Real pulses"; the plot ``docs/figures/real_pulses.png``).

Scenes: the default one (AM, 0.5 GPa, 29 us, r_m/R0 0.1, R_c0/R0 1.1), the paper's Fig. 3 thin
layer (AM, 0.2 GPa, 20 us, r_m/R0 0.95, R_c0/R0 1.1) and a thick shell (the default scene with
R_c0/R0 3). Pulses: the endless train (decrement 1), damped trains at 0.9, 0.7, 0.5, 0.3 (each
run to rest; its one pulse is its own first hump, docs/model.md), and one hump (``cycles = 1`` at
decrement 1, the paper's single pulse). Each split on ``--levels`` meshes refined by 2, the finest
the scene's own (``--refine 2``: twice its elements, the check that a finding survives the mesh),
``--cfl`` the explicit step's fraction of its stable limit (the check of the integrator's step).

Cost (estimated before running, 2-core machine): ~18 splits of 8-9 FE runs each, 1e6-1e7
element-steps a run: ~3 CPU min at the default meshes, x4 at ``--refine 2``. Run:
``nice python benchmarks/real_pulses.py [--refine 2] [--cfl 0.45] [--quick] [--scenes ...] [--out DIR]
[--plot docs/figures/real_pulses.png]``; the table is printed and written as
``DIR/real_pulses.json`` (default out/real_pulses); ``--from DIR/real_pulses.json --plot PNG``
draws the plot again without running.
"""
import argparse
import json
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from comparisons.crosscheck import causes, warm_lumped  # noqa: E402
from fem.settings import load_scene  # noqa: E402

SCENES = {"default": {}, "Fig. 3 thin layer": {"pulse.amplitude": 0.2e9, "pulse.period": 20e-6,
                                               "geometry.rod_radius": 9.5e-3},
          "thick shell": {"geometry.shell_radius": 30e-3}}
#: (label, overrides): the endless train, the damped trains, one hump
PULSES = (("1 (endless)", {}), ("0.9", {"pulse.decrement": 0.9}), ("0.7", {"pulse.decrement": 0.7}),
          ("0.5", {"pulse.decrement": 0.5}), ("0.3", {"pulse.decrement": 0.3}),
          ("one hump", {"pulse.cycles": 1}))
CAUSES = ("uniformity", "elastic", "recompaction")


def scene_of(name, over, refine=1.0, cfl=None):
    s = {**SCENES[name], **over}
    if refine != 1.0:
        s["fem.refinement"] = refine
    if cfl is not None:
        s["fem.cfl"] = cfl
    return load_scene(ROOT / "scenes" / "default.toml", s)


def row(name, label, sp, wall):
    parts = sp.parts()
    out = {"scene": name, "pulse": label, "total": sp.rel_diff, "total_err": sp.rel_err,
           "fem_train": sp.train.value, "fem_one": sp.one.value, "lumped_train": sp.lumped.rho_end,
           "lumped_one": sp.lumped_one.rho_end, "train_ended_by": [r["ended_by"] for r in sp.train.rows],
           "elements": [r.get("elements_powder") for r in sp.train.rows], "dominant": sp.dominant_cause,
           "notes": list(sp.notes), "wall_s": wall}
    for c in CAUSES:
        out[c], out[c + "_err"] = parts[c]
    return out


def pct(v, e=None):
    if v is None:
        return "-"
    return f"{100 * v:+.3f} %" + ("" if e is None else f" +- {100 * e:.3f} %")


def plot(rows, path):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    names = list(dict.fromkeys(r["scene"] for r in rows))
    fig, axs = plt.subplots(1, len(names), figsize=(4.2 * len(names), 3.6), sharey=False)
    labels = [p[0] for p in PULSES]
    for ax, name in zip(axs if len(names) > 1 else [axs], names, strict=True):
        by = {r["pulse"]: r for r in rows if r["scene"] == name}
        x = [i for i, lab in enumerate(labels) if lab in by]
        for key, style in (("total", "k-o"), ("uniformity", "C0-s"), ("elastic", "C1-^"),
                           ("recompaction", "C3-D")):
            y = [100 * by[labels[i]][key] if by[labels[i]][key] is not None else float("nan") for i in x]
            err = [100 * (by[labels[i]].get(key + "_err") or 0.0) for i in x]
            ax.errorbar(x, y, yerr=err, fmt=style, ms=4, capsize=2, lw=1, label=key)
        ax.axhline(0.0, color="0.6", lw=0.6)
        ax.set_xticks(range(len(labels)), ["1", "0.9", "0.7", "0.5", "0.3", "one\nhump"])
        ax.set_xlabel("decrement")
        ax.set_title(name, fontsize=9)
        ax.grid(alpha=0.3)
    (axs[0] if len(names) > 1 else axs).set_ylabel("(FE - lumped) / lumped of rho_end, %")
    (axs[0] if len(names) > 1 else axs).legend(fontsize=7)
    fig.suptitle("The FE-lumped difference by cause against the decrement of a damped train (each hump's "
                 "envelope over the previous one's; one hump: the paper's single pulse)", fontsize=9)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--scenes", default=",".join(SCENES))
    ap.add_argument("--pulses", default=",".join(p[0] for p in PULSES))
    ap.add_argument("--levels", type=int, default=3)
    ap.add_argument("--refine", type=float, default=1.0, help="fem.refinement (2: twice the elements)")
    ap.add_argument("--cfl", type=float, default=None, help="fem.cfl (the explicit step's fraction)")
    ap.add_argument("--quick", action="store_true", help="no stiff limit (recompaction part only)")
    ap.add_argument("--out", default="out/real_pulses")
    ap.add_argument("--plot", default=None, help="draw the plot to this PNG")
    ap.add_argument("--from", dest="stored", default=None, help="draw --plot from this JSON (no runs)")
    a = ap.parse_args(argv)
    if a.stored:
        plot(json.loads(Path(a.stored).read_text())["rows"], Path(a.plot))
        print(f"written: {a.plot}")
        return
    names = [s.strip() for s in a.scenes.split(",")]
    labels = [s.strip() for s in a.pulses.split(",")]
    out = Path(a.out)
    out.mkdir(parents=True, exist_ok=True)
    warm_lumped(load_scene(ROOT / "scenes" / "default.toml"))
    rows = []
    for name in names:
        for label, over in PULSES:
            if label not in labels:
                continue
            t0 = time.perf_counter()
            sp = causes.split(scene_of(name, over, a.refine, a.cfl), levels=a.levels, quick=a.quick)
            rows.append(row(name, label, sp, time.perf_counter() - t0))
            r = rows[-1]
            print(f"{name:18s} {label:12s} total {pct(r['total'], r['total_err']):24s} "
                  + " ".join(f"{c} {pct(r[c], r[c + '_err']):24s}" for c in CAUSES)
                  + f" train {r['train_ended_by'][-1]} ({r['wall_s']:.0f} s)", flush=True)
            (out / "real_pulses.json").write_text(json.dumps({"args": vars(a), "rows": rows}, indent=1,
                                                             default=str))
    if a.plot:
        plot(rows, Path(a.plot))
        print(f"written: {a.plot}")
    print(f"written: {out / 'real_pulses.json'}")


if __name__ == "__main__":
    main()
