"""Finished rows of an interrupted ``alys verify``, kept on disk so that a rerun reuses them.

The store is one SQLite file (``verify.partial.sqlite`` in the output folder), an
:class:`alys.core.store.Store` like the sweeps' results store: opened and validated the
same way, one transaction per finished row, so a kill at any moment leaves a valid
file. A row is filed under a hash of everything that fixes it: the check's definition
(type, labels, method, parameters, pass rule), the random streams of its lattice curves,
and the package version. A rerun reuses a row only when that hash matches, so other
parameters or another version recompute it.

Table (plain columns and JSON text; nothing is pickled)::

    rows  key (the hash), type (the row's class in ROW_TYPES), record (the row as JSON),
          version, written

Rows are rebuilt by their type name from ``alys.numerics.verify.table.ROW_TYPES``; a
row that does not rebuild is refused in one line naming the file (the store is corrupt).

Earlier versions kept the rows in ``verify.partial.json``. Such a file is refused with a
message saying to delete it, not migrated: its rows are filed under the earlier package
version, so this version would never reuse them, and a silent migration would only carry
unreadable data forward.
"""
from __future__ import annotations

import hashlib
import json
import os

from alys.core import _version
from alys.core.errors import InputError
from alys.core.io import to_jsonable
from alys.core.store import Store, now

from .table import ROW_TYPES, Row

__all__ = ["ResumeStore", "PARTIAL_NAME", "LEGACY_NAME"]

#: File name of the store in the output folder.
PARTIAL_NAME = "verify.partial.sqlite"
#: File name of the JSON resume file of earlier versions (refused).
LEGACY_NAME = "verify.partial.json"

_SCHEMA = """
CREATE TABLE IF NOT EXISTS rows (
    key TEXT PRIMARY KEY, type TEXT NOT NULL, record TEXT NOT NULL, version TEXT NOT NULL, written TEXT NOT NULL);
"""


class ResumeStore(Store):
    """Finished verify rows, by check key, in the SQLite file ``path``.

    Parameters
    ----------
    path : str or os.PathLike
        The file, or a folder (then ``folder/verify.partial.sqlite``).
    version : str, optional
        The package version the keys are made with (default: this package's).
    timeout : float
        Seconds a writer waits for another one's transaction.

    Raises
    ------
    InputError
        The file is not a verify resume store (see :class:`alys.core.store.Store`), or the
        folder holds the JSON resume file of an earlier version (delete it to start over).
    """

    KIND = "alys verify resume store"
    WHAT = "alys verify resume store"
    SCHEMA_VERSION = 1
    SCHEMA = _SCHEMA
    TABLES = {"rows": ("key", "type", "record", "version", "written")}
    CORRUPT = "the store is corrupt: delete it to start over"

    def __init__(self, path, version=None, timeout=60.0):
        path = os.fspath(path)
        if os.path.isdir(path):
            legacy = os.path.join(path, LEGACY_NAME)
            path = os.path.join(path, PARTIAL_NAME)
        else:
            legacy = path if os.path.basename(path) == LEGACY_NAME else None
        if legacy is not None and os.path.lexists(legacy):
            raise InputError(f"{legacy}: the resume file of an earlier alys (JSON); its rows are filed under that "
                             f"version and cannot be reused: delete it to start over")
        self.version = _version.__version__ if version is None else str(version)
        super().__init__(path, timeout=timeout)

    def key(self, check, seeds=None):
        """Hash of ``check.definition()``, the streams ``seeds`` of its curves and the version."""
        text = json.dumps(to_jsonable({"definition": check.definition(), "seeds": seeds, "version": self.version}),
                          sort_keys=True)
        return hashlib.sha256(text.encode()).hexdigest()

    def get(self, key):
        """The stored :class:`~numerics.verify.table.Row` under ``key``, or None.

        Raises
        ------
        InputError
            The stored row does not rebuild (malformed JSON, an unknown type, missing
            fields): one line naming the file.
        """
        with self.guard("read its rows"):
            found = self._db.execute("SELECT type, record FROM rows WHERE key = ?", (str(key),)).fetchone()
        if found is None:
            return None
        record = self.load_json(found["record"], f"row {str(key)[:16]}", finite=False)
        if not isinstance(record, dict) or found["type"] not in ROW_TYPES or record.get("type") != found["type"]:
            raise InputError(f"store {self.path}: row {str(key)[:16]} is not a verify row of a known type "
                             f"({found['type']!r}); {self.CORRUPT}")
        try:
            return Row.from_record(record)
        except (KeyError, TypeError, ValueError, AttributeError) as err:
            raise InputError(f"store {self.path}: row {str(key)[:16]} does not rebuild ({type(err).__name__}: "
                             f"{' '.join(str(err).split())[:120]}); {self.CORRUPT}") from None

    def put(self, key, row):
        """File ``row`` under ``key`` in one transaction."""
        record = row.record()
        text = json.dumps(to_jsonable(record), allow_nan=True)
        with self.transaction("file a row") as db:
            db.execute("INSERT OR REPLACE INTO rows VALUES (?, ?, ?, ?, ?)",
                       (str(key), record["type"], text, self.version, now()))

    def __len__(self):
        with self.guard("count its rows"):
            return int(self._db.execute("SELECT COUNT(*) FROM rows").fetchone()[0])

    def clear(self):
        """Forget every row: close and delete the file."""
        self.close()
        for suffix in ("", "-wal", "-shm"):
            if os.path.exists(self.path + suffix):
                os.remove(self.path + suffix)
