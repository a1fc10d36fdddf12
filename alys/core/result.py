"""Result objects shared by every solver, in the style of ``scipy.optimize.OptimizeResult``.

The contract
------------
* A result is a dict with attribute access. Its keys are the public quantities;
  names starting with ``_`` are ordinary attributes, kept off the dict (and so off
  every JSON).
* The same key means the same quantity in the same unit everywhere:
  ``sigma_M`` is the macroscopic stress and ``sigma_M_err`` its absolute error;
  ``D``, ``Gamma``, ``Gamma_plus``, ``Gamma_minus`` are per unit time, and
  ``D_tau``, ``Gamma_tau``, ``Gamma_plus_tau``, ``Gamma_minus_tau`` are the same
  quantities in units of ``1/tau`` (times ``tau``).
* ``provenance()`` returns what reproduces the result: ``parameters``, ``method``,
  ``tol``, ``precision``, ``version`` and ``seed`` (``None`` where they do not apply),
  JSON-ready.
* A result does not change itself after it is returned.
"""
from __future__ import annotations

import numpy as np

from . import _version
from .errors import SolverError

__all__ = ["Result", "SolverError", "make_provenance", "PROVENANCE_KEYS"]

#: Keys of every ``provenance()`` record, in this order.
PROVENANCE_KEYS = ("parameters", "method", "tol", "precision", "version", "seed")


def make_provenance(parameters, method, *, tol=None, precision=None, seed=None, **extra):
    """The provenance record of the result contract, with this package's version."""
    out = {"parameters": parameters, "method": method, "tol": tol, "precision": precision,
           "version": _version.__version__, "seed": seed}
    out.update(extra)
    return out


class Result(dict):
    """Dict with attribute access; ``repr`` lists the fields like ``OptimizeResult``.

    Subclasses set the private attribute ``_provenance`` (see :func:`make_provenance`)
    or override :meth:`provenance`.
    """

    _provenance = None

    def __getattr__(self, name):
        if name.startswith("_"):
            raise AttributeError(name)
        try:
            return self[name]
        except KeyError:
            raise AttributeError(name) from None

    def __setattr__(self, name, value):
        if name.startswith("_"):
            object.__setattr__(self, name, value)
        else:
            self[name] = value

    def __delattr__(self, name):
        if name.startswith("_"):
            object.__delattr__(self, name)
        else:
            del self[name]

    def __dir__(self):
        return list(self.keys())

    def provenance(self):
        """Parameters, method, tolerance, precision, package version and seed."""
        if self._provenance is None:
            return make_provenance(None, self.get("method"))
        return dict(self._provenance)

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
