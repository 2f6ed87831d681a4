"""What an FE run will cost, before it starts: steps, memory, output (and the limits on them).

:func:`estimate_model` estimates the run of a built model (:func:`fem.plan.prepare` calls it with
the integrator, step and time cap it resolved): the explicit step is ``fem.cfl`` times the
smallest element step of :func:`fem.elements.element_step`, taken in the *fully dense* state (powder
at ``theta = 0``, ``E = E_s``, elements shortened by the compaction: the stiffest the run can meet)
and with the artificial viscosity's share (its linear term at the element's sound speed, its
quadratic term at a velocity jump across an element as large as the lumped model's peak speed),
so ``steps`` is an upper estimate of the steps to the time cap. Implicit: the cap over the step.
The work (the cost in explicit element-steps, :func:`step_cost`) is counted to the end the end rule
is expected to reach (:func:`fem.end_rule.expected_end`), at the step of the powder compacted to
the lumped model's end porosity (about a run's mean step): what a run is expected to cost, the
limit a run is refused above.
Memory: :data:`BYTES_PER_ELEMENT` per element (measured, see there), known from the element
counts alone (:func:`memory`; before the integrator is chosen, the larger), so a mesh too large is
refused before it is built.

:func:`check` refuses (:class:`base.errors.InputError`) a run above either limit, with the
estimate and what sets it. The limits: :data:`MAX_STEPS`, :data:`MAX_WORK`, :data:`MAX_MEMORY`;
``python -m fem run --max-steps N --max-work N --max-memory GB`` raises them.
:func:`fem.plan.estimate` (``fem.estimate``) is the estimate of a scene's run (its plan's).
"""
import math
from dataclasses import dataclass

import numpy as np

from base.checks import Number
from base.errors import InputError

from .elements import element_step, wave_speed

#: Peak bytes of a run per element, by integrator: the tracemalloc peak of ``build_model`` +
#: ``solve`` (kernels compiled) per element, with some room (``tests/fem/test_robust.py`` measures
#: it against this); the explicit one keeps a cache and work space of 35 numbers per element, the
#: implicit one the banded tangent, its factors and Newton's work arrays.
BYTES_PER_ELEMENT = {"explicit": 760, "implicit": 820}
#: Default limits of one run (``--max-steps``, ``--max-memory``).
MAX_STEPS = 20_000_000
MAX_MEMORY = 2e9  # bytes
_FIELDS_CELL, _FIELDS_POINT = 9, 2  # written per frame (fem.output)
#: Bytes written per frame beside its fields' values: the HDF5 datasets' headers (~4.3 kB) and the
#: frame's XDMF text (~2.1 kB), measured on meshes of 24 and 404 elements.
FRAME_OVERHEAD = 6500


#: Default limit of the bytes a run with ``--out`` writes (``--max-output``, in MB at the CLI): the
#: frames of ``fem.output_every`` steps (``fem.output_every = 1`` wrote 800 MB of the default scene).
MAX_OUTPUT = 500e6
#: The limits as options (``fem run``/``fem refine`` and :func:`fem.prepare`, :func:`fem.run`,
#: :func:`fem.refine.refinement_study`), each read by the one number reader (``inf``: no limit).
MAX_STEPS_OPTION = Number("max_steps", 0.0, lo_open=True, inf_ok=True)
MAX_WORK_OPTION = Number("max_work", 0.0, lo_open=True, inf_ok=True)
MAX_MEMORY_OPTION = Number("max_memory", 0.0, lo_open=True, inf_ok=True, unit="bytes")
MAX_OUTPUT_OPTION = Number("max_output", 0.0, lo_open=True, inf_ok=True, unit="bytes")


def check_limits(max_steps=MAX_STEPS, max_memory=MAX_MEMORY, max_work=3e9):
    """The limits of a run, each checked (:class:`base.checks.Number`: an ``InputError`` naming it)."""
    return MAX_STEPS_OPTION(max_steps), MAX_MEMORY_OPTION(max_memory), MAX_WORK_OPTION(max_work)


def _ceil(x):
    """``ceil(x)`` as an int where finite, else ``inf`` (steps of a step near 0, or a huge cap)."""
    return math.ceil(x) if math.isfinite(x) else math.inf


#: Default limit of the work of one run (``--max-work``), in explicit element-steps (the cost of
#: one element in one explicit step; an implicit step costs :func:`step_cost`).
MAX_WORK = 3e9
#: The cost of one implicit step in explicit element-steps: a fixed part (the Newton iteration's
#: and line search's overhead per step) and a part per element (a residual, a tangent and a banded
#: solve per iteration, several iterations). Measured by ``benchmarks/bench_auto.py`` (a least-squares
#: fit of the seconds per implicit step against the element count, in units of the median seconds
#: per explicit element-step of the same process).
IMPLICIT_STEP_FIXED = 3.1e3
IMPLICIT_STEP_PER_ELEMENT = 33.0


