"""``method="auto"``: per point, the cheapest mean-field method whose error estimate meets ``rtol``.

The ladder, cheapest first (each rung only for the points the previous ones left):

1. ``asymptotic`` — the three-term series of eq. (8) with its remainder bound
   (:mod:`.asymptotic`), below alpha_c, below the crossover ``Sigma*``, and only when
   ``sigma_M`` is the only observable asked for (the ``D`` series has no remainder bound);
2. ``exact`` in pure float64 (``tol=inf``), with its error estimate;
3. ``exact`` in mpmath at the digits ``rtol`` needs;
4. ``bvp``, for a continuous rho or Delta the exact solver could not solve.

Each point records ``method``, ``error_estimate`` (relative error of ``sigma_M``) and a
short ``reason``. A point no rung can bring to ``rtol`` raises :class:`SolverError`
naming the best error reached and its method.
"""
from __future__ import annotations

import math

import numpy as np

from alys.errors import InputError, SolverError
from alys.io import to_jsonable
from alys.model.distributions import _PointMasses
from alys.result import make_provenance

from .asymptotic import series
from .base import MAX_DPS, check_sigma
from .flow import FlowCurve, flow_curve

__all__ = ["auto_flow_curve", "AutoCurve", "MEAN_FIELD_OBSERVABLES", "RTOL_RANGE"]

#: Observables a mean-field steady state gives (``P`` through ``steady.P``; ``exponent`` from the series).
MEAN_FIELD_OBSERVABLES = ("sigma_M", "D", "Gamma", "Gamma_plus", "Gamma_minus", "P")
#: Accepted ``rtol``: the loosest still meaningful, the tightest the mpmath rung reaches.
RTOL_RANGE = (1e-300, 0.1)
_COLUMNS = ("gammadot", "Sigma", "sigma_M", "sigma_M_err", "D", "Gamma", "Gamma_plus", "Gamma_minus",
            "error_estimate")


class AutoCurve(FlowCurve):
    """A :class:`FlowCurve` whose points may come from different methods.

    Extra attributes: ``methods`` and ``reasons`` (lists of str, one per point), ``rtol``.
    ``steady`` is None. At ``asymptotic`` points ``D`` is the two-term series
    ``C1 Sigma (1 + C2 Sigma^(1/2))`` (no bound: such points exist only when ``D`` was not
    asked for), ``Gamma = D / alpha`` and ``Gamma_plus``, ``Gamma_minus`` are NaN.
    """

    def records(self):
        """One JSON-ready dict per point: the keys of a flowcurve point plus ``reason``."""
        out = []
        for n in range(len(self.Sigma)):
            row = {k: float(self[k][n]) for k in _COLUMNS}
            row["sigma_err"] = row["sigma_M_err"]
            row["method"] = self.methods[n]
            row["reason"] = self.reasons[n]
            out.append(to_jsonable(row))
        return out


def check_rtol(rtol):
    """A real ``rtol`` in ``RTOL_RANGE``; InputError naming ``rtol`` otherwise."""
    lo, hi = RTOL_RANGE
    if isinstance(rtol, bool) or not isinstance(rtol, (int, float, np.floating)) or not lo <= rtol <= hi:
        raise InputError(f"rtol must be a real number in [{lo:g}, {hi:g}], got {rtol!r}")
    return float(rtol)


def _digits(rtol):
    """mpmath digits for a relative error ``rtol``: its decades plus a guard of 5."""
    return int(min(max(math.ceil(-math.log10(rtol)) + 5, 20), MAX_DPS))


def _series_rung(model, S, rtol, table, todo, best):
    try:
        ser = series(model)
    except (InputError, SolverError, NotImplementedError) as err:
        return f"no series ({str(err).split(';')[0]})"
    sig, D_tau, est, usable = ser.evaluate(S[todo])
    tau = model.laws.tau(table["gammadot"][todo])
    ok = usable & (est <= rtol)
    for j, i in enumerate(todo):
        if usable[j] and est[j] < best[i][0]:
            best[i] = (float(est[j]), "asymptotic")
    idx = todo[ok]
    table["Sigma"][idx] = S[idx]
    table["sigma_M"][idx] = sig[ok]
    table["error_estimate"][idx] = est[ok]
    table["sigma_M_err"][idx] = est[ok] * np.abs(sig[ok])
    table["D"][idx] = D_tau[ok] / tau[ok]
    table["Gamma"][idx] = table["D"][idx] / float(model.alpha)
    table["Gamma_plus"][idx] = table["Gamma_minus"][idx] = np.nan
    for i in idx:
        table["methods"][i] = "asymptotic"
        table["reasons"][i] = f"series remainder {table['error_estimate'][i]:.1e} <= rtol below Sigma* = {ser.Sigma_star:.2g}"
    return f"series remainder above rtol or Sigma > Sigma* = {ser.Sigma_star:.2g}"


