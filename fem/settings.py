"""The FE model's settings: a scene's ``[fem]`` section (docs/fem.md), validated once, when the scene
is loaded: :data:`SECTION` is the section as :func:`lumped.scene.scene_from_dict` takes it, and
:func:`load_scene` / :func:`scene_from_dict` are the FE-aware loaders (``scene.fem`` a
:class:`FemSettings`) that ``fem`` and ``comparisons`` read scenes with.

Keys (SI units): ``elements_powder``, ``elements_shell`` (unset: the automatic mesh of
:func:`fem.mesh.scene_nodes`), ``shell_grading``, ``refinement`` (mesh); ``integrator``
(``"auto"`` | ``"explicit"`` | ``"implicit"``, :mod:`fem.auto`), ``cfl``, ``viscosity_linear``,
``viscosity_quadratic`` (explicit), ``dt``, ``hht_alpha`` (implicit); ``elastic_scale``;
``rest_tol``, ``t_max`` (end of a run, :mod:`fem.end_rule`); ``output_every``.
"""
import dataclasses
import os
from collections.abc import Iterable, Mapping
from dataclasses import dataclass
from typing import Any

from lumped import scene as lumped_scene
from lumped.keys import SceneError, key_choice, key_number
from lumped.pulse import SHAPES, STEP

INTEGRATORS = ("auto", "explicit", "implicit")
#: Fewest steps per pulse period a set ``fem.dt`` must give (a longer step cannot resolve the pulse:
#: the answer and the energy balance are then off by percents; docs/fem-usage.md, "Integrators").
MIN_STEPS_PER_PERIOD = 50


#: Allowed ``fem.elastic_scale``: from far softer than any ceramic (such runs fail, exit 1) to well
#: beyond the rigid-plastic limit (docs/results.md, the stiff limit), below where the implicit Newton
#: iteration meets round-off.
ELASTIC_SCALE_RANGE = (1e-6, 1e5)


@dataclass(frozen=True)
class FemSettings:
    """Settings of the FE model (docs/fem.md); the lumped model ignores them."""

    elements_powder: int | None = None  # None: automatic (fem.mesh.powder_count: 200, fewer in thin layers)
    elements_shell: int | None = None  # None: automatic, graded (fem.mesh.scene_nodes)
    refinement: float = 1.0  # divides the automatic element sizes (refinement studies; fem.refine)
    integrator: str = "auto"  # "auto" (fem.auto: the cheaper at equal error) | "explicit" | "implicit"
    elastic_scale: float = 1.0  # multiplies the elastic moduli (stiff limit: large)
    cfl: float = 0.9  # safety factor on the stable explicit step (viscosity and hoop terms included)
    t_max: float | None = None  # s; None: chosen from the pulse and the lumped model (fem.end_rule)
    output_every: int = 500  # steps between written frames
    viscosity_linear: float = 0.06  # artificial bulk viscosity, linear coefficient
    viscosity_quadratic: float = 1.2  # artificial bulk viscosity, quadratic coefficient
    shell_grading: float = 1.0  # ratio of outermost to innermost shell element size
    dt: float | None = None  # s, implicit step; None: from the pulse period
    hht_alpha: float = -1.0 / 3.0  # HHT-alpha in [-1/3, 0]; -1/3: most damping of unresolved elastic modes
    rest_tol: float = 1e-4  # rest: relative change of the unloaded density over a whole period below this


#: Most elements of one region (and the largest ``output_every``): far beyond what the memory limit
#: admits (2 GB: some 5e6 elements, :mod:`fem.cost`), and exact in double precision.
COUNT_MAX = 1e9
#: The range of each number key of ``[fem]`` (:func:`lumped.keys.key_number`'s ``lo``, ``hi``, ...,
#: with the reason): every key is read by the one number reader with its range.
_VISCOSITY_WHY = ("the usual coefficients are 0.06 and 1.2 (docs/fem.md); beyond 10 the viscosity, "
                  "not the powder, carries the load")
RANGES: dict[str, dict[str, Any]] = {
    "elements_powder": dict(lo=1, hi=COUNT_MAX, integer=True),
    "elements_shell": dict(lo=1, hi=COUNT_MAX, integer=True),
    "output_every": dict(lo=1, hi=COUNT_MAX, integer=True),
    "refinement": dict(lo=1e-9, hi=1e15, why="a factor of the automatic element sizes: beyond 1e15 the "
                                             "element counts leave the exact integers of double precision "
                                             "(the memory limit refuses far below)"),
    "elastic_scale": dict(lo=ELASTIC_SCALE_RANGE[0], hi=ELASTIC_SCALE_RANGE[1],
                          why="the rigid-plastic limit lies well inside it, and beyond it the implicit "
                              "Newton iteration meets round-off (such runs do not finish)"),
    "t_max": dict(lo=0.0, lo_open=True, hi=1e6, unit="s",
                  why="11 days of simulated time is 1e10 times any pulse; the run's estimate refuses "
                      "far less"),
    "dt": dict(lo=0.0, lo_open=True, unit="s"),
    "shell_grading": dict(lo=1e-2, hi=1e2, why="an element 100 times its neighbour's size across the "
                                              "shell resolves neither"),
    "viscosity_linear": dict(lo=0.0, hi=10.0, why=_VISCOSITY_WHY),
    "viscosity_quadratic": dict(lo=0.0, hi=10.0, why=_VISCOSITY_WHY),
    "rest_tol": dict(lo=0.0, hi=0.1, lo_open=True, hi_open=True),
    "cfl": dict(lo=0.0, hi=1.0, lo_open=True),
    "hht_alpha": dict(lo=-1.0 / 3.0, hi=0.0),
}

