"""FE runs of one scene at chosen pulses and meshes, kept in a store (what the FE-verified design
evaluates, :mod:`comparisons.design.study`).

A point is the scene with the pulse ``(p_m, T)`` on one mesh level of the refinement the
cross-check uses (:func:`fem.refine.refined_plans`, :func:`fem.refine.refined`).
:meth:`FemPoints.at` runs the points the store does not hold yet: one point in this process, more
than one on the sweep runner (:func:`comparisons.sweeps.runner.run_sweep`, local processes or a Dask
cluster), every result recorded in the store (a scene the FE refuses, or a run that fails, raises in
this process at its first point: the CLI's exit 2 or 1) (so a design run again with the same ``--out``
takes them from there). The result of a point is the FE's run summary (``fem run --json``, SI).
"""
import math
import sys
from dataclasses import dataclass

from base.errors import RunFailed
from lumped.scene import with_pulse

MODEL = "fem"  # the sweep registry's FE model (comparisons.sweeps.registry.fem_model)


@dataclass(frozen=True)
class Mesh:
    """One mesh level: element sizes divided by ``factor`` against the scene's own mesh
    (:func:`fem.refine.refined`: 1/4, 1/2, 1, 2, ...), its powder and shell element counts."""

    factor: float
    elements_powder: int
    elements_shell: int

    def label(self):
        return f"{self.elements_powder} powder el." + (f" + {self.elements_shell} shell el."
                                                       if self.elements_shell else "")


def mesh(scene, factor):
    """The :class:`Mesh` ``factor`` times finer than ``scene``'s (counts without building it)."""
    from fem.model import element_counts
    from fem.refine import refined

    return Mesh(float(factor), *element_counts(refined(scene, factor)))


@dataclass(frozen=True)
class Point:
    """A finished FE run: pulse, mesh, what it was run for (``role``) and its summary (SI)."""

    p_m: float
    period: float | None
    mesh: Mesh
    role: str
    summary: dict
    stored: bool  # taken from the store (run by an earlier design), not run now

    @property
    def rho_end(self):
        return float(self.summary["rho_end"])

    @property
    def zero(self):
        return bool(self.summary["reached_zero"])


def _case(scene, index):
    from ..sweeps.spec import Case, case_key

    pu = scene.pulse
    fs = scene.fem
    axes = {"pulse.amplitude": pu.amplitude, "pulse.period": pu.period, "fem.refinement": fs.refinement,
            "fem.elements_powder": fs.elements_powder, "fem.elements_shell": fs.elements_shell,
            "fem.integrator": fs.integrator, "fem.dt": fs.dt}
    axes = {k: v for k, v in axes.items() if v is not None}
    return Case(index, axes, case_key(axes), scene.to_dict(), scene)


