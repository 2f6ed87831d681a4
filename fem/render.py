"""Off-screen rendering of an FE result directory (``python -m fem render``).

A result dir holds ``result.xdmf`` (+ ``.h5``, a ``meshio.xdmf.TimeSeriesWriter`` series: points are
the initial nodal radii ``(r0, 0, 0)``, one ``"line"`` block with the powder elements first, then the
shell; point data ``u``, ``v``; cell data ``theta``, ``rho``, ``sigma_r``, ``sigma_theta``, ``sigma_z``,
``Gamma0``, ``plastic``, ``region``; SI units, times in s) and ``summary.json`` (with ``"scene"``).

Two pictures come out of one call:

* the cross-section: the radial solution revolved about the axis at the current radii ``r0 + u``:
  the rod (grey, only if ``r_m > 0``), the powder coloured by the chosen field (scalar bar in human
  units), the shell (copper, only if there is one); several times side by side in one image, or one
  frame per time in an animation (``.gif``, or ``.mp4`` with imageio-ffmpeg);
* the radial profiles (matplotlib): the field against the current radius at those times, with the
  lumped model's uniform-compaction value for the same scene as a dashed reference, written beside
  the image as ``<stem>_profiles.png``.

Only the steps asked for are read, and of each only ``u`` and the chosen field.
SI units inside; mm, us, %, g/cm^3 and GPa only at the edges (labels, ``--times``, ``--clim``).
"""
import argparse
import functools
import json
import math
import sys
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path

import numpy as np

ROD_COLOUR = "#8c8c8c"
SHELL_COLOUR = "#b87333"
BACKGROUND = "white"
N_PHI = 256  # angular segments of the revolved cross-section

IMAGE_SUFFIXES = (".png", ".jpg", ".jpeg")
ANIMATION_SUFFIXES = (".gif", ".mp4")
MAX_FRAMES = 200  # an animation without --times shows at most this many steps (evenly picked)


@dataclass(frozen=True)
class Field:
    label: str  # for people
    unit: str  # human unit
    scale: float  # SI value * scale = value in the human unit
    center: str  # "cell" | "point"
    shell: bool  # meaningful in the shell too (drawn in the profiles there)
    cmap: str = "viridis"
    clim: tuple | None = None  # fixed colour range (human units), else the data's


FIELDS = {
    "theta": Field("porosity", "%", 100.0, "cell", False),
    "rho": Field("density", "g/cm^3", 1e-3, "cell", False),
    "sigma_r": Field("radial stress", "GPa", 1e-9, "cell", True, "coolwarm"),
    "sigma_theta": Field("hoop stress", "GPa", 1e-9, "cell", True, "coolwarm"),
    "sigma_z": Field("axial stress", "GPa", 1e-9, "cell", True, "coolwarm"),
    "Gamma0": Field("hardening measure Gamma0", "-", 1.0, "cell", False),
    "plastic": Field("yielding (1) / elastic (0)", "-", 1.0, "cell", True, clim=(0.0, 1.0)),
    "u": Field("radial displacement", "mm", 1e3, "point", True, "coolwarm"),
    "v": Field("radial velocity", "m/s", 1.0, "point", True, "coolwarm"),
}


class RenderError(Exception):
    """Bad input to the renderer; the message says what and what is allowed."""