def step_cost(integrator, n_elements):
    """The cost of one step of ``integrator`` on ``n_elements`` elements, in explicit element-steps."""
    if integrator == "implicit":
        return IMPLICIT_STEP_FIXED + IMPLICIT_STEP_PER_ELEMENT * n_elements
    return float(n_elements)


@dataclass(frozen=True)
class Estimate:
    """The cost of one run: ``steps`` (an upper estimate of the steps to the time cap), ``dt`` (s,
    the smallest step), ``t_max`` (s, the cap), ``t_expected`` (s, when the end rule is expected
    to end it: :func:`fem.end_rule.expected_end`), ``dt_typical`` (s, the step expected on the
    way there), ``work`` (explicit element-steps to ``t_expected``, :func:`step_cost`), ``memory``
    (bytes of arrays), ``frames`` and ``output`` (bytes written with ``--out``, to the cap),
    ``output_expected`` (bytes written to the expected end), ``elements``, ``integrator``."""

    steps: float
    dt: float
    t_max: float
    memory: int
    frames: int
    output: int
    elements: int
    integrator: str
    t_expected: float = math.nan
    work: float = math.nan
    dt_typical: float = math.nan
    output_expected: float = math.nan  # bytes written with --out to the expected end

    @property
    def steps_expected(self):
        """Steps to the expected end at the typical step."""
        return _ceil(self.t_expected / self.dt_typical) if self.dt_typical > 0 else math.inf

    def describe(self):
        return (f"~{self.steps_expected:.3g} {self.integrator} steps of ~{self.dt_typical * 1e9:.3g} ns to "
                f"the expected end at {self.t_expected * 1e6:.4g} us (<= {self.steps:.3g} to the cap at "
                f"{self.t_max * 1e6:.4g} us), {self.elements} elements, ~{self.work:.3g} element-steps of "
                f"work, {self.memory / 1e6:.4g} MB of arrays, ~{self.output_expected / 1e6:.4g} MB written "
                f"with --out ({self.frames} frames, {self.output / 1e6:.4g} MB, to the cap)")


def memory(n_elements, integrator=None):
    """Peak bytes of a run of ``n_elements`` elements with ``integrator`` (None: either)."""
    per = max(BYTES_PER_ELEMENT.values()) if integrator is None else BYTES_PER_ELEMENT[integrator]
    return per * int(n_elements)


def compacted_steps(model, settings, theta=0.0, v_peak=0.0):
    """Each element's stable step (:func:`fem.elements.element_step`) with the powder compacted
    uniformly to porosity ``theta`` (0: fully dense, ``E = E_s``, the stiffest state a run can
    meet): each powder annulus moved by the uniform-compaction map (6), the shell moved in at
    constant volume; the viscosity's linear term at the element's sound speed and its quadratic
    term at a velocity jump ``v_peak`` across the element (m/s)."""
    from lumped.uniform import R_c_of_R, R_of_theta, powder_point_radius

    r0, powder = model.r0, model.powder
    r_m = r0[0]
    th0 = float(model.theta0[powder].max()) if powder.any() else 0.0
    R0 = float(r0[model.left[powder][-1] + 1]) if powder.any() else r_m
    R = R_of_theta(min(theta, th0), r_m, R0, th0) if powder.any() else R0
    a, b = r0[model.left], r0[model.left + 1]

    def moved(r):  # the uniform-compaction map (6): powder, then incompressible shell
        out = np.empty_like(r)
        out[powder] = powder_point_radius(r[powder], R, r_m, R0)
        out[~powder] = R_c_of_R(R, R0, r[~powder])
        return out

    x0, x1 = moved(a), moved(b)
    h, rc = x1 - x0, 0.5 * (x0 + x1)
    rho = model.mass_e / (np.pi * (x1 ** 2 - x0 ** 2))
    th = np.where(powder, min(theta, th0), 0.0)
    c = np.array([wave_speed(int(g), E, n, t, r)
                  for g, E, n, t, r in zip(model.region, model.Eb, model.nu, th, rho, strict=True)])
    # compression (the viscosity acts in compression only) at the rate of a jump v_peak across the element
    d = -np.maximum(v_peak, 1e-300) / np.maximum(h, 1e-300)
    return np.frompyfunc(element_step, 6, 1)(h, rc, c, d, settings.viscosity_linear,
                                             settings.viscosity_quadratic).astype(float)


def explicit_step(model, settings, dt_max=math.inf, v_peak=0.0, theta=0.0):
    """``fem.cfl`` times the least of :func:`compacted_steps` (at most ``dt_max``): with ``theta =
    0`` the smallest step the run can meet (a bound); at the lumped model's end porosity about the
    run's mean step (the field is denser at the rod, looser before it compacted)."""
    return min(settings.cfl * float(compacted_steps(model, settings, theta, v_peak).min()), dt_max)