def _solver_rung(model, S, rtol, table, todo, best, method, options, label, reason):
    """Solve the points ``todo`` with one method; keep those whose estimate meets ``rtol``."""
    try:
        curve = flow_curve(model, Sigma=S[todo], method=method, **options)
    except SolverError as err:
        return f"{label} failed ({str(err)[:60]})"
    est = np.asarray(curve.error_estimate, float)
    for j, i in enumerate(todo):
        if est[j] < best[i][0]:
            best[i] = (float(est[j]), label)
    ok = est <= rtol
    sub = {k: np.asarray(curve[k], float)[ok] for k in _COLUMNS[1:]}
    idx = todo[ok]
    for k, v in sub.items():
        table[k][idx] = v
    for i in idx:
        table["methods"][i], table["reasons"][i] = label, reason
    return f"{label} estimate above rtol"


def auto_flow_curve(model, gammadot=None, Sigma=None, rtol=1e-8, observables=("sigma_M", "D")):
    """Flow curve of ``model`` with each point from the cheapest method meeting ``rtol``.

    Parameters
    ----------
    model : alys.model.Model
    gammadot, Sigma : array_like, shape (N,)
        Exactly one, as in :func:`numerics.meanfield.flow_curve`.
    rtol : float
        Relative error asked of ``sigma_M``, in ``RTOL_RANGE``.
    observables : sequence of str
        What is needed; ``("sigma_M",)`` alone allows the asymptotic series.

    Returns
    -------
    AutoCurve

    Raises
    ------
    InputError
        Bad grid, ``rtol`` or observable (one that needs the lattice).
    SolverError
        Some point no method brings to ``rtol``; names the best error and method.
    """
    rtol = check_rtol(rtol)
    bad = [o for o in observables if o not in MEAN_FIELD_OBSERVABLES]
    if bad:
        raise InputError(f"observable {bad[0]!r} is not given by a mean-field steady state "
                         f"(mean field gives {', '.join(MEAN_FIELD_OBSERVABLES)})")
    if (gammadot is None) == (Sigma is None):
        raise InputError("give exactly one of gammadot or Sigma")
    if gammadot is not None:
        gammadot = check_sigma(gammadot, "gammadot")
        S = model.laws.Sigma(gammadot)
    else:
        S = check_sigma(Sigma, "Sigma")
        gammadot = model.laws.gammadot(S)
    N = len(S)
    table = {k: np.full(N, np.nan) for k in _COLUMNS}
    table["gammadot"], table["Sigma"] = np.asarray(gammadot, float), S
    table["methods"], table["reasons"] = [None] * N, [None] * N
    best = [(math.inf, None)] * N
    why = []

    def todo():
        return np.array([i for i in range(N) if table["methods"][i] is None], dtype=int)

    prefix = ""
    if set(observables) <= {"sigma_M"} and todo().size:
        why.append(_series_rung(model, S, rtol, table, todo(), best))
        prefix = why[-1] + "; "
    dps = _digits(rtol)
    rungs = [("exact", {"tol": math.inf}, "exact", "float64 estimate meets rtol"),
             ("exact", {"dps": dps}, f"exact mp{dps}", f"float64 estimate above rtol; {dps} digits")]
    if not (isinstance(model.thresholds, _PointMasses) and isinstance(model.residual, _PointMasses)):
        # the BVP's estimate includes the threshold quadrature's: at its default 8 nodes it stays at
        # 2.3e-6 whatever tol (true 7e-10, uniform rho, Sigma = 1e-2); 16 nodes and a decade of margin
        rungs.append(("bvp", {"tol": min(max(rtol / 10, 1e-13), 0.05), "nodes": 16}, "bvp",
                      "exact solver could not meet rtol"))
    for method, options, label, reason in rungs:
        if todo().size:
            why.append(_solver_rung(model, S, rtol, table, todo(), best, method, options, label,
                                    prefix + reason))
    left = todo()
    if left.size:
        i = left[0]
        err, meth = best[i]
        raise SolverError(f"no method meets rtol = {rtol:g} at Sigma = {S[i]:g}: the best error estimate is "
                          f"{err:.3g} by {meth} ({'; '.join(w for w in why if w)})",
                          rtol=rtol, Sigma=float(S[i]), best_error=err, best_method=meth)
    curve = AutoCurve(**{k: table[k] for k in _COLUMNS}, method="auto", model=model, steady=None,
                      success=True, message="", methods=table["methods"], reasons=table["reasons"], rtol=rtol)
    counts = {m: table["methods"].count(m) for m in sorted(set(table["methods"]))}
    curve._provenance = make_provenance(model.to_dict(), "auto", tol=rtol, precision="per point",
                                        methods=counts)
    return curve