# ---------------------------------------------------------------------------------------------
# reading
class _SeriesReader:
    """A meshio XDMF time series read step by step and attribute by attribute."""

    def __init__(self, path):
        import meshio

        try:
            self._reader = meshio.xdmf.TimeSeriesReader(path)
        except (ET.ParseError, OSError, KeyError, meshio.ReadError) as err:
            raise RenderError(f"'{path}' is not a readable XDMF time series ({err or type(err).__name__})") from None
        self.path = path
        self.times = np.array([self._time(grid) for grid in self._reader.collection])

    def _time(self, grid):
        for c in grid:
            if c.tag == "Time":
                return float(c.attrib["Value"])
        raise RenderError(f"'{self.path}': a step without a time")

    def close(self):
        self._reader.__exit__()

    def points_cells(self):
        try:
            points, cells = self._reader.read_points_cells()
        except Exception as err:  # meshio/h5py raise many kinds on a broken file
            raise RenderError(f"cannot read the mesh of '{self.path}': {err}") from None
        lines = [c for c in cells if c.type == "line"]
        if len(cells) != 1 or not lines:
            raise RenderError(f"'{self.path}': expected one 'line' cell block, found "
                              f"{', '.join(c.type for c in cells) or 'none'}")
        return np.asarray(points), np.asarray(lines[0].data)

    def attribute_names(self, k=0):
        return {c.get("Name"): c.get("Center") for c in self._reader.collection[k] if c.tag == "Attribute"}

    def read(self, k, names):
        """``{name: 1D array}`` of the named attributes of step ``k`` (and nothing else)."""
        out = {}
        for c in self._reader.collection[k]:
            if c.tag == "Attribute" and c.get("Name") in names:
                try:
                    out[c.get("Name")] = np.asarray(self._reader._read_data_item(list(c)[0])).reshape(-1)
                except Exception as err:
                    raise RenderError(f"cannot read '{c.get('Name')}' of step {k} in '{self.path}': {err}") from None
        missing = set(names) - set(out)
        if missing:
            raise RenderError(f"step {k} of '{self.path}' has no {', '.join(sorted(missing))}")
        return out


@dataclass
class Frame:
    t: float  # s
    r: np.ndarray  # current nodal radii, m
    values: np.ndarray  # the field in SI: per element (cell field) or per node (point field)


class Result:
    """An FE result dir: scene, summary, mesh and the series (read lazily)."""

    def __init__(self, path):
        from lumped.scene import SceneError, scene_from_dict

        path = Path(path)
        if not path.is_dir():
            raise RenderError(f"result dir '{path}' does not exist" if not path.exists()
                              else f"'{path}' is not a directory (give the FE result dir)")
        for name in ("result.xdmf", "summary.json"):
            if not (path / name).is_file():
                raise RenderError(f"'{path}' is not an FE result dir: it has no {name}")
        try:
            self.summary = json.loads((path / "summary.json").read_text())
        except (OSError, UnicodeDecodeError, json.JSONDecodeError) as err:
            raise RenderError(f"cannot read '{path / 'summary.json'}': {err}") from None
        if not isinstance(self.summary, dict) or not isinstance(self.summary.get("scene"), dict):
            raise RenderError(f"'{path / 'summary.json'}' has no \"scene\"")
        try:
            self.scene = scene_from_dict(self.summary["scene"])
        except SceneError as err:
            raise RenderError(f"the scene in '{path / 'summary.json'}' is invalid: {err}") from None
        self.path = path
        self.series = _SeriesReader(path / "result.xdmf")
        self.times = self.series.times
        if len(self.times) == 0:
            raise RenderError(f"'{path / 'result.xdmf'}' has no time steps")
        points, self.cells = self.series.points_cells()
        self.r0 = points[:, 0]
        # powder elements first, then shell: split by the initial interface radius
        g = self.scene.geometry
        mid0 = 0.5 * (self.r0[self.cells[:, 0]] + self.r0[self.cells[:, 1]])
        self.is_powder = mid0 < g.powder_radius
        self.n_powder = int(self.is_powder.sum())
        if self.n_powder == 0 or not self.is_powder[: self.n_powder].all():
            raise RenderError(f"'{path}': the powder elements do not come first (below r = {g.powder_radius} m)")
        self.fields = self.series.attribute_names(0)

    def close(self):
        self.series.close()

    @property
    def title(self):
        """The scene's title; marks a run that stopped on an error (its frames are what it wrote)."""
        if self.summary.get("ended_by") == "error":
            return self.scene.title + " [FE run ended by an error]"
        return self.scene.title

    def summary_text(self):
        """One line of the run's end state in human units (what summary.json has of it)."""
        s, parts = self.summary, []
        if isinstance(s.get("rho_end"), (int, float)):
            parts.append(f"rho_end {s['rho_end'] * 1e-3:.4g} g/cm^3")
        if isinstance(s.get("theta_min"), (int, float)) and isinstance(s.get("theta_max"), (int, float)):
            parts.append(f"porosity {s['theta_min'] * 100:.3g}..{s['theta_max'] * 100:.3g} %")
        if isinstance(s.get("t_end"), (int, float)):
            parts.append(f"t_end {s['t_end'] * 1e6:.4g} us")
        if s.get("ended_by"):
            parts.append(f"ended by {s['ended_by']}")
        return "FE: " + ", ".join(parts) if parts else ""

    def check_field(self, name):
        if name not in FIELDS:
            raise RenderError(f"unknown field '{name}'; choose one of {', '.join(FIELDS)}")
        centre = self.fields.get(name)
        if centre is None:
            have = [f for f in FIELDS if f in self.fields]
            raise RenderError(f"field '{name}' is not in '{self.path / 'result.xdmf'}'; it has {', '.join(have)}")
        return FIELDS[name]

    def steps_for(self, times_us, default_count):
        """Step indices for the requested times (us; nearest written step), or evenly spread ones."""
        t = self.times
        if times_us is None:
            n = len(t)
            count = min(default_count, n)
            return sorted(set(np.linspace(0, n - 1, count).round().astype(int).tolist())) if count > 1 else [n - 1]
        tol = 1e-6 * max(t[-1] - t[0], 1e-9)
        steps = []
        for tu in times_us:
            ts = tu * 1e-6
            if not t[0] - tol <= ts <= t[-1] + tol:
                raise RenderError(f"time {tu:g} us is outside the run ({t[0] * 1e6:g} .. {t[-1] * 1e6:g} us)")
            steps.append(int(np.argmin(np.abs(t - ts))))
        return steps

    def frames(self, name, steps):
        """The chosen field and the current radii at the given steps (only ``u`` and it are read)."""
        out = []
        n_nodes, n_el = len(self.r0), len(self.cells)
        for k in steps:
            data = self.series.read(k, {"u", name})
            u, val = data["u"], data[name]
            if len(u) != n_nodes:
                raise RenderError(f"step {k}: 'u' has {len(u)} values for {n_nodes} nodes")
            want = n_nodes if FIELDS[name].center == "point" else n_el
            if len(val) != want:
                raise RenderError(f"step {k}: '{name}' has {len(val)} values, expected {want}")
            out.append(Frame(float(self.times[k]), self.r0 + u, val.astype(float)))
        return out


