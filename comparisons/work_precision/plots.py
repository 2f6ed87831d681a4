"""The work-precision plot: relative error of ``rho_end`` against run time, per scene, each model and
integrator against its own reference."""
from pathlib import Path

from base import outputs

from .measures import RTOL_REF, TOLERANCES


def plot(out, stiff, directory):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    n = len(out) + (1 if stiff else 0)
    fig, axs = plt.subplots(1, n, figsize=(5.2 * n, 4.6), squeeze=False)
    for ax, (name, d) in zip(axs[0], out.items(), strict=False):
        for key, style, lab in (("lumped", "ko-", "lumped (rtol)"),
                                ("explicit", "C0s-", "FE explicit (mesh)"),
                                ("implicit", "C1^-", "FE implicit (step and mesh)")):
            rows = d[key]
            floor = d["lumped_ref_err"] if key == "lumped" else d["fem_ref_err"]
            ax.loglog([r["runtime_s"] for r in rows], [max(r["error"], 0.5 * floor, 1e-16) for r in rows],
                      style, label=lab, ms=4)
        for tol in TOLERANCES:
            ax.axhline(tol, color="0.7", lw=0.6, ls=":")
        # below the FE reference's error
        ax.axhspan(1e-16, max(d["fem_ref_err"], 1e-16), color="C0", alpha=0.08, lw=0)
        ax.set_xlabel("run time (s)")
        ax.set_ylabel("relative error of rho_end")
        ax.set_title(f"{name}: {d['scene'].title}", fontsize=7)
        ax.grid(alpha=0.3, which="both")
        ax.legend(fontsize=7, loc="lower left")
        ax.text(0.98, 0.98, f"FE reference (end rule tightened with the mesh):\n{d['fem_ref_from']},"
                            "\nest. error "
                            f"{d['fem_ref_err']:.1e} (shaded; smaller errors drawn at half of it);\nlumped "
                            f"reference: rtol {RTOL_REF:g}, est. error {d['lumped_ref_err']:.1e}",
                transform=ax.transAxes, ha="right", va="top", fontsize=6)
    if stiff:
        ax = axs[0][-1]
        for i, (sc, d) in enumerate(stiff.items()):
            rows = d["rows"]
            ax.loglog([r["runtime_s"] for r in rows], [max(r["error"], 1e-16) for r in rows], f"C{i + 2}o-",
                      label=f"explicit, elastic_scale {sc:g} (ref. est. err {d['ref_err']:.1e})", ms=4)
        d0 = out.get("default")
        if d0:
            rows = d0["explicit"]
            ax.loglog([r["runtime_s"] for r in rows], [max(r["error"], 1e-16) for r in rows], "C0s--",
                      label="explicit, elastic_scale 1", ms=4)
        ax.set_xlabel("run time (s)")
        ax.set_ylabel("relative error of rho_end (own reference)")
        ax.set_title("stiff limit, default scene", fontsize=8)
        ax.grid(alpha=0.3, which="both")
        ax.legend(fontsize=6, loc="lower left")
    fig.tight_layout()
    outputs.save_figure(fig, Path(directory) / "work_precision.png", dpi=110)
    plt.close(fig)
