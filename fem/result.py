"""The result of an FE run: densities, the named fields, the JSON keys (docs/fem.md, "What every run
must report").

Densities (docs/fem.md, "Densities"), all means being total mass over total volume:

- unloaded density of an element, ``rho_max (1 - theta_e)`` (its elastic strain recovered: what
  is measured on the compact out of the press; the shell's is its reference density);
- ``rho_end``, the powder's unloaded density ``M / sum(m_e / (rho_max (1 - theta_e)))``: what the
  rigid-plastic lumped model predicts;
- ``rho_loaded``, the powder's density under the final load, ``M / sum(V_e)`` (includes the
  elastic volume strain and swings with the ringing).
"""
import math
from dataclasses import dataclass, field

import numpy as np
from numba import njit

#: The run's JSON keys (``python -m fem run --json``, ``summary.json``), in this order.
JSON_KEYS = ("rho_end", "rho_loaded", "theta_min", "theta_max", "theta_std", "theta_end", "reached_zero",
             "t_end", "t_compacted", "ended_by", "energy_residual", "max_tension", "dilation", "gap_rod",
             "gap_shell", "steps", "runtime_s", "integrator", "recompaction_rate", "rho_limit",
             "elastic_strain", "warnings")
#: Time series of :attr:`FemResult.history` (sampled during the run).
HISTORY_KEYS = ("t", "R", "R_c", "p_c", "kinetic", "work", "sigma_r_inner", "rho_unloaded", "rho_loaded",
                "tension", "dilation", "gap_rod", "gap_shell")
#: Relative distance of the unloaded density from ``rho_max`` that counts as zero porosity (docs/fem.md).
ZERO_POROSITY_TOL = 1e-3
#: The largest elastic volume strain of the powder within the range of its linear (small-strain)
#: elastic law (docs/fem-usage.md, "Output"): a run that compresses the powder beyond it is flagged
#: (its ``warnings``): the law's error is of the order of the strain itself, and the loaded density
#: can exceed the pore-free solid's ``rho_max``, which no real solid does under such loads.
ELASTIC_STRAIN_MAX = 0.05


def elastic_strain(history):
    """The largest elastic volume strain of the powder over the run, ``1 - rho_unloaded /
    rho_loaded`` of its mean densities (compression positive; 0 if it never compressed)."""
    un, lo = np.asarray(history["rho_unloaded"]), np.asarray(history["rho_loaded"])
    ok = np.isfinite(un) & np.isfinite(lo) & (lo > 0)
    return float(max(0.0, np.max(1.0 - un[ok] / lo[ok]))) if ok.any() else 0.0


def result_warnings(strain, history, rho_max):
    """What a run's numbers should not be trusted for (a list of one-line messages, empty if none)."""
    out = []
    if strain > ELASTIC_STRAIN_MAX:
        peak = float(np.nanmax(np.asarray(history["rho_loaded"])))
        out.append(f"the powder's elastic volume strain reached {100 * strain:.3g} % (loaded density up "
                   f"to {peak:.6g} kg/m^3, rho_max {rho_max:.6g}): beyond {100 * ELASTIC_STRAIN_MAX:g} % the "
                   f"linear elastic law is outside its range, so rho_loaded and the elastic response are not "
                   f"physical")
    return out


def unloaded_element_density(model, theta):
    """Per element unloaded density: ``rho_max (1 - theta_e)`` in the powder, the reference
    density ``rho0`` in the shell (no pores: its elastic strain recovered, it is what it was)."""
    return np.where(model.powder, model.rho_max * (1.0 - theta), model.rho0)


@njit(cache=True, error_model="numpy")
def unloaded_of(mass, theta, rho_max):
    """``M / sum(m_e / (rho_max (1 - theta_e)))`` over elements of masses ``mass`` and porosities
    ``theta`` (:func:`unloaded_density`; the explicit steps sample it with it)."""
    M = s = 0.0
    for e in range(mass.size):
        M += mass[e]
        s += mass[e] / (rho_max * (1.0 - theta[e]))
    return M / s


@njit(cache=True, error_model="numpy")
def loaded_of(mass, x, left):
    """``M / sum(V_e)`` over elements of masses ``mass`` on the nodes ``left[e]``, ``left[e] + 1`` of
    the radii ``x`` (:func:`loaded_density`)."""
    M = V = 0.0
    for e in range(mass.size):
        a = left[e]
        M += mass[e]
        V += math.pi * (x[a + 1] ** 2 - x[a] ** 2)
    return M / V


def unloaded_density(model, theta):
    """The powder's unloaded density ``M / sum(m_e / (rho_max (1 - theta_e)))`` (docs/fem.md,
    :func:`unloaded_of`); NaN without powder (the verification tubes)."""
    pw = model.powder
    if not pw.any():
        return float("nan")
    return float(unloaded_of(model.powder_mass, theta[pw], model.rho_max))


def loaded_density(model, x):
    """The powder's density under load ``M / sum(V_e)`` at nodal radii ``x`` (:func:`loaded_of`; NaN
    without powder)."""
    pw = model.powder
    if not pw.any():
        return float("nan")
    return float(loaded_of(model.powder_mass, x, model.left[pw]))


def reached_zero_porosity(model, rho_unloaded):
    """Zero porosity (docs/fem.md): the unloaded density within :data:`ZERO_POROSITY_TOL` of ``rho_max``."""
    return rho_unloaded >= model.rho_max * (1.0 - ZERO_POROSITY_TOL)