# ---------------------------------------------------------------------------------------------
# the lumped reference
class Reference:
    """The lumped model's uniform compaction of the same scene, as functions of time.

    ``R(t)`` is a cubic Hermite interpolant of the trajectory's interface radius and velocity (the
    solver's steps are few and long); porosity follows from (6). Beyond the lumped run's end the
    end state holds.
    """

    def __init__(self, scene, t, R, v=None, rho_end=None, ended_by=None):
        from scipy.interpolate import CubicHermiteSpline, PchipInterpolator

        t, R = np.asarray(t, float), np.asarray(R, float)
        keep = np.r_[True, np.diff(t) > 0]  # events repeat a time
        t, R = t[keep], R[keep]
        self.scene, self.t = scene, t
        self.rho_end, self.ended_by = rho_end, ended_by
        if len(t) < 2:
            self._R = lambda x: np.full_like(np.asarray(x, float), R[-1])
            self._V = lambda x: np.zeros_like(np.asarray(x, float))
        elif v is not None:
            spline = CubicHermiteSpline(t, R, np.asarray(v, float)[keep])
            self._R, self._V = spline, spline.derivative()
        else:
            spline = PchipInterpolator(t, R)
            self._R, self._V = spline, spline.derivative()

    @functools.cached_property
    def path(self):
        """The scene's uniform path (eq. (5)), built once for all the times drawn."""
        from lumped.uniform import UniformPath

        g, pw = self.scene.geometry, self.scene.powder
        return UniformPath(g.rod_radius, g.powder_radius, pw.theta0, pw.hardening)

    def _clamp(self, t):
        return min(max(t, self.t[0]), self.t[-1])

    def R_at(self, t):
        return float(self._R(self._clamp(t)))

    def V_at(self, t):
        return 0.0 if not self.t[0] <= t <= self.t[-1] else float(self._V(t))

    def theta_at(self, t):
        from lumped.uniform import theta_of_R

        g, pw = self.scene.geometry, self.scene.powder
        return max(0.0, float(theta_of_R(self.R_at(t), g.rod_radius, g.powder_radius, pw.theta0)))

    def profile(self, name, t):
        """``(r, value_SI)`` of the uniform-compaction reference for field ``name`` at ``t``, or None."""
        g, pw = self.scene.geometry, self.scene.powder
        theta = self.theta_at(t)
        R = self.R_at(t)
        r_in = g.rod_radius
        if name == "theta":
            return np.array([r_in, R]), np.array([theta, theta])
        if name == "rho":
            rho = pw.rho_max * (1.0 - theta)
            return np.array([r_in, R]), np.array([rho, rho])
        if name == "Gamma0":
            G = float(self.path.Gamma0(theta))
            return np.array([r_in, R]), np.array([G, G])
        if name in ("u", "v"):
            from lumped.uniform import R_c_of_R, powder_point_radius, uniform_velocity

            # material points of the uniformly compacted powder and of the incompressible shell (6)
            r0 = np.linspace(r_in, g.powder_radius, 60)
            r = powder_point_radius(r0, R, r_in, g.powder_radius)
            if g.has_shell:
                r0s = np.linspace(g.powder_radius, g.shell_radius, 20)[1:]
                r0 = np.r_[r0, r0s]
                r = np.r_[r, R_c_of_R(R, g.powder_radius, r0s)]
            if name == "u":
                return r, r - r0
            return r, uniform_velocity(r, R, self.V_at(t), r_in)
        return None


