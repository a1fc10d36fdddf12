"""Result objects shared by every solver, in the style of ``scipy.optimize.OptimizeResult``.

A result is a dict with attribute access. Every result carries ``success``,
``message``, ``method``, an ``error_estimate`` and ``wall_s``; ``provenance()``
adds what is needed to reproduce it (parameters, method, tolerance, version, seed).
"""
from __future__ import annotations

import json
import os
import tempfile

import numpy as np

__all__ = ["Result", "SolverError", "atomic_write", "to_jsonable"]


class Result(dict):
    """Dict with attribute access; ``repr`` lists the fields like ``OptimizeResult``."""

    def __getattr__(self, name):
        try:
            return self[name]
        except KeyError:
            raise AttributeError(name) from None

    def __setattr__(self, name, value):
        self[name] = value

    __delattr__ = dict.__delitem__

    def __dir__(self):
        return list(self.keys())

    def __repr__(self):
        if not self:
            return f"{type(self).__name__}()"
        width = max(map(len, self.keys())) + 1
        lines = []
        for key, value in self.items():
            text = repr(value) if not callable(value) else f"<{getattr(value, '__name__', 'callable')}>"
            if isinstance(value, np.ndarray) and value.size > 6:
                text = np.array2string(value, threshold=6, precision=6)
            lines.append(f"{key.rjust(width)}: {text}")
        return "\n".join(lines)


class SolverError(RuntimeError):
    """A solver did not converge. ``diagnostics`` holds what it knew when it gave up."""

    def __init__(self, message, **diagnostics):
        details = ", ".join(f"{k}={v!r}" for k, v in diagnostics.items())
        super().__init__(f"{message} ({details})" if details else message)
        self.diagnostics = diagnostics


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
