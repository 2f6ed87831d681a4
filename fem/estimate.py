"""What an FE run will cost, before it starts: steps, memory, output (and the limits on them).

``estimate(scene)`` builds the model at a few hundred elements (cheap whatever the scene asks for)
and scales: the explicit step is ``fem.cfl`` times the smallest element step of
:func:`fem.elements.element_step`, which is proportional to the element size; the estimate takes it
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

from .auto import resolve
from .end_rule import time_cap
from .elements import element_step, wave_speed
from .model import build_model
from .solver import implicit_dt, max_step

#: Peak bytes of a run per element: tracemalloc peak of ``build_model`` + ``solve`` (kernels
#: compiled) was 626 B per element at 2.2e4 elements with the automatic integrator and the
#: plastic-rate viscosity (385-430 B before them); with some room.
BYTES_PER_ELEMENT = 700
#: Default limits of one run (``--max-steps``, ``--max-memory``): ~85x the default scene's steps.
MAX_STEPS = 20_000_000
MAX_MEMORY = 2e9  # bytes
_FIELDS_CELL, _FIELDS_POINT = 9, 2  # written per frame (fem.output)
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


def _dense_steps(model):
    """Each element's stable step (:func:`fem.elements.element_step`, no viscosity) with the powder
    fully dense: ``theta = 0``, each powder annulus shrunk to full density, the shell moved in at
    constant volume."""
    from lumped.uniform import R_c_of_R, R_of_theta, powder_point_radius

    r0, powder = model.r0, model.powder
    r_m = r0[0]
    th0 = float(model.theta0[powder].max()) if powder.any() else 0.0
    R0 = float(r0[model.left[powder][-1] + 1]) if powder.any() else r_m
    R_min = R_of_theta(0.0, r_m, R0, th0) if powder.any() else R0
    a, b = r0[model.left], r0[model.left + 1]

    def dense(r):  # the uniform-compaction map (6) at full density: powder, then incompressible shell
        out = np.empty_like(r)
        out[powder] = powder_point_radius(r[powder], R_min, r_m, R0)
        out[~powder] = R_c_of_R(R_min, R0, r[~powder])
        return out

    x0, x1 = dense(a), dense(b)
    out = np.empty(model.n_elements)
    for e in range(model.n_elements):
        h, rc = x1[e] - x0[e], 0.5 * (x0[e] + x1[e])
        rho = model.mass_e[e] / (np.pi * (x1[e] ** 2 - x0[e] ** 2))
        c = wave_speed(int(model.region[e]), model.Eb[e], model.nu[e], 0.0, rho)
        out[e] = element_step(h, rc, c, 0.0, 0.0, 0.0)
    return out


def estimate(scene):
    """The :class:`Estimate` of the FE run of ``scene`` (nothing of its size is allocated).

    Counts given (``fem.elements_powder``/``_shell``): the model is built at :data:`_SAMPLE`
    elements and its smallest steps scaled by the count ratio. The automatic mesh
    (:func:`fem.mesh.scene_nodes`, a few hundred elements) is built as it is at ``refinement = 1``
    and scaled by ``fem.refinement``. The integrator is the one the run will use
    (:func:`fem.auto.resolve` for ``"auto"``)."""
    fs, g = scene.fem, scene.geometry
    auto_mesh = fs.elements_powder is None or (g.has_shell and fs.elements_shell is None)
    if auto_mesh:  # the shell's first element follows the powder's size (fem.mesh.scene_nodes)
        over = {"fem.refinement": 1}
        if fs.elements_powder is not None:
            over["fem.elements_powder"] = min(fs.elements_powder, _SAMPLE[0])
        small = build_model(with_overrides(scene, over))
        k_p = int(np.count_nonzero(small.powder))
        n_p = fs.elements_powder if fs.elements_powder is not None else k_p * fs.refinement
        n_s = (small.n_elements - k_p) * (fs.refinement if fs.elements_powder is None else 1)
        shell_scale = k_p / n_p  # the shell's smallest element shrinks with the powder's
    else:
        n_p, n_s = fs.elements_powder, fs.elements_shell if g.has_shell else 0
        k_p, k_s = min(n_p, _SAMPLE[0]), min(n_s, _SAMPLE[1]) if n_s else 0
        small = build_model(with_overrides(scene, {"fem.elements_powder": k_p,
                                                   "fem.elements_shell": max(k_s, 1)}))
        shell_scale = k_s / n_s if n_s else 1.0
    integrator, settings = resolve(small, fs)
    t_max = time_cap(scene, small)
    if integrator == "implicit":
        dt = min(implicit_dt(small, settings), max_step(small))
    else:
        steps = _dense_steps(small)
        powder = small.powder
        dt_p = steps[powder].min() * k_p / n_p if powder.any() else math.inf
        dt_s = steps[~powder].min() * shell_scale if n_s else math.inf
        dt = min(fs.cfl * min(dt_p, dt_s), max_step(small))
    steps = math.ceil(t_max / dt) if dt > 0 else math.inf
    n = n_p + n_s
    frames = int(min(steps, 1e18) // fs.output_every) + 2
    output = frames * 8 * (_FIELDS_CELL * n + _FIELDS_POINT * (n + 1))
    return Estimate(steps=steps, dt=dt, t_max=t_max, memory=BYTES_PER_ELEMENT * n, frames=frames,
                    output=output, elements=n, integrator=integrator)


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
        what = (f"; the steps grow with fem.elements_powder/_shell ({fs.elements_powder}/"
                f"{fs.elements_shell}), the cap (fem.t_max, default from pulse.period = "
                f"{scene.pulse.period * 1e6:.4g} us), 1/fem.cfl ({fs.cfl:g}), sqrt(fem.elastic_scale) "
                f"({fs.elastic_scale:g}) and powder.nu_s near 0.5 ({pw.nu_s!r}); the memory with the element "
                "count")
    raise InputError(f"fem run refused: {est.describe()}: {' and '.join(over)}{what}; change the scene or "
                     f"raise the limit")