def lumped_reference(scene):
    """The lumped model's trajectory for ``scene``, or ``(None, why)`` when it cannot be had."""
    try:
        from lumped.solver import solve
    except ImportError as err:
        return None, f"lumped model not available ({err})"
    try:
        res = solve(scene)
        return Reference(scene, res.t, res.R, getattr(res, "v", None), getattr(res, "rho_end", None),
                         getattr(res, "ended_by", None)), None
    except Exception as err:  # a reference is optional: say why it is missing, draw the rest
        return None, f"lumped model failed: {type(err).__name__}: {err}"


# ---------------------------------------------------------------------------------------------
# drawing
def _annulus(radii, n_phi=N_PHI):
    """PolyData of rings between consecutive ``radii`` (one cell per ring and angle segment)."""
    import pyvista as pv

    radii = np.asarray(radii, float)
    phi = np.linspace(0.0, 2 * np.pi, n_phi, endpoint=False)
    pts = np.zeros((len(radii) * n_phi, 3))
    pts[:, 0] = (radii[:, None] * np.cos(phi)[None, :]).ravel()
    pts[:, 1] = (radii[:, None] * np.sin(phi)[None, :]).ravel()
    i = np.arange(len(radii) - 1)[:, None]
    j = np.arange(n_phi)[None, :]
    jn = (j + 1) % n_phi
    quads = np.stack([i * n_phi + j, (i + 1) * n_phi + j, (i + 1) * n_phi + jn, i * n_phi + jn], axis=-1)
    faces = np.hstack([np.full((quads.shape[0] * n_phi, 1), 4), quads.reshape(-1, 4)]).ravel()
    return pv.PolyData(pts, faces)


def _ring_points(radii, n_phi=N_PHI):
    phi = np.linspace(0.0, 2 * np.pi, n_phi, endpoint=False)
    pts = np.zeros((len(radii) * n_phi, 3))
    pts[:, 0] = (np.asarray(radii)[:, None] * np.cos(phi)[None, :]).ravel()
    pts[:, 1] = (np.asarray(radii)[:, None] * np.sin(phi)[None, :]).ravel()
    return pts


def _powder_cell_values(result, field, frame):
    """Per-powder-element values of the field, in human units (point fields: mean of the 2 nodes)."""
    cells = result.cells[: result.n_powder]
    v = frame.values
    if field.center == "point":
        v = 0.5 * (v[cells[:, 0]] + v[cells[:, 1]])
    else:
        v = v[: result.n_powder]
    return v * field.scale


def _powder_radii(result, frame):
    cells = result.cells[: result.n_powder]
    return np.r_[frame.r[cells[:, 0]], frame.r[cells[-1, 1]]]


def _shell_radii(result, frame):
    if result.n_powder == len(result.cells):
        return None
    cells = result.cells[result.n_powder:]
    return np.array([frame.r[cells[0, 0]], frame.r[cells[-1, 1]]])


