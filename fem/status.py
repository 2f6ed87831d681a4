"""Named constants shared by the steppers and the run (one place): the status a stepper returns and
the slots of a run's energy vector.

The compiled kernels take plain integers (numba treats module-level integers as constants), so
each name below is an ``int``; :class:`Status` decodes a status for people (``Status(code).name``).
"""
from enum import IntEnum


class Status(IntEnum):
    """What a stepper's :meth:`fem.stepper.Stepper.advance` reports."""

    OK = 0  #: the steps asked for were taken (or ``t_stop`` was reached)
    NAN = 1  #: a non-finite stress or velocity, or Newton without convergence
    INVERTED = 2  #: an element of non-positive length
    ZERO_POROSITY = 3  #: the powder reached zero porosity (docs/fem.md, "End of a run")


OK, NAN, INVERTED, ZERO_POROSITY = (int(s) for s in Status)

#: Slots of a run's energy vector (J/m) and of the running quantities the steppers keep:
#: the work of ``p_c``, elastic, plastic and artificial-viscosity energy, kinetic energy;
#: ``TENSION``, the largest radial or hoop stress in the powder since the caller last reset it;
#: ``T_LAST_YIELD``, the time of the last plastic step; ``W_CONTACT``, the energy contact impacts
#: dissipated (:mod:`fem.contact`); ``W_NUM``, the implicit integrator's algorithmic dissipation
#: (:mod:`fem.implicit`; the explicit one's numerical dissipation is its artificial viscosity, ``W_VISC``).
W_EXT, W_EL, W_PL, W_VISC, KE, TENSION, T_LAST_YIELD, W_CONTACT, W_NUM = range(9)
#: Length of the energy vector.
N_ENERGY = 9
