"""``python -m comparisons sweep-plot STORE --x KEY [--y KEY] [--color KEY] --z RESULT --out FILE.png``.

A line plot of a stored result over one axis key (one line per value of ``--color``), or, with
``--y``, a filled map with contours over two. Keys are the sweep's axis keys or any dotted key of
the stored scene (``pulse.period``, ``geometry.rod_radius``, ``powder.name``); ``--z`` is a key of
the stored results (``rho_end``, ``rel_diff``, ...). ``--where KEY=VALUE`` keeps only the cases
with that value (repeatable; values in SI as stored, or a name). Axes in human units (mm, us, GPa,
g/cm^3) where the key's dimension is known. Failed cases are drawn as grey crosses on maps.

:func:`points`, :func:`plot_line` and :func:`plot_map` are the Python side; the validity map
(:mod:`comparisons.atlas.cli`) draws its maps with them.
"""
import math

import numpy as np

from base import outputs
from base.checks import Number

from ..errors import BadInput
from . import export

NAMES = {"pulse.period": "T", "pulse.amplitude": "p_m", "geometry.rod_radius": "r_m",
         "geometry.powder_radius": "R0", "geometry.shell_radius": "R_c0", "powder.name": "powder",
         "pulse.decrement": "decrement", "pulse.scale": "scale"}
SUFFIXES = (".png", ".pdf", ".svg")


def dimension(key):
    from base.units import DIMENSION

    return DIMENSION.get(key) or export.RESULT_DIMENSION.get(key)


def unit_of(key):
    """(human unit, its SI factor) of ``key``, or (None, 1.0) (base.units: one table)."""
    from base.units import HUMAN, UNITS

    dim = dimension(key)
    return (HUMAN[dim], UNITS[dim][HUMAN[dim]]) if dim else (None, 1.0)


def label(key):
    unit = unit_of(key)[0]
    name = NAMES.get(key, key)
    return f"{name} ({unit})" if unit else name


def human(key, values):
    """Values of ``key`` (SI) in human units (numbers only)."""
    return np.asarray(values, dtype=float) / unit_of(key)[1]


def _lookup(inputs, key):
    axes = inputs.get("axes", {})
    if key in axes:
        return axes[key]
    node = inputs.get("scene", {})
    for part in key.split("."):
        if not isinstance(node, dict) or part not in node:
            return None
        node = node[part]
    return node


def points(store_path, keys, z, model=None, where=None, case_keys=None, warn=None):
    """``[(values of keys, z value or nan, status)]`` of the stored cases (``where``: {key: value};
    ``case_keys``: only the cases with these keys); damaged rows are left out, and ``warn(line)``
    is told of them (:meth:`comparisons.sweeps.store.Store.rows`)."""
    from .store import Store

    with Store(store_path, create=False) as st:
        rows = st.rows(model)
        if warn is not None and st.damage_note():
            warn(st.damage_note())
    if case_keys is not None:
        rows = [r for r in rows if r["case_key"] in case_keys]
    if not rows:
        raise BadInput(f"store '{store_path}' holds no cases" + (f" of model '{model}'" if model else ""))
    where = where or {}
    axes_seen = sorted({k for r in rows for k in r["inputs"].get("axes", {})})
    for k in list(keys) + list(where):
        if all(_lookup(r["inputs"], k) is None for r in rows):
            raise BadInput(f"key '{k}' is neither an axis nor a scene key of the stored cases; "
                           f"axes: {', '.join(axes_seen) or 'none'}")
    results_seen = sorted({k for r in rows for k in (r["results"] or {})})
    if results_seen and z not in results_seen:
        raise BadInput(f"result '{z}' is not stored; results: {', '.join(results_seen)}")
    out = []
    for r in rows:
        inp = r["inputs"]
        if any(not _same(_lookup(inp, k), v) for k, v in where.items()):
            continue
        vals = tuple(_lookup(inp, k) for k in keys)
        zv = (r["results"] or {}).get(z)
        if r["status"] == "ok" and zv is not None and not _is_number(zv):
            numeric = [k for k in results_seen if any(_is_number((x["results"] or {}).get(k)) for x in rows)]
            raise BadInput(f"result '{z}' is not a number (e.g. {zv!r}): sweep-plot draws numbers; numeric "
                           f"results: {', '.join(numeric) or 'none'}")
        out.append((vals, float(zv) if _is_number(zv) and r["status"] == "ok" else math.nan, r["status"]))
    if not out:
        raise BadInput("no stored case matches " + ", ".join(f"{k}={v}" for k, v in where.items()))
    return out