def colour_limits(result, field, frames, clim=None):
    if clim is not None:
        return clim
    if field.clim is not None:
        return field.clim
    vals = np.concatenate([_powder_cell_values(result, field, f) for f in frames])
    vals = vals[np.isfinite(vals)]
    if len(vals) == 0:
        raise RenderError("the field has no finite value in the powder at the chosen times")
    lo, hi = float(vals.min()), float(vals.max())
    if field.cmap == "coolwarm":  # signed fields: white is zero, blue negative, red positive
        m = max(abs(lo), abs(hi))
        lo, hi = -m, m
    if hi - lo <= 1e-9 * max(abs(lo), abs(hi), 1e-30):
        pad = max(abs(lo) * 1e-3, 1e-6)
        lo, hi = lo - pad, hi + pad
    return lo, hi


@dataclass(frozen=True)
class Layout:
    """Pixel layout of the cross-section image: a title row, the discs, a scalar bar row."""

    width: int
    height: int
    n: int
    title_frac: float = 0.1
    bar_frac: float = 0.17

    @property
    def row_weights(self):
        return [self.title_frac, 1 - self.title_frac - self.bar_frac, self.bar_frac]

    def disc_viewport_px(self, i):
        """``(x0, y0_from_top, w, h)`` in pixels of subplot ``i``."""
        w = self.width / self.n
        return i * w, self.title_frac * self.height, w, (1 - self.title_frac - self.bar_frac) * self.height

    def parallel_scale(self, radius):
        _, _, w, h = self.disc_viewport_px(0)
        return 1.15 * radius * max(1.0, h / w)

    def centre_px(self, i):
        """Pixel (column, row from top) of the axis in subplot ``i``."""
        x0, y0, w, h = self.disc_viewport_px(i)
        return x0 + w / 2, y0 + h / 2

    def px_per_m(self, radius):
        _, _, _, h = self.disc_viewport_px(0)
        return (h / 2) / self.parallel_scale(radius)


def _font(layout, base):
    return max(6, int(round(base * min(layout.height / 600, layout.width / (300 * layout.n + 300)) ** 0.5)))


def _bar_title(name, field):
    return f"{field.label} [{field.unit}]" if field.unit != "-" else field.label


def _new_plotter(layout):
    try:
        import pyvista as pv
    except ImportError as err:
        raise RenderError(f"rendering needs pyvista ({err})") from None

    pv.OFF_SCREEN = True
    groups = [(0, np.s_[:]), (2, np.s_[:])] if layout.n > 1 else None
    p = pv.Plotter(off_screen=True, shape=(3, layout.n), groups=groups, row_weights=layout.row_weights,
                   border=False, window_size=[layout.width, layout.height])
    p.set_background(BACKGROUND)
    return p


class _Section:
    """The actors of one cross-section (rod, powder, shell), updated in place for animations."""

    def __init__(self, plotter, result, field, frame, clim, layout):
        g = result.scene.geometry
        kw = dict(lighting=False, show_edges=False, show_scalar_bar=False)
        self.result, self.field = result, field
        if g.has_rod:
            self.rod = _annulus([0.0, g.rod_radius])
            plotter.add_mesh(self.rod, color=ROD_COLOUR, **kw)
        self.powder = _annulus(_powder_radii(result, frame))
        self.powder.cell_data["value"] = np.repeat(_powder_cell_values(result, field, frame), N_PHI)
        n_colors = 2 if field.clim == (0.0, 1.0) else 256
        self.actor = plotter.add_mesh(self.powder, scalars="value", cmap=field.cmap, clim=clim,
                                      n_colors=n_colors, **kw)
        self.shell = None
        sr = _shell_radii(result, frame)
        if sr is not None:
            self.shell = _annulus(sr)
            plotter.add_mesh(self.shell, color=SHELL_COLOUR, **kw)
        plotter.view_xy()
        cam = plotter.camera
        cam.parallel_projection = True
        outer0 = max(g.shell_radius, g.powder_radius)
        cam.focal_point = (0.0, 0.0, 0.0)
        cam.position = (0.0, 0.0, 10 * outer0)
        cam.up = (0.0, 1.0, 0.0)
        cam.parallel_scale = layout.parallel_scale(outer0)

    def update(self, frame):
        self.powder.points = _ring_points(_powder_radii(self.result, frame))
        self.powder.cell_data["value"] = np.repeat(_powder_cell_values(self.result, self.field, frame), N_PHI)
        sr = _shell_radii(self.result, frame)
        if self.shell is not None:
            self.shell.points = _ring_points(sr)