def estimate_model(model, settings, integrator, t_max, t_expected=None, dt=None, dt_max=math.inf,
                   v_peak=0.0, theta_end=0.0):
    """The :class:`Estimate` of a run of ``model`` with ``integrator`` to ``t_max`` (expected to
    end at ``t_expected``, default ``t_max``): implicit at the step ``dt``; explicit, the steps to
    the cap at :func:`explicit_step` of the dense powder (an upper estimate), the work to the
    expected end at the step of the powder at ``theta_end`` (the lumped model's end porosity)."""
    t_expected = t_max if t_expected is None else min(t_expected, t_max)
    if integrator == "implicit":
        step = typical = dt
    else:
        step = explicit_step(model, settings, dt_max, v_peak)
        typical = explicit_step(model, settings, dt_max, v_peak, theta_end)
    steps = _ceil(t_max / step) if step > 0 else math.inf
    n = model.n_elements
    work = (_ceil(t_expected / typical) if typical > 0 else math.inf) * step_cost(integrator, n)
    frames = int(min(steps, 1e18) // settings.output_every) + 2
    frame_bytes = 8 * (_FIELDS_CELL * n + _FIELDS_POINT * (n + 1)) + FRAME_OVERHEAD
    steps_expected = _ceil(t_expected / typical) if typical > 0 else math.inf
    frames_expected = min(frames, int(min(steps_expected, 1e18) // settings.output_every) + 2)
    return Estimate(steps=steps, dt=step, t_max=t_max, memory=memory(n, integrator), frames=frames,
                    output=frames * frame_bytes, elements=n, integrator=integrator, t_expected=t_expected,
                    work=work, dt_typical=typical, output_expected=float(frames_expected * frame_bytes))


def drivers(scene):
    """What sets a run's cost, for a refusal's message."""
    fs, pw = scene.fem, scene.powder
    rise = ""
    if scene.pulse.trace is not None:  # the implicit step resolves a trace's fastest rise (fem.auto)
        from lumped.pulse import rise_time

        rise = (f" (at most a fraction of the trace's fastest rise by half its peak, "
                f"{rise_time(scene.pulse.load()) * 1e9:.3g} ns: fem.auto.RISE_STEPS)")
    return (f"the steps grow with the element counts (fem.elements_powder/_shell {fs.elements_powder}/"
            f"{fs.elements_shell}, fem.refinement {fs.refinement:g}), the cap (fem.t_max, default from "
            f"pulse.period = {scene.pulse.period * 1e6:.4g} us and the lumped model's rest time), 1/fem.cfl "
            f"({fs.cfl:g}), fem.viscosity_linear ({fs.viscosity_linear:g}), sqrt(fem.elastic_scale) "
            f"({fs.elastic_scale:g}), powder.nu_s near 0.5 ({pw.nu_s!r}) and, implicit, 1/fem.dt{rise}; the "
            "memory with the element count")


def check_output(est, max_output=MAX_OUTPUT, command="fem run"):
    """Refuse (:class:`InputError`) a run whose frames, written with ``--out`` to its expected end
    (``est.output_expected`` bytes), exceed ``max_output`` bytes, naming the estimate and what
    sets it."""
    max_output = MAX_OUTPUT_OPTION(max_output)
    if est.output_expected > max_output:
        raise InputError(f"{command} refused: {est.describe()}: more than --max-output "
                         f"{max_output / 1e6:.4g} MB written; the output grows with the frames "
                         f"(steps / fem.output_every) and the element count: raise fem.output_every, or "
                         f"raise the limit")
    return est


def check_memory(n_elements, max_memory=MAX_MEMORY, scene=None, command="fem run"):
    """Refuse (:class:`InputError`) a mesh of ``n_elements`` above ``max_memory`` bytes."""
    need = memory(n_elements)
    if need <= max_memory:
        return need
    what = f"; {drivers(scene)}" if scene is not None else ""
    raise InputError(f"{command} refused: {n_elements} elements, {need / 1e6:.4g} MB of arrays: more than "
                     f"--max-memory {max_memory / 1e9:.3g} GB{what}; change the scene or raise the limit")


def check(est, max_steps=MAX_STEPS, max_memory=MAX_MEMORY, scene=None, command="fem run", max_work=MAX_WORK):
    """Refuse (:class:`InputError`) a run above ``max_steps`` (to the cap), ``max_memory`` (bytes)
    or ``max_work`` (element-steps to the expected end), naming the estimate, what sets it and how
    to raise the limit."""
    over = []
    if est.steps > max_steps:
        over.append(f"more than --max-steps {max_steps:.3g}")
    if est.work > max_work:
        over.append(f"more than --max-work {max_work:.3g} element-steps")
    if est.memory > max_memory:
        over.append(f"more than --max-memory {max_memory / 1e9:.3g} GB")
    if not over:
        return est
    what = f"; {drivers(scene)}" if scene is not None else ""
    raise InputError(f"{command} refused: {est.describe()}: {' and '.join(over)}{what}; change the scene or "
                     f"raise the limit")
