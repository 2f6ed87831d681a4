"""Reading an FE result directory (the contract of :mod:`fem.output`) for drawing.

A result dir holds ``result.xdmf`` (+ ``.h5``, a ``meshio.xdmf.TimeSeriesWriter`` series: points are
the initial nodal radii ``(r0, 0, 0)``, one ``"line"`` block with the powder elements first, then the
shell; point data ``u``, ``v``; cell data ``theta``, ``rho``, ``sigma_r``, ``sigma_theta``, ``sigma_z``,
``Gamma0``, ``plastic``, ``region`` (0 powder, 1 shell) and, when the run wrote it, ``rho_unloaded``;
SI units, times in s) and ``summary.json`` (the run's keys, ``"scene"`` and ``"times"``).

The series is read with meshio's public :class:`meshio.xdmf.TimeSeriesReader`, one step at a time
and only the steps asked for. The powder/shell split is the written ``region`` field. The scene in
``summary.json`` is checked against the mesh (rod, interface and outer radii) and its frame times
against the series, so that a summary from another run, or an edited one, is refused rather than
drawn over data it does not describe.
"""
import json
import math
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from base.checks import did_you_mean

from .fields import FIELDS, RenderError

GEOMETRY_RTOL = 1e-6  # of the outer radius: the mesh's radii against the summary's scene


class SeriesReader:
    """A meshio XDMF time series: its times up front, then steps read one at a time."""

    def __init__(self, path):
        import meshio

        self.path = Path(path)
        try:
            self._reader = meshio.xdmf.TimeSeriesReader(self.path)
        except (ET.ParseError, OSError, KeyError, ValueError, meshio.ReadError) as err:
            raise RenderError(f"'{self.path}' is not a readable XDMF time series "
                              f"({err or type(err).__name__})") from None
        self.times = np.array([self._time(grid) for grid in self._reader.collection])
        self._points_cells = None

    def _time(self, grid):
        for c in grid:
            if c.tag == "Time":
                try:
                    return float(c.attrib["Value"])
                except (KeyError, ValueError):
                    break
        raise RenderError(f"'{self.path}': a step without a time")

    def close(self):
        self._reader.__exit__()

    def points_cells(self):
        """``(points, cells)``: the nodes (n x 3) and the one ``line`` block's connectivity."""
        if self._points_cells is None:
            try:
                points, cells = self._reader.read_points_cells()
            except Exception as err:  # meshio/h5py raise many kinds on a broken file
                raise RenderError(f"cannot read the mesh of '{self.path}': "
                                  f"{err or type(err).__name__}") from None
            lines = [c for c in cells if c.type == "line"]
            if len(cells) != 1 or not lines:
                raise RenderError(f"'{self.path}': expected one 'line' cell block, found "
                                  f"{', '.join(c.type for c in cells) or 'none'}")
            self._points_cells = np.asarray(points, float), np.asarray(lines[0].data)
        return self._points_cells

    def attribute_names(self, k=0):
        """``{name: "Node" | "Cell"}`` of step ``k``'s attributes (from the XDMF, no data read)."""
        return {c.get("Name"): c.get("Center") for c in self._reader.collection[k] if c.tag == "Attribute"}

    def read(self, k):
        """``{name: 1D array}`` of all point and cell data of step ``k``."""
        self.points_cells()  # meshio needs the cells to split cell data
        try:
            _, point_data, cell_data = self._reader.read_data(k)
        except Exception as err:  # a truncated or corrupted .h5: h5py/meshio errors of many kinds
            raise RenderError(f"cannot read step {k} of '{self.path}': {err or type(err).__name__}") from None
        out = {name: np.asarray(a).reshape(-1) for name, a in point_data.items()}
        out.update({name: np.asarray(blocks[0]).reshape(-1) for name, blocks in cell_data.items()})
        return out


@dataclass
class Frame:
    t: float  # s
    r: np.ndarray  # current nodal radii, m
    values: np.ndarray  # the field in SI: per element (cell field) or per node (point field)


def _close(a, b, scale):
    return abs(a - b) <= GEOMETRY_RTOL * scale


