"""Writing results: JSON-ready conversion and atomic files."""
from __future__ import annotations

import json
import os
import tempfile

import numpy as np

__all__ = ["atomic_write", "to_jsonable"]


def to_jsonable(value):
    """Convert numpy/mpmath/SymPy scalars and arrays into JSON-ready Python objects."""
    if isinstance(value, dict):
        return {str(k): to_jsonable(v) for k, v in value.items() if not callable(v)}
    if isinstance(value, (list, tuple)):
        return [to_jsonable(v) for v in value]
    if isinstance(value, np.ndarray):
        return to_jsonable(value.tolist())
    if isinstance(value, (np.bool_, bool)):
        return bool(value)
    if isinstance(value, (np.integer,)):
        return int(value)
    if isinstance(value, (int, str)) or value is None:
        return value
    try:
        out = float(value)
    except (TypeError, ValueError):
        return str(value)
    return out if np.isfinite(out) else str(out)


def atomic_write(path, data, mode="w"):
    """Write ``data`` to ``path`` atomically (temporary file in the same folder, then rename)."""
    path = os.fspath(path)
    folder = os.path.dirname(os.path.abspath(path))
    os.makedirs(folder, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=folder, prefix=".tmp-", suffix=os.path.basename(path))
    try:
        with os.fdopen(fd, mode) as fh:
            if isinstance(data, (dict, list)) and "b" not in mode:
                json.dump(to_jsonable(data), fh, indent=1)
            else:
                fh.write(data)
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise
    return path
