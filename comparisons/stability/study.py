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
from pathlib import Path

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
    ("table 1ns rise", "a pressure table rising to 0.5 GPa within 1 ns, then falling to 0 over 29 us (a "
                         "crowbarred discharge)", {"pulse.trace": "sharp"}),
    ("table 1ns rise implicit", "the same under the implicit FE, whose step must resolve the rise "
                                   "(1/4 of it: refused as too dear)", {"pulse.trace": "sharp",
                                                                        "fem.integrator": "implicit"}),
    ("table 100ns rise implicit", "a rise within 100 ns under the implicit FE: its step shortened to "
                                     "resolve it", {"pulse.trace": "rise 100 ns",
                                                    "fem.integrator": "implicit"}),
    ("current 1ns x 1e5", "a coil-current trace sampled every 1 ns, 10^5 points (a damped discharge over "
                            "100 us, 0.3 % noise; a file)", {"pulse.trace": "sampled"}),
)
POWDERS = ("AM", "alpha-AM")
#: The sampled trace's file, written into the study's output directory (its cases name it).
SAMPLED_FILE = "stability_trace_1ns.csv"


def trace_pulse(name, directory):
    """The ``[pulse]`` table of a trace case (``pulse.trace`` of :data:`CASES`): ``"sharp"`` (a
    rise within 1 ns), ``"rise 100 ns"``, ``"sampled"`` (a current trace of 10^5 points at 1 ns,
    the damped discharge of docs/model.md with a seeded 0.3 % noise, written as
    :data:`SAMPLED_FILE` into ``directory``, once)."""
    import numpy as np

    from base import outputs

    if name in ("sharp", "rise 100 ns"):
        rise = 1e-9 if name == "sharp" else 100e-9
        return {"shape": "table", "time": [0.0, rise, 10e-6, 20e-6, 29e-6],
                "pressure": [0.0, 0.5e9, 0.4e9, 0.15e9, 0.0]}
    path = (directory / SAMPLED_FILE).resolve()
    if not path.exists():
        T, n = 29e-6, 100_000
        t = np.arange(n) * 1e-9
        current = 1.5e4 * 0.5 ** (t / (2 * T)) * np.sin(np.pi * t / T)  # decrement 0.5 per hump
        current += 0.003 * 1.5e4 * np.random.default_rng(12).standard_normal(n)
        rows = "".join(f"{a * 1e9:.0f}, {b / 1e3:.5f}\n" for a, b in zip(t, current, strict=True))
        outputs.write_text(path, "# SYNTHETIC: a damped discharge sampled every 1 ns with 0.3 % noise "
                                 "(comparisons stability)\nt [ns], I [kA]\n" + rows)
    return {"shape": "current", "file": str(path), "field_per_ampere": 2000.0}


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
def build_cases(powders, names=None, directory=None):
    from fem.settings import scene_from_dict
    from lumped.scene import SceneError, apply_overrides, read_toml
    from lumped.threshold import p_m0

    from ..crosscheck.study import DEFAULT_SCENE
    from ..sweeps.spec import Case, case_key

    base = read_toml(DEFAULT_SCENE)
    out, meta, pulses = [], [], {}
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
            over_raw = {k: v for k, v in over.items() if k != "pulse.trace"}
            raw = apply_overrides(base, over_raw)
            if "pulse.trace" in over:  # a trace's pulse in place of the default scene's
                name_ = over["pulse.trace"]
                if name_ not in pulses:
                    pulses[name_] = trace_pulse(name_, Path(directory or "."))
                raw["pulse"] = dict(pulses[name_])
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
