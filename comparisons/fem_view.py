"""What the comparisons read from one FE run (docs/fem.md, "What every run must report"), in one place.

:func:`fem_row` gives the quantities compared with the lumped model (the UNLOADED density
``rho_end``, the final porosity field's min/max/std, ``t_compacted``) and the FE's own (loaded
density, tension, gaps, energy residual, integrator, steps). :func:`mesh_levels` and
:func:`refine_scene` define the refinement used by the cross-check, the validity map and the
work-precision study: element counts (and the implicit step) scaled together by 2 per level.
"""
import numpy as np

from lumped.scene import with_overrides

FEM_COLUMNS = ("elements_powder", "elements_shell", "dt", "integrator", "rho_end", "rho_loaded", "theta_min",
               "theta_max", "theta_std", "t_compacted", "t_end", "ended_by", "steps", "runtime_s",
               "energy_residual", "max_tension", "dilation", "gap_rod", "gap_shell", "reached_zero", "finite")


def powder_mask(result):
    from fem.mesh import POWDER

    return np.asarray(result.region) == POWDER


def element_nodes(result):
    """Index of each element's inner node in ``result.x``: with powder and shell in unilateral
    contact each body has its own interface node (one node more than elements + 1)."""
    if getattr(result, "left", None) is not None:
        return np.asarray(result.left)
    n = np.asarray(result.theta).size
    left = np.arange(n)
    if np.asarray(result.x).size == n + 2:
        left = left + (left >= int(np.count_nonzero(powder_mask(result))))
    return left


def theta_profile(result):
    """(current mid-radius of each powder element, m; its final porosity)."""
    pw = powder_mask(result)
    x = np.asarray(result.x)
    left = element_nodes(result)
    mid = 0.5 * (x[left] + x[left + 1])
    return mid[pw], np.asarray(result.theta)[pw]


def density_history(result):
    """(t, unloaded mean density, loaded mean density) of the powder along the run's history."""
    h = result.history
    return np.asarray(h["t"]), np.asarray(h["rho_unloaded"]), np.asarray(h["rho_loaded"])


def fem_row(result, scene):
    """The CSV/JSON row of one FE run (SI)."""
    pw = powder_mask(result)
    fields = [result.x, result.v, result.theta, result.sigma]
    finite = bool(all(np.all(np.isfinite(np.asarray(f))) for f in fields if f is not None))
    fs = scene.fem
    return {"elements_powder": int(pw.sum()), "elements_shell": int((~pw).sum()),
            "dt": fs.dt if result.integrator == "implicit" else None, "integrator": result.integrator,
            "rho_end": float(result.rho_end), "rho_loaded": float(result.rho_loaded),
            "theta_min": float(result.theta_min), "theta_max": float(result.theta_max),
            "theta_std": float(result.theta_std), "t_compacted": float(result.t_compacted),
            "t_end": float(result.t_end), "ended_by": result.ended_by, "steps": int(result.steps),
            "runtime_s": float(result.runtime_s), "energy_residual": float(result.energy_residual),
            "max_tension": float(result.max_tension), "dilation": float(result.dilation),
            "gap_rod": float(result.gap_rod), "gap_shell": float(result.gap_shell),
            "reached_zero": bool(result.reached_zero), "finite": finite}


def base_elements(scene):
    """(powder, shell) element counts of the scene's FE mesh (its finest level)."""
    from fem.model import build_model

    m = build_model(scene)
    n_p = int(np.count_nonzero(m.powder))
    return n_p, int(m.n_elements - n_p)


def mesh_levels(scene, levels, finest=None):
    """Mesh levels ``(powder elements, shell elements or None)``, each half as fine as the next,
    the finest last: the finest has ``finest`` powder elements or the scene's own count. A shell
    count the scene sets is halved alongside; otherwise the shell is the FE's automatic mesh, which
    starts at the powder's element size (:func:`fem.mesh.scene_nodes`) and so follows it."""
    n_p, n_s = base_elements(scene)
    if finest is not None:
        n_p = int(finest)
    fixed_shell = scene.fem.elements_shell is not None and scene.geometry.has_shell
    out = []
    for k in range(levels - 1, -1, -1):
        f = 2 ** k
        out.append((max(2, n_p // f), max(1, scene.fem.elements_shell // f) if fixed_shell else None))
    return out


def integrator_of(scene):
    """The integrator the FE runs the scene with (``"auto"`` resolved by :mod:`fem.auto`)."""
    if scene.fem.integrator != "auto":
        return scene.fem.integrator
    from fem.auto import choose_integrator
    from fem.model import build_model

    return choose_integrator(build_model(scene), "auto")


def refine_scene(scene, n_powder, n_shell, dt_factor=None, integrator=None):
    """The scene with this mesh and the integrator of the scene itself (pinned: ``"auto"`` could
    pick another one on another mesh), or ``integrator``; for the implicit integrator the step
    scaled by ``dt_factor`` (from the scene's own step: ``fem.dt``, or the step the FE takes by
    default, :func:`fem.auto.resolve`)."""
    integ = integrator or integrator_of(scene)
    over = {"fem.elements_powder": int(n_powder), "fem.integrator": integ}
    if n_shell is not None:
        over["fem.elements_shell"] = int(n_shell)
    if dt_factor is not None and integ == "implicit":
        over["fem.dt"] = default_dt(scene) * dt_factor
    return with_overrides(scene, over)


def default_dt(scene):
    """The implicit step the FE takes on ``scene`` as given (``fem.dt``, or its default for the
    integrator asked, "auto" included: :func:`fem.auto.resolve`)."""
    from fem.auto import resolve
    from fem.model import build_model
    from fem.solver import implicit_dt

    model = build_model(scene)
    return implicit_dt(model, resolve(model, scene.fem)[1])


class Probe:
    """A frame writer for :func:`fem.solve` that keeps, at every written frame, the time and a few
    per-element fields in memory (no files): for looking at the fields of a run."""

    def __init__(self):
        self.times, self.frames = [], []

    def write(self, t, u, v, theta, *per_element):
        sig = next(np.asarray(a) for a in per_element if np.ndim(a) == 2)  # the (n, 3) stresses
        self.times.append(float(t))
        self.frames.append({"u": np.array(u), "v": np.array(v), "theta": np.array(theta),
                            "sigma_r": sig[:, 0].copy()})

    def close(self):
        pass

    def write_summary(self, *a, **k):
        pass
