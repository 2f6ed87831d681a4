"""The stability study (``python -m comparisons stability --out DIR``): the stiff and extreme cases,
both models.

Each case (:data:`CASES`, for both powders) runs by both models on the sweep runner (a resumable
store, ``--workers``, ``--scheduler``), each model under a wall-clock limit (``--time-limit``,
default :data:`TIME_LIMIT_S` s per model and case; exceeding it is a failure the table shows): the
model runs in a forked child process that is killed at the limit, so nothing hangs. A case a
solver cannot do in reason is refused up front with the reason, not attempted
(:mod:`comparisons.stability.runs`: one case; the steps here: cases, sweep, table; the report
:mod:`comparisons.stability.report`).

The sweep's model is ``comparisons.stability.study:limit_<seconds>`` (the limit is part of the model's
name, so a store never mixes limits).
"""
import json

from .runs import both_models

#: (name, what it probes, scene overrides over the default scene). ``"p_m0*0.99"``: 0.99 of the
#: lumped threshold (a near-zero final porosity).
CASES = (
    ("default", "the default scene", {}),
    ("T=0.5us", "shortest pulse: 0.5 us (the lumped model compacts over ~50 periods)",
     {"pulse.period": 0.5e-6}),
    ("T=10ms explicit", "longest pulse, explicit FE", {"pulse.period": 10e-3, "fem.integrator": "explicit"}),
    ("T=10ms implicit", "longest pulse, implicit FE", {"pulse.period": 10e-3, "fem.integrator": "implicit"}),
    ("p_m=10GPa", "hard impact at zero porosity", {"pulse.amplitude": 10e9}),
    ("step 1GPa", "step pulse p_m/2 = 1 GPa (never returns to zero)",
     {"pulse.shape": "step", "pulse.amplitude": 2e9}),
    ("near zero porosity", "0.99 p_m0: a near-zero final porosity", {"pulse.amplitude": "p_m0*0.99"}),
    ("r_m/R0=0.999", "a 10 um powder layer", {"geometry.rod_radius": 9.99e-3}),
    ("R_c0/R0=30", "thick shell, 300 mm", {"geometry.shell_radius": 0.3}),
    ("R_c0/R0=100", "thick shell, 1 m", {"geometry.shell_radius": 1.0}),
    ("R_c0/R0=30, 1 pulse", "thick shell, one pulse", {"geometry.shell_radius": 0.3, "pulse.cycles": 1}),
    ("R_c0/R0=100, 1 pulse", "thick shell, one pulse", {"geometry.shell_radius": 1.0, "pulse.cycles": 1}),
    ("no rod, no shell", "solid powder cylinder, pressure on the powder", {"geometry.rod_radius": 0.0,
                                                                           "geometry.shell_radius": 10e-3}),
    ("elastic_scale=10", "stiff limit", {"fem.elastic_scale": 10.0}),
    ("elastic_scale=100", "stiff limit", {"fem.elastic_scale": 100.0}),
)
POWDERS = ("AM", "alpha-AM")


def __getattr__(name):  # ``limit_60`` -> the model under a 60 s limit (a sweep's model target)
    if name.startswith("limit_"):
        try:
            limit = float(name[len("limit_"):].replace("p", "."))
        except ValueError:
            raise AttributeError(name) from None

        def model(scene):
            return both_models(scene, limit)

        model.__name__ = name
        return model
    raise AttributeError(name)


def model_target(limit):
    return f"comparisons.stability.study:limit_{f'{limit:g}'.replace('.', 'p')}"


# -- the sweep ---------------------------------------------------------------------------------
def build_cases(powders, names=None):
    from fem.settings import scene_from_dict
    from lumped.scene import SceneError, apply_overrides, read_toml
    from lumped.threshold import p_m0

    from ..crosscheck.study import DEFAULT_SCENE
    from ..sweeps.spec import Case, case_key

    base = read_toml(DEFAULT_SCENE)
    out, meta = [], []
    for p in powders:
        for name, what, over in CASES:
            if names and name not in names:
                continue
            over = dict(over, **{"powder.name": p})
            err = None
            if over.get("pulse.amplitude") == "p_m0*0.99":
                s0 = scene_from_dict(apply_overrides(base,
                                                     {k: v for k, v in over.items()
                                                      if k != "pulse.amplitude"}))
                try:
                    over["pulse.amplitude"] = 0.99 * p_m0(s0, rtol=1e-6)
                except ValueError as e:
                    over["pulse.amplitude"], err = s0.pulse.amplitude, f"refused: no threshold: {e}"
            raw = apply_overrides(base, over)
            try:
                scene = scene_from_dict(raw, source=f"stability:{name}")
            except SceneError as e:
                scene, err = None, f"refused: {e}"
            axes = {"case": name, "powder.name": p}
            out.append(Case(len(out), axes, case_key(axes), raw, scene if err is None else None, err))
            meta.append((name, what, p, over))
    return out, meta


def rows_of(cases, meta, stored):
    rows = []
    for c, (name, what, p, over), st in zip(cases, meta, stored, strict=True):
        res = (st or {}).get("results") or {}
        row = {"case": name, "powder": p, "probes": what, "overrides": json.dumps(over, sort_keys=True),
               "status": (st or {}).get("status", "not run"), "error": (st or {}).get("error") or c.error}
        row.update(res)
        if row["status"] != "ok":
            msg = row["error"] or "not run"
            for which in ("lumped", "fem"):
                row.setdefault(f"{which}_outcome",
                               "refused" if msg.startswith(("SceneError", "refused")) else "failed")
                row.setdefault(f"{which}_reason", msg)
        rows.append(row)
    return rows
