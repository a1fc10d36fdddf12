"""Fit the mean-field (ALYS) model's flow curve to a measured one.

The fitted model is the Hébraud–Lequeux family of eq. (2) of the paper: one yield
threshold ``sigma_c``, closure ``D = alpha Gamma``, ``Sigma = G0 tau gammadot`` with a
constant ``G0 tau``, and a residual stress ``Delta+ = delta(sigma - x0)`` after a yield
(``x0 = 0``: full relaxation, the default; ``partial=True`` frees ``x0``).

The steady state is invariant under ``sigma -> lam sigma``, ``alpha -> lam**2 alpha``,
``Sigma -> lam Sigma`` (and ``x0 -> lam x0``), so

    sigma_M(gammadot) = sigma_c * F(a, xi; u),   a = alpha / sigma_c**2,
                        xi = x0 / sigma_c,       u = (G0 tau / sigma_c) gammadot,

and only the dimensionless ``F`` (the exact solver on ``Model(a, Dirac(1), Dirac(xi))``)
is ever computed. The optimiser works on ``p = (ln sigma_c, ln s, a[, xi])`` with
``s = G0 tau / sigma_c``: ``sigma_c`` is a pure amplitude (``d sigma_M / d ln sigma_c =
sigma_M`` exactly) and ``ln s`` shifts the curve along ``ln gammadot``, so the
Jacobian needs finite differences only in ``ln u``, ``a`` and ``xi``.

Public API
----------
fit_model
    One fit, no initial guess needed; returns a :class:`ModelFit`.
model_stress
    The forward model ``sigma_M(gammadot)`` for physical parameters.
ModelFit
    The result: parameters with covariance errors, ``alpha / alpha_c``, the regime,
    ``fit_report()``, ``eval()``, ``eval_uncertainty()``, ``plot()``.
"""
from __future__ import annotations

import math
import time
from functools import lru_cache

import numpy as np

from numerics.meanfield.exact import steady_state
from .hb import _as_1d, _unpack, check_flow_curve, plot_curve_fit
from alys.result import Result, SolverError, make_provenance

__all__ = ["ModelFit", "fit_model", "model_stress", "A_MAX", "XI_MAX"]

#: Default upper bound of ``a = alpha / sigma_c**2``: twice alpha_c of full relaxation,
#: so a fit may cross into the Newtonian branch and say so.
A_MAX = 1.0
#: Default bound on ``|xi| = |x0| / sigma_c`` (the residual must stay inside the threshold).
XI_MAX = 0.9
_A_MIN = 1e-4
#: Above this |correlation| the message warns that the covariance is only a linear estimate.
_DEGENERATE = 0.999
#: Range of ``u = Sigma / sigma_c`` the solver is asked about (float64-safe, see exact.py).
_U_RANGE = (1e-14, 1e4)
#: Finite-difference steps: central differences, truncation ~h**2, round-off ~1e-13/h.
_H_LNU, _H_A, _H_XI = 1e-4, 1e-5, 1e-5
#: The start grid: ``a`` as fractions of alpha_c, ``xi`` values (partial fits).
_A_GRID = (0.02, 0.1, 0.25, 0.4, 0.55, 0.7, 0.8, 0.88, 0.94, 0.98, 1.0, 1.05, 1.2, 1.5, 2.0)
_XI_GRID = (-0.5, 0.0, 0.5)
_MASTER = np.geomspace(*_U_RANGE, 109)   # 6 nodes per decade for the start grid
_LNS_STEP = math.log(10) / 8


@lru_cache(maxsize=256)
def _alpha_c(xi):
    """Dimensionless alpha_c of ``Model(., Dirac(1), Dirac(xi))`` from the asymptotics engine."""
    from asymptotics.coefficients import critical_alpha
    from alys.model import Dirac, Model
    return float(critical_alpha(Model(1, residual=Dirac(float(xi)))))


