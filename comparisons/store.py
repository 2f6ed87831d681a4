"""The SQLite store of a sweep: one row per finished case, committed as soon as it finishes.

Only the process driving the sweep writes (workers return outcomes to it), so a killed worker or a
killed driver can lose only cases that were not finished; a case's row is one transaction.
A row is identified by ``(model, case_key, scene_hash)``: re-running the same spec finds it, while a
changed base scene gives new hashes and so new rows (old rows stay, see ``export_csv(spec=...)``).
"""
import csv
import datetime
import json
import sqlite3
from pathlib import Path

SCHEMA_VERSION = 1

SCHEMA = """
CREATE TABLE IF NOT EXISTS runs (
    run_id      INTEGER PRIMARY KEY,
    started     TEXT NOT NULL,          -- UTC ISO time
    finished    TEXT,
    spec        TEXT,                   -- spec file path
    model       TEXT NOT NULL,
    backend     TEXT NOT NULL,          -- 'processes:N' or 'dask:ADDRESS'
    n_cases     INTEGER NOT NULL,
    outcome     TEXT                    -- 'complete', 'interrupted', 'error: ...' (NULL: still running or killed)
);
CREATE TABLE IF NOT EXISTS cases (
    id          INTEGER PRIMARY KEY,
    model       TEXT NOT NULL,          -- name given to --model
    case_key    TEXT NOT NULL,          -- canonical JSON of the case's axis values (SI)
    scene_hash  TEXT NOT NULL,          -- Scene.hash() of the resolved scene ('raw-...' if invalid)
    inputs      TEXT NOT NULL,          -- JSON {"axes": {...}, "scene": full resolved scene}
    results     TEXT,                   -- JSON of the model's results (SI); NULL if failed
    status      TEXT NOT NULL CHECK (status IN ('ok', 'failed')),
    error       TEXT,                   -- 'ExceptionType: message' if failed
    traceback   TEXT,
    runtime_s   REAL,                   -- wall time of the model call in its worker
    attempts    INTEGER NOT NULL DEFAULT 1,
    run_id      INTEGER REFERENCES runs(run_id),
    finished    TEXT NOT NULL,          -- UTC ISO time the row was written
    UNIQUE (model, case_key, scene_hash)
);
"""


class StoreError(ValueError):
    """The store file cannot be used."""


def _now():
    return datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds")


class Store:
    def __init__(self, path, create=True):
        self.path = Path(path)
        if not create and not self.path.is_file():
            raise StoreError(f"store '{self.path}' not found")
        if create and not self.path.parent.is_dir():
            raise StoreError(f"cannot create store '{self.path}': directory '{self.path.parent}' does not exist")
        try:
            self.db = sqlite3.connect(self.path, timeout=60.0)
            version = self.db.execute("PRAGMA user_version").fetchone()[0]
            tables = {r[0] for r in self.db.execute("SELECT name FROM sqlite_master WHERE type='table'")}
        except sqlite3.DatabaseError as err:
            raise StoreError(f"'{self.path}' is not a usable SQLite store: {err}") from None
        if tables and "cases" not in tables:
            raise StoreError(f"'{self.path}' is an SQLite file but not a sweep store (tables: {', '.join(sorted(tables))})")
        if "cases" in tables and version != SCHEMA_VERSION:
            raise StoreError(f"store '{self.path}' has schema version {version}, this code reads {SCHEMA_VERSION}")
        if not tables:
            if not create:
                raise StoreError(f"'{self.path}' is an empty file, not a sweep store")
            with self.db:
                self.db.executescript(SCHEMA)
                self.db.execute(f"PRAGMA user_version = {SCHEMA_VERSION}")
        try:
            # WAL with synchronous=NORMAL: a committed row survives the process being killed at any
            # point (only an OS crash or power loss could drop the last commits), and a commit costs
            # no fsync, which matters for sweeps of millisecond cases
            if self.db.execute("PRAGMA journal_mode = WAL").fetchone()[0] == "wal":
                self.db.execute("PRAGMA synchronous = NORMAL")
        except sqlite3.OperationalError:
            pass  # e.g. a file system without shared memory: keep the rollback journal

    def close(self):
        self.db.close()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    # -- runs ---------------------------------------------------------------------------------
    def start_run(self, spec, model, backend, n_cases):
        with self.db:
            cur = self.db.execute("INSERT INTO runs (started, spec, model, backend, n_cases) VALUES (?, ?, ?, ?, ?)",
                                  (_now(), spec, model, backend, n_cases))
        return cur.lastrowid

    def finish_run(self, run_id, outcome):
        with self.db:
            self.db.execute("UPDATE runs SET finished = ?, outcome = ? WHERE run_id = ?", (_now(), outcome, run_id))

    # -- cases --------------------------------------------------------------------------------
    def statuses(self, model):
        """{(case_key, scene_hash): status} of the stored cases of ``model``."""
        rows = self.db.execute("SELECT case_key, scene_hash, status FROM cases WHERE model = ?", (model,))
        return {(k, h): s for k, h, s in rows}

    def record(self, model, case, outcome, run_id=None):
        """Write one finished case (replacing a failed row of the same case) and commit."""
        with self.db:
            self.db.execute(
                """INSERT INTO cases (model, case_key, scene_hash, inputs, results, status, error, traceback,
                                      runtime_s, run_id, finished)
                   VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?)
                   ON CONFLICT (model, case_key, scene_hash) DO UPDATE SET
                       inputs = excluded.inputs, results = excluded.results, status = excluded.status,
                       error = excluded.error, traceback = excluded.traceback, runtime_s = excluded.runtime_s,
                       attempts = cases.attempts + 1, run_id = excluded.run_id, finished = excluded.finished""",
                (model, case.key, case.scene_hash, json.dumps(case.inputs), outcome["results"],
                 outcome["status"], outcome["error"], outcome.get("traceback"), outcome["runtime_s"],
                 run_id, _now()))

    def rows(self, model=None):
        """Stored cases as dicts (inputs and results decoded), in insertion order."""
        q = ("SELECT id, model, case_key, scene_hash, inputs, results, status, error, runtime_s, attempts, "
             "run_id, finished FROM cases")
        args = ()
        if model is not None:
            q, args = q + " WHERE model = ?", (model,)
        cols = ["id", "model", "case_key", "scene_hash", "inputs", "results", "status", "error", "runtime_s",
                "attempts", "run_id", "finished"]
        out = []
        for r in self.db.execute(q + " ORDER BY id", args):
            d = dict(zip(cols, r))
            d["inputs"] = json.loads(d["inputs"])
            d["results"] = None if d["results"] is None else json.loads(d["results"])
            out.append(d)
        return out


