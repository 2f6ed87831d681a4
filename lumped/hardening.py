"""Hardening laws tau0(Gamma0) of the powder (docs/powders.md).

Each law is an immutable object with

- ``tau0(Gamma0)``: the matrix shear yield stress as a function of the accumulated shape-change
  strain ``Gamma0`` (numpy arrays or scalars, Pa),
- ``dtau0(Gamma0)``: its derivative,
- ``tau0_max``: the saturation value (eq. (7) needs ``tau0`` to saturate),
- ``to_dict()``: the parameters, as a scene file would give them.

Three constructions are offered: the calibrated saturating family, a monotone table, and a table
built from a measured uniaxial (die) compaction curve by the method of the paper's ref. [1].
"""
from dataclasses import dataclass, field

import numpy as np
from scipy.integrate import quad
from scipy.interpolate import PchipInterpolator

from base.checks import number

from .porosity import Psi, phi

#: The least saturation strength ``tau0_max`` a law may have (Pa): a matrix that yields below 1 kPa
#: is a fluid, not a powder that a pulse compacts (metals and ceramics yield at MPa to GPa), and
#: the low-porosity limit (8)-(10) scales its speeds by ``tau0^(-1/3)``, which overflows for
#: strengths near the smallest doubles. 1 kPa is 1e-6 of a 1 GPa pulse: the no-strength limit is
#: still within reach.
TAU0_MIN = 1e3
#: The largest exponent ``n`` of the saturating law: at ``n = 20`` the strength rises from 10 % to
#: 90 % of ``tau0_max`` within 15 % of ``Gamma_s`` (the rise spans about ``3 Gamma_s / n``); a
#: steeper law is a step, which the sampled laws of the models (splines through some thousand
#: points, docs/powders.md) do not follow.
N_MAX = 20.0
#: The least exponent ``n``: at ``n = 0.1`` the strength is at 37 % of ``tau0_max`` at
#: ``Gamma0 = 1e-4 Gamma_s`` already; a smaller ``n`` is a jump at ``Gamma0 = 0``, which the sampled
#: laws do not follow either.
N_MIN = 0.1
#: The largest saturation strength (Pa): 100 GPa is beyond the ideal shear strength of any solid
#: (about a tenth of its shear modulus: diamond's is ~500 GPa). Far beyond it (1e300 Pa) the
#: sampled laws overflowed.
TAU0_MAX = 1e11
#: The range of ``Gamma_s``, the shape-change strain at which the saturating law saturates: the
#: strain of a compaction to full density is of order 1 (docs/powders.md, calibrated 0.30486); a
#: law saturating within 1e-4 of it is a constant strength, one at 1e2 never hardens on the way.
GAMMA_S_RANGE = (1e-4, 1e2)
#: The ranges of the numbers of a hardening law (a table's and a compaction curve's lists: each
#: element), as :class:`base.checks.Number` takes them: the one definition that the laws here and
#: the scene's ``[powder.hardening]`` (:mod:`lumped.sections`) check.
RANGES = {
    "tau0_max": dict(lo=TAU0_MIN, hi=TAU0_MAX, unit="Pa",
                     why="a matrix that yields below 1 kPa is a fluid, not a powder (metals and ceramics "
                         "yield at MPa to GPa), and the low-porosity limit overflows as the strength goes "
                         "to 0; 100 GPa is beyond the ideal shear strength of any solid"),
    "Gamma_s": dict(lo=GAMMA_S_RANGE[0], hi=GAMMA_S_RANGE[1],
                    why="the shape-change strain of a compaction to full density is of order 1: a law "
                        "saturating within 1e-4 of it is a constant strength, one at 1e2 never hardens"),
    "n": dict(lo=N_MIN, hi=N_MAX,
              why=f"below {N_MIN:g} the strength jumps at Gamma0 = 0, above {N_MAX:g} it rises from 10 % to "
                  f"90 % of tau0_max within {300 / N_MAX:.0f} % of Gamma_s: steps that the models' sampled "
                  "hardening laws do not follow"),
    "Gamma0": dict(lo=0.0, hi=GAMMA_S_RANGE[1] * 10),
    "tau0": dict(lo=0.0, hi=TAU0_MAX, unit="Pa"),
    "rho": dict(lo=0.0, lo_open=True, hi=25e3, unit="kg/m^3"),
    "p": dict(lo=0.0, lo_open=True, hi=1e12, unit="Pa"),
}


