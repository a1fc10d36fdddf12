"""Flow curves: steady states (eq. (5)) over shear rate, through one interface for every solver.

``flow_curve(model, gammadot=...)`` maps shear rates through the model's laws,
``Sigma = G0(gammadot) gammadot tau(gammadot)`` (eq. (3)), solves the steady state with the chosen
``method`` and returns a :class:`FlowCurve` in physical units (``D`` and ``Gamma``
per unit time, using ``tau(gammadot)``).
"""
from __future__ import annotations

import io
import json

import numpy as np

from alys.core.errors import InputError
from alys.core.io import atomic_write, to_jsonable
from alys.core.result import Result

from .base import check_sigma
from .registry import solver

__all__ = ["flow_curve", "FlowCurve"]


class FlowCurve(Result):
    """Steady-state stress against shear rate, array-backed.

    Attributes
    ----------
    gammadot, Sigma, sigma_M, sigma_M_err : ndarray, shape (N,)
        Shear rate, effective rate ``G0 gammadot tau``, stress ``sigma_M`` and its
        estimated absolute error.
    D, Gamma, Gamma_plus, Gamma_minus : ndarray, shape (N,)
        Diffusion coefficient and plastic activities per unit time.
    method : str
    steady : SteadyState
        The solver's full result (``tau`` units).
    """

    def records(self):
        """One JSON-ready dict per point."""
        keys, extra = self._columns()
        out = []
        for n in range(len(self.Sigma)):
            row = {k: float(self[k][n]) for k in keys}
            row["sigma_err"] = row["sigma_M_err"]          # the JSON key of earlier versions
            row.update({k: to_jsonable(np.asarray(self.steady[k])[n]) for k in extra})
            row["method"] = self.method
            out.append(row)
        return out

    def _columns(self):
        keys = ["gammadot", "Sigma", "sigma_M", "sigma_M_err", "D", "Gamma", "Gamma_plus",
                "Gamma_minus", "error_estimate"]
        return keys, [k for k in ("nodes",) if k in self.steady]

    def to_csv(self, path=None):
        """Write the curve as CSV (atomically) with a provenance header; return the text."""
        buf = io.StringIO()
        buf.write(f"# alys flow curve {json.dumps(to_jsonable(self.provenance()))}\n")
        rows = self.records()
        keys, extra = self._columns()
        cols = [k for k in rows[0] if k != "method"] if rows else keys + ["sigma_err"] + extra
        buf.write(",".join(cols) + "\n")
        for r in rows:
            buf.write(",".join(repr(r[k]) for k in cols) + "\n")
        text = buf.getvalue()
        if path is not None:
            atomic_write(path, text)
        return text

    def plot(self, ax=None, **kwargs):
        """Log-log plot of ``sigma_M`` against ``gammadot``; returns the Axes."""
        if ax is None:
            import matplotlib.pyplot as plt
            ax = plt.gca()
        kwargs.setdefault("marker", "o")
        kwargs.setdefault("label", self.method)
        ax.errorbar(self.gammadot, self.sigma_M, yerr=self.sigma_M_err, **kwargs)
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xlabel(r"$\dot\gamma$")
        ax.set_ylabel(r"$\sigma_M$")
        return ax


def flow_curve(model, gammadot=None, Sigma=None, method="exact", **options):
    """Flow curve of ``model`` at shear rates ``gammadot`` or effective rates ``Sigma``.

    Parameters
    ----------
    model : alys.core.model.Model
    gammadot, Sigma : array_like, shape (N,)
        Exactly one: shear rates in ``(0, inf)``, or effective rates ``Sigma`` in
        ``(0, inf)``, from which ``gammadot`` is recovered by inverting the laws
        (eq. (3)). An empty array gives an empty curve (every field of shape (0,)).
    method : {"exact", "bvp"}
        A key of ``alys.numerics.meanfield.METHODS``.
    **options
        Passed to the solver (``dps``, ``nodes``, ``tol``, ...); checked by it.

    Returns
    -------
    FlowCurve
        Its ``provenance()`` is that of the steady state it was built from.

    Raises
    ------
    InputError
        Neither or both of ``gammadot`` and ``Sigma``; a value outside ``(0, inf)``; an
        unknown method or option.
    SolverError
        The method could not solve valid input.
    """
    if (gammadot is None) == (Sigma is None):
        raise InputError("give exactly one of gammadot or Sigma")
    run = solver(method)
    laws = model.laws
    if gammadot is not None:
        gammadot = check_sigma(gammadot, "gammadot")
        Sigma = laws.Sigma(gammadot)
    else:
        Sigma = check_sigma(Sigma, "Sigma")
        gammadot = laws.gammadot(Sigma)
    ss = run.solve(model, Sigma, **options)
    sigma = np.asarray(ss["sigma_M"], float)
    err = np.asarray(ss["error_estimate"], float)
    # the four rates in one division (a single point is dominated by per-call costs)
    D, Gamma, Gamma_plus, Gamma_minus = np.array(
        [ss["D_tau"], ss["Gamma_tau"], ss["Gamma_plus_tau"], ss["Gamma_minus_tau"]], float) / laws.tau(gammadot)
    curve = FlowCurve(
        gammadot=gammadot, Sigma=Sigma, sigma_M=sigma, sigma_M_err=err * np.abs(sigma), error_estimate=err,
        D=D, Gamma=Gamma, Gamma_plus=Gamma_plus, Gamma_minus=Gamma_minus,
        method=ss["method"], model=model, steady=ss, success=ss["success"], message=ss["message"],
        wall_s=ss["wall_s"],
    )
    curve._provenance = ss.provenance()
    return curve