class _Scaled:
    """The dimensionless flow curve ``F(a, xi; u)``, with a few recent solves cached
    (the optimiser asks for the residual, then the Jacobian, at the same point)."""

    def __init__(self, tol):
        self.tol = tol
        self.nsolve = 0
        self._last = {}

    def __call__(self, a, xi, u, tol=None):
        from alys.model import Dirac, Model
        key = (float(a), float(xi), u.tobytes(), tol)
        hit = self._last.get(key)
        if hit is not None:
            return hit
        model = Model(float(a), residual=Dirac(float(xi)))
        ss = steady_state(model, u, tol=self.tol if tol is None else tol)
        self.nsolve += 1
        out = (np.asarray(ss.sigma_M, dtype=float), np.asarray(ss.error_estimate, dtype=float))
        if len(self._last) > 8:
            self._last.clear()
        self._last[key] = out
        return out

    def value(self, a, xi, u):
        return self(a, xi, u)[0]

    def gradient(self, a, xi, u, partial):
        """``F`` and its derivatives in ``ln u``, ``a`` (and ``xi``) at the points ``u``."""
        F = self.value(a, xi, u)
        e = math.exp(_H_LNU)
        both = self.value(a, xi, np.concatenate([u * e, u / e]))
        cols = [(both[:u.size] - both[u.size:]) / (2 * _H_LNU)]
        h = _H_A * max(a, 1e-2)
        cols.append((self.value(a + h, xi, u) - self.value(a - h, xi, u)) / (2 * h))
        if partial:
            cols.append((self.value(a, xi + _H_XI, u) - self.value(a, xi - _H_XI, u)) / (2 * _H_XI))
        return F, np.column_stack(cols)


def model_stress(gammadot, sigma_c, alpha, G0tau, x0=0.0, tol=1e-10):
    """Steady-state stress of the fitted model family, in physical units.

    Parameters
    ----------
    gammadot : array_like, shape (N,)
        Shear rates, > 0.
    sigma_c : float
        Yield threshold (stress), > 0.
    alpha : float
        Closure coefficient (stress**2), > 0.
    G0tau : float
        ``G0 * tau`` (stress times time), > 0, so that ``Sigma = G0tau * gammadot``.
    x0 : float
        Residual stress after a yield, ``|x0| < sigma_c`` (0: full relaxation).
    tol : float
        Relative tolerance passed to :func:`numerics.exact.steady_state`.

    Returns
    -------
    ndarray, shape (N,)
        ``sigma_M = sigma_c * F(alpha / sigma_c**2, x0 / sigma_c; G0tau gammadot / sigma_c)``.
    """
    x = np.atleast_1d(_as_1d(gammadot, "gammadot"))
    if (x <= 0).any():
        raise ValueError(f"shear rates must be > 0, got {x[x <= 0][0]:g}")
    for name, v in (("sigma_c", sigma_c), ("alpha", alpha), ("G0tau", G0tau)):
        if not (np.isfinite(v) and v > 0):
            raise ValueError(f"{name} must be finite and > 0, got {v!r}")
    if not abs(x0) < sigma_c:
        raise ValueError(f"|x0| must be < sigma_c, got x0={x0!r}, sigma_c={sigma_c!r}")
    F = _Scaled(tol).value(alpha / sigma_c ** 2, x0 / sigma_c, G0tau / sigma_c * x)
    return sigma_c * F


# --- input checks ----------------------------------------------------------------------

def _check(gammadot, sigma, sigma_err, residuals, nparams):
    """Validated float arrays; every failure is one ValueError naming the problem."""
    names = ("sigma_c", "alpha", "G0tau", "x0")[:nparams]
    x, y, err = check_flow_curve(gammadot, sigma, sigma_err, residuals, names, kind="model")
    if (y <= 0).any():
        i = int(np.flatnonzero(y <= 0)[0])
        raise ValueError(f"stresses must be > 0: the model stress is positive at every "
                         f"rate (sigma[{i}] = {y[i]:g})")
    span = math.log10(x.max() / x.min())
    if span > math.log10(_U_RANGE[1] / _U_RANGE[0]) - 2:
        raise ValueError(f"the shear rates span {span:.1f} decades, more than the "
                         f"{math.log10(_U_RANGE[1] / _U_RANGE[0]) - 2:.0f} the fit supports")
    return x, y, err


# --- the problem -----------------------------------------------------------------------

class _Problem:
    """Weighted residuals ``c * (sigma_c F(a, xi; s x) - y)`` in internal parameters.

    ``p = (ln sigma_c, ln s, a[, xi])``. The weights ``c`` are ``1/y`` (relative),
    ``1/y_ref`` (absolute, ``y_ref`` the median stress: O(1) residuals for the
    optimiser) or ``1/err`` (given errors).
    """

    def __init__(self, x, y, err, residuals, partial, F):
        self.x, self.y, self.err, self.partial, self.F = x, y, err, partial, F
        self.residuals = residuals
        self.y_ref = float(np.median(y))
        if err is not None:
            self.c = 1.0 / err
        elif residuals == "relative":
            self.c = 1.0 / y
        else:
            self.c = np.full_like(y, 1.0 / self.y_ref)
        self.npar = 4 if partial else 3

    def unpack(self, p):
        return math.exp(p[0]), math.exp(p[1]), p[2], (p[3] if self.partial else 0.0)

    def model(self, p, x=None):
        sc, s, a, xi = self.unpack(p)
        return sc * self.F.value(a, xi, s * (self.x if x is None else x))

    def resid(self, p):
        return self.c * (self.model(p) - self.y)

    def model_jac(self, p, x=None):
        """``d sigma_M / d p`` at the rates ``x`` (default: the data), shape (N, npar)."""
        sc, s, a, xi = self.unpack(p)
        F, dF = self.F.gradient(a, xi, s * (self.x if x is None else x), self.partial)
        return sc * np.column_stack([F, dF])

    def jac(self, p):
        return self.c[:, None] * self.model_jac(p)


