"""The revolved cross-section (pyvista, off-screen): rod, powder coloured by a field, copper shell.

The radial solution is revolved about the axis at the current radii ``r0 + u``: the rod (grey,
only if ``r_m > 0``), the powder coloured by the field (one colour bar in human units), the shell
(copper, only if there is one). Several times side by side in one image, or one frame per time in
an animation (``.gif``, or ``.mp4`` with imageio-ffmpeg). All discs share one scale, so the
shrinking shows.
"""
from dataclasses import dataclass

import numpy as np

from base.interrupt import deferred_interrupt

from .fields import FIELDS, RenderError, bar_title

ROD_COLOUR = "#8c8c8c"
SHELL_COLOUR = "#b87333"
BACKGROUND = "white"
N_PHI = 256  # angular segments of the revolved cross-section


def ring_points(radii, n_phi=N_PHI):
    """Points of the circles of the given radii (``n_phi`` per circle), circle after circle."""
    phi = np.linspace(0.0, 2 * np.pi, n_phi, endpoint=False)
    radii = np.asarray(radii, float)
    pts = np.zeros((len(radii) * n_phi, 3))
    pts[:, 0] = (radii[:, None] * np.cos(phi)[None, :]).ravel()
    pts[:, 1] = (radii[:, None] * np.sin(phi)[None, :]).ravel()
    return pts


def annulus(radii, n_phi=N_PHI):
    """PolyData of rings between consecutive ``radii`` (one cell per ring and angle segment)."""
    import pyvista as pv

    i = np.arange(len(radii) - 1)[:, None]
    j = np.arange(n_phi)[None, :]
    jn = (j + 1) % n_phi
    quads = np.stack([i * n_phi + j, (i + 1) * n_phi + j, (i + 1) * n_phi + jn, i * n_phi + jn], axis=-1)
    faces = np.hstack([np.full((quads.shape[0] * n_phi, 1), 4), quads.reshape(-1, 4)]).ravel()
    return pv.PolyData(ring_points(radii, n_phi), faces)


def powder_cell_values(result, field, frame):
    """Per-powder-element values of the field, in human units (point fields: mean of the 2 nodes)."""
    cells = result.cells[: result.elements_powder]
    v = frame.values
    if field.center == "point":
        v = 0.5 * (v[cells[:, 0]] + v[cells[:, 1]])
    else:
        v = v[: result.elements_powder]
    return v * field.scale


def _powder_radii(result, frame):
    cells = result.cells[: result.elements_powder]
    return np.r_[frame.r[cells[:, 0]], frame.r[cells[-1, 1]]]


def _shell_radii(result, frame):
    if result.elements_powder == len(result.cells):
        return None
    cells = result.cells[result.elements_powder:]
    return np.array([frame.r[cells[0, 0]], frame.r[cells[-1, 1]]])


def colour_limits(result, field, frames, clim=None):
    """The colour range (human units): ``clim``, the field's fixed one, or the data's in the powder
    (symmetric about 0 for signed fields)."""
    if clim is not None:
        return clim
    if field.clim is not None:
        return field.clim
    vals = np.concatenate([powder_cell_values(result, field, f) for f in frames])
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

    def font(self, base):
        return max(6, int(round(base * min(self.height / 600, self.width / (300 * self.n + 300)) ** 0.5)))


def default_window(n_times, animate):
    """``(W, H)`` in pixels: a 640 x 600 animation, or about 300 pixels a time side by side."""
    return (640, 600) if animate else (max(600, 300 * n_times), 520)


def _new_plotter(layout):
    import pyvista as pv
    from vtkmodules.vtkCommonCore import vtkLogger

    pv.OFF_SCREEN = True
    # VTK's own warnings (on a machine without a screen "bad X server connection" before it falls
    # back to EGL) are not the user's business: errors only
    vtkLogger.SetStderrVerbosity(vtkLogger.VERBOSITY_ERROR)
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
            plotter.add_mesh(annulus([0.0, g.rod_radius]), color=ROD_COLOUR, **kw)
        self.powder = annulus(_powder_radii(result, frame))
        self.powder.cell_data["value"] = np.repeat(powder_cell_values(result, field, frame), N_PHI)
        n_colors = 2 if field.clim == (0.0, 1.0) else 256
        self.actor = plotter.add_mesh(self.powder, scalars="value", cmap=field.cmap, clim=clim,
                                      n_colors=n_colors, **kw)
        self.shell = None
        sr = _shell_radii(result, frame)
        if sr is not None:
            self.shell = annulus(sr)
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
        self.powder.points = ring_points(_powder_radii(self.result, frame))
        self.powder.cell_data["value"] = np.repeat(powder_cell_values(self.result, self.field, frame), N_PHI)
        if self.shell is not None:
            self.shell.points = ring_points(_shell_radii(self.result, frame))