def check_strength(tau0_max, what):
    """Refuse (``ValueError``) a saturation strength below :data:`TAU0_MIN`."""
    if not tau0_max >= TAU0_MIN:
        raise ValueError(f"{what} must be at least {TAU0_MIN:g} Pa (got {float(tau0_max)!r}): a matrix that "
                         f"yields below 1 kPa is a fluid, not a powder (metals and ceramics yield at MPa "
                         f"to GPa), and the low-porosity limit overflows as the strength goes to 0")


@dataclass(frozen=True)
class SaturatingHardening:
    """The calibrated family ``tau0 = tau0_max (1 - exp(-(Gamma0/Gamma_s)^n))`` (docs/powders.md).

    For ``n < 1`` the slope is infinite at ``Gamma0 = 0``: the loose powder yields at once.
    """

    tau0_max: float
    Gamma_s: float
    n: float

    def __post_init__(self):
        for key in ("tau0_max", "Gamma_s", "n"):
            object.__setattr__(self, key, number(getattr(self, key), f"hardening.{key}", **RANGES[key]))

    def tau0(self, Gamma0):
        g = np.maximum(np.asarray(Gamma0, dtype=float), 0.0) / self.Gamma_s
        with np.errstate(over="ignore"):  # g^n -> inf far beyond Gamma_s: tau0 = tau0_max there
            return self.tau0_max * -np.expm1(-(g**self.n))

    def dtau0(self, Gamma0):
        """``tau0_max n/Gamma_s g^(n-1) exp(-g^n)`` (``g = Gamma0/Gamma_s``): 0 where ``g^n``
        overflows (far beyond ``Gamma_s``: saturated, not ``inf * 0``), ``inf`` at ``Gamma0 = 0`` for
        ``n < 1``."""
        g = np.maximum(np.asarray(Gamma0, dtype=float), 0.0) / self.Gamma_s
        with np.errstate(over="ignore", divide="ignore", invalid="ignore"):
            gn = g**self.n
            d = self.tau0_max * self.n / self.Gamma_s * g ** (self.n - 1.0) * np.exp(-gn)
        return np.where(np.isinf(gn), 0.0, d)

    def to_dict(self):
        return {"kind": "saturating", "tau0_max": self.tau0_max, "Gamma_s": self.Gamma_s, "n": self.n}


@dataclass(frozen=True)
class TableHardening:
    """A monotone table ``Gamma0 -> tau0`` with shape-preserving (PCHIP) interpolation.

    ``Gamma0`` must start at 0 and increase strictly; ``tau0`` must not decrease. Beyond the last
    point the law stays at its last value, which is ``tau0_max``.
    """

    Gamma0: tuple
    tau0_values: tuple
    _pchip: object = field(init=False, repr=False, compare=False)

    def __post_init__(self):
        G = np.array([number(x, f"hardening table: Gamma0[{i}]", **RANGES["Gamma0"])
                      for i, x in enumerate(np.ravel(self.Gamma0))])
        t = np.array([number(x, f"hardening table: tau0[{i}]", **RANGES["tau0"])
                      for i, x in enumerate(np.ravel(self.tau0_values))])
        if np.ndim(self.Gamma0) != 1 or G.shape != t.shape or G.size < 2:
            raise ValueError("hardening table: Gamma0 and tau0 must be lists of equal length >= 2")
        if G[0] != 0.0 or np.any(np.diff(G) <= 0):
            raise ValueError("hardening table: Gamma0 must start at 0 and increase strictly")
        if np.any(t < 0) or np.any(np.diff(t) < 0) or t[-1] <= 0:
            raise ValueError("hardening table: tau0 must be >= 0, non-decreasing and end above 0")
        check_strength(t[-1], "hardening table: its last tau0 (the saturation strength tau0_max)")
        object.__setattr__(self, "Gamma0", tuple(G.tolist()))
        object.__setattr__(self, "tau0_values", tuple(t.tolist()))
        object.__setattr__(self, "_pchip", PchipInterpolator(G, t, extrapolate=False))

    @property
    def tau0_max(self):
        return self.tau0_values[-1]

    def tau0(self, Gamma0):
        g = np.clip(np.asarray(Gamma0, dtype=float), 0.0, self.Gamma0[-1])
        return self._pchip(g)

    def dtau0(self, Gamma0):
        g = np.asarray(Gamma0, dtype=float)
        inside = (g >= 0.0) & (g < self.Gamma0[-1])
        return np.where(inside, self._pchip.derivative()(np.clip(g, 0.0, self.Gamma0[-1])), 0.0)

    def to_dict(self):
        return {"kind": "table", "Gamma0": list(self.Gamma0), "tau0": list(self.tau0_values)}


