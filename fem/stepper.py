"""The stepper contract (as scipy's ``OdeSolver``): what a time integrator of the FE model offers the
run (:func:`fem.solver.integrate`) and what a call returns.

A stepper is built for one :class:`fem.model.Model` and its settings. :meth:`Stepper.start` prepares
it for a :class:`State` at its initial time (forces, accelerations); :meth:`Stepper.advance` takes
steps on the state, in place, up to a number of steps or a time, and returns a :class:`StepReport`:
the :class:`fem.status.Status`, the element concerned (a failure's) and a message. The run never
reads anything else off a stepper; it hands it its :class:`fem.solver.History`, which the stepper
samples (the explicit one within its compiled steps, so that a call takes many steps). The two
steppers: :class:`fem.explicit.ExplicitStepper` (central differences) and
:class:`fem.implicit.HHTStepper` (HHT-alpha; docs/fem.md, "Time integration").
"""
from abc import ABC, abstractmethod
from dataclasses import dataclass

import numpy as np

from .status import N_ENERGY, Status

#: What a failure says when the stepper gives no message of its own.
DEFAULT_MESSAGES = {Status.NAN: "non-finite stress or velocity",
                    Status.INVERTED: "inverted element (non-positive length)"}


class State:
    """Mutable state of a run (nodal and per element arrays; :mod:`fem.status` names the slots of
    ``en``)."""

    def __init__(self, model):
        n, N = model.n_elements, model.r0.size
        self.x = model.r0.copy()
        self.v = np.zeros(N)
        self.a = np.zeros(N)
        self.f = np.zeros(N)
        self.sig = np.zeros((n, 3))
        self.th = model.theta0.astype(float).copy()
        self.Gm = np.zeros(n)
        self.ep = np.zeros(n)
        self.q = np.zeros(n)
        self.dvol = np.zeros(n)
        self.yflag = np.zeros(n, dtype=np.int64)
        self.thmin = self.th.copy()  # lowest porosity so far, per element
        self.dil = np.zeros(n)  # largest rise of the porosity above thmin (yielding in tension)
        self.en = np.zeros(N_ENERGY)
        self.t = 0.0
        self.steps = 0


@dataclass(frozen=True)
class StepReport:
    """The outcome of :meth:`Stepper.advance`: ``status`` (:class:`fem.status.Status`), ``element``
    (the failed element, -1 if none) and ``message`` (what failed; empty when nothing did)."""

    status: Status
    element: int = -1
    message: str = ""

    @classmethod
    def of(cls, status, element=-1, message=None):
        """A report with the status as a :class:`fem.status.Status` and, for a failure without a
        message, the default one (:data:`DEFAULT_MESSAGES`)."""
        status = Status(int(status))
        if message is None:
            message = DEFAULT_MESSAGES.get(status, "")
        return cls(status, int(element), message)

    @property
    def failed(self):
        """True for a failed step (NaN, inverted element, Newton without convergence)."""
        return self.status in (Status.NAN, Status.INVERTED)


class Stepper(ABC):
    """A time integrator of the FE model (see the module)."""

    #: ``"explicit"`` or ``"implicit"`` (the result's ``integrator``).
    name: str

    @abstractmethod
    def start(self, state: State) -> None:
        """Prepare for ``state`` at its current time (initial forces and accelerations)."""

    @abstractmethod
    def advance(self, state: State, t_stop: float, nmax: int, history=None) -> StepReport:
        """Take up to ``nmax`` steps on ``state`` (in place), none beyond ``t_stop``; stop early on a
        failure or at zero porosity. ``history`` (a :class:`fem.solver.History`, or None): a sample
        after every step of the run whose count is a multiple of ``history.every``."""
