"""The stepper contract (fem.stepper): both integrators advance a run's state in place, never past
the time asked for, by at most the steps asked for, and say what happened in a StepReport."""
import dataclasses

import numpy as np
import pytest

from fem.explicit import ExplicitStepper
from fem.implicit import HHTStepper
from fem.model import tube_model
from fem.settings import FemSettings
from fem.status import KE, W_EXT, Status
from fem.stepper import State, Stepper, StepReport

T = 20e-6


def steppers(model):
    s = dataclasses.replace(FemSettings(), dt=T / 200)
    return [ExplicitStepper(model, s, T / 50), HHTStepper(model, s, T / 200)]


@pytest.mark.parametrize("k", [0, 1])
def test_advance_stops_at_t_stop_and_nmax(k):
    """``advance`` takes at most ``nmax`` steps, lands on ``t_stop`` exactly, and the state it
    advanced is the run's (work done by the pressure, kinetic energy)."""
    model = tube_model(5e-3, 10e-3, 20, 50e6, T)
    stepper = steppers(model)[k]
    assert isinstance(stepper, Stepper) and stepper.name in ("explicit", "implicit")
    state = State(model)
    stepper.start(state)
    report = stepper.advance(state, T / 2, 3)
    assert isinstance(report, StepReport) and report.status == Status.OK and not report.failed
    assert state.steps == 3 and 0 < state.t < T / 2
    while state.t < T / 2:
        report = stepper.advance(state, T / 2, 10 ** 6)
        assert report.status == Status.OK
    assert state.t == pytest.approx(T / 2, rel=1e-12)
    assert state.en[W_EXT] > 0 and state.en[KE] > 0
    assert np.all(state.x > model.r0[0] * 0.99)


def test_failed_report_names_the_cause():
    """A failure's report carries the element and a message (the default one unless the stepper
    gives its own); OK and zero porosity are not failures."""
    assert StepReport.of(Status.INVERTED, 4).message == "inverted element (non-positive length)"
    assert StepReport.of(Status.NAN, 2, "Newton without convergence").failed
    assert not StepReport.of(Status.ZERO_POROSITY).failed and StepReport.of(Status.OK).element == -1
