"""Output of a run (the contract the rendering helper reads; keep it exactly).

``DIR/result.xdmf`` (+ ``result.h5``), a :class:`meshio.xdmf.TimeSeriesWriter` series:
points = initial nodal radii as ``(r0, 0, 0)`` (the powder/shell interface has two points, one
per body, at the same initial radius: the contact may open); one cell block ``"line"`` (powder
elements first, then shell); point data ``u`` (radial displacement, m), ``v`` (m/s); cell data ``theta``,
``rho`` (``m_e / V_e``, under load, kg/m^3), ``rho_unloaded`` (``rho_max (1 - theta)`` in the
powder, the reference density in the shell; kg/m^3), ``sigma_r``, ``sigma_theta``, ``sigma_z`` (Pa), ``Gamma0`` (0 in the shell),
``plastic`` (1 if the element yielded since the previous frame), ``region`` (0 powder, 1 shell);
times in seconds. ``DIR/summary.json``: the run's JSON keys, ``"scene"`` (the resolved
``scene.to_dict()``) and ``"times"`` (the written frame times).
"""
import json
from pathlib import Path

import h5py
import meshio
import numpy as np


class FrameWriter:
    """Writes frames as they come; :meth:`close` finishes the XDMF file (also after an error,
    so that what was written stays readable)."""

    def __init__(self, out, r0, region, left=None):
        self.dir = Path(out)
        self.dir.mkdir(parents=True, exist_ok=True)
        self.times = []
        self._writer = meshio.xdmf.TimeSeriesWriter(str(self.dir / "result.xdmf"))
        # meshio's __enter__ opens the .h5 in the working directory; open it next to the .xdmf
        # (the XDMF refers to it by base name)
        self._writer.h5_filename = str(self.dir / "result.h5")
        self._writer.h5_file = h5py.File(self._writer.h5_filename, "w")
        pts = np.zeros((r0.size, 3))
        pts[:, 0] = r0
        left = np.arange(region.size) if left is None else np.asarray(left)
        cells = [("line", np.c_[left, left + 1])]
        self._writer.write_points_cells(pts, cells)
        self._region = region.astype(np.int64)
        self._open = True

    def write(self, t, u, v, theta, rho, rho_unloaded, sig, Gamma0, plastic):
        cd = {"theta": theta, "rho": rho, "rho_unloaded": rho_unloaded, "sigma_r": sig[:, 0], "sigma_theta": sig[:, 1],
              "sigma_z": sig[:, 2], "Gamma0": Gamma0, "plastic": plastic.astype(np.int64),
              "region": self._region}
        self._writer.write_data(float(t), point_data={"u": np.array(u, dtype=float), "v": np.array(v, dtype=float)},
                                cell_data={k: [np.array(a)] for k, a in cd.items()})
        self.times.append(float(t))

    def close(self):
        if self._open:
            self._writer.__exit__(None, None, None)
            self._open = False

    def write_summary(self, summary, scene_dict):
        data = dict(summary)
        data["scene"] = scene_dict
        data["times"] = list(self.times)
        (self.dir / "summary.json").write_text(json.dumps(data, indent=2))