class Result:
    """An FE result dir: scene, summary, mesh, regions and the series (read lazily)."""

    def __init__(self, path):
        path = Path(path)
        if not path.is_dir():
            raise RenderError(f"result dir '{path}' does not exist" if not path.exists()
                              else f"'{path}' is not a directory (give the FE result dir)")
        for name in ("result.xdmf", "summary.json"):
            if not (path / name).is_file():
                raise RenderError(f"'{path}' is not an FE result dir: it has no {name}")
        self.path = path
        self.summary, self.scene = _read_summary(path / "summary.json")
        self.series = SeriesReader(path / "result.xdmf")
        try:
            self._load()
        except RenderError:
            self.close()
            raise

    def _load(self):
        path = self.path
        self.times = self.series.times
        if len(self.times) == 0:
            raise RenderError(f"'{path / 'result.xdmf'}' has no time steps")
        if not np.all(np.isfinite(self.times)) or np.any(np.diff(self.times) < 0):
            raise RenderError(f"'{path / 'result.xdmf'}': its times are not finite and increasing")
        points, self.cells = self.series.points_cells()
        self.r0 = points[:, 0]
        self.fields = self.series.attribute_names(0)
        if "region" not in self.fields:
            raise RenderError(f"'{path / 'result.xdmf'}' has no 'region' field (0 powder, 1 shell)")
        first = self.series.read(0)
        self.region = first["region"].astype(int)
        if len(self.region) != len(self.cells):
            raise RenderError(f"'{path / 'result.xdmf'}': 'region' has {len(self.region)} values for "
                              f"{len(self.cells)} elements")
        self.elements_powder = int((self.region == 0).sum())
        if self.elements_powder == 0 or not (self.region[: self.elements_powder] == 0).all() \
                or not (self.region[self.elements_powder:] == 1).all():
            raise RenderError(f"'{path / 'result.xdmf'}': 'region' must list the powder elements (0) first, "
                              "then the shell (1)")
        self._check_mesh()
        self._check_times()

    def _check_mesh(self):
        """The mesh must be the chain of elements of the summary's scene: same rod, interface, outer
        radius."""
        r0, cells, g = self.r0, self.cells, self.scene.geometry
        where = f"'{self.path / 'result.xdmf'}'"
        # a chain of elements; powder and shell may be two bodies with their own interface point
        # (the FE's unilateral contact: one more point, at the same initial radius)
        n = len(cells)
        split = n if len(r0) == n + 1 or self.elements_powder >= n else self.elements_powder
        left = np.arange(n) + (np.arange(n) >= split)
        r_chain = np.delete(r0, split + 1) if split < n and len(r0) == n + 2 else r0
        if not np.all(np.isfinite(r0)) or len(r0) != n + 1 + (split < n) \
                or not np.array_equal(cells, np.c_[left, left + 1]) \
                or not np.all(np.diff(r_chain) > 0) or (split < n and r0[split] != r0[split + 1]):
            raise RenderError(f"{where}: the mesh is not a chain of elements of increasing radius "
                              "(a truncated or overwritten file?)")
        outer = max(g.shell_radius, g.powder_radius)
        mesh = (r0[0], r0[cells[self.elements_powder - 1, 1]], r0[-1])
        scene = (g.rod_radius, g.powder_radius, outer)
        has_shell_mesh = self.elements_powder < len(cells)
        if has_shell_mesh != g.has_shell or not all(_close(a, b, outer)
                                                    for a, b in zip(mesh, scene, strict=True)):
            def mm(x):
                return f"{x * 1e3:.6g}"
            raise RenderError(
                f"the scene in '{self.path / 'summary.json'}' (rod {mm(scene[0])}, powder {mm(scene[1])}, "
                f"outer {mm(scene[2])} mm{'' if g.has_shell else ', no shell'}) does not match the mesh in "
                f"{where} (rod {mm(mesh[0])}, interface {mm(mesh[1])}, outer {mm(mesh[2])} mm"
                f"{'' if has_shell_mesh else ', no shell'}): the two files are not from one run")

    def _check_times(self):
        times = self.summary.get("times")
        if times is None:
            return
        ok = isinstance(times, list) and len(times) == len(self.times)
        try:
            ok = ok and np.allclose(np.asarray(times, float), self.times, rtol=1e-9, atol=0.0)
        except (TypeError, ValueError):
            ok = False
        if not ok:
            raise RenderError(f"the frame times in '{self.path / 'summary.json'}' do not match the "
                              f"{len(self.times)} steps of '{self.path / 'result.xdmf'}': the two files are "
                              "not from one run")

    def close(self):
        self.series.close()

    @property
    def title(self):
        """The scene's title; marks a run that did not end normally (its frames are what it wrote)."""
        ended = self.summary.get("ended_by")
        if ended in ("error", "interrupted"):
            return (self.scene.title
                    + f" [FE run ended by {'an error' if ended == 'error' else 'interruption'}]")
        return self.scene.title

    def summary_text(self):
        """One line of the run's end state in human units (what summary.json has of it)."""
        s, parts = self.summary, []

        def num(key):
            return isinstance(s.get(key), (int, float)) and math.isfinite(s[key])
        if num("rho_end"):
            parts.append(f"rho_end {s['rho_end'] * 1e-3:.4g} g/cm^3")
        if num("theta_min") and num("theta_max"):
            parts.append(f"porosity {s['theta_min'] * 100:.3g}..{s['theta_max'] * 100:.3g} %")
        if num("t_end"):
            parts.append(f"t_end {s['t_end'] * 1e6:.4g} us")
        if s.get("ended_by"):
            parts.append(f"ended by {s['ended_by']}")
        return "FE: " + ", ".join(parts) if parts else ""

    def check_field(self, name):
        if name not in FIELDS:
            raise RenderError(f"unknown field '{name}'{did_you_mean(name, FIELDS)}; choose one of "
                              f"{', '.join(FIELDS)}")
        if name not in self.fields:
            have = [f for f in FIELDS if f in self.fields]
            raise RenderError(f"field '{name}' is not in '{self.path / 'result.xdmf'}'; it has "
                              f"{', '.join(have)}")
        return FIELDS[name]

    def steps_for(self, times_us, default_count):
        """Step indices for the requested times (us; nearest written step; ``inf``: the last), or
        evenly spread ones; two times nearest the same written step give it once."""
        t = self.times
        if times_us is None:
            n = len(t)
            count = min(default_count, n)
            return (sorted(set(np.linspace(0, n - 1, count).round().astype(int).tolist())) if count > 1
                    else [n - 1])
        tol = 1e-6 * max(t[-1] - t[0], 1e-9)
        steps = []
        for tu in times_us:
            if tu == math.inf:  # "end": the last written frame
                steps.append(len(t) - 1)
                continue
            ts = tu * 1e-6
            if not t[0] - tol <= ts <= t[-1] + tol:
                raise RenderError(f"time {tu:g} us is outside the run ({t[0] * 1e6:g} .. {t[-1] * 1e6:g} us)")
            steps.append(int(np.argmin(np.abs(t - ts))))
        return list(dict.fromkeys(steps))  # each written step once, in the order asked

    def frames(self, name, steps):
        """The field and the current radii at the given steps (only those steps are read)."""
        out = []
        n_nodes, n_el = len(self.r0), len(self.cells)
        for k in steps:
            data = self.series.read(k)
            for key in ("u", name):
                if key not in data:
                    raise RenderError(f"step {k} of '{self.path / 'result.xdmf'}' has no '{key}'")
            u, val = data["u"], data[name]
            if len(u) != n_nodes:
                raise RenderError(f"step {k}: 'u' has {len(u)} values for {n_nodes} nodes")
            if not np.all(np.isfinite(u)):
                raise RenderError(f"step {k} of '{self.path / 'result.xdmf'}': 'u' is not finite (a broken "
                                  "file?)")
            want = n_nodes if FIELDS[name].center == "point" else n_el
            if len(val) != want:
                raise RenderError(f"step {k}: '{name}' has {len(val)} values, expected {want}")
            out.append(Frame(float(self.times[k]), self.r0 + u, val.astype(float)))
        return out

    def powder_mass_weights(self):
        """Weights proportional to the powder elements' masses (their initial areas times (1 - theta0))."""
        cells = self.cells[: self.elements_powder]
        return self.r0[cells[:, 1]] ** 2 - self.r0[cells[:, 0]] ** 2


def _read_summary(path):
    from lumped.scene import SceneError

    from ..settings import scene_from_dict

    try:
        summary = json.loads(path.read_text())
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as err:
        raise RenderError(f"cannot read '{path}': {err}") from None
    if not isinstance(summary, dict) or not isinstance(summary.get("scene"), dict):
        raise RenderError(f"'{path}' has no \"scene\"")
    try:
        scene = scene_from_dict(summary["scene"])
    except SceneError as err:
        raise RenderError(f"the scene in '{path}' is invalid: {err}") from None
    return summary, scene