def _bounds(x, a_max, xi_max, partial):
    lo_s = math.log(_U_RANGE[0] / x.min())
    hi_s = math.log(_U_RANGE[1] / x.max())
    lo = [-np.inf, lo_s, _A_MIN] + ([-xi_max] if partial else [])
    hi = [np.inf, hi_s, a_max] + ([xi_max] if partial else [])
    return np.array(lo), np.array(hi)


def _start(prob, a_max, xi_max):
    """Best grid node over ``(a, xi, ln s)``, with ``sigma_c`` profiled in closed form.

    For each ``(a, xi)`` node one solve on a master grid of ``u`` (6 per decade over
    ``_U_RANGE``) gives ``F``; every ``ln s`` on a 1/8-decade grid is then a log-log
    interpolation, and the best amplitude ``sigma_c`` of ``c (sigma_c F - y)`` is linear.
    Points whose float64 value is unreliable (Newtonian branch at tiny ``u``) are skipped.
    """
    x, y, c = prob.x, prob.y, prob.c
    lo, hi = _bounds(x, a_max, xi_max, prob.partial)
    ln_s = np.arange(lo[1], hi[1], _LNS_STEP)
    if ln_s.size == 0:
        ln_s = np.array([0.5 * (lo[1] + hi[1])])
    lu = np.log(x)[None, :] + ln_s[:, None]                     # (S, N)
    lm = np.log(_MASTER)
    xis = [x0 for x0 in _XI_GRID if abs(x0) <= xi_max] if prob.partial else [0.0]
    best = (np.inf, None)
    for xi in xis:
        ac = _alpha_c(xi)
        for frac in _A_GRID:
            a = frac * ac
            if not _A_MIN <= a <= a_max:
                continue
            F, err = prob.F(a, xi, _MASTER, tol=np.inf)
            ok = (F > 0) & (err < 1e-2)
            if ok.sum() < 2:
                continue
            Fi = np.exp(np.interp(lu, lm[ok], np.log(F[ok])))
            valid = (lu >= lm[ok][0]) & (lu <= lm[ok][-1])
            w = c * c
            sc = (w * Fi * y).sum(axis=1) / (w * Fi * Fi).sum(axis=1)
            cost = ((c * (sc[:, None] * Fi - y)) ** 2).sum(axis=1)
            cost[~valid.all(axis=1)] = np.inf
            k = int(np.argmin(cost))
            if cost[k] < best[0]:
                p = [math.log(sc[k]), ln_s[k], a] + ([xi] if prob.partial else [])
                best = (cost[k], np.array(p))
    if best[1] is None:
        raise SolverError("model fit: no start point on the (alpha, G0tau) grid gave a "
                          "finite cost", npoints=x.size, a_max=a_max)
    return best[1]


def _cov(J, scale):
    """Pseudo-inverse of ``J^T J`` (SVD, tiny singular values dropped) times ``scale``."""
    _, sv, Vt = np.linalg.svd(J, full_matrices=False)
    keep = sv > np.finfo(float).eps * max(J.shape) * sv[0]
    inv = np.where(keep, 1.0 / np.where(keep, sv, 1.0) ** 2, 0.0)
    inv[~keep] = np.inf          # an undetermined direction has an infinite error, not zero
    with np.errstate(invalid="ignore"):
        cov = (Vt.T * inv) @ Vt * scale
    cond = float(sv[0] / sv[-1]) if sv[-1] > 0 else math.inf
    return cov, cond


# --- result -----------------------------------------------------------------------------

_PHYSICAL = ("sigma_c", "alpha", "G0tau", "x0")


