"""Models a sweep can run, and the worker function that runs one case.

A model is a callable ``f(scene) -> dict`` of JSON-able results (SI). The registry maps a name to
the import path ``"module:function"`` of its callable; workers receive the import path, so a model
needs only to be importable where the workers run (local processes or Dask workers).
``--model`` takes a registered name or any ``module:function`` directly.
"""
import importlib
import json
import time
import traceback

MODELS = {
    "lumped": "comparisons.models:lumped_model",
    "fem": "comparisons.models:fem_model",
}


class ModelError(ValueError):
    """Unknown or unimportable model."""


def lumped_model(scene):
    """The lumped ODE model: lumped.solver.solve(scene).summary() (the CLI's JSON dict, SI)."""
    from lumped import solver

    return solver.solve(scene).summary()


def fem_model(scene):
    """The radial FE model: fem.run(...).summary()."""
    import fem

    return fem.run(scene, out=None, progress=False).summary()


def register(name, target):
    """Register ``name`` -> ``"module:function"`` (e.g. a test model)."""
    if ":" not in target:
        raise ModelError(f"model target must be 'module:function' (got {target!r})")
    MODELS[name] = target


def resolve(name):
    """The import path of model ``name`` (a registered name or ``module:function``)."""
    if name in MODELS:
        return MODELS[name]
    if ":" in name:
        return name
    raise ModelError(f"unknown model '{name}'; choose one of {', '.join(MODELS)} "
                     f"or give an importable 'module:function'")


def load(target):
    """Import the callable behind ``"module:function"``."""
    module, _, func = target.partition(":")
    try:
        f = getattr(importlib.import_module(module), func)
    except Exception as err:  # ImportError, AttributeError, or the module failing at import
        raise ModelError(f"cannot load model '{target}': {type(err).__name__}: {err}") from None
    if not callable(f):
        raise ModelError(f"model '{target}' is not callable")
    return f


def check_available(name):
    """Resolve and import a model in this process (fails early with a clear message)."""
    target = resolve(name)
    load(target)
    if target == MODELS.get("lumped"):
        _require("lumped.solver", ("solve",), name)
    elif target == MODELS.get("fem"):
        _require("fem", ("run",), name)
    return target


def _require(module, names, model):
    try:
        mod = importlib.import_module(module)
    except Exception as err:
        raise ModelError(f"model '{model}' is not available: cannot import {module} "
                         f"({type(err).__name__}: {err})") from None
    missing = [n for n in names if not hasattr(mod, n)]
    if missing:
        raise ModelError(f"model '{model}' is not available: {module} has no {', '.join(missing)}")


def _jsonable(obj):
    if hasattr(obj, "tolist"):  # numpy scalars and arrays
        return obj.tolist()
    raise TypeError(f"result value of type {type(obj).__name__} is not JSON-serialisable")


def run_case(target, scene_dict):
    """Worker: validate the scene, run the model, return a plain outcome dict.

    ``{"status": "ok"|"failed", "results": JSON text or None, "error": one line or None,
    "traceback": text or None, "runtime_s": float}``. Exceptions of the model become a failed
    outcome; KeyboardInterrupt passes through (the sweep is being interrupted).
    """
    from lumped.scene import scene_from_dict

    t0 = time.perf_counter()
    try:
        scene = scene_from_dict(scene_dict)
        results = load(target)(scene)
        if not isinstance(results, dict):
            raise TypeError(f"model returned {type(results).__name__}, expected a dict")
        text = json.dumps(results, default=_jsonable, sort_keys=True)
        return {"status": "ok", "results": text, "error": None, "traceback": None,
                "runtime_s": time.perf_counter() - t0}
    except (Exception, SystemExit) as err:
        return {"status": "failed", "results": None, "error": f"{type(err).__name__}: {err}",
                "traceback": traceback.format_exc(), "runtime_s": time.perf_counter() - t0}