class FemPoints:
    """FE runs of ``scene`` kept in the SQLite store at ``store_path`` (None: a temporary store of
    this object's own, removed with it); ``workers`` (local
    processes, default the CPU count) or ``scheduler`` (a Dask address) for the runner.
    ``ran`` counts the runs made now, ``taken`` those found in the store, ``steps`` the steps of
    all of them."""

    def __init__(self, scene, store_path=None, *, workers=None, scheduler=None, allow_mixed_versions=False,
                 progress=False):
        self.scene = scene
        if store_path is None:  # a store of this object's own, gone with it
            import tempfile
            from pathlib import Path

            self._own_store = tempfile.TemporaryDirectory(prefix="pulsecompact-points-")
            store_path = Path(self._own_store.name) / "store.sqlite"
        self.store_path = str(store_path)
        self.workers, self.scheduler = workers, scheduler
        self.allow_mixed_versions = allow_mixed_versions
        self.progress = progress
        self.points = []  # every Point asked for, in order, once
        self._asked = {}  # (case key, scene hash) -> Point
        self.ran = self.taken = self.steps = 0

    def scene_at(self, p_m, period, mesh=None):
        """The scene with this pulse (``period`` None: the scene's) on this mesh level (None: the
        scene's own mesh), as :func:`fem.refine.refined_plans` refines it: the integrator the
        scene's own plan at this pulse uses, pinned, and (implicit) its step divided by the factor."""
        from fem.plan import prepare
        from fem.refine import refined

        scene = with_pulse(self.scene, p_m, period)  # a trace: p_m its peak pressure, not its scale
        if mesh is None:
            return scene
        own = prepare(scene, max_steps=math.inf, command="comparisons design")
        dt = own.dt / mesh.factor if own.integrator == "implicit" else None
        return refined(scene, mesh.factor, own.integrator, dt)

    def at(self, items, role):
        """The :class:`Point` of each ``(p_m, period, mesh)`` of ``items`` (runs what the store
        lacks: one in this process, more on the runner). A point asked for again in this design is
        the same point (counted once). A run that fails, or is stopped by its time cap, raises
        :class:`base.errors.RunFailed` naming its pulse and mesh."""
        from fem.plan import prepare

        from ..sweeps import registry as models
        from ..sweeps.caselist import CaseList
        from ..sweeps.runner import run_sweep
        from ..sweeps.store import Store

        cases = [_case(self.scene_at(p, T, m), i) for i, (p, T, m) in enumerate(items)]
        idents = [(c.key, c.scene_hash) for c in cases]
        todo = list({i: c for i, c in zip(idents, cases, strict=True) if i not in self._asked}.values())
        if todo:
            with Store(self.store_path) as st:
                version = models.model_version(MODEL)
                st.check_version(MODEL, version, self.allow_mixed_versions)
                have = {k for k, s in st.statuses(MODEL).items() if s == "ok"}
                run = [c for c in todo if (c.key, c.scene_hash) not in have]
                if len(run) == 1:  # one point: in this process (no pool to start); a scene the FE
                    # refuses raises here (bad input), a run that fails is recorded as failed
                    prepare(run[0].scene, command="comparisons design")
                    outcome = models.run_case(models.resolve(MODEL), run[0].raw)
                    st.record(MODEL, run[0], outcome, model_version=version)
                elif run:
                    run_sweep(CaseList(f"design:{role}", tuple(run)), st, MODEL, workers=self.workers,
                              scheduler=self.scheduler, retry_failed=True, progress=self.progress,
                              allow_mixed_versions=self.allow_mixed_versions)
                rows = {(r["case_key"], r["scene_hash"]): r for r in st.rows(MODEL)}
            fresh = {(c.key, c.scene_hash) for c in run}
            for (p, T, m), ident in zip(items, idents, strict=True):
                if ident in self._asked:
                    continue
                self._asked[ident] = self._point(p, T, m, role, rows.get(ident), ident not in fresh)
        return [self._asked[i] for i in idents]

    def one(self, p_m, period, mesh, role):
        return self.at([(p_m, period, mesh)], role)[0]

    def _point(self, p, T, mesh, role, row, stored):
        where = f"p_m = {p / 1e9:.6g} GPa" + ("" if T is None else f", T = {T * 1e6:.6g} us") + \
            f" on {mesh.label()}"
        if row is None or row["status"] != "ok":
            raise RunFailed(f"the FE run at {where} failed: {'not run' if row is None else row['error']}")
        pt = Point(float(p), T, mesh, role, row["results"], stored=stored)
        if pt.summary.get("ended_by") == "time_cap":
            raise RunFailed(f"the FE run at {where} was stopped by its time cap before its end state; "
                            "not taken as an answer")
        self.ran += not stored
        self.taken += stored
        self.steps += int(pt.summary.get("steps") or 0)
        self.points.append(pt)
        if self.progress:
            print(f"  FE run {len(self.points)} ({role}): {where}: rho_end {pt.rho_end:.2f} kg/m^3, ended by "
                  f"{pt.summary['ended_by']}, {pt.summary['steps']} steps"
                  + (" (from the store)" if stored else ""),
                  file=sys.stderr)
        return pt

    @property
    def evaluations(self):
        """FE runs this design used (run now or taken from the store)."""
        return len(self.points)
