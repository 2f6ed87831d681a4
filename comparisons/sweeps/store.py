"""The SQLite store of a sweep: one row per finished case.

Only the processes driving sweeps write (workers return outcomes to them). Finished cases are
committed in batches, a transaction at least every ~0.1 s (:data:`comparisons.sweeps.runner.FLUSH_S`), so
a killed driver loses at most the cases in flight and those of the last fraction of a second; a
killed worker loses nothing stored. A row is identified by ``(model, case_key, scene_hash)``:
re-running the same spec finds it, a changed base scene gives new hashes and so new rows (old rows
stay, see ``export_csv(cases=...)``). Each row records the model's version (package version and a
hash of the model's sources); a store refuses results of another version unless asked.

Several sweeps may run on one store at once: before a case is run, its driver claims it (table
``claims``, one transaction per batch of cases); a case claimed by a live sweep is left to it.
A claim dies with its run: when the run ends, when its process is gone (same host), or when its
heartbeat is older than :data:`STALE_S`.
"""
import contextlib
import datetime
import json
import os
import socket
import sqlite3
import time
from pathlib import Path

from base import outputs
from base.errors import InputError, WriteFailed

from .schema import MIGRATE_1_2, SCHEMA, SCHEMA_VERSION

STALE_S = 60.0  # a run whose heartbeat is older than this is dead (its claims are free)

#: What a store path may not be: SQLite's in-memory and temporary databases keep nothing.
NOT_PERSISTENT = (":memory:",)


class StoreError(InputError):
    """The store file cannot be used (or would be misused)."""


def _now():
    return datetime.datetime.now(datetime.UTC).isoformat(timespec="seconds")


is_sqlite = outputs.is_sqlite  # a regular file that starts as SQLite does (never reads a terminal)


def check_store_path(path, name="store"):
    """Refuse (:class:`StoreError`) a store path that does not name a file that persists: empty (an
    unset variable), SQLite's ``:memory:``, a ``file:`` URI (``file:u.sqlite?mode=memory``: the
    tool opens plain paths only), a path ending in a separator, a symbolic link loop. Returns it as
    a Path."""
    text = "" if path is None else str(path)
    if not text.strip():
        raise StoreError(f"the {name} path is empty (an unset variable?): give a file name")
    if text in NOT_PERSISTENT or text.lower().startswith("file:"):
        raise StoreError(f"{name} '{text}' is not a file: a store must persist on disk (SQLite's "
                         f"in-memory databases and URIs are refused); give a file name such as "
                         f"out/sweep.sqlite")
    if text.endswith(("/", os.sep)):
        raise StoreError(f"{name} '{text}' ends with '/': a store is a file, not a directory; give a "
                         f"file name (e.g. {text.rstrip('/' + os.sep) or 'store'}.sqlite)")
    if Path(text).is_dir():
        raise StoreError(f"{name} '{text}' is a directory, not a file")
    try:
        outputs.resolve(text, name)
    except InputError as err:
        raise StoreError(str(err)) from None
    return Path(text)


def store_arg(text):
    """argparse type of every ``--store``: :func:`check_store_path` while the arguments are parsed
    (before a command creates anything)."""
    import argparse

    try:
        path = check_store_path(text, "store")
        if path.is_file() and path.stat().st_size > 0 and not is_sqlite(path):
            raise StoreError(f"store '{text}' is a file that is not an SQLite store (a scene, a spec?): "
                             f"give a new file or a store written by 'sweep'")
    except StoreError as err:
        raise argparse.ArgumentTypeError(str(err)) from None
    return str(path)


def _full(err):
    """Whether an SQLite error is a write that failed: the disk full (``SQLITE_FULL``), or an I/O
    error writing (``SQLITE_IOERR_*``: what SQLite makes of ``EFBIG``, the file-size limit)."""
    name = getattr(err, "sqlite_errorname", "") or ""
    return (getattr(err, "sqlite_errorcode", None) == sqlite3.SQLITE_FULL or name.startswith("SQLITE_IOERR")
            or "disk is full" in str(err) or "disk I/O error" in str(err))


def _uri(path, **query):
    """The SQLite URI of a plain file path (``mode=ro``, ``immutable=1``, ...)."""
    from urllib.parse import quote

    return f"file:{quote(str(Path(path).absolute()))}?" + "&".join(f"{k}={v}" for k, v in query.items())


def _wal_mode(path):
    """Whether the database file ``path`` is in WAL mode (its header's read/write versions are 2)."""
    try:
        with open(path, "rb") as f:
            head = f.read(20)
    except OSError:
        return False
    return len(head) == 20 and head[18] == 2 and head[19] == 2


