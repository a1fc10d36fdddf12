"""Exponents of the fluidisation time: ``tau_f ~ gammadot**(-a)`` and ``tau_f ~ (sigma - sigma_Y)**(-b)``.

fit_power_law
    ``ln tau = ln C - a ln x`` by least squares on every contiguous window of at least
    ``min_points`` points; the error of ``a`` is the covariance error of the fit over all
    points combined with the drift over windows, by the error model of
    :func:`alys.numerics.fitting.window_scan` (the random-effects spread of the window
    exponents beyond what their own errors explain, the same function, not a copy).
fit_exponent
    ``fit_power_law`` for each operational definition of ``tau_f``
    (:mod:`.times`); the quoted exponent is that of the reference definition and its
    error adds, in quadrature, the rms difference of the other definitions' exponents
    from it. Definitions that do not exist over enough points (no overshoot, say) are
    listed as unused, not silently dropped.
creep_exponent
    ``fit_exponent`` against ``sigma - sigma_Y`` for a stated ``sigma_Y``.
"""
from __future__ import annotations

import math

import numpy as np

from alys.core.errors import InputError
from alys.core.result import Result, make_provenance
from alys.numerics.fitting.window import excess_scatter
from alys.numerics.stats import covariance

__all__ = ["PowerLawFit", "ExponentFit", "fit_power_law", "fit_exponent", "creep_exponent"]


class PowerLawFit(Result):
    """``tau = prefactor * x**(-exponent)`` with window errors.

    Keys: ``exponent``, ``error_fit`` (covariance error of the all-points fit),
    ``error_window`` (drift over windows), ``error = hypot(error_fit, error_window)``,
    ``prefactor``, ``x``, ``tau``, ``windows`` (``start``, ``stop``, ``exponent``,
    ``error`` per window), ``points``.
    """


class ExponentFit(Result):
    """The exponent of ``tau_f`` over several definitions.

    Keys: ``exponent`` (reference definition), ``error`` (``hypot`` of ``error_fit``,
    ``error_window`` and ``error_definition``), ``reference`` (its name), ``definitions``
    (name -> :class:`PowerLawFit`), ``unused`` (names with too few points), ``variable``
    (what ``x`` is), ``x``.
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


def fit_exponent(x, times, tau_err=None, *, reference=None, min_points=4, variable="gammadot"):
    """The exponent of ``tau_f`` in ``x`` over several definitions of ``tau_f``.

    Parameters
    ----------
    x : array_like
        Control parameter, one per run.
    times : mapping
        Definition name -> times, one per run (None or NaN where the definition does not
        exist for that run: those runs are left out of that definition's fit).
    tau_err : mapping, optional
        Definition name -> one-sigma errors of the times.
    reference : str, optional
        The definition quoted (default: the first of ``times``).
    min_points : int
        Smallest window; a definition with fewer valid runs is ``unused``.
    variable : str
        What ``x`` is (recorded).

    Returns
    -------
    ExponentFit
    """
    if not times:
        raise InputError("times must name at least one definition of tau_f")
    x = np.asarray(x, float)
    reference = next(iter(times)) if reference is None else reference
    if reference not in times:
        raise InputError(f"reference must be one of {list(times)}, got {reference!r}")
    fits, unused = {}, []
    for name, tau in times.items():
        tau = np.array([np.nan if v is None else v for v in tau], float)
        if tau.shape != x.shape:
            raise InputError(f"times[{name!r}] must have one entry per x ({x.size}), got {tau.size}")
        good = np.isfinite(tau) & (tau > 0)
        err = None if tau_err is None or tau_err.get(name) is None else np.asarray(tau_err[name], float)[good]
        if np.unique(x[good]).size < min_points:
            unused.append(name)
            continue
        fits[name] = fit_power_law(x[good], tau[good], err, min_points=min_points)
    if reference not in fits:
        raise InputError(f"the reference definition {reference!r} exists at fewer than "
                         f"min_points = {min_points} values of {variable}")
    ref = fits[reference]
    others = [f.exponent - ref.exponent for k, f in fits.items() if k != reference]
    e_def = float(np.sqrt(np.mean(np.square(others)))) if others else 0.0
    out = ExponentFit(exponent=ref.exponent, error=math.sqrt(ref.error ** 2 + e_def ** 2),
                      error_fit=ref.error_fit, error_window=ref.error_window, error_definition=e_def,
                      reference=reference, definitions=fits, unused=unused, variable=variable,
                      x=x)
    out._provenance = make_provenance({"min_points": min_points, "reference": reference,
                                       "definitions": list(times), "variable": variable},
                                      "fluidisation exponent: power law per definition, window and "
                                      "definition spread in quadrature", precision="float64")
    return out


def creep_exponent(sigma, times, sigma_Y, tau_err=None, *, reference=None, min_points=4):
    """``fit_exponent`` of creep times against ``sigma - sigma_Y``.

    Raises
    ------
    InputError
        When some ``sigma <= sigma_Y``.
    """
    sigma, sigma_Y = np.asarray(sigma, float), float(sigma_Y)
    if not math.isfinite(sigma_Y) or (sigma <= sigma_Y).any():
        raise InputError(f"every sigma must exceed sigma_Y = {sigma_Y}, got min {sigma.min()}")
    out = fit_exponent(sigma - sigma_Y, times, tau_err, reference=reference, min_points=min_points,
                       variable="sigma - sigma_Y")
    out["sigma_Y"] = sigma_Y
    return out
