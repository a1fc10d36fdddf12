"""The results store: one SQLite file per study, that loses nothing and runs nothing twice.

Tables (plain columns and JSON text; nothing is pickled)::

    alys_schema  version, created, package_version, application       (one row)
    tasks        key (hash of the parameters and version), pkey (without version), params,
                 axes, seed, method, tol, version, git_commit, status (running/done/failed),
                 owner, error, extras, wall_s, started, ended, host,
                 claims (times claimed), computed (results written), failures
    points       key, i, gammadot, Sigma, sigma_M, sigma_M_err, error_estimate, method,
                 data (the point as JSON)
    owners       token, host, pid, started, heartbeat (the sweeps writing now)

The file is in WAL mode (readers never block the writer). A task is claimed in one
transaction before it runs and its result written in one transaction when it ends, so a
kill at any moment leaves a valid store: the killed sweep's claims are stale (its
process is gone, or its heartbeat older than :data:`STALE_S`) and the next sweep takes
them over. Two sweeps on one store share the work: neither runs a task the other has
claimed. A file that is not a store of this schema (another program's SQLite file, a
corrupt file, a newer schema) is refused before anything is written to it.
"""
from __future__ import annotations

import contextlib
import json
import os
import socket
import sqlite3
import threading
import time
import uuid

from alys.core._version import __version__
from alys.core.errors import InputError
from alys.core.io import to_jsonable

from . import views
from .worker import now as _now

__all__ = ["ResultsStore", "SCHEMA_VERSION", "APPLICATION_ID"]

SCHEMA_VERSION = 1
#: ``PRAGMA application_id`` of a store: "alys" in ASCII.
APPLICATION_ID = 0x616C7973
#: Seconds after which a claim whose owner stopped beating is stale.
STALE_S = 60.0
#: Seconds between heartbeats of a running sweep.
HEARTBEAT_S = 10.0
_MAGIC = b"SQLite format 3\x00"
_TABLES = ("alys_schema", "tasks", "points", "owners")

_SCHEMA = """
CREATE TABLE IF NOT EXISTS alys_schema (
    version INTEGER NOT NULL, created TEXT NOT NULL, package_version TEXT NOT NULL, application TEXT NOT NULL);
CREATE TABLE IF NOT EXISTS tasks (
    key TEXT PRIMARY KEY, pkey TEXT NOT NULL, params TEXT NOT NULL, axes TEXT NOT NULL, seed TEXT,
    method TEXT NOT NULL, tol REAL, version TEXT NOT NULL, git_commit TEXT,
    status TEXT NOT NULL CHECK (status IN ('running', 'done', 'failed')), owner TEXT, error TEXT,
    extras TEXT, wall_s REAL, started TEXT, ended TEXT, host TEXT,
    claims INTEGER NOT NULL DEFAULT 0, computed INTEGER NOT NULL DEFAULT 0, failures INTEGER NOT NULL DEFAULT 0);
CREATE INDEX IF NOT EXISTS tasks_pkey ON tasks (pkey, status);
CREATE TABLE IF NOT EXISTS points (
    key TEXT NOT NULL, i INTEGER NOT NULL, gammadot REAL, Sigma REAL, sigma_M REAL, sigma_M_err REAL,
    error_estimate REAL, method TEXT, data TEXT NOT NULL, PRIMARY KEY (key, i));
CREATE TABLE IF NOT EXISTS owners (
    token TEXT PRIMARY KEY, host TEXT NOT NULL, pid INTEGER NOT NULL, started TEXT NOT NULL, heartbeat REAL NOT NULL);
"""
_COLUMNS = ("gammadot", "Sigma", "sigma_M", "sigma_M_err", "error_estimate", "method")


def _refuse(path, why):
    return InputError(f"store {path}: {why}; the file is left untouched")


def _check_header(path):
    """Refuse, from its first 100 bytes, a file that is not a store this version reads."""
    with open(path, "rb") as fh:
        head = fh.read(100)
    if len(head) < 100 or not head.startswith(_MAGIC):
        raise _refuse(path, "not an alys results store (not an SQLite database: a foreign or corrupt file)")
    app = int.from_bytes(head[68:72], "big")
    if app != APPLICATION_ID:
        raise _refuse(path, f"an SQLite database of another program (application_id {app:#x}, "
                            f"an alys store has {APPLICATION_ID:#x})")
    version = int.from_bytes(head[60:64], "big")
    if version > SCHEMA_VERSION:
        raise _refuse(path, f"written by a newer alys (store schema {version}; this alys {__version__} reads "
                            f"schema <= {SCHEMA_VERSION}): upgrade alys to read it")
    if version < 1:
        raise _refuse(path, f"corrupt (store schema {version})")