def _label(result, field_name, field, frame):
    text = f"t = {frame.t * 1e6:.4g} us"
    if field_name in ("theta", "rho"):
        # mass-weighted mean over the powder (element mass is proportional to its initial area)
        cells = result.cells[: result.n_powder]
        w = result.r0[cells[:, 1]] ** 2 - result.r0[cells[:, 0]] ** 2
        mean = np.average(_powder_cell_values(result, field, frame), weights=w)
        text += f"\nmean {mean:.4g} {field.unit}"
    return text


def _add_bar(plotter, layout, actor, title, field):
    plotter.subplot(2, 0)
    bar = plotter.add_scalar_bar(title=title, mapper=actor.mapper, vertical=False, color="black",
                                 position_x=0.15, position_y=0.05, width=0.7, height=0.9,
                                 n_labels=2 if field.clim == (0.0, 1.0) else 5,
                                 fmt="%.3g", title_font_size=_font(layout, 20), label_font_size=_font(layout, 14))
    bar.SetTextPositionToPrecedeScalarBar()  # labels under the bar, title above it
    bar.SetBarRatio(0.3)


def _check_out(out):
    out = Path(out)
    suffix = out.suffix.lower()
    if suffix not in IMAGE_SUFFIXES + ANIMATION_SUFFIXES:
        raise RenderError(f"--out '{out}': unknown suffix '{out.suffix}'; use one of "
                          f"{', '.join(IMAGE_SUFFIXES + ANIMATION_SUFFIXES)}")
    if not out.parent.is_dir():
        raise RenderError(f"--out '{out}': directory '{out.parent}' does not exist")
    if suffix == ".mp4":
        try:
            import imageio_ffmpeg  # noqa: F401
        except ImportError:
            raise RenderError("an .mp4 needs the imageio-ffmpeg package (pip install imageio-ffmpeg); "
                              "or write a .gif") from None
    return out


def default_window(n_times, animate):
    """``(W, H)`` in pixels: a 640 x 600 animation, or about 300 pixels a time side by side."""
    return (640, 600) if animate else (max(600, 300 * n_times), 520)


def render_cross_sections(result, field_name, frames, out, window=None, clim=None, fps=8):
    """Draw the revolved cross-sections: side by side in an image, or as animation frames."""
    field = FIELDS[field_name]
    out = Path(out)
    animate = out.suffix.lower() in ANIMATION_SUFFIXES
    clim = colour_limits(result, field, frames, clim)
    n = 1 if animate else len(frames)
    window = window or default_window(n, animate)
    layout = Layout(int(window[0]), int(window[1]), n)
    p = _new_plotter(layout)
    try:
        p.subplot(0, 0)
        title = result.title
        size = min(_font(layout, 13), int(0.95 * layout.width / (0.85 * len(title))))  # fit the width
        p.add_text(title, position="upper_edge", font_size=max(size, 5), color="black")
        sections = []
        for i, frame in enumerate(frames[:n]):
            p.subplot(1, i)
            sections.append(_Section(p, result, field, frame, clim, layout))
            p.add_text(_label(result, field_name, field, frame), position="upper_left",
                       font_size=_font(layout, 11), color="black", name="time")
        _add_bar(p, layout, sections[0].actor, _bar_title(field_name, field), field)
        if not animate:
            p.screenshot(str(out), window_size=[layout.width, layout.height])
            return out
        if out.suffix.lower() == ".gif":
            p.open_gif(str(out), fps=fps)
        else:
            p.open_movie(str(out), framerate=fps, quality=7, macro_block_size=1)
        for frame in frames:
            p.subplot(1, 0)
            sections[0].update(frame)
            p.add_text(_label(result, field_name, field, frame), position="upper_left",
                       font_size=_font(layout, 11), color="black", name="time")
            p.write_frame()
        return out
    finally:
        p.close()


