"""Finished rows of an interrupted ``alys verify``, kept on disk so that a rerun reuses them.

The store is one JSON file (``verify.partial.json`` in the output folder), rewritten
atomically after every finished row. A row is filed under a hash of everything that
fixes it: the check's definition (type, labels, method, parameters, pass rule), the
random streams of its lattice curves, and the package version. A rerun reuses a row
only when that hash matches, so other parameters or another version recompute it.

The file is read as JSON data only; rows are rebuilt by their type name from
``alys.numerics.verify.table.ROW_TYPES``. A file that is not a store is ignored (and
replaced at the first finished row).
"""
from __future__ import annotations

import hashlib
import json
import os

from alys.core import _version
from alys.core.io import atomic_write, to_jsonable

from .table import Row

__all__ = ["ResumeStore", "PARTIAL_NAME"]

#: File name of the store in the output folder.
PARTIAL_NAME = "verify.partial.json"
_FORMAT = "alys-verify-partial/1"


class ResumeStore:
    """Rows of a run, by check key, in the JSON file ``path``.

    Parameters
    ----------
    path : str
        The file, or a folder (then ``folder/verify.partial.json``).
    version : str, optional
        The package version the keys are made with (default: this package's).
    """

    def __init__(self, path, version=None):
        path = os.fspath(path)
        self.path = os.path.join(path, PARTIAL_NAME) if os.path.isdir(path) else path
        self.version = _version.__version__ if version is None else str(version)
        self._records = self._load()

    def _load(self):
        try:
            with open(self.path, encoding="utf-8") as fh:
                data = json.load(fh)
        except FileNotFoundError:
            return {}
        except (OSError, ValueError):
            return {}
        if not isinstance(data, dict) or data.get("format") != _FORMAT or not isinstance(data.get("rows"), dict):
            return {}
        return data["rows"]

    def key(self, check, seeds=None):
        """Hash of ``check.definition()``, the streams ``seeds`` of its curves and the version."""
        text = json.dumps(to_jsonable({"definition": check.definition(), "seeds": seeds, "version": self.version}),
                          sort_keys=True)
        return hashlib.sha256(text.encode()).hexdigest()

    def get(self, key):
        """The stored :class:`~numerics.verify.table.Row` under ``key``, or None."""
        record = self._records.get(key)
        if record is None:
            return None
        try:
            return Row.from_record(record)
        except (KeyError, TypeError, ValueError):
            return None

    def put(self, key, row):
        """File ``row`` under ``key`` and rewrite the file."""
        self._records[key] = row.record()
        atomic_write(self.path, json.dumps({"format": _FORMAT, "version": self.version, "rows": self._records}))

    def __len__(self):
        return len(self._records)

    def clear(self):
        """Forget every row and delete the file."""
        self._records = {}
        if os.path.exists(self.path):
            os.remove(self.path)
