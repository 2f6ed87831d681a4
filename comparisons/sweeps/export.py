"""``sweep-export``: a store's cases as CSV (:func:`export_csv`), never over the store itself
(:func:`check_export_target`)."""
import csv
import json
from pathlib import Path

from base import outputs
from base.errors import InputError
from base.provenance import cell
from base.units import DIMENSION, HUMAN, to_human

from .store import StoreError

META = ["model", "status", "error", "runtime_s", "attempts", "model_version", "scene_hash", "case_key"]


def _sort_key(axis_cols):
    def key(row):
        vals = []
        for c in axis_cols:
            v = row["inputs"]["axes"].get(c)
            vals.append((0, v, "") if isinstance(v, (int, float)) and not isinstance(v, bool)
                        else (1, 0, json.dumps(v)))
        return (row["model"], vals)
    return key


#: result keys with a dimension, the models' and the studies' (``sweep-export --units human`` shows
#: them in base.units.HUMAN, header "key [unit]"; ``sweep-plot`` labels its axes with them)
RESULT_DIMENSION = {"rho_end": "density", "t_end": "time", "t_compacted": "time", "max_tension": "pressure",
                    **dict.fromkeys(("rho_loaded", "lumped_rho_end", "fem_rho_end", "fem_rho_err",
                                     "fem_rho_coarse", "fem_rho_fine"), "density"),
                    "gap_rod": "length", "gap_shell": "length", "amplitude": "pressure", "p_m0": "pressure"}


def _human(dimension):
    """(header suffix, function SI value -> human value) of a column."""
    if dimension is None:
        return "", lambda v: v
    return f" [{HUMAN[dimension]}]", lambda v: (
        to_human(v, dimension) if isinstance(v, (int, float)) and not isinstance(v, bool) else v)


def spec_inputs(spec):
    """``{what: path}`` of the files a spec makes a command read: the spec, its base scene and the
    pulse trace either names (``pulse.file``: relative to the scene file, or to the spec for its
    inline ``[scene.pulse]``) (:func:`base.outputs.check_not_input`); empty without a spec."""
    if spec is None:
        return {}
    import tomllib

    from lumped.scene import read_toml

    out = {"the spec": spec}
    try:
        with open(spec, "rb") as f:
            data = tomllib.load(f)
    except (OSError, ValueError):
        return out  # the spec's own loader says what is wrong with it
    base = data.get("base")
    scenes = [(Path(spec).parent, data.get("scene"))]
    if isinstance(base, str) and base.strip():
        out["the spec's base scene"] = Path(spec).parent / base
        try:
            scenes.append((Path(spec).parent, read_toml(Path(spec).parent / base)))
        except ValueError:
            pass  # the spec's own loader says what is wrong with its base scene
    for where, scene in scenes:
        pulse = scene.get("pulse") if isinstance(scene, dict) else None
        trace = pulse.get("file") if isinstance(pulse, dict) else None
        if isinstance(trace, str) and trace:
            out.setdefault("the spec's pulse trace", where / trace)
    return out


def check_export_target(out, store_path, force=False, spec=None):
    """Refuse to write an export over what it reads, ever: its own store (or the store's WAL/journal
    files), its spec and the spec's base scene; and over any other SQLite file unless ``force``
    (:func:`base.outputs.output_file`). Returns the output as a Path."""
    try:
        inputs = {"the store being exported": store_path, **spec_inputs(spec)}
        return outputs.output_file(out, "--csv", inputs=inputs, sqlite_ok=force)
    except InputError as err:
        hint = "; or --force to replace it" if "SQLite" in str(err) and not force else ""
        raise StoreError(f"{err}{hint}") from None


def export_csv(store, out, model=None, cases=None, units="si", force=False, warn=None):
    """Write the store (or the given ``cases`` of a spec, in spec order) as CSV; returns the row count.

    Columns: one per axis, the meta columns, one per result key. Values in SI (``units="si"``,
    the store's) or, with ``units="human"``, lengths in mm, times in us, pressures in GPa and
    densities in g/cm^3 where the key is known to have that dimension (header ``key [unit]``).
    Floats are written with ``repr`` (exact round trip); lists, tables and booleans as JSON;
    missing values empty. ``out`` is written beside and moved into place (never half a file), never
    over the store itself, nor over another SQLite file unless ``force``. Damaged rows are left out
    (:meth:`comparisons.sweeps.store.Store.rows`), and ``warn(line)`` is told of them.
    """
    check_export_target(out, store.path, force)
    if units not in ("si", "human"):
        raise StoreError(f"units must be 'si' or 'human' (got {units!r})")
    rows = store.rows(model)
    if warn is not None and store.damage_note():
        warn(store.damage_note())
    if cases is not None:
        order = {(c.key, c.scene_hash): c.index for c in cases}
        rows = sorted((r for r in rows if (r["case_key"], r["scene_hash"]) in order),
                      key=lambda r: (r["model"], order[(r["case_key"], r["scene_hash"])]))
    axis_cols, result_cols = [], []
    for r in rows:
        for k in r["inputs"]["axes"]:
            if k not in axis_cols:
                axis_cols.append(k)
        for k in r["results"] or {}:
            if k not in result_cols:
                result_cols.append(k)
    if cases is None:
        rows.sort(key=_sort_key(axis_cols))
    taken = set(axis_cols) | set(META)
    result_names = [f"result.{k}" if k in taken else k for k in result_cols]
    human = units == "human"
    ax = [_human(DIMENSION.get(k) if human else None) for k in axis_cols]
    rs = [_human(RESULT_DIMENSION.get(k) if human else None) for k in result_cols]
    with outputs.staged(out) as tmp, open(tmp, "w", newline="") as f:  # whole or not at all
        _write_rows(csv.writer(f), rows, axis_cols, result_cols, result_names, ax, rs)
    return len(rows)


def _write_rows(w, rows, axis_cols, result_cols, result_names, ax, rs):
    w.writerow([k + u for k, (u, _) in zip(axis_cols, ax, strict=True)] + META
               + [k + u for k, (u, _) in zip(result_names, rs, strict=True)])
    for r in rows:
        res = r["results"] or {}
        w.writerow([cell(conv(r["inputs"]["axes"].get(k)))
                    for k, (_, conv) in zip(axis_cols, ax, strict=True)]
                   + [cell(r[k]) for k in META]
                   + [cell(conv(res.get(k))) for k, (_, conv) in zip(result_cols, rs, strict=True)])
