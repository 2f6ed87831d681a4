"""``sweep-export``: a store's cases as CSV (:func:`export_csv`), never over the store itself
(:func:`check_export_target`)."""
import csv
import json
import os
import tempfile
from pathlib import Path

from base import outputs
from base.provenance import cell
from base.units import DIMENSION, HUMAN, to_human

from .store import StoreError, is_sqlite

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


def check_export_target(out, store_path, force=False):
    """Refuse to write an export over its own store (or its WAL/journal files), ever, and over any
    other SQLite file unless ``force``."""
    out, store_path = outputs.output_file(out, "--csv"), Path(store_path)
    own = [store_path] + [store_path.with_name(store_path.name + s) for s in ("-wal", "-shm", "-journal")]
    if any(out.exists() and p.exists() and os.path.samefile(out, p) for p in own) or (
            out.resolve() in [p.resolve() for p in own]):
        raise StoreError(f"'{out}' is the store being exported (or one of its files): "
                         f"give another output file")
    if out.exists() and is_sqlite(out) and not force:
        raise StoreError(f"'{out}' is an SQLite file (a store?): not overwritten; give another output file, "
                         f"or --force to replace it")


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
    out = Path(out)
    fd, tmp = tempfile.mkstemp(prefix=f".{out.name}.", suffix=".part", dir=out.parent)
    try:
        with os.fdopen(fd, "w", newline="") as f:
            _write_rows(csv.writer(f), rows, axis_cols, result_cols, result_names, ax, rs)
        os.chmod(tmp, 0o666 & ~_umask())
        os.replace(tmp, out)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    return len(rows)


def _umask():
    mask = os.umask(0)
    os.umask(mask)
    return mask


def _write_rows(w, rows, axis_cols, result_cols, result_names, ax, rs):
    w.writerow([k + u for k, (u, _) in zip(axis_cols, ax, strict=True)] + META
               + [k + u for k, (u, _) in zip(result_names, rs, strict=True)])
    for r in rows:
        res = r["results"] or {}
        w.writerow([cell(conv(r["inputs"]["axes"].get(k)))
                    for k, (_, conv) in zip(axis_cols, ax, strict=True)]
                   + [cell(r[k]) for k in META]
                   + [cell(conv(res.get(k))) for k, (_, conv) in zip(result_cols, rs, strict=True)])
