"""Power laws ``y = C x**(-a)`` with an error bar that includes the fitting window.

``ln y = ln C - a ln x`` by least squares on every contiguous window of at least
``min_points`` points; the error of ``a`` is the covariance error of the fit over all
points combined with the drift over windows, by the error model of
:func:`alys.numerics.fitting.window_scan` (the random-effects spread of the window
exponents beyond what their own errors explain, the same function, not a copy). The
fluidisation exponents and the scenario test's psi1 and psi2 are fitted by it.
"""
from __future__ import annotations

import math

import numpy as np

from alys.core.errors import InputError
from alys.core.result import Result, make_provenance
from alys.numerics.stats import covariance

from .window import excess_scatter

__all__ = ["PowerLawFit", "fit_power_law"]


class PowerLawFit(Result):
    """``tau = prefactor * x**(-exponent)`` with window errors.

    Keys: ``exponent``, ``error_fit`` (covariance error of the all-points fit),
    ``error_window`` (drift over windows), ``error = hypot(error_fit, error_window)``,
    ``prefactor``, ``x``, ``tau``, ``windows`` (``start``, ``stop``, ``exponent``,
    ``error`` per window), ``points``.
    """


def _line(lx, ly, w):
    """Weighted straight line ``ly = c0 + c1 lx``: coefficients, covariance of c1 (scaled by redchi if w is None)."""
    J = np.column_stack([np.ones_like(lx), lx])
    wt = np.ones_like(lx) if w is None else w
    coef, *_ = np.linalg.lstsq(J * wt[:, None], ly * wt, rcond=None)
    r = (ly - J @ coef) * wt
    dof = lx.size - 2
    scale = float(r @ r) / dof if (w is None and dof > 0) else 1.0
    cov, _ = covariance(J * wt[:, None], scale=scale)
    return coef, math.sqrt(cov[1, 1]) if np.isfinite(cov[1, 1]) else math.inf


def _check_xy(x, tau, tau_err, min_points):
    x, tau = np.asarray(x, float), np.asarray(tau, float)
    if x.ndim != 1 or x.shape != tau.shape:
        raise InputError(f"x and tau must be 1-d arrays of the same length, got {x.shape} and {tau.shape}")
    if not (np.isfinite(x).all() and np.isfinite(tau).all() and (x > 0).all() and (tau > 0).all()):
        raise InputError("x and tau must be finite and > 0 (a power law is fitted in ln-ln)")
    if isinstance(min_points, bool) or not isinstance(min_points, int) or min_points < 3:
        raise InputError(f"min_points must be an integer >= 3, got {min_points!r}")
    if np.unique(x).size < min_points:
        raise InputError(f"need at least min_points = {min_points} distinct x, got {np.unique(x).size}")
    if tau_err is not None:
        tau_err = np.asarray(tau_err, float)
        if tau_err.shape != tau.shape or not (np.isfinite(tau_err).all() and (tau_err > 0).all()):
            raise InputError("tau_err must be finite, > 0 and of the shape of tau")
    order = np.argsort(x, kind="stable")
    return x[order], tau[order], None if tau_err is None else tau_err[order]


def fit_power_law(x, tau, tau_err=None, *, min_points=4):
    """Fit ``tau = C x**(-a)`` with an error that includes the fitting window.

    Parameters
    ----------
    x, tau : array_like
        Control parameter (``gammadot`` or ``sigma - sigma_Y``) and times, all > 0.
    tau_err : array_like, optional
        One-sigma errors of ``tau`` (seed-averaged lattice runs); without them the fit is
        unweighted in ``ln tau`` and its covariance is scaled by the reduced chi-square.
    min_points : int
        Smallest window (>= 3, so each window has a degree of freedom).

    Returns
    -------
    PowerLawFit
    """
    x, tau, tau_err = _check_xy(x, tau, tau_err, min_points)
    lx, ly = np.log(x), np.log(tau)
    w = None if tau_err is None else tau / tau_err          # 1 / error of ln tau
    coef, err_ref = _line(lx, ly, w)
    rows = []
    N = x.size
    for i in range(N - min_points + 1):
        for j in range(i + min_points, N + 1):
            if np.unique(x[i:j]).size < 3:
                continue
            c, e = _line(lx[i:j], ly[i:j], None if w is None else w[i:j])
            rows.append((i, j, -c[1], e))
    a_ref = -float(coef[1])
    a_w = np.array([r[2] for r in rows])
    e_w = np.array([r[3] for r in rows])
    ok = np.isfinite(e_w) & (e_w > 0)
    drift = (excess_scatter(a_w[ok] - a_ref, e_w[ok], err_ref) if ok.any() and err_ref > 0
             else float(np.sqrt(np.mean((a_w - a_ref) ** 2))) if rows else 0.0)
    out = PowerLawFit(exponent=a_ref, error_fit=float(err_ref), error_window=float(drift),
                      error=math.hypot(err_ref, drift), prefactor=float(math.exp(coef[0])),
                      x=x, tau=tau, points=int(N),
                      windows={"start": np.array([r[0] for r in rows]), "stop": np.array([r[1] for r in rows]),
                               "exponent": a_w, "error": e_w})
    out._provenance = make_provenance({"min_points": min_points, "weighted": tau_err is not None},
                                      "power law in ln-ln, every window", precision="float64")
    return out
