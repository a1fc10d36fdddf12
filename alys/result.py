"""Result objects shared by every solver, in the style of ``scipy.optimize.OptimizeResult``.

A result is a dict with attribute access. Every result carries ``success``,
``message``, ``method``, an ``error_estimate`` and ``wall_s``; ``provenance()``
adds what is needed to reproduce it (parameters, method, tolerance, version, seed).
"""
from __future__ import annotations

import numpy as np

__all__ = ["Result", "SolverError"]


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