class ModelFit(Result):
    """Result of a mean-field model fit (dict with attribute access).

    Attributes
    ----------
    sigma_c, alpha, G0tau, x0 : float
        Physical parameters: threshold (stress), closure coefficient (stress**2),
        ``G0 tau`` (stress * time) and residual stress (0 unless ``partial``).
    sigma_c_err, alpha_err, G0tau_err, x0_err : float
        One-standard-deviation errors from the covariance (``x0_err`` 0 when fixed).
    a, a_err, xi, xi_err : float
        Dimensionless ``alpha / sigma_c**2`` and ``x0 / sigma_c``, with errors.
    alpha_c, alpha_c_err : float
        Implied ``alpha_c = sigma_c**2 * alpha_c(xi)`` (stress**2).
    alpha_over_alpha_c, alpha_over_alpha_c_err : float
        Distance to the critical coupling, ``a / alpha_c(xi)``.
    regime : str
        ``'below'`` or ``'above'`` alpha_c (``'critical'`` only on equality), by the
        fitted value; ``regime_sigma = (1 - alpha/alpha_c) / error`` says how many
        standard errors below alpha_c it lies (negative: above).
    sigma_Y, sigma_Y_err : float
        Model yield stress: ``sigma_M`` at ``Sigma = 1e-14 sigma_c`` below alpha_c
        (relative error ~1e-7 from the ``Sigma**(1/2)`` term), 0 above.
    param_names : list of str
        Order of ``covar``: the free ones of ``sigma_c, alpha, G0tau, x0``.
    covar : ndarray, shape (k, k)
        Covariance of the free physical parameters.
    correl : ndarray, shape (k, k)
        Correlation matrix of the same.
    redchi, chisqr : float
        Reduced and total chi-square of ``residuals`` (Pa**2 for absolute residuals).
    residuals : ndarray
        ``(model - data)/data``, ``model - data`` or ``(model - data)/sigma_err``.
    residual_kind : str
        ``'relative'``, ``'absolute'`` or ``'errors'``.
    window : tuple of float
        ``(gammadot_min, gammadot_max)`` of the data; ``Sigma_range`` the same in units
        of ``sigma_c`` (``u = G0tau gammadot / sigma_c``).
    success, status, message
        ``status`` 0: converged; 1: no degrees of freedom; 2: a parameter at a bound of
        its search box (named in ``message``), so the model cannot describe the data
        inside it.
    method : str
        Start and optimiser used.
    nfev, njev, nsolve : int
        Residual and Jacobian evaluations, and exact-solver calls (start grid included).
    wall_s : float
    bootstrap : Result or None
        With ``bootstrap=n``: ``names`` (sigma_c, alpha, G0tau, x0, alpha_over_alpha_c),
        ``samples`` (n_ok, 5), ``std``, ``ci95``, ``nboot``, ``nfail``, ``seed``.
    provenance : dict
        Data source, residual kind, bounds, solver tolerance, package version.
    """

    def _problem(self):
        prob = _Problem(self.gammadot, self.sigma, self.sigma_err, "relative",
                        self.partial, _Scaled(self._provenance["tol"]))
        return prob, np.asarray(self.p_internal, dtype=float)

    def eval(self, gammadot=None):
        """Model stress at ``gammadot`` (default: the fitted rates)."""
        x = self.gammadot if gammadot is None else np.atleast_1d(_as_1d(gammadot, "gammadot"))
        prob, p = self._problem()
        return prob.model(p, x)

    def eval_uncertainty(self, gammadot=None, sigma=1.0):
        """Delta-method standard error of the model stress, times ``sigma``."""
        x = self.gammadot if gammadot is None else np.atleast_1d(_as_1d(gammadot, "gammadot"))
        prob, p = self._problem()
        G = prob.model_jac(p, x)
        var = np.einsum("ij,jk,ik->i", G, np.asarray(self.covar_internal), G)
        return sigma * np.sqrt(np.maximum(var, 0.0))

    def fit_report(self):
        """Human-readable report, in the style of ``lmfit.ModelResult.fit_report``."""
        relax = "partial relaxation, x0 free" if self.partial else "full relaxation, x0 = 0"
        lines = ["[[Model]]",
                 "    ALYS mean field (Hebraud-Lequeux): sigma_M = sigma_c * F(alpha/sigma_c^2, "
                 "x0/sigma_c; G0tau*gammadot/sigma_c)",
                 f"    {relax}",
                 "[[Fit Statistics]]",
                 f"    method             = {self.method}",
                 f"    residuals          = {self.residual_kind}",
                 f"    # data points      = {self.ndata}",
                 f"    # variables        = {len(self.param_names)}",
                 f"    window             = [{self.window[0]:.6g}, {self.window[1]:.6g}]"
                 f"  (Sigma/sigma_c in [{self.Sigma_range[0]:.3g}, {self.Sigma_range[1]:.3g}])",
                 f"    chi-square         = {self.chisqr:.6g}",
                 f"    reduced chi-square = {self.redchi:.6g}",
                 f"    evaluations        = {self.nfev} residual, {self.njev} jacobian, "
                 f"{self.nsolve} solver calls",
                 f"    wall time          = {self.wall_s:.3g} s",
                 f"    success            = {self.success}  ({self.message})",
                 "[[Variables]]"]
        for name in ("sigma_c", "alpha", "G0tau", "x0"):
            v, e = self[name], self[name + "_err"]
            fixed = name not in self.param_names
            rel = f" ({100 * e / abs(v):.3g}%)" if v and np.isfinite(e) and not fixed else ""
            lines.append(f"    {name + ':':9s} {v:.10g}" + (" (fixed)" if fixed else f" +/- {e:.4g}{rel}"))
        lines.append("[[Derived]]")
        for name, label in (("a", "alpha/sigma_c^2"), ("alpha_c", "alpha_c"),
                            ("alpha_over_alpha_c", "alpha/alpha_c"), ("sigma_Y", "sigma_Y")):
            lines.append(f"    {label + ':':17s} {self[name]:.10g} +/- {self[name + '_err']:.4g}")
        lines.append(f"    regime:           {self.regime} alpha_c "
                     f"({abs(self.regime_sigma):.3g} standard errors {'below' if self.regime_sigma > 0 else 'above'})")
        if self.get("bootstrap"):
            b = self.bootstrap
            lines.append(f"[[Bootstrap]] ({b.nboot} resamples, {b.nfail} failed, seed {b.seed})")
            for i, name in enumerate(b.names):
                lines.append(f"    {name + ':':19s} std {b.std[i]:.4g}, "
                             f"95% [{b.ci95[0][i]:.6g}, {b.ci95[1][i]:.6g}]")
        lines.append("[[Correlations]] (|corr| > 0.1)")
        k = len(self.param_names)
        for i in range(k):
            for j in range(i + 1, k):
                rho = self.correl[i, j]
                if np.isfinite(rho) and abs(rho) > 0.1:
                    lines.append(f"    C({self.param_names[i]}, {self.param_names[j]}) = {rho:+.4f}")
        return "\n".join(lines)

    def plot(self, ax=None, band=2.0):
        """Data and fitted model flow curve on log-log axes.

        Parameters
        ----------
        ax : matplotlib Axes, optional
        band : float
            Half-width of the shaded model band in standard deviations (0: none).

        Returns
        -------
        matplotlib.axes.Axes
        """
        label = (f"mean-field fit: α/α_c = {self.alpha_over_alpha_c:.3g} "
                 f"± {self.alpha_over_alpha_c_err:.2g}")
        return plot_curve_fit(self, label, band, ("σ_Y", self.sigma_Y), ax)

    def summary(self):
        """The scalar fields as a plain dict (for JSON and tables)."""
        keys = ["sigma_c", "sigma_c_err", "alpha", "alpha_err", "G0tau", "G0tau_err", "x0",
                "x0_err", "alpha_c", "alpha_c_err", "alpha_over_alpha_c",
                "alpha_over_alpha_c_err", "regime", "regime_sigma", "sigma_Y", "sigma_Y_err", "redchi",
                "ndata", "residual_kind", "success", "message", "wall_s"]
        out = {k: self[k] for k in keys}
        if self.get("bootstrap"):
            out["bootstrap_std"] = dict(zip(self.bootstrap.names, self.bootstrap.std))
        return out