#: The keys of the ``[fem]`` section.
KEYS = frozenset(f.name for f in dataclasses.fields(FemSettings))


def parse(d, pulse=None):
    """Validate a ``[fem]`` table (``d``, plain data) into :class:`FemSettings`; ``pulse`` (the
    scene's :class:`lumped.scene.Pulse`) for the checks against the pulse; the scene loader has
    checked its keys against :data:`KEYS`. Raises :class:`lumped.keys.SceneError` naming the key and
    what is allowed."""
    f = FemSettings()
    kw = {key: key_number(d, "fem", key, getattr(f, key), **RANGES[key]) for key in RANGES}
    kw["integrator"] = key_choice(d, "fem", "integrator", INTEGRATORS, f.integrator)
    if pulse is not None and kw["dt"] is not None and SHAPES[pulse.shape] != STEP:
        if kw["dt"] > pulse.period / MIN_STEPS_PER_PERIOD:
            raise SceneError(f"scene key 'fem.dt' must be at most pulse.period / {MIN_STEPS_PER_PERIOD} = "
                             f"{pulse.period / MIN_STEPS_PER_PERIOD:.6g} s to resolve the pulse "
                             f"(got {kw['dt']!r})")
    return FemSettings(**kw)


#: The ``[fem]`` section as the scene loader takes it (:class:`lumped.scene.Section`).
SECTION = lumped_scene.Section("fem", KEYS, parse)
#: The keys of each section of an FE scene (sweeps check their axes against them).
SCENE_KEYS = lumped_scene.scene_keys((SECTION,))


def scene_from_dict(raw: Mapping, source: str | None = None,
                    sections: Iterable[lumped_scene.Section] = ()) -> lumped_scene.Scene:
    """The one scene validator, :func:`lumped.scene.scene_from_dict`, called with the ``[fem]`` section.

    Parameters
    ----------
    raw : Mapping
        The scene's sections as TOML gives them, SI units; ``fem`` may be left out (the automatic
        mesh and integrator; its keys: docs/scenes.md, "[fem]").
    source : str, optional
        The scene file's path (a trace's ``pulse.file`` is relative to its directory).
    sections : iterable of Section
        Further sections the caller validates.

    Returns
    -------
    Scene
        The validated scene; ``scene.fem`` is a :class:`FemSettings`.

    Examples
    --------
    >>> import fem
    >>> scene = fem.scene_from_dict({
    ...     "geometry": {"rod_radius": 1e-3, "powder_radius": 10e-3, "shell_radius": 11e-3},
    ...     "powder": {"name": "AM"},
    ...     "pulse": {"amplitude": 0.5e9, "period": 29e-6, "shape": "sin2"},
    ...     "fem": {"elements_powder": 25, "elements_shell": 3}})
    >>> scene.fem.elements_powder, scene.fem.integrator
    (25, 'auto')
    >>> print(f"{fem.run(scene).rho_end:.1f} kg/m^3")
    2913.2 kg/m^3
    """
    return lumped_scene.scene_from_dict(raw, source, (SECTION, *sections))


def load_scene(path: str | os.PathLike, overrides: Mapping | None = None,
               sections: Iterable[lumped_scene.Section] = ()) -> lumped_scene.Scene:
    """The one scene loader, :func:`lumped.scene.load_scene`, called with the ``[fem]`` section.

    Parameters
    ----------
    path : str or os.PathLike
        A TOML scene file (docs/scenes.md), SI units.
    overrides : Mapping, optional
        ``{"section.key": value}`` set before validation (as ``--set section.key=value``).
    sections : iterable of Section
        Further sections the caller validates.

    Returns
    -------
    Scene
        The validated scene; ``scene.fem`` is a :class:`FemSettings`.

    Examples
    --------
    >>> import fem
    >>> scene = fem.load_scene("scenes/default.toml", {"fem.refinement": 0.25})
    >>> scene.fem.refinement, scene.fem.integrator, scene.fem.elements_powder is None
    (0.25, 'auto', True)
    """
    return lumped_scene.load_scene(path, overrides, (SECTION, *sections))


def with_settings(scene: lumped_scene.Scene, **changes) -> lumped_scene.Scene:
    """``scene`` with fields of its ``[fem]`` section changed (``with_settings(s, refinement=2.0)``):
    the parsed :class:`FemSettings` replaced (:func:`lumped.scene.with_section`: validated again,
    once), the other sections kept as they are; equal to the scene :func:`lumped.scene.with_overrides`
    gives for ``{"fem.<key>": value}``, without reading the scene again."""
    return lumped_scene.with_section(fem_scene(scene), SECTION.name, **changes)


def fem_scene(scene: lumped_scene.Scene) -> lumped_scene.Scene:
    """``scene`` as the FE needs it, with ``scene.fem`` a :class:`FemSettings`: a scene read by
    :func:`lumped.scene.load_scene` (without the ``[fem]`` section's parser) keeps ``[fem]`` as
    plain data, or has none; it is validated here (:data:`SECTION`, a bad key refused as
    :class:`lumped.keys.SceneError`), once, at the edge of the FE."""
    if isinstance(getattr(scene, "fem", None), FemSettings):
        return scene
    others = tuple(s for s in scene.sections if s.name != SECTION.name)
    return scene_from_dict(scene.to_dict(), scene.source, others)