def zero_porosity_sum(model):
    """The threshold on ``sum(m_e / (1 - theta_e))`` over the powder at or below which a run ends
    by zero porosity (:func:`reached_zero_porosity`; the compiled steps test this sum), or 0 (never
    met: the sum is positive) when the initial state already meets it: an end rule may end only a
    run that moved (docs/fem.md, "End of a run"), so a powder that starts within the tolerance of
    full density runs to rest like any other."""
    if reached_zero_porosity(model, unloaded_density(model, model.theta0)):
        return 0.0
    return float(model.mass_e[model.powder].sum() / (1.0 - ZERO_POROSITY_TOL))


def ends_at_zero_porosity(model, theta):
    """Whether the porosity field ``theta`` ends the run by zero porosity (:func:`zero_porosity_sum`)."""
    pw = model.powder
    return bool(pw.any() and np.sum(model.mass_e[pw] / (1.0 - theta[pw])) <= zero_porosity_sum(model))


@dataclass
class FemResult:
    """The result of a run, with named fields (like scipy's ``OdeResult``); SI units.

    Scalars (the JSON keys, :data:`JSON_KEYS`): ``rho_end`` (unloaded, see the module),
    ``rho_loaded``, ``theta_min``, ``theta_max``, ``theta_std`` (mass-weighted), ``theta_end``
    (``1 - rho_end / rho_max``, the lumped model's counterpart), ``reached_zero``, ``t_end``,
    ``t_compacted`` (:func:`lumped.compaction_time.t_compacted` of the unloaded density's history),
    ``ended_by`` (``"rest"``, ``"recompacting"``, ``"zero_porosity"``, ``"time_cap"``;
    :mod:`fem.end_rule`), ``energy_residual`` (fraction
    of the work of ``p_c``), ``max_tension`` (largest radial or hoop stress in the powder after
    ``t_compacted``, Pa, 0 if none; sampled as the running maximum between history samples),
    ``dilation`` (largest rise of an element's porosity above its lowest value so far: only
    yielding in tension raises it; over the whole run, ``history["dilation"]`` says when),
    ``gap_rod``, ``gap_shell`` (final contact gaps, m),
    ``steps``, ``runtime_s``, ``integrator``; ``recompaction_rate``, the gain of the unloaded
    density per period over the last rest window of a ``sin2`` run (relative; None without a whole
    window, or under a step), and ``rho_limit``, the unloaded density an endless train's
    geometrically decaying gains tend to (None unless they decrease monotonically;
    :func:`fem.end_rule.recompaction`); ``elastic_strain`` (:func:`elastic_strain`) and ``warnings``
    (:func:`result_warnings`: e.g. the strain beyond :data:`ELASTIC_STRAIN_MAX`).

    Arrays are the final state: ``r0`` (initial nodal radii), ``x`` (current), ``v`` (with a shell,
    the powder/shell interface has two nodes, ``left[elements_powder]`` being the shell's); per element
    ``left`` (its inner node: element ``e`` spans ``x[left[e]] .. x[left[e] + 1]``),
    ``theta``, ``rho`` (``m_e / V_e``), ``rho_unloaded``, ``sigma`` (n, 3: r, theta, z),
    ``Gamma0``, ``eps_p`` (copper), ``region``. ``mass_e`` (element masses) and ``mass_node``
    (lumped nodal masses). ``energy`` holds ``work``, ``kinetic``, ``elastic``, ``plastic``,
    ``viscous``, ``contact`` (dissipated by contact impacts), ``residual`` (J/m). ``history``:
    :data:`HISTORY_KEYS` (``sigma_r_inner`` is the radial stress of the innermost element, the load
    on the rod; ``rho_unloaded``/``rho_loaded`` the powder's densities; ``tension`` the largest
    tension since the previous sample; ``dilation`` the largest porosity rise so far; ``gap_rod``,
    ``gap_shell`` the contact gaps).
    """

    rho_end: float
    rho_loaded: float
    theta_min: float
    theta_max: float
    theta_std: float
    theta_end: float
    reached_zero: bool
    t_end: float
    t_compacted: float
    ended_by: str
    energy_residual: float
    max_tension: float
    dilation: float
    gap_rod: float
    gap_shell: float
    steps: int
    runtime_s: float
    integrator: str = "explicit"
    elastic_strain: float = 0.0
    warnings: list = field(default_factory=list)
    recompaction_rate: float | None = None
    rho_limit: float | None = None
    r0: np.ndarray = None
    x: np.ndarray = None
    v: np.ndarray = None
    theta: np.ndarray = None
    rho: np.ndarray = None
    rho_unloaded: np.ndarray = None
    sigma: np.ndarray = None
    Gamma0: np.ndarray = None
    eps_p: np.ndarray = None
    region: np.ndarray = None
    left: np.ndarray = None
    mass_e: np.ndarray = None
    mass_node: np.ndarray = None
    energy: dict = field(default_factory=dict)
    history: dict = field(default_factory=dict)
    times: list = field(default_factory=list)

    def summary(self) -> dict:
        """The run's JSON keys (SI units) as a dict."""
        out = {}
        for k in JSON_KEYS:
            v = getattr(self, k)
            if k == "warnings":
                out[k] = [str(w) for w in v]
            elif v is None:
                out[k] = None
            elif isinstance(v, (str, bool, np.bool_)):
                out[k] = v if isinstance(v, str) else bool(v)
            else:
                out[k] = int(v) if k == "steps" else float(v)
        return out