def pid_alive(pid):
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    try:  # a killed process not yet reaped by its parent is a zombie: dead
        return Path(f"/proc/{pid}/stat").read_text().rpartition(")")[2].split()[0] != "Z"
    except (OSError, IndexError):
        return True


class Store:
    """A sweep store. ``create``: create the file if it is missing (a sweep); else it must exist.
    ``readonly`` (default: ``not create``, what the readers use: export, plot, dry run): open it
    read-only, writing nothing beside it (no ``-wal``, ``-shm`` or journal file, no schema upgrade),
    so that a store in a read-only directory, a read-only store file, or another user's store
    can be read."""

    def __init__(self, path, create=True, readonly=None):
        self.path = check_store_path(path)
        self.readonly = (not create) if readonly is None else bool(readonly)
        if not create and not self.path.is_file():
            raise StoreError(f"store '{self.path}' not found")
        if create and not self.path.parent.is_dir():
            raise StoreError(f"cannot create store '{self.path}': directory '{self.path.parent}' "
                             f"does not exist")
        if not self.readonly:
            self._check_writable()
        self._made = not self.path.exists()
        try:
            # autocommit: every transaction below is explicit (BEGIN IMMEDIATE takes the write lock
            # before reading, so two drivers claiming cases at once wait for each other, in turn)
            self.db = self._connect_readonly() if self.readonly else sqlite3.connect(
                self.path, timeout=60.0, isolation_level=None)
        except sqlite3.DatabaseError as err:
            raise StoreError(f"'{self.path}' is not a usable SQLite store: {err}") from None
        try:
            self._check_integrity()
            version = self.db.execute("PRAGMA user_version").fetchone()[0]
            tables = {r[0] for r in self.db.execute("SELECT name FROM sqlite_master WHERE type='table'")}
        except BaseException:
            self.db.close()
            raise
        if tables and "cases" not in tables:
            self.db.close()
            raise StoreError(f"'{self.path}' is an SQLite file but not a sweep store "
                             f"(tables: {', '.join(sorted(tables))})")
        self.damaged = []  # (case id, case key, what is wrong) of the rows rows() skipped
        if "cases" in tables and version not in (1, SCHEMA_VERSION):
            raise StoreError(f"store '{self.path}' has schema version {version}, this code reads "
                             f"{SCHEMA_VERSION}")
        if not tables and not create:
            self.db.close()
            raise StoreError(f"'{self.path}' is an empty file, not a sweep store")
        self._tables, self._columns = tables, None
        if self.readonly:
            self._columns = {r[1] for r in self.db.execute("PRAGMA table_info(cases)")}
            if tables:  # a schema-1 store read as it is lacks model_version only (read as NULL)
                self._check_columns(allowed_missing={"model_version"} if version == 1 else set())
            return
        if version != SCHEMA_VERSION:
            try:
                with self.transaction():
                    if self.db.execute("PRAGMA user_version").fetchone()[0] == 1:  # (or upgraded meanwhile)
                        for stmt in MIGRATE_1_2.strip().splitlines():
                            self.db.execute(stmt)
                    for stmt in SCHEMA.split(";"):
                        if stmt.strip():
                            self.db.execute(stmt)
                    self.db.execute(f"PRAGMA user_version = {SCHEMA_VERSION}")
            except sqlite3.DatabaseError as err:
                self.db.close()
                what = "create" if not tables else f"upgrade (schema {version} to {SCHEMA_VERSION})"
                if _full(err):
                    self._remove_if_made()  # a store this run made is not left half made
                    raise WriteFailed(f"cannot {what} store '{self.path}': {err} (the disk full, or "
                                      f"the file-size limit?)") from None
                raise StoreError(f"cannot {what} store '{self.path}': {err}") from None
            except WriteFailed:
                self.db.close()
                self._remove_if_made()
                raise
        try:
            # WAL with synchronous=NORMAL: a committed row survives the process being killed at any
            # point (only an OS crash or power loss could drop the last commits), and a commit costs
            # no fsync
            if self.db.execute("PRAGMA journal_mode = WAL").fetchone()[0] == "wal":
                self.db.execute("PRAGMA synchronous = NORMAL")
        except sqlite3.OperationalError:
            pass  # e.g. a file system without shared memory: keep the rollback journal
        self._check_columns()

    def _check_columns(self, allowed_missing=frozenset()):
        """Refuse (:class:`StoreError`) a store whose ``cases`` table lacks a column of the schema
        (a column dropped by hand; ``allowed_missing``: the columns an older schema read as it is
        does not have): one line naming the store and the columns, before anything reads or writes
        a row."""
        have = {r[1] for r in self.db.execute("PRAGMA table_info(cases)")}
        missing = [c for c in CASE_COLUMNS if c not in have and c not in allowed_missing]
        if missing:
            self.db.close()
            raise StoreError(f"store '{self.path}' is damaged: its table 'cases' lacks the column(s) "
                             f"{', '.join(missing)}; it is not read or written: restore it from a copy, or "
                             f"start a new store")

    def _check_writable(self):
        """Refuse (:class:`StoreError`) to write a store that cannot be written (a read-only file,
        or one in a read-only directory, where SQLite keeps its journal) before anything is run."""
        parent = self.path.parent if str(self.path.parent) else Path(".")
        if self.path.exists() and not os.access(self.path, os.W_OK):
            what = "the file"
        elif not os.access(parent, os.W_OK | os.X_OK):
            what = "its directory"
        else:
            return
        raise StoreError(f"store '{self.path}' is read-only ({what} cannot be written) and a sweep writes "
                         f"its cases into it; sweep-export, sweep-plot and --dry-run read it as it is")

    def _remove_if_made(self):
        """Remove the store file (and SQLite's files beside it) if this object created it."""
        if self._made:
            for suffix in ("", *outputs.SQLITE_SIDECARS):
                Path(f"{self.path}{suffix}").unlink(missing_ok=True)

    def _connect_readonly(self):
        """A read-only connection that creates no file: a WAL store in use (its ``-wal`` file is
        there) is read as SQLite's readers do, sharing the writer's index (``mode=ro``); a store that
        no connection has open is read as it lies on disk (``immutable=1``: nothing to create, also
        in a read-only directory)."""
        wal = Path(f"{self.path}-wal")
        if wal.exists() or not _wal_mode(self.path):
            try:
                db = sqlite3.connect(_uri(self.path, mode="ro"), uri=True, timeout=60.0, isolation_level=None)
                db.execute("SELECT count(*) FROM sqlite_master").fetchone()
                return db
            except sqlite3.OperationalError as err:
                if wal.exists() and wal.stat().st_size > 0:
                    raise StoreError(f"store '{self.path}' has commits in '{wal.name}' that cannot be read "
                                     f"without write access to its directory ({err}): read it where it "
                                     f"can be written, or copy the store and its -wal file") from None
        return sqlite3.connect(_uri(self.path, mode="ro", immutable=1), uri=True, isolation_level=None)

    def _check_integrity(self):
        """Refuse (:class:`StoreError`) a file that is not SQLite or whose pages are damaged
        (``PRAGMA quick_check``: every page and record readable, in time linear in the file's
        size), before anything is written to it."""
        try:
            problems = [r[0] for r in self.db.execute("PRAGMA quick_check(5)")]
        except sqlite3.DatabaseError as err:
            raise StoreError(f"'{self.path}' is not a usable SQLite store: {err}") from None
        if problems != ["ok"]:
            first = " ".join(str(problems[0]).replace("*** in database main ***", "").split())
            raise StoreError(f"store '{self.path}' is damaged (SQLite quick_check: {first}); it is "
                             f"not read or written: restore it from a copy, or start a new store")

    def _column(self, name):
        """``name``, or ``NULL`` where a store of the first schema, read without its upgrade, lacks it."""
        return name if self._columns is None or name in self._columns else f"NULL AS {name}"

    def close(self):
        self.db.close()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    @contextlib.contextmanager
    def transaction(self):
        """One write transaction (the write lock is taken at its start). Whatever ends it early (an
        error, or a Ctrl-C or SIGTERM between any two of its statements, its BEGIN and COMMIT
        included) rolls it back, so that the store takes the next transaction: an interrupted sweep
        then records what it finished ("cannot start a transaction within a transaction", exit 1,
        had followed a signal between BEGIN and the body's first statement)."""
        try:
            self.db.execute("BEGIN IMMEDIATE")
            yield self.db
            self.db.execute("COMMIT")
        except BaseException as err:
            if self.db.in_transaction:
                with contextlib.suppress(sqlite3.Error):
                    self.db.execute("ROLLBACK")
            if not (isinstance(err, sqlite3.OperationalError) and _full(err)):
                raise
            raise WriteFailed(f"cannot write the store '{self.path}': {err} (the disk full, or the file-size "
                              f"limit?); what was committed before is kept: free some space and run the "
                              f"same command again to resume") from None

    # -- runs ---------------------------------------------------------------------------------
    def start_run(self, spec, model, backend, n_cases, model_version=None):
        with self.transaction():
            cur = self.db.execute(
                "INSERT INTO runs (started, spec, model, backend, n_cases, model_version, host, pid, "
                "heartbeat) VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?)",
                (_now(), spec, model, backend, n_cases, model_version, socket.gethostname(), os.getpid(),
                 time.time()))
        return cur.lastrowid

    def heartbeat(self, run_id):
        with self.transaction():
            self.db.execute("UPDATE runs SET heartbeat = ? WHERE run_id = ?", (time.time(), run_id))

    def finish_run(self, run_id, outcome):
        """Close a run and free the claims it still holds."""
        with self.transaction():
            self.db.execute("UPDATE runs SET finished = ?, outcome = ? WHERE run_id = ?",
                            (_now(), outcome, run_id))
            self.db.execute("DELETE FROM claims WHERE run_id = ?", (run_id,))

    def _run_alive(self, run_id, host):
        row = self.db.execute("SELECT outcome, host, pid, heartbeat FROM runs WHERE run_id = ?",
                              (run_id,)).fetchone()
        if row is None or row[0] is not None:
            return False
        _, run_host, pid, beat = row
        if beat is None or time.time() - beat > STALE_S:
            return False
        return run_host != host or pid is None or pid_alive(pid)

    # -- versions -----------------------------------------------------------------------------
    def versions(self, model):
        """{model_version: number of rows} of ``model`` (``None``: rows older than versions)."""
        version = self._column("model_version")
        rows = self.db.execute(f"SELECT {version}, count(*) FROM cases WHERE model = ? GROUP BY 1", (model,))
        return dict(rows.fetchall())

    def check_version(self, model, version, allow_mixed=False):
        """Refuse to add rows of ``version`` to a store holding other versions of ``model``."""
        other = {v: n for v, n in self.versions(model).items() if v != version}
        if other and not allow_mixed:
            held = "; ".join(f"{n} at {'an unrecorded version' if v is None else 'version ' + v}"
                             for v, n in sorted(other.items(), key=lambda kv: -kv[1]))
            raise StoreError(f"store '{self.path}' holds results of model '{model}' of another version "
                             f"({held}); this code is version {version}. Use a new store, or "
                             f"--allow-mixed-versions to add to it (each row records its version)")

    # -- cases --------------------------------------------------------------------------------
    def statuses(self, model):
        """{(case_key, scene_hash): status} of the stored cases of ``model``."""
        rows = self.db.execute("SELECT case_key, scene_hash, status FROM cases WHERE model = ?", (model,))
        return {(k, h): s for k, h, s in rows}

    def claimed(self, model):
        """{(case_key, scene_hash): run_id} of the cases of ``model`` claimed by live runs."""
        host, alive, out = socket.gethostname(), {}, {}
        if "claims" not in self._tables and self.readonly:  # a store of the first schema: no claims
            return out
        rows = self.db.execute("SELECT case_key, scene_hash, run_id FROM claims WHERE model = ?", (model,))
        for k, h, r in rows.fetchall():
            if r not in alive:
                alive[r] = self._run_alive(r, host)
            if alive[r]:
                out[(k, h)] = r
        return out

    def claim(self, model, cases, run_id, retry_failed=False):
        """Claim for ``run_id`` those of ``cases`` that are neither stored (ok, or failed without
        ``retry_failed``) nor claimed by another live run; one transaction.

        Returns ``(todo, stored, busy)``: the claimed cases, those stored, and those another
        sweep is running now."""
        todo, stored, busy = [], [], []
        host, alive = socket.gethostname(), {}
        with self.transaction():
            for case in cases:
                ident = (model, case.key, case.scene_hash)
                row = self.db.execute("SELECT status FROM cases WHERE model = ? AND case_key = ? "
                                      "AND scene_hash = ?", ident).fetchone()
                if row is not None and (row[0] == "ok" or not retry_failed):
                    stored.append(case)
                    continue
                c = self.db.execute("SELECT run_id FROM claims WHERE model = ? AND case_key = ? "
                                    "AND scene_hash = ?", ident).fetchone()
                if c is not None and c[0] != run_id:
                    if c[0] not in alive:
                        alive[c[0]] = self._run_alive(c[0], host)
                    if alive[c[0]]:
                        busy.append(case)
                        continue
                self.db.execute("INSERT OR REPLACE INTO claims (model, case_key, scene_hash, run_id) "
                                "VALUES (?, ?, ?, ?)", (*ident, run_id))
                todo.append(case)
            self.db.execute("UPDATE runs SET heartbeat = ? WHERE run_id = ?", (time.time(), run_id))
        return todo, stored, busy

    def record(self, model, case, outcome, run_id=None, model_version=None):
        """Write one finished case and commit (see :meth:`record_many`)."""
        self.record_many(model, [(case, outcome)], run_id, model_version)

    def record_many(self, model, finished, run_id=None, model_version=None):
        """Write finished ``(case, outcome)`` pairs in one transaction and free their claims.
        A failed row of the same case is replaced (``attempts`` + 1); an ok row never is."""
        if not finished:
            return
        now = _now()
        with self.transaction():
            for case, outcome in finished:
                self.db.execute(
                    """INSERT INTO cases (model, case_key, scene_hash, inputs, results, status, error,
                                          traceback, runtime_s, run_id, finished, model_version)
                       VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?)
                       ON CONFLICT (model, case_key, scene_hash) DO UPDATE SET
                           inputs = excluded.inputs, results = excluded.results, status = excluded.status,
                           error = excluded.error, traceback = excluded.traceback,
                           runtime_s = excluded.runtime_s, attempts = cases.attempts + 1,
                           run_id = excluded.run_id, finished = excluded.finished,
                           model_version = excluded.model_version
                       WHERE cases.status = 'failed'""",
                    (model, case.key, case.scene_hash, json.dumps(case.inputs), outcome["results"],
                     outcome["status"], outcome["error"], outcome.get("traceback"), outcome["runtime_s"],
                     run_id, now, model_version))
            self.db.executemany("DELETE FROM claims WHERE model = ? AND case_key = ? AND scene_hash = ?",
                                [(model, c.key, c.scene_hash) for c, _ in finished])
            if run_id is not None:
                self.db.execute("UPDATE runs SET heartbeat = ? WHERE run_id = ?", (time.time(), run_id))

    def rows(self, model=None):
        """Stored cases as dicts (inputs and results decoded), in insertion order. A row whose
        contents are damaged (inputs or results that are not the JSON the store writes: not JSON,
        ``null`` inputs, axes that are not a table) is skipped and listed in :attr:`damaged`
        (``(id, case key, what is wrong)``; :meth:`damage_note` says it in one line), so that the
        commands that read a store (export, plots) go on with the rest."""
        cols = ["id", "model", "case_key", "scene_hash", "inputs", "results", "status", "error", "runtime_s",
                "attempts", "run_id", "finished", "model_version"]
        q, args = f"SELECT {', '.join(map(self._column, cols))} FROM cases", ()
        if model is not None:
            q, args = q + " WHERE model = ?", (model,)
        out, self.damaged = [], []
        for r in self.db.execute(q + " ORDER BY id", args):
            d = dict(zip(cols, r, strict=True))
            what = _decode(d)
            if what is not None:
                self.damaged.append((d["id"], d["case_key"], what))
                continue
            out.append(d)
        return out

    def damage_note(self):
        """One line on the damaged rows the last :meth:`rows` skipped, or None."""
        if not self.damaged:
            return None
        first = "; ".join(f"case {i} ({k!r}): {w}" for i, k, w in self.damaged[:3])
        more = f"; and {len(self.damaged) - 3} more" if len(self.damaged) > 3 else ""
        return (f"store '{self.path}': {len(self.damaged)} damaged case(s) skipped ({first}{more}); restore "
                f"the store from a copy, or run the sweep again into a new store")


#: The columns of the ``cases`` table that the store reads (:data:`comparisons.sweeps.schema.SCHEMA`).
CASE_COLUMNS = ("id", "model", "case_key", "scene_hash", "inputs", "results", "status", "error", "runtime_s",
                "attempts", "run_id", "finished", "model_version")


def _decode(d):
    """Decode a row's ``inputs`` and ``results`` in place; what is wrong with them, or None."""
    try:
        inputs = json.loads(d["inputs"]) if isinstance(d["inputs"], (str, bytes)) else None
    except ValueError:
        return "its inputs are not JSON"
    if not isinstance(inputs, dict) or not isinstance(inputs.get("axes", {}), dict) \
            or not isinstance(inputs.get("scene", {}), dict):
        return f"its inputs are not a table of axes and scene (got {str(d['inputs'])[:40]!r})"
    try:
        results = None if d["results"] is None else json.loads(d["results"])
    except (TypeError, ValueError):
        return "its results are not JSON"
    if results is not None and not isinstance(results, dict):
        return f"its results are not a table (got {str(d['results'])[:40]!r})"
    if d["status"] not in ("ok", "failed"):
        return f"its status is {d['status']!r}"
    d["inputs"], d["results"] = inputs, results
    return None