# -- CSV export ---------------------------------------------------------------------------------
META = ["model", "status", "error", "runtime_s", "attempts", "scene_hash", "case_key"]


def _cell(v):
    if v is None:
        return ""
    if isinstance(v, str):
        return v
    if isinstance(v, float):
        return repr(v)  # shortest repr: reads back to the same float
    return json.dumps(v)  # ints, bools, lists, tables


def _sort_key(axis_cols):
    def key(row):
        vals = []
        for c in axis_cols:
            v = row["inputs"]["axes"].get(c)
            vals.append((0, v, "") if isinstance(v, (int, float)) and not isinstance(v, bool)
                        else (1, 0, json.dumps(v)))
        return (row["model"], vals)
    return key


# human units of the export (--units human): SI value / factor, header "key [unit]"
HUMAN = {"length": ("mm", 1e-3), "time": ("us", 1e-6), "pressure": ("GPa", 1e9), "density": ("g/cm^3", 1e3)}
RESULT_DIMENSION = {"rho_end": "density", "t_end": "time", "max_tension": "pressure"}


def _human(dimension):
    """(header suffix, function SI value -> human value) of a column."""
    if dimension is None:
        return "", lambda v: v
    unit, factor = HUMAN[dimension]
    return f" [{unit}]", lambda v: float(f"{v / factor:.15g}") if isinstance(v, (int, float)) and not isinstance(v, bool) else v


def export_csv(store, out, model=None, cases=None, units="si"):
    """Write the store (or the given ``cases`` of a spec, in spec order) as CSV; returns the row count.

    Columns: one per axis, the meta columns, one per result key. Values in SI (``units="si"``,
    the store's) or, with ``units="human"``, lengths in mm, times in us, pressures in GPa and
    densities in g/cm^3 where the key is known to have that dimension (header ``key [unit]``).
    Floats are written with ``repr`` (exact round trip); lists, tables and booleans as JSON;
    missing values empty.
    """
    from .spec import DIMENSION

    if units not in ("si", "human"):
        raise StoreError(f"units must be 'si' or 'human' (got {units!r})")
    rows = store.rows(model)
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
    with open(out, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow([k + u for k, (u, _) in zip(axis_cols, ax)] + META
                   + [k + u for k, (u, _) in zip(result_names, rs)])
        for r in rows:
            res = r["results"] or {}
            w.writerow([_cell(conv(r["inputs"]["axes"].get(k))) for k, (_, conv) in zip(axis_cols, ax)]
                       + [_cell(r[k]) for k in META]
                       + [_cell(conv(res.get(k))) for k, (_, conv) in zip(result_cols, rs)])
    return len(rows)
