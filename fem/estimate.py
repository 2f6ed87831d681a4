"""What an FE run will cost, before it starts: steps, memory, output (and the limits on them).

``estimate(scene)`` builds the model at a few hundred elements (cheap whatever the scene asks for)
and scales: the explicit step is ``fem.cfl`` times the smallest element step of
:func:`fem.kernels.stable_step`, which is proportional to the element size; the estimate takes it
in the *fully dense* state (powder at ``theta = 0``, ``E = E_s``, elements shortened by the
compaction), the stiffest the run can meet, so ``steps`` is an upper estimate of the steps to the
time cap (``fem.t_max`` or the default cap). Measured on the default scene: 2.4e5 steps estimated
for the cap, 2.3e5 taken to the end by "rest" at 2/3 of the cap. Implicit: the cap over the
nominal step. Memory: :data:`BYTES_PER_ELEMENT` per element (measured, see there).

``check(est, max_steps, max_memory)`` refuses (:class:`lumped.cliutil.InputError`) a run above
either limit, with the estimate and what sets it. The limits: :data:`MAX_STEPS`,
:data:`MAX_MEMORY`; ``python -m fem run --max-steps N --max-memory GB`` raises them.
"""
import math
from dataclasses import dataclass

import numpy as np

from lumped.cliutil import InputError
from lumped.scene import with_overrides

from .kernels import stable_step
from .model import build_model
from .solver import _default_t_max, implicit_dt

#: Peak bytes of a run per element: tracemalloc peak of ``build_model`` + ``solve`` was 385-430 B
#: per element at 1e5-4e5 elements (the issue's 1e7 elements: 3.9 GB); with some room.
BYTES_PER_ELEMENT = 450
#: Default limits of one run (``--max-steps``, ``--max-memory``): ~85x the default scene's steps.
MAX_STEPS = 20_000_000
MAX_MEMORY = 2e9  # bytes
_FIELDS_CELL, _FIELDS_POINT = 8, 2  # written per frame (fem.output)
_SAMPLE = (400, 40)  # element counts of the model the step is measured on


@dataclass(frozen=True)
class Estimate:
    """The cost of one run: ``steps`` (upper estimate to the time cap), ``dt`` (s, the smallest
    step), ``t_max`` (s, the cap), ``memory`` (bytes of arrays), ``frames`` and ``output`` (bytes
    written with ``--out``), ``elements``, ``integrator``."""

    steps: int
    dt: float
    t_max: float
    memory: int
    frames: int
    output: int
    elements: int
    integrator: str

    def describe(self):
        return (f"~{self.steps:.3g} {self.integrator} steps of >= {self.dt * 1e9:.3g} ns to the cap at "
                f"{self.t_max * 1e6:.4g} us, {self.elements} elements, {self.memory / 1e6:.4g} MB of arrays, "
                f"{self.frames} frames ({self.output / 1e6:.4g} MB written)")


def _dense_step(model, cfl):
    """``cfl`` times the smallest element step with the powder fully dense (``theta = 0``), per
    region (powder, shell): (dt_powder, dt_shell); ``inf`` for an absent region."""
    from lumped.uniform import R_of_theta

    r0, powder = model.r0, model.powder
    n_p = int(powder.sum())
    r_m = r0[0]
    th0 = float(model.theta0[powder].max()) if n_p else 0.0
    x = r0.copy()
    # each powder annulus keeps its mass at full density; the shell moves in at constant volume
    x[:n_p + 1] = np.sqrt(r_m ** 2 + (r0[:n_p + 1] ** 2 - r_m ** 2) * (1.0 - th0))
    if n_p < model.n_elements:
        R_min = R_of_theta(0.0, r_m, r0[n_p], th0)
        x[n_p:] = np.sqrt(r0[n_p:] ** 2 - (r0[n_p] ** 2 - R_min ** 2))
    th = np.zeros(model.n_elements)
    zero = np.zeros(model.n_elements)
    out = []
    for sl in (slice(0, n_p), slice(n_p, model.n_elements)):
        if sl.stop > sl.start:
            xs = x[sl.start:sl.stop + 1]
            dt, _ = stable_step(xs, model.region[sl], model.Eb[sl], model.nu[sl], th[sl], model.mass_e[sl],
                                zero[sl], 0.0, 0.0)
            out.append(cfl * dt)
        else:
            out.append(math.inf)
    return out


def estimate(scene):
    """The :class:`Estimate` of the FE run of ``scene`` (nothing of its size is allocated)."""
    fs = scene.fem
    n_p, n_s = fs.elements_powder, fs.elements_shell if scene.geometry.has_shell else 0
    k_p, k_s = min(n_p, _SAMPLE[0]), min(n_s, _SAMPLE[1]) if n_s else 0
    small = build_model(with_overrides(scene, {"fem.elements_powder": k_p, "fem.elements_shell": max(k_s, 1)}))
    t_max = fs.t_max if fs.t_max is not None else _default_t_max(small)
    if fs.integrator == "implicit":
        dt = implicit_dt(small, fs)
    else:
        dt_p, dt_s = _dense_step(small, fs.cfl)
        dt = min(dt_p * k_p / n_p, dt_s * (k_s / n_s if n_s else 1.0))
    steps = math.ceil(t_max / dt) if dt > 0 else math.inf
    n = n_p + n_s
    frames = int(min(steps, 1e18) // fs.output_every) + 2
    output = frames * 8 * (_FIELDS_CELL * n + _FIELDS_POINT * (n + 1))
    return Estimate(steps=steps, dt=dt, t_max=t_max, memory=BYTES_PER_ELEMENT * n, frames=frames, output=output,
                    elements=n, integrator=fs.integrator)


def check(est, max_steps=MAX_STEPS, max_memory=MAX_MEMORY, scene=None):
    """Refuse (:class:`InputError`) a run above ``max_steps`` or ``max_memory`` (bytes), naming
    the estimate, what sets it and how to raise the limit."""
    over = []
    if est.steps > max_steps:
        over.append(f"more than --max-steps {max_steps:.3g}")
    if est.memory > max_memory:
        over.append(f"more than --max-memory {max_memory / 1e9:.3g} GB")
    if not over:
        return est
    what = ""
    if scene is not None:
        fs, pw = scene.fem, scene.powder
        what = (f"; the steps grow with fem.elements_powder/_shell ({fs.elements_powder}/{fs.elements_shell}), "
                f"the cap (fem.t_max, default 30 pulse.period = {30 * scene.pulse.period * 1e6:.4g} us), "
                f"1/fem.cfl ({fs.cfl:g}), sqrt(fem.elastic_scale) ({fs.elastic_scale:g}) and powder.nu_s near 0.5 "
                f"({pw.nu_s!r}); the memory with the element count")
    raise InputError(f"fem run refused: {est.describe()}: {' and '.join(over)}{what}; change the scene or raise "
                     f"the limit")