# --- the fit ------------------------------------------------------------------------------

def fit_model(gammadot, sigma=None, sigma_err=None, *, partial=False, residuals="relative",
              a_max=A_MAX, xi_max=XI_MAX, scale_covar=None, p0=None, solver_tol=1e-10,
              max_nfev=200, bootstrap=0, seed=0, source=None):
    """Fit the mean-field model's flow curve to data, without an initial guess.

    Parameters
    ----------
    gammadot : array_like, shape (N,), or flow curve
        Shear rates, > 0. A flow-curve object (``.gammadot``, ``.sigma``, optional
        ``.sigma_err``) may be passed instead, with ``sigma`` omitted.
    sigma : array_like, shape (N,)
        Stresses, > 0.
    sigma_err : array_like, shape (N,), optional
        One-standard-deviation stress errors; the residuals are then
        ``(model - data)/sigma_err`` and the covariance is not rescaled.
    partial : bool
        Free the residual stress ``x0`` (partial relaxation); default ``x0 = 0``.
    residuals : {'relative', 'absolute'}
        Without ``sigma_err``: minimise ``(model - data)/data`` (default) or
        ``model - data``, as in :func:`numerics.fit.fit_hb`.
    a_max : float
        Upper bound of ``a = alpha / sigma_c**2`` (default 1, twice ``alpha_c`` of
        full relaxation, so data on the Newtonian branch are fitted there, not clipped).
    xi_max : float
        Bound on ``|x0| / sigma_c`` (default 0.9), with ``partial``.
    scale_covar : bool, optional
        Multiply the covariance by the reduced chi-square. Default: True without
        ``sigma_err``, False with it.
    p0 : dict, optional
        Start ``{'sigma_c', 'alpha', 'G0tau'[, 'x0']}`` instead of the start grid.
    solver_tol : float
        Relative tolerance of the exact solver inside the fit.
    max_nfev : int
        Most residual evaluations of the optimiser.
    bootstrap : int
        Number of residual-bootstrap refits (0: none), each started from the fit. The
        covariance errors are linear; with ``partial`` the parameters lie along a curved,
        nearly degenerate valley and the bootstrap spread is the safer error bar.
    seed : int or numpy.random.SeedSequence
        Seed of the bootstrap.
    source : str, optional
        Where the data came from (file, sample), recorded in ``provenance``.

    Returns
    -------
    ModelFit

    Raises
    ------
    ValueError
        NaN or inf values, non-positive rates or stresses, mismatched lengths, fewer
        points (or distinct rates) than parameters, a bad ``p0`` or option.
    SolverError
        If the optimiser or the exact solver inside it fails; ``diagnostics`` holds the
        last parameters, the cost and the optimiser's message.

    Notes
    -----
    Start: for each node of a grid over ``a`` (15 fractions 0.02 ... 2 of ``alpha_c``, and
    ``xi`` in {-0.5, 0, 0.5} with ``partial``) the dimensionless curve is solved once on a
    master grid of ``u``; every shift ``ln s`` on a 1/8-decade grid is an interpolation,
    with ``sigma_c`` profiled in closed form. Then ``scipy.optimize.least_squares``
    (``trf``, bounded) on ``(ln sigma_c, ln s, a[, xi])`` with an analytic amplitude and
    central-difference Jacobian. The covariance is ``(J^T J)^-1`` at the optimum (times
    the reduced chi-square when ``scale_covar``), mapped to the physical parameters and to
    ``alpha/alpha_c`` by the delta method.
    """
    t0 = time.perf_counter()
    npar = 4 if partial else 3
    if not (_A_MIN < a_max):
        raise ValueError(f"a_max must be > {_A_MIN:g}, got {a_max!r}")
    if not (0 < xi_max < 1):
        raise ValueError(f"xi_max must be in (0, 1), got {xi_max!r}")
    if not (solver_tol > 0):
        raise ValueError(f"solver_tol must be > 0, got {solver_tol!r}")
    if int(bootstrap) < 0:
        raise ValueError(f"bootstrap must be >= 0, got {bootstrap!r}")

    x, y, err = _check(*_unpack(gammadot, sigma, sigma_err), residuals, npar)
    order = np.argsort(x, kind="stable")
    x, y = x[order], y[order]
    err = None if err is None else err[order]
    F = _Scaled(solver_tol)
    prob = _Problem(x, y, err, residuals, partial, F)
    lo, hi = _bounds(x, a_max, xi_max, partial)

    if p0 is None:
        start, how = _start(prob, a_max, xi_max), "grid start"
    else:
        start, how = _p0(p0, partial, lo, hi), "given start"
    opt = _optimise(prob, start, lo, hi, max_nfev)
    p = opt.x
    sc, s, a, xi = prob.unpack(p)
    r = prob.resid(p)
    N = x.size
    nfree = N - npar
    chisqr = float(r @ r) * (prob.y_ref ** 2 if err is None and residuals == "absolute" else 1.0)
    redchi = chisqr / nfree if nfree > 0 else math.nan
    if scale_covar is None:
        scale_covar = err is None
    scale = (float(r @ r) / nfree if nfree > 0 else math.nan) if scale_covar else 1.0
    J = prob.jac(p)
    cov_p, cond = _cov(J, scale)

    # delta method: internal (ln sigma_c, ln s, a, xi) -> physical and derived quantities
    G0tau, alpha, x0 = s * sc, a * sc * sc, xi * sc
    ac = _alpha_c(xi)
    dac = (_alpha_c(xi + 1e-3) - _alpha_c(xi - 1e-3)) / 2e-3 if partial else 0.0
    z = [0.0] * (npar - 3)
    grads = {
        "sigma_c": [sc, 0.0, 0.0] + z,
        "alpha": [2 * alpha, 0.0, sc * sc] + z,
        "G0tau": [G0tau, G0tau, 0.0] + z,
        "x0": [x0, 0.0, 0.0, sc] if partial else None,
        "a": [0.0, 0.0, 1.0] + z,
        "xi": [0.0, 0.0, 0.0, 1.0] if partial else None,
        "alpha_c": [2 * ac * sc * sc, 0.0, 0.0] + ([sc * sc * dac] if partial else []),
        "alpha_over_alpha_c": [0.0, 0.0, 1.0 / ac] + ([-a * dac / ac ** 2] if partial else []),
    }
    u_low = np.array([_U_RANGE[0]])
    sY, dsY = F.gradient(a, xi, u_low, partial)
    grads["sigma_Y"] = [sc * sY[0], 0.0] + list(sc * dsY[0, 1:])

    def err_of(g):
        if g is None:
            return 0.0
        g = np.asarray(g)
        with np.errstate(invalid="ignore"):
            v = float(g @ cov_p @ g)
        return math.sqrt(v) if v >= 0 else math.nan

    names = list(_PHYSICAL[:npar])
    T = np.array([grads[n] for n in names])
    with np.errstate(invalid="ignore"):
        covar = T @ cov_p @ T.T
        d = np.sqrt(np.abs(np.diag(covar)))
        correl = covar / np.outer(d, d)
    ratio, ratio_err = a / ac, err_of(grads["alpha_over_alpha_c"])
    regime = "below" if ratio < 1 else "above" if ratio > 1 else "critical"
    sigma_Y, sigma_Y_err = (sc * float(sY[0]), err_of(grads["sigma_Y"])) if ratio < 1 else (0.0, 0.0)

    status, message = 0, f"converged ({opt.message})"
    # trf approaches a bound only asymptotically: "at" means within 1e-6 of the box width
    width = hi - lo
    at_bound = [nm for nm, v, l, h, w in zip(("sigma_c", "G0tau/sigma_c", "a", "xi"), p, lo, hi, width)
                if np.isfinite(w) and min(v - l, h - v) <= 1e-6 * w]
    off = np.abs(np.where(np.eye(npar, dtype=bool), 0.0, np.nan_to_num(correl)))
    i, j = np.unravel_index(int(np.argmax(off)), off.shape)
    if off[i, j] > _DEGENERATE:
        message += (f"; {names[i]} and {names[j]} nearly degenerate (|corr| = {off[i, j]:.5f}): "
                    "the linear covariance errors can understate the uncertainty")
    if nfree <= 0:
        status, message = 1, "no degrees of freedom: as many points as parameters, errors undefined"
    elif at_bound:
        status = 2
        message = (f"{', '.join(at_bound)} at a bound of the search box "
                   f"(a in [{_A_MIN:g}, {a_max:g}], |xi| <= {xi_max:g}, "
                   f"u in [{_U_RANGE[0]:g}, {_U_RANGE[1]:g}])")

    res_phys = r * prob.y_ref if err is None and residuals == "absolute" else r
    out = ModelFit(
        sigma_c=sc, sigma_c_err=err_of(grads["sigma_c"]),
        alpha=alpha, alpha_err=err_of(grads["alpha"]),
        G0tau=G0tau, G0tau_err=err_of(grads["G0tau"]),
        x0=x0, x0_err=err_of(grads["x0"]),
        a=a, a_err=err_of(grads["a"]), xi=xi, xi_err=err_of(grads["xi"]),
        alpha_c=ac * sc * sc, alpha_c_err=err_of(grads["alpha_c"]),
        alpha_over_alpha_c=ratio, alpha_over_alpha_c_err=ratio_err, regime=regime,
        regime_sigma=(1 - ratio) / ratio_err if ratio_err > 0 else math.copysign(math.inf, 1 - ratio),
        sigma_Y=sigma_Y, sigma_Y_err=sigma_Y_err,
        param_names=names, covar=covar, correl=correl,
        p_internal=p.tolist(), covar_internal=cov_p, cond=cond,
        redchi=redchi, chisqr=chisqr, ndata=N, nfree=nfree, partial=bool(partial),
        residuals=res_phys, residual_kind="errors" if err is not None else residuals,
        window=(float(x[0]), float(x[-1])), Sigma_range=(float(s * x[0]), float(s * x[-1])),
        gammadot=x, sigma=y, sigma_err=err,
        success=status == 0, status=status, message=message,
        method=f"{how} + scipy least_squares(trf), exact float64 solver",
        nfev=int(opt.nfev), njev=int(opt.njev or 0), nsolve=F.nsolve,
        error_estimate=ratio_err, wall_s=0.0, bootstrap=None,
    )
    out._provenance = make_provenance(
        {"source": source, "residuals": "errors" if err is not None else residuals,
         "partial": bool(partial), "a_max": a_max, "xi_max": xi_max, "scale_covar": bool(scale_covar),
         "start": how, "bootstrap": int(bootstrap or 0)},
        "fit_model", tol=solver_tol, precision="float64", seed=(seed.entropy if isinstance(seed, np.random.SeedSequence) else seed) if bootstrap else None)
    if bootstrap:
        out.bootstrap = _bootstrap(prob, p, lo, hi, max_nfev, int(bootstrap), seed)

    out.wall_s = time.perf_counter() - t0
    return out