def compact_mean(result, field_name, frame):
    """The whole compact's porosity or density (SI) at a frame, as docs/fem.md defines it: total mass
    over total volume (``M / sum(m_e / rho_e)``), and the pores' share of the unloaded volume
    (``sum(V_e theta_e) / sum(V_e)``, ``V_e = m_e / (rho_max (1 - theta_e))``); None for other fields."""
    m = result.powder_mass_weights()
    values = frame.values[: result.elements_powder]
    if field_name == "theta":
        V = m / (1.0 - values)
        return float(np.sum(V * values) / np.sum(V))
    if field_name in ("rho", "rho_unloaded"):
        return float(np.sum(m) / np.sum(m / values))
    return None


def _label(result, field_name, field, frame):
    text = f"t = {frame.t * 1e6:.4g} us"
    mean = compact_mean(result, field_name, frame)
    if mean is not None:
        text += f"\ncompact {mean * field.scale:.4g} {field.unit}"
    return text


def _add_bar(plotter, layout, actor, field):
    plotter.subplot(2, 0)
    bar = plotter.add_scalar_bar(title=bar_title(field), mapper=actor.mapper, vertical=False, color="black",
                                 position_x=0.15, position_y=0.05, width=0.7, height=0.9,
                                 n_labels=2 if field.clim == (0.0, 1.0) else 5, fmt="%.3g",
                                 title_font_size=layout.font(20), label_font_size=layout.font(14))
    bar.SetTextPositionToPrecedeScalarBar()  # labels under the bar, title above it
    bar.SetBarRatio(0.3)


def render_cross_sections(result, field_name, frames, out, window=None, clim=None, fps=8, animate=False):
    """Draw the revolved cross-sections to ``out``: side by side in an image, or as animation frames
    (``animate``; ``out`` ending in ``.gif`` or ``.mp4``, lower case).

    A Ctrl-C or SIGTERM while VTK draws (or while pyvista is imported) is held until the drawing
    library is back in Python (between the frames of an animation, else at the end): raised within
    VTK's native calls it crashed the process now and then (SIGSEGV, nothing said) instead of ending
    it as interrupted (:class:`base.interrupt.deferred_interrupt`)."""
    with deferred_interrupt() as di:
        return _render_cross_sections(result, field_name, frames, out, window, clim, fps, animate, di)


def _render_cross_sections(result, field_name, frames, out, window, clim, fps, animate, di):
    field = FIELDS[field_name]
    clim = colour_limits(result, field, frames, clim)
    n = 1 if animate else len(frames)
    window = window or default_window(n, animate)
    layout = Layout(int(window[0]), int(window[1]), n)
    p = _new_plotter(layout)
    try:
        p.subplot(0, 0)
        title = result.title
        size = min(layout.font(13), int(0.95 * layout.width / (0.85 * len(title))))  # fit the width
        p.add_text(title, position="upper_edge", font_size=max(size, 5), color="black")
        sections = []
        for i, frame in enumerate(frames[:n]):
            p.subplot(1, i)
            sections.append(_Section(p, result, field, frame, clim, layout))
            p.add_text(_label(result, field_name, field, frame), position="upper_left",
                       font_size=layout.font(11), color="black", name="time")
        _add_bar(p, layout, sections[0].actor, field)
        if not animate:
            p.screenshot(str(out), window_size=[layout.width, layout.height])
            return out
        if str(out).endswith(".gif"):
            p.open_gif(str(out), fps=fps)
        else:
            p.open_movie(str(out), framerate=fps, quality=7, macro_block_size=1)
        for frame in frames:
            p.subplot(1, 0)
            sections[0].update(frame)
            p.add_text(_label(result, field_name, field, frame), position="upper_left",
                       font_size=layout.font(11), color="black", name="time")
            p.write_frame()
            di.check()
        return out
    finally:
        p.close()
