"""The cross-check's plots (:mod:`comparisons.crosscheck.study`): the histories of both models, the final
porosity field, and the split by cause."""
from pathlib import Path

import numpy as np

from base import outputs

from ..fem_view import density_history, theta_profile
from . import causes


def ladders(sp):
    """The split's FE ladders, each once (train, one pulse unless it is the train, stiff limit if run)."""
    return [sp.train] + [x for x in (sp.one, sp.stiff) if x is not None and x is not sp.train]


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
    outputs.save_figure(fig, Path(directory) / "crosscheck_history.png", dpi=120)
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
    outputs.save_figure(fig, Path(directory) / "crosscheck_theta.png", dpi=120)
    plt.close(fig)


def plot_causes(cc, directory):
    """The split: the unloaded density of each run's finest FE mesh against time with the lumped end
    values (left), and the three parts with their errors beside the total (right)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    sp = cc.split
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(11, 4.2), gridspec_kw={"width_ratios": [1.6, 1]})
    L1 = sp.lumped_one.rho_end
    late = []
    for k, lad in enumerate(ladders(sp)):
        t, rho_u, _ = density_history(lad.results[-1])
        lab = lad.label + (f" (elastic x{lad.scene.fem.elastic_scale:g})" if lad is sp.stiff else "")
        y = 100 * (rho_u - L1) / L1
        late.append(y[t >= lad.rows[-1]["t_compacted"]])
        a1.plot(t * 1e6, y, f"C{k}-", lw=1.2, label=f"FE {lab}, {lad.rows[-1]['elements_powder']} el.")
    a1.axhline(100 * (sp.lumped.rho_end - L1) / L1, color="k", ls="--", lw=1.5, label="lumped, train")
    if sp.lumped_one is not sp.lumped:
        a1.axhline(0.0, color="k", ls=":", lw=1.5, label="lumped, one pulse")
    lo = min(min(v.min() for v in late if v.size), 100 * (sp.lumped.rho_end - L1) / L1, 0.0)
    hi = max(max(v.max() for v in late if v.size), 100 * (sp.lumped.rho_end - L1) / L1, 0.0)
    pad = 0.15 * (hi - lo) + 0.02
    a1.set_ylim(lo - pad, hi + pad)
    a1.set_xlabel("t (us)")
    a1.set_ylabel("unloaded density against lumped, one pulse (%)")
    a1.legend(fontsize=7)
    a1.grid(alpha=0.3)
    names = list(causes.CAUSES) + ["total"]
    parts = sp.parts()
    vals = [parts[c][0] for c in causes.CAUSES] + [sp.rel_diff]
    errs = [parts[c][1] for c in causes.CAUSES] + [sp.rel_err]
    x = np.arange(len(names))
    ok = [v is not None for v in vals]
    a2.bar(x[ok], [100 * v for v, o in zip(vals, ok, strict=True) if o],
           yerr=[100 * e for e, o in zip(errs, ok, strict=True) if o],
           color=["C2", "C3", "C4", "0.4"][:len(names)] if all(ok) else "C0", capsize=4)
    a2.axhline(0, color="k", lw=0.8)
    a2.set_xticks(x, [n if o else f"{n}\n(not run)" for n, o in zip(names, ok, strict=True)], fontsize=8)
    a2.set_ylabel("(FE - lumped) / lumped (%)")
    a2.set_title(f"dominant cause: {sp.dominant_cause}", fontsize=9)
    a2.grid(alpha=0.3, axis="y")
    fig.suptitle(sp.scene.title, fontsize=10)
    fig.tight_layout()
    outputs.save_figure(fig, Path(directory) / "crosscheck_causes.png", dpi=120)
    plt.close(fig)
