"""Powders: density of the solid, initial porosity, hardening law and (FE only) elastic data.

Built-in powders (docs/powders.md). Provenance: the paper (Boltachev & Volkov 2008) takes the powder
data from its ref. [1], which is not at hand. Only ``rho_max`` is published. The hardening
parameters and ``theta0`` below are *inferred* from the paper's own results by fitting the lumped
model of docs/model.md, not measured:

- ``AM`` (gamma/delta alumina nanopowder): ``rho_max = 3.66 g/cm^3``; saturating hardening with
  ``tau0_max = 1.1021 GPa``, ``Gamma_s = 0.30486``, ``n = 0.86874``; ``theta0 = 0.54224``.
  Fitted to ``p_m0(29 us) = 1.11 GPa``, ``p_m0(T->0) = 1.94 GPa`` and Fig. 5's
  ``rho_end(34.4 us) = 2.247 g/cm^3``.
- ``alpha-AM`` (alpha alumina nanopowder): ``rho_max = 3.986 g/cm^3``; ``tau0_max = 3.0755 GPa``,
  the same ``Gamma_s`` and ``n`` as AM; ``theta0 = 0.67675``. Fitted to ``p_m0(21 us) = 2.13 GPa``
  and Fig. 5's ``rho_end(27.6 us) = 1.841 g/cm^3``.

Elastic data are an FE-only assumption (docs/fem.md): ``E(theta) = E_s phi(theta)``, ``nu_s = 0.23``,
``E_s = 260 GPa`` (AM) and ``380 GPa`` (alpha-AM).
"""
from dataclasses import dataclass

from .hardening import SaturatingHardening, hardening_from_dict


@dataclass(frozen=True)
class Powder:
    name: str
    rho_max: float  # kg/m^3, density of the pore-free solid
    theta0: float  # initial porosity
    hardening: object  # a law from lumped.hardening
    E_s: float | None = None  # Pa, Young's modulus of the solid (FE only)
    nu_s: float | None = None  # Poisson ratio (FE only)

    @property
    def rho0(self):
        """Initial density, kg/m^3."""
        return self.rho_max * (1.0 - self.theta0)

    def to_dict(self):
        return {
            "name": self.name,
            "rho_max": self.rho_max,
            "theta0": self.theta0,
            "E_s": self.E_s,
            "nu_s": self.nu_s,
            "hardening": self.hardening.to_dict(),
        }


_SHAPE = dict(Gamma_s=0.30486, n=0.86874)

AM = Powder("AM", 3660.0, 0.54224, SaturatingHardening(1.1021e9, **_SHAPE), E_s=260e9, nu_s=0.23)
ALPHA_AM = Powder("alpha-AM", 3986.0, 0.67675, SaturatingHardening(3.0755e9, **_SHAPE), E_s=380e9, nu_s=0.23)

POWDERS = {p.name: p for p in (AM, ALPHA_AM)}


def powder_from_dict(d):
    """A powder from a resolved dict (the output of :meth:`Powder.to_dict`)."""
    h = dict(d["hardening"])
    if h.get("kind") == "compaction_curve":
        h.update(rho_max=d["rho_max"], theta0=d["theta0"])
    return Powder(d["name"], float(d["rho_max"]), float(d["theta0"]), hardening_from_dict(h),
                  d.get("E_s"), d.get("nu_s"))