def _optimise(prob, start, lo, hi, max_nfev):
    """Bounded ``least_squares`` from ``start``; a SolverError with diagnostics on failure."""
    from scipy.optimize import least_squares
    # strictly inside the box: trf starts from an interior point
    margin = np.where(np.isfinite(hi - lo), 1e-9 * (hi - lo), 0.0)
    start = np.clip(start, lo + margin, hi - margin)
    try:
        opt = least_squares(prob.resid, start, jac=prob.jac, bounds=(lo, hi), method="trf",
                            x_scale="jac", ftol=1e-10, xtol=1e-10, gtol=1e-10, max_nfev=max_nfev)
    except SolverError as exc:
        raise SolverError("model fit: the exact solver failed inside the optimiser",
                          cause=str(exc), start=start.tolist()) from exc
    if opt.status <= 0 or not np.all(np.isfinite(opt.fun)):
        raise SolverError(f"model fit did not converge: {opt.message}", status=opt.status,
                          p=opt.x.tolist(), cost=float(opt.cost), nfev=opt.nfev, start=start.tolist())
    return opt


_BOOT_NAMES = ("sigma_c", "alpha", "G0tau", "x0", "alpha_over_alpha_c")


def _physical(prob, p):
    """``(sigma_c, alpha, G0tau, x0, alpha/alpha_c)`` of internal parameters ``p``."""
    sc, s, a, xi = prob.unpack(p)
    return sc, a * sc * sc, s * sc, xi * sc, a / _alpha_c(xi)