def _json(value):
    return None if value is None else json.dumps(to_jsonable(value), allow_nan=False)


def _real(value):
    try:
        v = float(value)
    except (TypeError, ValueError):
        return None
    return v if v == v and abs(v) != float("inf") else None


def _pid_alive(pid):
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except (PermissionError, OSError):
        return True
    return True


class ResultsStore:
    """One SQLite file of results, shared by the sweeps of a study.

    Parameters
    ----------
    path : str or os.PathLike
        Created when missing (its folder must exist).
    timeout : float
        Seconds a writer waits for another one's transaction (default 60).

    Raises
    ------
    InputError
        The file is not a store (another program's SQLite file, not SQLite, corrupt) or was
        written by a newer schema; nothing is written to it.

    Examples
    --------
    >>> import tempfile, os
    >>> with ResultsStore(os.path.join(tempfile.mkdtemp(), "study.sqlite")) as store:
    ...     store.counts()
    {'done': 0, 'failed': 0, 'running': 0}
    """

    def __init__(self, path, timeout=60.0):
        self.path = os.fspath(path)
        self.timeout = float(timeout)
        folder = os.path.dirname(os.path.abspath(self.path))
        if os.path.isdir(self.path):
            raise InputError(f"store {self.path}: is a directory, expected a file")
        if not os.path.isdir(folder):
            raise InputError(f"store {self.path}: folder {folder} does not exist")
        new = not os.path.exists(self.path) or os.path.getsize(self.path) == 0
        if not new:
            _check_header(self.path)
        self._db = self._connect()
        try:
            self._create() if new else self._check()
        except BaseException:
            self._db.close()
            raise
        self._beat = None

    # -- opening ------------------------------------------------------------------------
    def _connect(self):
        db = sqlite3.connect(self.path, timeout=self.timeout, isolation_level=None)
        db.row_factory = sqlite3.Row
        return db

    @contextlib.contextmanager
    def _tx(self, db=None):
        """One write transaction (BEGIN IMMEDIATE: writers queue, readers go on)."""
        db = self._db if db is None else db
        db.execute("BEGIN IMMEDIATE")
        try:
            yield db
        except BaseException:
            db.execute("ROLLBACK")
            raise
        db.execute("COMMIT")

    def _create(self):
        with self._tx() as db:
            for statement in _SCHEMA.split(";"):
                if statement.strip():
                    db.execute(statement)
            db.execute(f"PRAGMA application_id = {APPLICATION_ID}")
            db.execute(f"PRAGMA user_version = {SCHEMA_VERSION}")
            if db.execute("SELECT COUNT(*) FROM alys_schema").fetchone()[0] == 0:
                db.execute("INSERT INTO alys_schema VALUES (?, ?, ?, ?)",
                           (SCHEMA_VERSION, _now(), __version__, "alys results store"))
        for _ in range(100):           # another connection may hold the lock for a moment
            try:
                self._db.execute("PRAGMA journal_mode = WAL")
                break
            except sqlite3.OperationalError:
                time.sleep(0.05)
        self._db.execute("PRAGMA synchronous = NORMAL")

    def _check(self):
        try:
            ok = self._db.execute("PRAGMA quick_check").fetchone()[0]
            if ok != "ok":
                raise _refuse(self.path, f"corrupt (SQLite quick_check: {ok})")
            names = {r[0] for r in self._db.execute("SELECT name FROM sqlite_master WHERE type = 'table'")}
            missing = [t for t in _TABLES if t not in names]
            if missing:
                raise _refuse(self.path, f"corrupt or foreign (no table {missing[0]})")
            row = self._db.execute("SELECT version FROM alys_schema").fetchone()
        except sqlite3.DatabaseError as err:
            raise _refuse(self.path, f"corrupt ({err})") from None
        if row is not None and row[0] > SCHEMA_VERSION:
            raise _refuse(self.path, f"written by a newer alys (store schema {row[0]}; this alys {__version__} "
                                     f"reads schema <= {SCHEMA_VERSION}): upgrade alys to read it")
        if row is None or row[0] != SCHEMA_VERSION:
            raise _refuse(self.path, f"corrupt (schema table says {None if row is None else row[0]}, "
                                     f"the header {SCHEMA_VERSION})")
        self._db.execute("PRAGMA synchronous = NORMAL")

    def close(self):
        """Stop the heartbeat and close the file (WAL checkpointed)."""
        if self._beat is not None:
            self._beat.set()
            self._beat = None
        if self._db is not None:
            self._db.close()
            self._db = None

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    def __repr__(self):
        return f"ResultsStore({self.path!r})"

    # -- owners: the sweeps writing now -------------------------------------------------
    def register(self):
        """Register this sweep as an owner of claims; start its heartbeat. Returns its token."""
        host = socket.gethostname()
        token = f"{host}:{os.getpid()}:{uuid.uuid4().hex[:12]}"
        with self._tx() as db:
            dead = [r["token"] for r in db.execute("SELECT token FROM owners") if not self._alive(db, r["token"])]
            db.executemany("DELETE FROM owners WHERE token = ?", [(t,) for t in dead])   # their claims are stale
            db.execute("INSERT INTO owners VALUES (?, ?, ?, ?, ?)", (token, host, os.getpid(), _now(), time.time()))
        stop = threading.Event()
        threading.Thread(target=self._heartbeat, args=(token, stop), daemon=True).start()
        self._beat = stop
        return token

    def _heartbeat(self, token, stop):
        db = self._connect()
        try:
            while not stop.wait(HEARTBEAT_S):
                with contextlib.suppress(sqlite3.Error):
                    with self._tx(db):
                        db.execute("UPDATE owners SET heartbeat = ? WHERE token = ?", (time.time(), token))
        finally:
            db.close()

    def unregister(self, token):
        """Drop ``token``'s unfinished claims (never computed) and the owner itself."""
        if self._beat is not None:
            self._beat.set()
            self._beat = None
        with self._tx() as db:
            db.execute("DELETE FROM tasks WHERE status = 'running' AND owner = ? AND failures = 0", (token,))
            db.execute("UPDATE tasks SET status = 'failed', owner = NULL WHERE status = 'running' AND owner = ?",
                       (token,))
            db.execute("DELETE FROM owners WHERE token = ?", (token,))

    def _alive(self, db, token):
        row = db.execute("SELECT host, pid, heartbeat FROM owners WHERE token = ?", (token,)).fetchone()
        if row is None:
            return False
        if row["host"] == socket.gethostname() and not _pid_alive(row["pid"]):
            return False
        return time.time() - row["heartbeat"] < STALE_S

    # -- tasks --------------------------------------------------------------------------
    def lookup(self, task, any_version=False):
        """The stored row of ``task`` (a dict), or None; with ``any_version`` also a done row
        of the same parameters written by another package version."""
        row = self._db.execute("SELECT * FROM tasks WHERE key = ?", (task.key,)).fetchone()
        if (row is None or row["status"] != "done") and any_version:
            other = self._db.execute("SELECT * FROM tasks WHERE pkey = ? AND status = 'done' "
                                     "ORDER BY ended DESC LIMIT 1", (task.pkey,)).fetchone()
            row = other if other is not None else row
        return None if row is None else dict(row)

    def claim(self, task, token, retry_failed=False):
        """Claim ``task`` for ``token`` in one transaction.

        Returns
        -------
        str
            ``"claimed"`` (run it), ``"done"`` (already computed), ``"failed"`` (failed before
            and ``retry_failed`` is off) or ``"busy"`` (another live sweep runs it).
        """
        with self._tx() as db:
            row = db.execute("SELECT status, owner FROM tasks WHERE key = ?", (task.key,)).fetchone()
            if row is not None:
                if row["status"] == "done":
                    return "done"
                if row["status"] == "failed" and not retry_failed:
                    return "failed"
                if row["status"] == "running" and row["owner"] != token and self._alive(db, row["owner"]):
                    return "busy"
                db.execute("UPDATE tasks SET status = 'running', owner = ?, claims = claims + 1 "
                           "WHERE key = ?", (token, task.key))
                return "claimed"
            db.execute("INSERT INTO tasks (key, pkey, params, axes, method, tol, version, git_commit, status, "
                       "owner, claims) VALUES (?, ?, ?, ?, ?, ?, ?, ?, 'running', ?, 1)",
                       (task.key, task.pkey, _json(task.params), _json(task.values), task.method, task.tol,
                        task.version, views.git_commit(), token))
            return "claimed"

    def finish(self, task, token, outcome):
        """Write ``task``'s outcome (from :func:`alys.numerics.sweeps.worker.compute`) in one transaction.

        Returns
        -------
        bool
            False when ``token`` no longer holds the claim (nothing written).
        """
        done = outcome.get("status") == "done"
        with self._tx() as db:
            row = db.execute("SELECT owner, status FROM tasks WHERE key = ?", (task.key,)).fetchone()
            if row is None or row["owner"] != token or row["status"] != "running":
                return False
            db.execute("UPDATE tasks SET status = ?, owner = NULL, error = ?, seed = ?, extras = ?, wall_s = ?, "
                       "started = ?, ended = ?, host = ?, computed = computed + ?, failures = failures + ? "
                       "WHERE key = ?",
                       ("done" if done else "failed", outcome.get("error"),
                        _json((outcome.get("extras") or {}).get("seed")),
                        _json({k: v for k, v in (outcome.get("extras") or {}).items() if k != "seed"}),
                        _real(outcome.get("wall_s")), outcome.get("started"), outcome.get("ended"),
                        outcome.get("host"), int(done), int(not done), task.key))
            db.execute("DELETE FROM points WHERE key = ?", (task.key,))
            if done:
                db.executemany("INSERT INTO points VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?)",
                               [(task.key, i, *(_real(p.get(c)) for c in _COLUMNS[:5]), p.get("method"),
                                 _json(p)) for i, p in enumerate(outcome.get("points", []))])
        return True

    # -- reading ------------------------------------------------------------------------
    def task_rows(self, keys=None):
        """Task rows (dicts, JSON columns decoded), all or those of ``keys``, in store order."""
        if keys is None:
            rows = self._db.execute("SELECT * FROM tasks ORDER BY rowid").fetchall()
        else:
            found = {}
            for n in range(0, len(keys), 500):
                chunk = list(keys[n:n + 500])
                q = f"SELECT * FROM tasks WHERE key IN ({','.join('?' * len(chunk))})"
                found.update({r["key"]: r for r in self._db.execute(q, chunk)})
            rows = [found[k] for k in keys if k in found]
        return [views.decode_task(dict(r)) for r in rows]

    def points(self, key):
        """The stored points of task ``key`` (dicts, in grid order)."""
        rows = self._db.execute("SELECT data FROM points WHERE key = ? ORDER BY i", (key,)).fetchall()
        return [json.loads(r[0]) for r in rows]

    def counts(self):
        """Tasks per status: ``{"done": n, "failed": n, "running": n}``."""
        out = {"done": 0, "failed": 0, "running": 0}
        for status, n in self._db.execute("SELECT status, COUNT(*) FROM tasks GROUP BY status"):
            out[status] = n
        return out

    def rows(self, **match):
        """One dict per stored point (of done tasks), with its task's values, seed, method and version.

        Parameters
        ----------
        **match
            Keep the points whose task has these values (swept keys, keys of its
            parameters such as ``gamma_c`` or ``alpha``, or ``task``/``pkey``: its store keys).
        """
        return views.rows(self, match)

    def to_csv(self, path=None, **match):
        """CSV text of :meth:`rows` (written atomically to ``path`` if given)."""
        return views.to_csv(self, path, match)

    def to_json(self, path=None):
        """The whole store as JSON-ready data: ``{"schema", "tasks": [... with "points"]}``
        (written atomically to ``path`` if given)."""
        return views.to_json(self, path)

    def flow_curve(self, average=False, **match):
        """The flow curve of the done task matching ``match`` (see :meth:`rows`).

        Parameters
        ----------
        average : bool
            Several tasks match (seeds, say): average them point by point, the error
            ``sqrt(sum err^2) / n`` of independent runs. Without it, several matching
            tasks are an error.

        Returns
        -------
        StoredFlowCurve
            ``gammadot``, ``sigma_M``, ``sigma_M_err`` (and ``Sigma`` for mean field), which
            the fitting functions take as a curve; ``plot(ax=None)``.
        """
        return views.flow_curve(self, match, average)