def _is_number(v):
    return isinstance(v, (int, float)) and not isinstance(v, bool)


def check_numeric(pts, keys, names):
    """Refuse (:class:`BadInput`) an axis key whose values are not numbers (a name, a table): it can
    split the cases (``--color``, ``--where``) but not be an axis."""
    for i, (key, name) in enumerate(zip(keys, names, strict=True)):
        bad = next((vals[i] for vals, _, _ in pts if not _is_number(vals[i])), None)
        if bad is not None:
            raise BadInput(f"{name} '{key}' is not numeric (e.g. {bad!r}): an axis takes numbers; such a key "
                           f"can split the cases: --color {key} (line plots) or --where {key}=VALUE")


def _same(a, b):
    if isinstance(a, (int, float)) and isinstance(b, (int, float)) and not isinstance(a, bool):
        return math.isclose(a, b, rel_tol=1e-9, abs_tol=0.0)
    return a == b


def _is_log(v):
    v = np.unique(np.asarray(v, dtype=float))
    if v.size < 3 or np.any(v <= 0):
        return False
    r = v[1:] / v[:-1]
    return bool((r.max() / r.min() < 1.25 and r.min() > 1.3) or v.max() / v.min() > 20)


def _unique_per(pts, n_keys, what):
    seen = {}
    for vals, z, st in pts:
        k = vals[:n_keys]
        if k in seen:
            raise BadInput(f"several cases at the same {what} {k}: fix the other axes with --where KEY=VALUE"
                           + (" or use --color KEY" if n_keys == 1 else ""))
        seen[k] = (z, st)
    return seen


def plot_line(ax, pts, x, z, color=None, fmt="o-"):
    """Line(s) of ``z`` over ``x`` on ``ax``; ``pts`` from :func:`points` with keys ``(x, color)``."""
    groups = {}
    for vals, zv, st in pts:
        groups.setdefault(vals[1] if color else None, []).append((vals[0], zv, st))
    for i, (g, rows) in enumerate(sorted(groups.items(), key=lambda kv: str(kv[0]))):
        _unique_per([((xv,), zv, st) for xv, zv, st in rows], 1, x)
        rows.sort(key=lambda r: r[0])
        xs = human(x, [r[0] for r in rows])
        zs = human(z, [r[1] for r in rows])
        lab = None if g is None else f"{NAMES.get(color, color)} = " + (
            f"{human(color, [g])[0]:g}" if isinstance(g, (int, float)) else str(g))
        ax.plot(xs, zs, fmt, color=f"C{i}", label=lab)
    if _is_log([v[0] for v, _, _ in pts]):
        ax.set_xscale("log")
    ax.set_xlabel(label(x))
    ax.set_ylabel(label(z))
    ax.grid(alpha=0.3)
    if color:
        ax.legend(fontsize=8)


def grid(pts, x="x", y="y"):
    """(sorted x values, sorted y values, Z[len(ys), len(xs)]) of map points (nan where missing)."""
    cell = _unique_per(pts, 2, f"({x}, {y})")
    xs = sorted({k[0] for k in cell})
    ys = sorted({k[1] for k in cell})
    Z = np.full((len(ys), len(xs)), np.nan)
    for (xv, yv), (zv, _status) in cell.items():
        Z[ys.index(yv), xs.index(xv)] = zv
    return xs, ys, Z


