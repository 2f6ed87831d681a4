"""The FE-verified design's plot (``design_rho_pm.png``): ``rho_end(p_m)`` of both models around the
answer, the FE mesh-corrected."""
from pathlib import Path

import numpy as np

from base import outputs


def plot(d, scene, directory):
    """``design_rho_pm.png``: ``rho_end(p_m)`` of both models around the answer (and, with the period
    search, the FE density against the period)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from lumped.solver import Prepared

    T = d.period if d.period is not None else scene.pulse.period
    ps = [h.p_m for h in d.history]
    p = np.geomspace(0.98 * min(ps), 1.02 * max(ps), 41)
    prep = Prepared(scene)
    rho_l = np.array([prep.summary(prep.at(x, T))["rho_end"] for x in p])
    panels = 2 if d.period_search is not None else 1
    fig, axes = plt.subplots(1, panels, figsize=(6.8 * panels, 4.4), squeeze=False)
    ax = axes[0, 0]
    ax.plot(p / 1e9, rho_l / 1e3, "k-", lw=1.8, label="lumped")
    for k, m in enumerate(d.mesh_error.meshes):
        hk = sorted((h.p_m, h.rho) for h in d.history if h.mesh == k)
        if hk:
            x, y = np.array(hk).T
            ax.plot(x / 1e9, y / 1e3, "o-" if k == 0 else "s", color=f"C{min(k, 3)}", ms=5, lw=0.8,
                    label=f"FE, {m.label()} (mesh-corrected)")
    ax.axhline(d.rho_target / 1e3, color="0.4", ls="--", lw=1, label="target")
    ax.axhspan(d.rho_target * (1 - d.tol) / 1e3, d.rho_target * (1 + d.tol) / 1e3, color="0.85", zorder=0,
               label=f"tolerance {d.tol:g}")
    ax.axvline(d.lumped.p_m / 1e9, color="k", ls=":", lw=1, label="lumped pulse")
    if d.p_m_fem is not None:
        ax.axvline(d.p_m_fem / 1e9, color="C0", ls=":", lw=1, label="FE-corrected pulse")
    ax.set_xlabel("amplitude p_m (GPa)")
    ax.set_ylabel("end density rho_end, unloaded (g/cm^3)")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7)
    if d.period_search is not None:
        sr = d.period_search
        a2 = axes[0, 1]
        a2.plot(np.array(sr.periods) * 1e6, np.array(sr.rho) / 1e3, "o-", color="C0",
                label=f"FE at p_m = {sr.p_m / 1e9:.4g} GPa")
        a2.axvline(d.period * 1e6, color="k", ls=":", lw=1, label="lumped optimum")
        a2.axvline(sr.period_fem * 1e6, color="C0", ls="--", lw=1, label="FE densest")
        a2.set_xlabel("period T (us)")
        a2.set_ylabel("FE rho_end, mesh-corrected (g/cm^3)")
        a2.grid(alpha=0.3)
        a2.legend(fontsize=7)
    fig.suptitle(scene.title, fontsize=9)
    fig.tight_layout()
    outputs.save_figure(fig, Path(directory) / "design_rho_pm.png", dpi=120)
    plt.close(fig)