def uniaxial_Gamma0(theta, theta0):
    """Gamma0 along uniaxial (die) compaction from theta0 to theta (docs/powders.md):
    ``int_theta^theta0 sqrt(Psi + 2 phi/3) dtheta' / (1 - theta')^(3/2)``."""

    def integrand(s):  # theta' = s^2 removes the theta^(-1/2) singularity at 0
        th = s * s
        return 2.0 * s * np.sqrt(Psi(th) + 2.0 * phi(th) / 3.0) / (1.0 - th) ** 1.5

    return quad(integrand, np.sqrt(theta), np.sqrt(theta0), epsabs=0.0, epsrel=1e-12, limit=200)[0]


def uniaxial_pressure_factor(theta):
    """``p / tau0`` in uniaxial compaction: ``sqrt((Psi + 2 phi/3)(1 - theta))`` (docs/powders.md)."""
    return np.sqrt((Psi(theta) + 2.0 * phi(theta) / 3.0) * (1.0 - theta))


def hardening_from_compaction_curve(rho, p, rho_max, theta0):
    """Build ``tau0(Gamma0)`` from a measured uniaxial compaction curve ``p(rho)`` (method of [1]).

    ``rho`` (kg/m^3, increasing, above the initial density ``rho_max (1 - theta0)``) and ``p`` (Pa,
    increasing) are the measured points. Each point gives ``Gamma0(theta)`` and
    ``tau0 = p / sqrt((Psi + 2 phi/3)(1 - theta))``; the point ``(0, 0)`` (loose powder) is added.
    Returns a :class:`TableHardening`.
    """
    if np.ndim(rho) != 1 or np.ndim(p) != 1:
        raise ValueError("compaction curve: rho and p must be lists of equal length >= 2")
    rho = np.array([number(x, f"compaction curve: rho[{i}]", **RANGES["rho"]) for i, x in enumerate(rho)])
    p = np.array([number(x, f"compaction curve: p[{i}]", **RANGES["p"]) for i, x in enumerate(p)])
    if rho.ndim != 1 or rho.shape != p.shape or rho.size < 2:
        raise ValueError("compaction curve: rho and p must be lists of equal length >= 2")
    rho0 = rho_max * (1.0 - theta0)
    if np.any(np.diff(rho) <= 0) or rho[0] <= rho0 or rho[-1] >= rho_max:
        raise ValueError(
            f"compaction curve: rho must increase strictly within ({rho0:.6g}, {rho_max:.6g}) kg/m^3"
        )
    if np.any(p <= 0) or np.any(np.diff(p) < 0):
        raise ValueError("compaction curve: p must be positive and non-decreasing")
    theta = 1.0 - rho / rho_max
    G = np.array([uniaxial_Gamma0(th, theta0) for th in theta])
    tau0 = p / uniaxial_pressure_factor(theta)
    return TableHardening(tuple(np.r_[0.0, G]), tuple(np.maximum.accumulate(np.r_[0.0, tau0])))


def hardening_from_dict(d):
    """A hardening law from a scene's ``[powder.hardening]`` table (kind: saturating | table |
    compaction_curve; the last needs ``rho_max`` and ``theta0`` passed in ``d``)."""
    d = dict(d)
    kind = d.pop("kind", "saturating")
    if kind == "saturating":
        return SaturatingHardening(**d)
    if kind == "table":
        return TableHardening(tuple(d.pop("Gamma0")), tuple(d.pop("tau0")), **d)
    if kind == "compaction_curve":
        return hardening_from_compaction_curve(d["rho"], d["p"], d["rho_max"], d["theta0"])
    raise ValueError(f"hardening.kind must be 'saturating', 'table' or 'compaction_curve' (got {kind!r})")