def render_profiles(result, field_name, frames, out, reference=None, note=None, max_lines=8):
    """The field against the current radius at the frames' times (at most ``max_lines`` of them)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    field = FIELDS[field_name]
    if len(frames) > max_lines:
        frames = [frames[i] for i in np.linspace(0, len(frames) - 1, max_lines).round().astype(int)]
    fig, ax = plt.subplots(figsize=(8.0, 5.0), dpi=100)
    colours = plt.cm.plasma(np.linspace(0.0, 0.85, max(len(frames), 2)))
    cells = result.cells
    n_p = result.n_powder
    drew_ref = False
    for frame, c in zip(frames, colours):
        label = f"t = {frame.t * 1e6:.4g} us"
        if field.center == "point":
            last = len(result.r0) if field.shell else cells[n_p - 1, 1] + 1
            order = np.argsort(frame.r[:last])
            ax.plot(frame.r[:last][order] * 1e3, frame.values[:last][order] * field.scale, color=c, label=label)
        else:
            ne = len(cells) if field.shell else n_p
            edges = np.r_[frame.r[cells[:ne, 0]], frame.r[cells[ne - 1, 1]]] * 1e3
            ax.stairs(frame.values[:ne] * field.scale, edges, color=c, label=label, linewidth=1.6,
                      baseline=None)
        if reference is not None:
            prof = reference.profile(field_name, frame.t)
            if prof is not None:
                ax.plot(prof[0] * 1e3, prof[1] * field.scale, "--", color=c, linewidth=1.2, alpha=0.9)
                drew_ref = True
        if result.n_powder < len(cells):
            ax.axvline(frame.r[cells[n_p - 1, 1]] * 1e3, color=c, linestyle=":", linewidth=0.8)
    if reference is None and note:
        ax.text(0.01, 0.01, f"no reference: {note}", transform=ax.transAxes, fontsize=7, color="grey")
    elif reference is not None and not drew_ref:
        ax.text(0.01, 0.01, f"no lumped counterpart of {field_name}", transform=ax.transAxes, fontsize=7,
                color="grey")
    ax.set_xlabel("current radius r [mm]" + ("  (dotted: powder/shell interface)" if n_p < len(cells) else ""))
    ax.set_ylabel(_bar_title(field_name, field))
    lines = [result.summary_text()]
    if reference is not None and reference.rho_end is not None:
        lines.append(f"lumped: rho_end {reference.rho_end * 1e-3:.4g} g/cm^3"
                     + (f", ended by {reference.ended_by}" if reference.ended_by else ""))
    ax.set_title("\n".join([result.title] + [x for x in lines if x]), fontsize=8)
    ax.grid(alpha=0.3)
    handles, labels = ax.get_legend_handles_labels()
    if drew_ref:
        from matplotlib.lines import Line2D

        handles.append(Line2D([], [], color="black", linestyle="--", linewidth=1.2))
        labels.append("lumped model, uniform compaction (same colour: same time)")
    ax.legend(handles, labels, fontsize=8, loc="best")
    fig.tight_layout()
    fig.savefig(out)
    plt.close(fig)
    return out


def profiles_path(out):
    out = Path(out)
    return out.with_name(out.stem + "_profiles.png")


@dataclass(frozen=True)
class Rendered:
    out: Path
    profiles: Path | None
    note: str | None
    times: list


def render(result_dir, out, field="theta", times_us=None, window=None, clim=None, fps=8,
           profiles=True, reference=True):
    """Render ``result_dir`` to ``out`` (image or animation) and its radial profiles beside it.

    Returns a :class:`Rendered` (``out``, ``profiles`` path or None, ``note``: why the lumped
    reference is missing, or None; ``times``: the written steps' times shown, s).
    """
    out = _check_out(out)
    animate = out.suffix.lower() in ANIMATION_SUFFIXES
    if out.suffix.lower() == ".mp4" and window and (window[0] % 2 or window[1] % 2):
        raise RenderError(f"an .mp4 needs an even window size (got {window[0]},{window[1]})")
    result = Result(result_dir)
    try:
        result.check_field(field)
        if clim is not None and not clim[0] < clim[1]:
            raise RenderError(f"--clim: MIN must be < MAX (got {clim[0]:g},{clim[1]:g})")
        steps = result.steps_for(times_us, MAX_FRAMES if animate else 4)
        if animate and times_us is None and len(steps) < 2:
            raise RenderError("an animation needs at least two written steps; this run has one")
        frames = result.frames(field, steps)
        render_cross_sections(result, field, frames, out, window=window, clim=clim, fps=fps)
        prof, note = None, None
        if profiles:
            ref = None
            if reference:
                ref, note = lumped_reference(result.scene)
            prof = render_profiles(result, field, frames, profiles_path(out), ref, note)
        return Rendered(out, prof, note, [f.t for f in frames])
    finally:
        result.close()


# ---------------------------------------------------------------------------------------------
# command line
def _pair(text, kind, what):
    parts = text.split(",")
    try:
        vals = [kind(p) for p in parts]
    except ValueError:
        vals = []
    if len(vals) != 2:
        raise argparse.ArgumentTypeError(f"{what} must be two numbers 'A,B' (got {text!r})")
    return tuple(vals)


def _window(text):
    w, h = _pair(text, int, "--window")
    if not (64 <= w <= 8192 and 64 <= h <= 8192):
        raise argparse.ArgumentTypeError(f"--window sizes must lie in 64..8192 pixels (got {text!r})")
    return w, h


def _clim(text):
    lo, hi = _pair(text, float, "--clim")
    if not (math.isfinite(lo) and math.isfinite(hi)):
        raise argparse.ArgumentTypeError(f"--clim must be finite (got {text!r})")
    return lo, hi


def _times(text):
    try:
        vals = [float(p) for p in text.split(",") if p.strip()]
    except ValueError:
        vals = None
    if not vals or not all(math.isfinite(v) for v in vals):
        raise argparse.ArgumentTypeError(f"--times must be a comma-separated list of times in us (got {text!r})")
    return vals


def _configure(parser):
    parser.add_argument("result_dir", metavar="RESULT_DIR", help="FE result dir (result.xdmf, summary.json)")
    parser.add_argument("--out", required=True, metavar="FILE",
                        help="image (.png/.jpg: the times side by side) or animation (.gif/.mp4); "
                             "the radial profiles go to FILE's stem + '_profiles.png'")
    parser.add_argument("--field", default="theta", metavar="NAME",
                        help=f"field colouring the powder: {', '.join(FIELDS)} (default theta, in %%)")
    parser.add_argument("--times", type=_times, metavar="T1,T2,...",
                        help="times in us (the nearest written step is shown); default: 4 evenly spread "
                             f"steps for an image, every step (at most {MAX_FRAMES}) for an animation")
    parser.add_argument("--window", type=_window, metavar="W,H",
                        help="image size in pixels (default: 300 a time side by side x 520, at least "
                             "600 wide; 640,600 for an animation)")
    parser.add_argument("--clim", type=_clim, metavar="MIN,MAX",
                        help="colour range in the field's human unit (default: the data's range)")
    parser.add_argument("--fps", type=float, default=8.0, help="animation frames per second (default 8)")
    parser.add_argument("--no-profiles", action="store_true", help="skip the radial-profile PNG")
    parser.add_argument("--no-reference", action="store_true",
                        help="skip the lumped model's reference line (saves its run)")
    parser.set_defaults(func=render_main)
    return parser


def add_render_parser(subparsers):
    """Add the ``render`` subcommand to an argparse subparsers object (for ``python -m fem``)."""
    p = subparsers.add_parser("render", help="draw an FE result off-screen (cross-sections, radial profiles)",
                              description="Draw an FE result dir off-screen: revolved cross-sections coloured "
                                          "by a field, and the field's radial profiles against the lumped model.")
    return _configure(p)


def render_main(args):
    """Run the parsed ``render`` arguments; returns the exit code (2 on bad input, one message)."""
    if not args.fps > 0:
        print("error: --fps must be > 0", file=sys.stderr)
        return 2
    try:
        done = render(args.result_dir, args.out, field=args.field, times_us=args.times,
                      window=args.window, clim=args.clim, fps=args.fps,
                      profiles=not args.no_profiles, reference=not args.no_reference)
    except RenderError as err:
        print(f"error: {err}", file=sys.stderr)
        return 2
    shown = ", ".join(f"{t * 1e6:.4g}" for t in done.times[:12]) + (", ..." if len(done.times) > 12 else "")
    print(f"wrote {done.out} ({len(done.times)} step(s) at t = {shown} us: the written steps nearest "
          f"to the times asked)" if args.times else f"wrote {done.out} ({len(done.times)} step(s), t = {shown} us)")
    if done.profiles is not None:
        print(f"wrote {done.profiles}" + (f" (no lumped reference: {done.note})" if done.note else ""))
    return 0


def main(argv=None):
    parser = _configure(argparse.ArgumentParser(prog="python -m fem.render", description=__doc__.split("\n")[0]))
    args = parser.parse_args(argv)
    return render_main(args)


if __name__ == "__main__":
    sys.exit(main())
