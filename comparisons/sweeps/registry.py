"""Models a sweep can run, and the worker function that runs one case.

A model is a callable ``f(scene) -> dict`` of JSON-able results (SI). The registry maps a name to
the import path ``"module:function"`` of its callable; workers receive the import path, so a model
needs only to be importable where the workers run (local processes or Dask workers).
``--model`` takes a registered name or any ``module:function`` directly.

A model may carry two optional attributes: ``batch``, a factory of a function ``f(scene)`` that
runs many scenes faster than the model one by one (the lumped model's shares the
:class:`lumped.solver.Prepared` of scenes that differ only in the pulse), and ``warmup(scene)``,
run once in the sweep's driver before its worker processes fork (they then inherit the loaded
compiled kernel instead of each loading it), and ``sources``, the modules and packages whose
sources define it (its version hashes them; default: its top-level package).

A model's version (:func:`model_version`) is the package version and a hash of the model's
sources: a store refuses to mix the results of two versions unless asked.
"""
import hashlib
import importlib
import importlib.metadata
import json
import time
import traceback
from pathlib import Path

from base.checks import did_you_mean
from base.errors import InputError
from base.strict_json import dumps

MODELS = {
    "lumped": "comparisons.sweeps.registry:lumped_model",
    "fem": "comparisons.sweeps.registry:fem_model",
}


#: the packages whose sources define each built-in model (its version hashes them)
SOURCES = {
    "comparisons.sweeps.registry:lumped_model": ("lumped", "base"),
    "comparisons.sweeps.registry:fem_model": ("fem", "lumped", "base"),
}

#: the project's packages, each standing on those after it (imports point one way): a model in
#: one of them is defined by its package and every package below (a study's model that runs the
#: FE must not reuse points stored by another FE)
LAYERS = ("comparisons", "fem", "lumped", "base")


class ModelError(InputError):
    """Unknown or unimportable model."""


def lumped_model(scene):
    """The lumped ODE model: lumped.solver.solve(scene).summary() (the CLI's JSON dict, SI)."""
    from lumped import solver

    return solver.solve(scene).summary()


def pulse_free_key(scene):
    """A key of what a :class:`lumped.solver.Prepared` depends on: the scene's input without pulse
    amplitude and period (equal inputs validate to equal scenes)."""
    d = dict(scene.raw if scene.raw is not None else scene.to_dict())
    d["pulse"] = {k: v for k, v in d.get("pulse", {}).items() if k not in ("amplitude", "period")}
    return json.dumps(d, sort_keys=True)


def _lumped_batch():
    """``f(scene)`` equal to :func:`lumped_model`, reusing the last scene's ``Prepared`` while only
    the pulse amplitude and period change (a sweep sends such cases together)."""
    from lumped.solver import Prepared

    last = {}

    def run(scene):
        key = pulse_free_key(scene)
        if key not in last:
            last.clear()
            last[key] = Prepared(scene)
        return last[key].summary(scene.pulse.load())

    return run


def _lumped_warmup(scene):
    from lumped.solver import Prepared

    Prepared(scene).run(scene.pulse.load())


lumped_model.batch = _lumped_batch
lumped_model.warmup = _lumped_warmup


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
    """The import path of model ``name`` (a registered name or ``module:function``; an empty name,
    or a ``module:function`` with either part empty, is refused)."""
    if not isinstance(name, str) or not name.strip():
        raise ModelError(f"the model name is empty (got {name!r}); choose one of {', '.join(MODELS)} or "
                         f"give an importable 'module:function'")
    if name in MODELS:
        return MODELS[name]
    if ":" in name:
        module, _, func = name.partition(":")
        if not module.strip() or not func.strip():
            raise ModelError(f"model '{name}' must be 'module:function' with both parts given")
        return name
    raise ModelError(f"unknown model '{name}'{did_you_mean(name, MODELS)}; choose one of {', '.join(MODELS)} "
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
    if getattr(importlib.import_module(module), "__file__", None) is None:
        raise ModelError(f"model '{target}' is in a built-in module without source files: a model is a "
                         f"function of a module of yours, f(scene) -> dict of results (its version hashes "
                         f"its sources)")
    return f


def check_available(name):
    """Resolve and import a model in this process (fails early with a clear message)."""
    target = resolve(name)
    load(target)
    return target


def _module_files(name):
    """The source files of module or package ``name`` (a package: every module under it)."""
    path = Path(importlib.import_module(name).__file__)
    if path.name != "__init__.py":
        return [path]
    return [f for f in path.parent.rglob("*.py") if "__pycache__" not in f.parts]


def source_files(target):
    """The files whose content defines the model behind ``target``: the packages of
    :data:`SOURCES` for a built-in model, else the modules and packages the model names in its
    ``sources`` attribute, else the module's top-level package (or its file) and, for a package of
    the project, the packages it stands on (:data:`LAYERS`)."""
    names = SOURCES.get(target) or getattr(load(target), "sources", None)
    if not names:
        top = target.partition(":")[0].split(".")[0]
        names = LAYERS[LAYERS.index(top):] if top in LAYERS else (top,)
    return sorted({f for name in names for f in _module_files(name)})


def model_version(name):
    """``PACKAGE_VERSION+src.HASH``: the installed package's version and the first 12 hex digits
    of the SHA-256 of the model's source files (names and contents)."""
    target = resolve(name)
    try:
        package = importlib.metadata.version("pulsecompact")
    except importlib.metadata.PackageNotFoundError:
        package = "unknown"
    h = hashlib.sha256()
    for f in source_files(target):
        h.update(f.name.encode() + b"\0" + f.read_bytes() + b"\0")
    return f"{package}+src.{h.hexdigest()[:12]}"


def warmup(target, scene):
    """Run the model's ``warmup`` (if it has one) in this process; errors are the cases' business."""
    f = getattr(load(target), "warmup", None)
    if f is not None:
        try:
            f(scene)
        except Exception:
            pass


def batches(target):
    """Whether the model behind ``target`` runs many cases faster together (``batch``)."""
    return getattr(load(target), "batch", None) is not None


def run_chunk(target, scene_dicts, started=None):
    """Worker: :func:`run_case` for each scene of ``scene_dicts`` (through the model's ``batch``
    function, if it has one); returns the list of outcomes. ``started(i)`` is called as the
    ``i``-th case starts."""
    model = load(target)
    f = model.batch() if getattr(model, "batch", None) is not None else model
    out = []
    for i, d in enumerate(scene_dicts):
        if started is not None:
            started(i)
        out.append(run_case(target, d, f))
    return out


def run_case(target, scene_dict, f=None):
    """Worker: validate the scene, run the model, return a plain outcome dict.

    ``{"status": "ok"|"failed", "results": JSON text or None, "error": one line or None,
    "traceback": text or None, "runtime_s": float}``. Exceptions of the model become a failed
    outcome; KeyboardInterrupt passes through (the sweep is being interrupted).
    """
    from fem.settings import scene_from_dict

    t0 = time.perf_counter()
    try:
        scene = scene_from_dict(scene_dict)
        results = (f or load(target))(scene)
        if not isinstance(results, dict):
            raise TypeError(f"model returned {type(results).__name__}, expected a dict")
        text = dumps(results, sort_keys=True, nulls="nan")  # strict JSON; NaN a missing value
        return {"status": "ok", "results": text, "error": None, "traceback": None,
                "runtime_s": time.perf_counter() - t0}
    except (Exception, SystemExit) as err:
        return {"status": "failed", "results": None, "error": f"{type(err).__name__}: {err}",
                "traceback": traceback.format_exc(), "runtime_s": time.perf_counter() - t0}
