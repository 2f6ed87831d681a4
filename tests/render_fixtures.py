"""Synthetic FE result directories in the FE output contract, for the renderer's tests.

Contract (docs/fem.md / issue of the FE model): ``result.xdmf`` (+ ``.h5``) written with
``meshio.xdmf.TimeSeriesWriter``; points are the initial nodal radii as ``(r0, 0, 0)``; one cell
block ``"line"`` (powder elements first, then shell elements); point data ``u`` (m), ``v`` (m/s);
cell data ``theta``, ``rho`` (kg/m^3), ``sigma_r``, ``sigma_theta``, ``sigma_z`` (Pa), ``Gamma0``,
``plastic`` (0/1), ``region`` (0 powder, 1 shell) and optionally ``rho_unloaded`` (kg/m^3);
times in s. ``summary.json`` holds the run's keys plus ``"scene"`` (resolved scene dict) and
``"times"``.

The fields are made up but kinematically consistent: every powder element keeps its mass
(``(r_out^2 - r_in^2)(1 - theta)`` is constant), the shell is incompressible, and the inner
boundary stays put (rod or axis).
"""
import contextlib
import json
from pathlib import Path

import meshio
import numpy as np

from fem.settings import scene_from_dict

WITH_ROD = {
    "geometry": {"rod_radius": 1.0e-3, "powder_radius": 10.0e-3, "shell_radius": 11.0e-3},
    "powder": {"name": "AM"},
    "pulse": {"amplitude": 0.5e9, "period": 29.0e-6},
}
NO_ROD_NO_SHELL = {
    "geometry": {"rod_radius": 0.0, "powder_radius": 10.0e-3},
    "powder": {"name": "AM"},
    "pulse": {"amplitude": 0.5e9, "period": 29.0e-6},
}


def write_result(out, scene_dict=WITH_ROD, *, nonuniform=False, elements_powder=40, elements_shell=6,
                 times=None, theta_end=0.2, gradient=0.6, unloaded=False):
    """Write a synthetic result dir at ``out``; returns its path.

    Porosity falls from ``theta0`` to ``theta_end`` over the run. ``nonuniform``: the porosity at
    time ``t`` varies linearly across the powder, ``theta_mean (1 + g (x - 1/2))`` with ``x`` in
    [0, 1] from the inside out and ``g = gradient * progress`` (denser outside, as in the real
    compaction); otherwise it is uniform in ``r``. ``unloaded``: also write ``rho_unloaded``
    (``rho_max (1 - theta)``, while ``rho`` is then 1 % above it, as under the shell's load).
    """
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    scene = scene_from_dict(scene_dict)
    g = scene.geometry
    theta0, rho_max = scene.powder.theta0, scene.powder.rho_max
    times = np.linspace(0.0, 20e-6, 11) if times is None else np.asarray(times, float)

    r0_p = np.linspace(g.rod_radius, g.powder_radius, elements_powder + 1)
    nodes = [r0_p]
    if g.has_shell:
        nodes.append(np.linspace(g.powder_radius, g.shell_radius, elements_shell + 1)[1:])
    else:
        elements_shell = 0
    r0 = np.concatenate(nodes)
    n_el = elements_powder + elements_shell
    points = np.column_stack([r0, np.zeros_like(r0), np.zeros_like(r0)])
    cells = [("line", np.column_stack([np.arange(n_el), np.arange(1, n_el + 1)]))]
    region = np.r_[np.zeros(elements_powder), np.ones(elements_shell)]
    x = (np.arange(elements_powder) + 0.5) / elements_powder

    frames = []
    r_prev = r0.copy()
    for k, t in enumerate(times):
        s = (t - times[0]) / (times[-1] - times[0]) if len(times) > 1 else 1.0
        progress = 3 * s ** 2 - 2 * s ** 3
        theta_mean = theta0 + (theta_end - theta0) * progress
        theta = np.full(elements_powder, theta_mean)
        if nonuniform:
            theta = theta_mean * (1.0 - gradient * progress * (x - 0.5))
        # current radii: element mass conserved, inner node fixed; incompressible shell
        area0 = np.diff(r0_p ** 2) * (1.0 - theta0) / (1.0 - theta)
        r_p = np.sqrt(g.rod_radius ** 2 + np.r_[0.0, np.cumsum(area0)])
        r = r_p
        if elements_shell:
            r_s = np.sqrt(r0[elements_powder + 1:] ** 2 - g.powder_radius ** 2 + r_p[-1] ** 2)
            r = np.r_[r_p, r_s]
        u = r - r0
        dt = (times[k] - times[k - 1]) if k else 1.0
        v = (r - r_prev) / dt if k else np.zeros_like(r)
        r_prev = r
        p = scene.pulse.amplitude * np.sin(np.pi * t / scene.pulse.period) ** 2
        theta_all = np.r_[theta, np.zeros(elements_shell)]
        rho_unl = np.r_[rho_max * (1.0 - theta), np.full(elements_shell, 8960.0)]
        rho = rho_unl * np.r_[np.full(elements_powder, 1.01 if unloaded else 1.0), np.ones(elements_shell)]
        sig_r = -p * np.r_[0.5 + 0.5 * x, np.ones(elements_shell)]
        frames.append((t, {"u": u, "v": v}, {
            "theta": [theta_all], "rho": [rho], "sigma_r": [sig_r], "sigma_theta": [1.2 * sig_r],
            "sigma_z": [0.8 * sig_r], "Gamma0": [np.r_[2.0 * (theta0 - theta), np.zeros(elements_shell)]],
            "plastic": [np.r_[np.full(elements_powder, float(progress < 1)), np.zeros(elements_shell)]],
            "region": [region], **({"rho_unloaded": [rho_unl]} if unloaded else {})}))

    # meshio 5.3's TimeSeriesWriter opens its .h5 in the working directory: write from ``out``
    with contextlib.chdir(out), meshio.xdmf.TimeSeriesWriter("result.xdmf") as writer:
        writer.write_points_cells(points, cells)
        for t, pd, cd in frames:
            writer.write_data(t, point_data=pd, cell_data=cd)

    last_theta = frames[-1][2]["theta"][0][:elements_powder]
    w = np.diff(r0_p ** 2)
    mean = float(np.average(last_theta, weights=w))
    summary = {
        "rho_end": rho_max * (1.0 - mean), "theta_min": float(last_theta.min()),
        "theta_max": float(last_theta.max()),
        "theta_std": float(np.sqrt(np.average((last_theta - mean) ** 2, weights=w))),
        "t_end": float(times[-1]), "ended_by": "synthetic",
        "scene": scene.to_dict(), "times": [float(t) for t in times],
    }
    (out / "summary.json").write_text(json.dumps(summary, indent=1))
    return out