def plot_map(ax, pts, x, y, z, contours=None, cmap=None, center=None, clim=None, percent=None):
    """Filled map of ``z`` over ``(x, y)`` with contour lines at ``contours`` (values of z, SI);
    ``center``: a diverging colour map centred there (e.g. 0 for a signed difference);
    ``percent``: contour labels in per cent (default: for a centred map).
    Returns the filled contour set (for a colour bar)."""
    import matplotlib.colors as mcolors

    xs, ys, Z = grid(pts, x, y)
    X, Y = human(x, xs), human(y, ys)
    Zh = human(z, Z)
    finite = Zh[np.isfinite(Zh)]
    if finite.size == 0:
        raise BadInput(f"no finite value of '{z}' to map")
    lo, hi = (clim if clim is not None else (float(finite.min()), float(finite.max())))
    norm = None
    if center is not None:
        m = max(abs(lo - center), abs(hi - center), 1e-12)
        lo, hi = center - m, center + m
        cmap = cmap or "RdBu_r"
        norm = mcolors.TwoSlopeNorm(vcenter=center, vmin=lo, vmax=hi)
    if hi <= lo:
        hi = lo + max(abs(lo), 1.0) * 1e-6
    levels = np.linspace(lo, hi, 21)
    on_grid = len(xs) >= 2 and len(ys) >= 2
    if on_grid:
        cs = ax.contourf(X, Y, np.ma.masked_invalid(Zh), levels=levels, cmap=cmap or "viridis", norm=norm,
                         extend="both")
        if contours:
            cl = ax.contour(X, Y, np.ma.masked_invalid(Zh), levels=sorted(human(z, contours)), colors="k",
                            linewidths=[1.6 if abs(c) == min(abs(np.asarray(contours))) else 0.9 for c in
                                        sorted(contours)])
            pct = center is not None if percent is None else percent
            ax.clabel(cl, fmt=(lambda v: f"{v:+.0%}") if pct else (lambda v: f"{v:g}"), fontsize=7)
    else:
        cs = ax.scatter(*np.meshgrid(X, Y), c=Zh, cmap=cmap or "viridis", norm=norm, s=80)
    XX, YY = np.meshgrid(X, Y)
    ok = np.isfinite(Zh)
    ax.plot(XX[ok], YY[ok], "k.", ms=2)
    if (~ok).any():
        ax.plot(XX[~ok], YY[~ok], "x", color="0.4", ms=6, label="failed")
    if _is_log(xs):
        ax.set_xscale("log")
    if _is_log(ys):
        ax.set_yscale("log")
    ax.set_xlabel(label(x))
    ax.set_ylabel(label(y))
    return cs


#: A contour level of a map (``sweep-plot --contours``, :func:`sweep_plot`'s ``contours``).
CONTOUR = Number("contour level")


def parse_contours(text):
    """``--contours V1,V2,...``: the argument's type (each a finite number)."""
    import argparse

    out = []
    for part in str(text).split(","):
        try:
            out.append(CONTOUR.arg(part.strip()))
        except argparse.ArgumentTypeError as err:
            raise argparse.ArgumentTypeError(f"numbers separated by commas: {err}") from None
    return out


def parse_where(items):
    from lumped.scene import SceneError, parse_overrides

    try:
        return parse_overrides(items)
    except SceneError as err:
        raise BadInput(str(err).replace("--set", "--where")) from None


def sweep_plot(store, x, z, out, y=None, color=None, model=None, where=None, contours=None, title=None,
               warn=None):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    if contours is not None:
        contours = [CONTOUR.read(c, error=BadInput) for c in contours]
    out = outputs.output_file(out, "--out", SUFFIXES, inputs={"the store being plotted": store})
    if y is not None and color is not None:
        raise BadInput("--color applies to line plots (without --y)")
    keys = (x, y) if y else ((x, color) if color else (x,))
    pts = points(store, keys, z, model, where, warn=warn)
    check_numeric(pts, (x, y) if y else (x,), ("--x", "--y") if y else ("--x",))
    fig, ax = plt.subplots(figsize=(6.4, 4.6))
    if y:
        cs = plot_map(ax, pts, x, y, z, contours=contours)
        fig.colorbar(cs, ax=ax, label=label(z))
    else:
        plot_line(ax, pts, x, z, color)
    filt = ", ".join(f"{k} = {v}" for k, v in (where or {}).items())
    ax.set_title(title or (f"{z}" + (f" ({filt})" if filt else "")), fontsize=9)
    fig.tight_layout()
    try:
        outputs.save_figure(fig, out, "sweep-plot", dpi=120)  # whole or not at all
    finally:
        plt.close(fig)
    return len(pts)