def _bootstrap(prob, p, lo, hi, max_nfev, nboot, seed):
    """Residual bootstrap: resample the weighted residuals, rebuild data, refit from ``p``.

    The covariance is linear in the parameters; with partial relaxation ``(sigma_c, alpha,
    x0)`` lie along a curved, nearly degenerate valley where it can understate the spread.
    """
    ss = seed if isinstance(seed, np.random.SeedSequence) else np.random.SeedSequence(seed)
    rng = np.random.default_rng(ss)
    m = prob.model(p)
    r = prob.c * (m - prob.y)
    N = r.size
    pool = (r - r.mean()) * math.sqrt(N / max(N - prob.npar, 1))   # dof-inflated, centred
    relative = prob.err is None and prob.residuals == "relative"
    out, nfail = [], 0
    for _ in range(nboot):
        rs = pool[rng.integers(0, N, N)]
        # relative residuals: r = (m - y)/y  =>  y = m/(1 + r)
        ystar = m / np.maximum(1.0 + rs, 1e-3) if relative else m - rs / prob.c
        boot = _Problem(prob.x, ystar, prob.err, prob.residuals, prob.partial, prob.F)
        try:
            out.append(_physical(boot, _optimise(boot, p, lo, hi, max_nfev).x))
        except SolverError:
            nfail += 1
    samples = np.array(out, dtype=float).reshape(-1, len(_BOOT_NAMES))
    enough = len(samples) > 1
    return Result(names=list(_BOOT_NAMES), samples=samples,
                  std=samples.std(axis=0, ddof=1) if enough else np.full(len(_BOOT_NAMES), np.nan),
                  ci95=(np.percentile(samples, [2.5, 97.5], axis=0) if enough
                        else np.full((2, len(_BOOT_NAMES)), np.nan)),
                  nboot=nboot, nfail=nfail,
                  seed=ss.entropy if isinstance(seed, np.random.SeedSequence) else seed)


def _p0(p0, partial, lo, hi):
    """Internal start vector from a physical ``p0`` dict, validated."""
    need = list(_PHYSICAL[:4 if partial else 3])
    missing = [k for k in need[:3] if k not in p0]
    if missing:
        raise ValueError(f"p0 lacks {', '.join(missing)} (needs {', '.join(need)})")
    sc, alpha, G0tau = (float(p0[k]) for k in need[:3])
    if not all(np.isfinite(v) and v > 0 for v in (sc, alpha, G0tau)):
        raise ValueError(f"p0 values must be finite and > 0, got {p0!r}")
    p = [math.log(sc), math.log(G0tau / sc), alpha / sc ** 2]
    if partial:
        p.append(float(p0.get("x0", 0.0)) / sc)
    p = np.array(p)
    if np.any(p < lo) or np.any(p > hi):
        raise ValueError(f"p0 {p0!r} lies outside the search box (alpha/sigma_c^2 in "
                         f"[{lo[2]:g}, {hi[2]:g}], G0tau*gammadot/sigma_c in {_U_RANGE})")
    return p
