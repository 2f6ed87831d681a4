"""The one JSON writer of every result: strict JSON, a non-finite number refused."""
import json
import math

from .errors import RunFailed


def _non_finite(obj, path="result"):
    """The path (``result['key'][2]``) of the first non-finite float in ``obj``, or None."""
    if isinstance(obj, float):
        return None if math.isfinite(obj) else f"{path} = {obj!r}"
    if isinstance(obj, dict):
        items = obj.items()
    elif isinstance(obj, (list, tuple)):
        items = enumerate(obj)
    else:
        return None
    for k, v in items:
        where = _non_finite(v, f"{path}[{k!r}]")
        if where is not None:
            return where
    return None


def _to_none(obj, test):
    if isinstance(obj, float) and test(obj):
        return None
    if isinstance(obj, dict):
        return {k: _to_none(v, test) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_to_none(v, test) for v in obj]
    return obj


def dumps(obj, *, nulls="none", default=None, **kw):
    """The one JSON writer of every result (``--json``, ``summary.json``, the stores, the CSVs'
    provenance): strict JSON (``allow_nan=False``; numpy scalars and arrays as numbers and lists).
    A non-finite number is a failed result: :class:`base.errors.RunFailed` naming where it is.
    ``nulls="nan"``: NaN marks a missing value (a study's table, e.g. a column of a failed case) and
    is written as ``null``, an infinity is still refused; ``nulls="all"``: every non-finite number
    is written as ``null`` (what a failed run leaves, metadata)."""
    def plain(o):
        if hasattr(o, "tolist"):  # numpy scalars and arrays
            return o.tolist()
        if default is not None:
            return default(o)
        raise TypeError(f"a value of type {type(o).__name__} is not JSON-serialisable")

    obj = json.loads(json.dumps(obj, default=plain))  # plain data (numpy values as floats), NaN kept
    if nulls != "none":
        obj = _to_none(obj, math.isnan if nulls == "nan" else (lambda v: not math.isfinite(v)))
    where = _non_finite(obj)
    if where is not None:
        raise RunFailed(f"a non-finite number in the result: {where} (refused: a result must be finite)")
    return json.dumps(obj, allow_nan=False, **kw)
