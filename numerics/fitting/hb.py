"""Herschel–Bulkley fits of flow curves, with exponent error bars and window sensitivity.

The model is ``sigma = sigma_y + A * gammadot**n`` (additive form) or, equivalently,
``sigma = sigma_y * (1 + (tau * gammadot)**n)`` (normalised form, ``A = sigma_y * tau**n``).

The fit needs no initial guess. At fixed ``n`` the model is linear in ``(sigma_y, A)``,
so the weighted least-squares problem is solved in closed form (with ``sigma_y >= 0``,
``A >= 0``) and the residual is profiled over ``n`` alone (variable projection): a dense
grid over ``n`` locates the global minimum of the profile, bounded Brent refines it, and a
few Gauss–Newton steps on all three parameters polish it to machine precision. The
result is deterministic: the same data always give the same numbers.

Public API
----------
fit_hb
    One fit; returns an :class:`HBFit`.
window_scan
    Fits of every contiguous window of at least ``min_points`` points, and a summary
    exponent whose error combines the covariance error with the drift over windows.
local_slope
    ``d ln(sigma - sigma_y) / d ln gammadot`` from the data.
plot_fit, plot_windows
    Matplotlib views (optional dependency, imported lazily); both return Axes.
"""
from __future__ import annotations

import math
import time

import numpy as np

from alys.result import Result

__all__ = ["HBFit", "WindowScan", "fit_hb", "hb", "hb_normalised", "window_scan",
           "local_slope", "plot_fit", "plot_windows", "N_BOUNDS"]

#: Default search interval for the exponent n.
N_BOUNDS = (1e-3, 2.0)
_GRID = 161          # profile grid over n: fine enough that the profile is unimodal between nodes
_NPARAMS = 3
_RESIDUALS = ("relative", "absolute")


def hb(gammadot, sigma_y, A, n):
    """Herschel–Bulkley stress ``sigma_y + A * gammadot**n``."""
    return sigma_y + A * np.power(gammadot, n)


def hb_normalised(gammadot, sigma_y, tau, n):
    """Normalised Herschel–Bulkley stress ``sigma_y * (1 + (tau * gammadot)**n)``."""
    return sigma_y * (1.0 + np.power(tau * np.asarray(gammadot, dtype=float), n))


# --- input checks ----------------------------------------------------------------------

def _as_1d(values, name):
    try:
        arr = np.asarray(values, dtype=float)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be numbers") from None
    if arr.ndim != 1:
        arr = arr.ravel() if arr.ndim == 0 or arr.size == max(arr.shape) else arr
        if arr.ndim != 1:
            raise ValueError(f"{name} must be one-dimensional, got shape {np.shape(values)}")
    bad = ~np.isfinite(arr)
    if bad.any():
        i = int(np.flatnonzero(bad)[0])
        raise ValueError(f"{name} contains NaN or inf (first at index {i}: {arr[i]!r})")
    return arr


def _unpack(gammadot, sigma, sigma_err):
    """Accept a flow-curve object (``.gammadot``, ``.sigma_M``, optional ``.sigma_M_err``)."""
    if sigma is None and hasattr(gammadot, "sigma_M") and hasattr(gammadot, "gammadot"):
        curve = gammadot
        err = getattr(curve, "sigma_M_err", None) if sigma_err is None else sigma_err
        if err is not None and not np.any(np.asarray(err, dtype=float) > 0):
            err = None                                       # exact solvers report zero errors
        return curve.gammadot, curve.sigma_M, err
    if sigma is None:
        raise ValueError("sigma is required (or pass a flow curve with .gammadot and .sigma_M)")
    return gammadot, sigma, sigma_err


def stress_errors(sigma_err, n):
    """Validated per-point stress errors (None stays None): ``n`` values, all > 0."""
    if sigma_err is None:
        return None
    err = _as_1d(sigma_err, "sigma_err")
    if err.size != n:
        raise ValueError(f"sigma_err and sigma differ in length ({err.size} and {n})")
    if (err <= 0).any():
        i = int(np.flatnonzero(err <= 0)[0])
        raise ValueError(f"stress errors must be > 0 (sigma_err[{i}] = {err[i]:g})")
    return err


def check_flow_curve(gammadot, sigma, sigma_err, residuals, params, kind="Herschel-Bulkley"):
    """Validated float arrays of a flow curve to be fitted with the parameters ``params``.

    Every failure is one ValueError naming the problem: the residual kind, lengths,
    fewer (distinct) rates than parameters, non-positive rates or stress errors.
    """
    if residuals not in _RESIDUALS:
        raise ValueError(f"residuals must be one of {_RESIDUALS}, got {residuals!r}")
    x = _as_1d(gammadot, "gammadot")
    y = _as_1d(sigma, "sigma")
    if x.size != y.size:
        raise ValueError(f"gammadot and sigma differ in length ({x.size} and {y.size})")
    k = len(params)
    if x.size < k:
        raise ValueError(f"fewer points than parameters: {x.size} point(s) for the "
                         f"{k} {kind} parameters ({', '.join(params)})")
    if (x <= 0).any():
        i = int(np.flatnonzero(x <= 0)[0])
        raise ValueError(f"shear rates must be > 0 (gammadot[{i}] = {x[i]:g})")
    if np.unique(x).size < k:
        raise ValueError(f"fewer distinct shear rates ({np.unique(x).size}) than the {k} {kind} parameters "
                         f"({', '.join(params)})")
    return x, y, stress_errors(sigma_err, y.size)


def _check(gammadot, sigma, sigma_err, residuals):
    x, y, err = check_flow_curve(gammadot, sigma, sigma_err, residuals, ("sigma_y", "A", "n"))
    if err is None and residuals == "relative" and (y <= 0).any():
        i = int(np.flatnonzero(y <= 0)[0])
        raise ValueError(f"relative residuals need stresses > 0 (sigma[{i}] = {y[i]:g}); "
                         "use residuals='absolute'")
    return x, y, err


# --- the core: variable projection in scaled units ---------------------------------------

class _Problem:
    """Scaled weighted least-squares problem ``r = c * (s + a*u**n - ys)``.

    ``u = gammadot / x_ref`` (geometric mean) and ``ys = sigma / y_ref`` keep the basis
    well conditioned: unscaled, ``sigma_y`` and ``A`` are nearly collinear when the rates
    span decades.
    """

    def __init__(self, x, y, err, residuals):
        self.x, self.y, self.err = x, y, err
        self.x_ref = float(np.exp(np.mean(np.log(x))))
        self.y_ref = float(np.median(np.abs(y))) or 1.0
        self.u = x / self.x_ref
        self.lu = np.log(self.u)
        self.ys = y / self.y_ref
        if err is not None:
            self.c = self.y_ref / err
        elif residuals == "relative":
            self.c = 1.0 / self.ys
        else:
            self.c = np.ones_like(self.ys)
        self.w = self.c ** 2
        self.nfev = 0

    def linear(self, n):
        """Best ``(s, a)`` and cost at each exponent in ``n`` (array), with s, a >= 0."""
        n = np.atleast_1d(np.asarray(n, dtype=float))
        P = np.exp(np.outer(n, self.lu))                     # (G, N)
        w, ys = self.w, self.ys
        S0 = w.sum()
        mean_y = (w * ys).sum() / S0
        mean_P = (P * w).sum(axis=1) / S0
        Pc = P - mean_P[:, None]                             # centred basis: no cancellation in the 2x2 solve
        den = (w * Pc * Pc).sum(axis=1)
        with np.errstate(divide="ignore", invalid="ignore"):
            a = np.where(den > 0, (w * Pc * (ys - mean_y)).sum(axis=1) / den, 0.0)
        s = mean_y - a * mean_P
        # nonnegativity: one active constraint at a time (two unknowns)
        neg_s = s < 0
        if neg_s.any():
            S2 = (w * P[neg_s] ** 2).sum(axis=1)
            a[neg_s] = np.maximum((w * P[neg_s] * ys).sum(axis=1) / S2, 0.0)
            s[neg_s] = 0.0
        neg_a = a < 0
        if neg_a.any():
            a[neg_a] = 0.0
            s[neg_a] = max(mean_y, 0.0)
        r = self.c * (s[:, None] + a[:, None] * P - ys)
        self.nfev += n.size
        return s, a, 0.5 * (r * r).sum(axis=1)

    def resid(self, theta):
        s, a, n = theta
        return self.c * (s + a * np.exp(n * self.lu) - self.ys)

    def jac(self, theta):
        s, a, n = theta
        P = np.exp(n * self.lu)
        return self.c[:, None] * np.column_stack([np.ones_like(P), P, a * P * self.lu])

    def to_physical(self, theta):
        s, a, n = theta
        return s * self.y_ref, a * self.y_ref * self.x_ref ** (-n), n

    def physical_jacobian(self, theta):
        """d(sigma_y, A, n) / d(s, a, n)."""
        s, a, n = theta
        A = a * self.y_ref * self.x_ref ** (-n)
        return np.array([[self.y_ref, 0.0, 0.0],
                         [0.0, self.y_ref * self.x_ref ** (-n), -A * math.log(self.x_ref)],
                         [0.0, 0.0, 1.0]])


def _profile_minimum(prob, n_bounds, grid):
    """Global minimum of the profiled cost over n: grid, then bounded Brent between nodes."""
    from scipy.optimize import minimize_scalar
    lo, hi = n_bounds
    ns = np.linspace(lo, hi, grid)
    _, _, cost = prob.linear(ns)
    k = int(np.argmin(cost))
    a, b = ns[max(k - 1, 0)], ns[min(k + 1, grid - 1)]
    opt = minimize_scalar(lambda t: prob.linear(t)[2][0], bounds=(a, b), method="bounded",
                          options={"xatol": 1e-7, "maxiter": 200})   # Gauss-Newton finishes
    n = float(opt.x) if opt.fun <= cost[k] else float(ns[k])
    s, a_, _ = prob.linear(n)
    return np.array([s[0], a_[0], n])


def _polish(prob, theta, n_bounds, maxiter=30):
    """Projected Gauss–Newton on (s, a, n) from the profile minimum, down to round-off."""
    r = prob.resid(theta)
    cost = 0.5 * r @ r
    for _ in range(maxiter):
        J = prob.jac(theta)
        free = np.ones(3, bool)
        # hold a parameter at its bound when the step would push it outside
        grad = J.T @ r
        if theta[0] <= 0 and grad[0] > 0:
            free[0] = False
        step = np.zeros(3)
        step[free] = np.linalg.lstsq(J[:, free], -r, rcond=None)[0]
        improved = False
        t = 1.0
        for _ in range(30):
            new = theta + t * step
            new[0] = max(new[0], 0.0)
            new[1] = max(new[1], 0.0)
            new[2] = min(max(new[2], n_bounds[0]), n_bounds[1])
            rn = prob.resid(new)
            cn = 0.5 * rn @ rn
            prob.nfev += 1
            if cn <= cost:
                improved = cn < cost
                theta, r, cost = new, rn, cn
                break
            t *= 0.5
        if not improved or np.all(np.abs(t * step) <= 1e-15 * (np.abs(theta) + 1e-300)):
            break
    return theta, r, cost


def _solve(x, y, err, residuals, n_bounds, grid):
    prob = _Problem(x, y, err, residuals)
    theta = _profile_minimum(prob, n_bounds, grid)
    theta, r, cost = _polish(prob, theta, n_bounds)
    return prob, theta, r, cost


def _cov(J, scale):
    """Pseudo-inverse of J^T J via SVD (tiny singular values dropped), times ``scale``."""
    _, sv, Vt = np.linalg.svd(J, full_matrices=False)
    keep = sv > np.finfo(float).eps * max(J.shape) * sv[0]
    inv = np.where(keep, 1.0 / np.where(keep, sv, 1.0) ** 2, 0.0)
    cond = float(sv[0] / sv[-1]) if sv[-1] > 0 else math.inf
    return (Vt.T * inv) @ Vt * scale, cond


# --- result -----------------------------------------------------------------------------

class HBFit(Result):
    """Result of a Herschel–Bulkley fit (dict with attribute access).

    Attributes
    ----------
    sigma_y, A, n, tau : float
        Fitted parameters; ``tau = (A / sigma_y)**(1/n)`` is the normalised-form time
        scale (NaN when ``sigma_y == 0``).
    sigma_y_err, A_err, n_err, tau_err : float
        One-standard-deviation errors from the covariance.
    param_names : list of str
        Order of ``covar``: ``['sigma_y', 'A', 'n']`` or ``['sigma_y', 'tau', 'n']``.
    covar : ndarray, shape (3, 3)
        Covariance of the parameters in ``param_names`` order.
    covar_hb : ndarray, shape (3, 3)
        Covariance of ``(sigma_y, A, n)`` whatever the form.
    redchi, chisqr : float
        Reduced and total chi-square of ``residuals``.
    residuals : ndarray
        ``(model - data)/data`` (relative), ``model - data`` (absolute) or
        ``(model - data)/sigma_err`` (given errors).
    window : tuple of float
        ``(gammadot_min, gammadot_max)`` of the fitted data.
    success, message, status
        ``status`` 0: converged; 1: no degrees of freedom; 2: degenerate (``A == 0`` or
        ``n`` at a bound of its search interval).
    bootstrap : Result or None
        ``samples`` (nboot, 3) of ``(sigma_y, A, n)``, ``std``, ``ci95``, ``seed``.
    """

    def eval(self, gammadot=None):
        """Model stress at ``gammadot`` (default: the fitted rates)."""
        x = self.gammadot if gammadot is None else np.asarray(gammadot, dtype=float)
        return hb(x, self.sigma_y, self.A, self.n)

    def eval_uncertainty(self, gammadot=None, sigma=1.0):
        """Delta-method standard error of the model stress, times ``sigma``.

        Parameters
        ----------
        gammadot : array_like, optional
            Rates (default: the fitted rates).
        sigma : float
            Number of standard deviations (lmfit convention).
        """
        x = np.atleast_1d(self.gammadot if gammadot is None else np.asarray(gammadot, dtype=float))
        P = np.power(x, self.n)
        G = np.column_stack([np.ones_like(P), P, self.A * P * np.log(x)])
        var = np.einsum("ij,jk,ik->i", G, self.covar_hb, G)
        return sigma * np.sqrt(np.maximum(var, 0.0))

    def fit_report(self):
        """Human-readable report, in the style of ``lmfit.ModelResult.fit_report``."""
        lines = ["[[Model]]",
                 "    Herschel-Bulkley: sigma = sigma_y + A*gammadot**n"
                 + ("  (= sigma_y*(1 + (tau*gammadot)**n))" if self.form == "normalised" else ""),
                 "[[Fit Statistics]]",
                 f"    method             = {self.method}",
                 f"    residuals          = {self.residual_kind}",
                 f"    # data points      = {self.ndata}",
                 f"    # variables        = {_NPARAMS}",
                 f"    window             = [{self.window[0]:.6g}, {self.window[1]:.6g}]",
                 f"    chi-square         = {self.chisqr:.6g}",
                 f"    reduced chi-square = {self.redchi:.6g}",
                 f"    function evals     = {self.nfev}",
                 f"    success            = {self.success}  ({self.message})",
                 "[[Variables]]"]
        names = ["sigma_y", "A", "n", "tau"]
        for name in names:
            v, e = self[name], self[name + "_err"]
            rel = f" ({100 * e / abs(v):.2f}%)" if v and np.isfinite(e) and np.isfinite(v) else ""
            lines.append(f"    {name + ':':9s} {v:.10g} +/- {e:.4g}{rel}")
        if self.get("bootstrap"):
            b = self.bootstrap
            lines.append(f"[[Bootstrap]] ({b.nboot} resamples, seed {b.seed})")
            for i, name in enumerate(["sigma_y", "A", "n"]):
                lines.append(f"    {name + ':':9s} std {b.std[i]:.4g}, "
                             f"95% [{b.ci95[0][i]:.6g}, {b.ci95[1][i]:.6g}]")
        lines.append("[[Correlations]] (|corr| > 0.1)")
        C = self.covar
        d = np.sqrt(np.diag(C))
        for i in range(3):
            for j in range(i + 1, 3):
                if d[i] > 0 and d[j] > 0:
                    rho = C[i, j] / (d[i] * d[j])
                    if abs(rho) > 0.1:
                        lines.append(f"    C({self.param_names[i]}, {self.param_names[j]}) = {rho:+.4f}")
        return "\n".join(lines)

    def plot(self, ax=None, **kw):
        """Same as :func:`plot_fit`."""
        return plot_fit(self, ax=ax, **kw)

    def summary(self):
        """The scalar fields as a plain dict (for JSON and tables)."""
        keys = ["sigma_y", "sigma_y_err", "A", "A_err", "n", "n_err", "tau", "tau_err",
                "redchi", "ndata", "window", "residual_kind", "form", "success", "message"]
        return {k: self[k] for k in keys}


def _bootstrap(prob, theta, r, err, residuals, n_bounds, grid, nboot, seed):
    """Residual bootstrap: resample the weighted residuals, rebuild data, refit."""
    ss = seed if isinstance(seed, np.random.SeedSequence) else np.random.SeedSequence(seed)
    rng = np.random.default_rng(ss)
    N = r.size
    f = prob.ys + r / prob.c                             # model in scaled units
    pool = (r - r.mean()) * math.sqrt(N / max(N - _NPARAMS, 1))   # dof-inflated, centred
    out, nfail = [], 0
    for _ in range(nboot):
        rs = pool[rng.integers(0, N, N)]
        if err is None and residuals == "relative":
            # r = (f - y)/y  =>  y = f/(1 + r)
            ystar = f / np.maximum(1.0 + rs, 1e-3)
        else:
            ystar = f - rs / prob.c
        try:
            ysphys = ystar * prob.y_ref
            p2, th2, _, _ = _solve(prob.x, ysphys, err, residuals, n_bounds, grid)
            out.append(p2.to_physical(th2))
        except (ValueError, np.linalg.LinAlgError):
            nfail += 1
    samples = np.array(out, dtype=float).reshape(-1, 3)
    entropy = ss.entropy if isinstance(ss.entropy, int) else None
    return Result(samples=samples, std=samples.std(axis=0, ddof=1) if len(samples) > 1 else np.full(3, np.nan),
                  ci95=np.percentile(samples, [2.5, 97.5], axis=0) if len(samples) else np.full((2, 3), np.nan),
                  nboot=nboot, nfail=nfail, seed=seed if not isinstance(seed, np.random.SeedSequence) else entropy)


def fit_hb(gammadot, sigma=None, sigma_err=None, *, residuals="relative", form="additive",
           n_bounds=N_BOUNDS, scale_covar=None, bootstrap=0, seed=0, grid=_GRID):
    """Fit a Herschel–Bulkley law to a flow curve, without an initial guess.

    Parameters
    ----------
    gammadot : array_like, shape (N,), or flow curve
        Shear rates, > 0. Order does not matter. A flow-curve object with ``.gammadot``,
        ``.sigma`` and optional ``.sigma_err`` may be passed instead, with ``sigma`` omitted
        (all-zero ``sigma_err``, as exact solvers report, counts as no errors).
    sigma : array_like, shape (N,)
        Stresses (> 0 for relative residuals).
    sigma_err : array_like, shape (N,), optional
        One-standard-deviation stress errors (e.g. lattice block errors). When given, the
        residuals are ``(model - data)/sigma_err`` and the covariance is not rescaled.
    residuals : {'relative', 'absolute'}
        Without ``sigma_err``: minimise ``(model - data)/data`` (default, every decade of
        stress counts equally) or ``model - data``.
    form : {'additive', 'normalised'}
        Which parametrisation ``covar`` and ``param_names`` describe. Both sets of
        values and errors are always reported.
    n_bounds : (float, float)
        Search interval for ``n``, default ``(1e-3, 2)``.
    scale_covar : bool, optional
        Multiply the covariance by the reduced chi-square. Default: True without
        ``sigma_err``, False with it (errors taken as absolute, as in
        ``curve_fit(absolute_sigma=True)``).
    bootstrap : int
        Number of residual-bootstrap refits (0: none).
    seed : int or numpy.random.SeedSequence
        Seed of the bootstrap, for reproducibility.
    grid : int
        Nodes of the profile grid over ``n``.

    Returns
    -------
    HBFit

    Raises
    ------
    ValueError
        NaN or inf values, non-positive rates (or stresses, for relative residuals),
        mismatched lengths, or fewer points than parameters.

    Notes
    -----
    At fixed ``n`` the weighted problem is linear in ``(sigma_y, A)`` and solved in closed
    form with the nonnegativity constraints; the profiled cost ``S(n)`` is minimised on a
    grid of ``grid`` nodes and by bounded Brent between the neighbours of the best node
    (variable projection, Golub & Pereyra 1973). Projected Gauss–Newton on the three
    parameters then polishes the optimum. The covariance is ``(J^T J)^-1`` at the optimum
    (times the reduced chi-square when ``scale_covar``), mapped to each parametrisation
    by the delta method.
    """
    t0 = time.perf_counter()
    if form not in ("additive", "normalised"):
        raise ValueError(f"form must be 'additive' or 'normalised', got {form!r}")
    lo, hi = float(n_bounds[0]), float(n_bounds[1])
    if not (0 < lo < hi):
        raise ValueError(f"n_bounds must satisfy 0 < low < high, got {n_bounds!r}")
    x, y, err = _check(*_unpack(gammadot, sigma, sigma_err), residuals)
    prob, theta, r, cost = _solve(x, y, err, residuals, (lo, hi), int(grid))
    sigma_y, A, n = prob.to_physical(theta)

    N = x.size
    nfree = N - _NPARAMS
    chisqr = float(r @ r)
    if err is None and residuals == "absolute":
        chisqr *= prob.y_ref ** 2                          # back to Pa^2
    redchi = chisqr / nfree if nfree > 0 else math.nan
    if scale_covar is None:
        scale_covar = err is None
    J = prob.jac(theta)
    scale = (float(r @ r) / nfree if nfree > 0 else math.nan) if scale_covar else 1.0
    cov_s, cond = _cov(J, scale)
    T = prob.physical_jacobian(theta)
    cov_hb = T @ cov_s @ T.T

    # normalised form: tau = (A/sigma_y)**(1/n)
    ltau = math.log(A / sigma_y) / n if sigma_y > 0 and A > 0 else math.inf
    if abs(ltau) < 700:
        tau = math.exp(ltau)
        Tn = np.array([[1.0, 0.0, 0.0],
                       [-tau / (n * sigma_y), tau / (n * A), -tau * ltau / n],
                       [0.0, 0.0, 1.0]])
        with np.errstate(over="ignore", invalid="ignore"):
            cov_norm = Tn @ cov_hb @ Tn.T
        tau_err = math.sqrt(max(cov_norm[1, 1], 0.0))
    else:
        tau, tau_err = math.nan, math.nan
        cov_norm = np.full((3, 3), np.nan)

    errs = np.sqrt(np.maximum(np.diag(cov_hb), 0.0))
    status, message = 0, "converged"
    if nfree <= 0:
        status, message = 1, "no degrees of freedom: as many points as parameters, errors undefined"
    elif A <= 0:
        status, message = 2, "degenerate: A = 0, the data show no rate dependence"
    elif n <= lo * (1 + 1e-9) or n >= hi * (1 - 1e-9):
        status, message = 2, f"n at a bound of its search interval [{lo:g}, {hi:g}]"
    elif sigma_y == 0:
        message = "converged; sigma_y at its bound 0 (power-law fluid)"

    if residuals == "relative" and err is None:
        res_phys = (hb(x, sigma_y, A, n) - y) / y
    elif err is None:
        res_phys = hb(x, sigma_y, A, n) - y
    else:
        res_phys = (hb(x, sigma_y, A, n) - y) / err

    out = HBFit(
        sigma_y=float(sigma_y), sigma_y_err=float(errs[0]),
        A=float(A), A_err=float(errs[1]),
        n=float(n), n_err=float(errs[2]),
        tau=float(tau), tau_err=float(tau_err),
        param_names=["sigma_y", "A", "n"] if form == "additive" else ["sigma_y", "tau", "n"],
        covar=cov_hb if form == "additive" else cov_norm,
        covar_hb=cov_hb,
        redchi=redchi, chisqr=chisqr, ndata=N, nfree=nfree, cond=cond,
        residuals=res_phys, residual_kind="errors" if err is not None else residuals,
        form=form, window=(float(x.min()), float(x.max())),
        gammadot=x, sigma=y, sigma_err=err,
        success=status == 0, status=status, message=message,
        method="varpro-brent+gauss-newton", nfev=prob.nfev,
        error_estimate=float(errs[2]), bootstrap=None, wall_s=0.0,
    )
    if bootstrap:
        out.bootstrap = _bootstrap(prob, theta, r, err, residuals, (lo, hi), int(grid),
                                   int(bootstrap), seed)
    out.wall_s = time.perf_counter() - t0
    return out


# --- window sensitivity -----------------------------------------------------------------

class WindowScan(Result):
    """Fits over every contiguous window of at least ``min_points`` points.

    Per-window arrays (one entry per window, sorted by start then stop): ``start``,
    ``stop`` (point indices in rate order, ``stop`` exclusive), ``gmin``, ``gmax``,
    ``npoints``, ``n``, ``n_err``, ``sigma_y``, ``A``, ``redchi``, ``ok``.

    These arrays live in ``windows`` (a dict). The summary is ``n_ref`` (exponent of the
    reference fit, by default all points), ``n_stat`` (its covariance error), ``n_sys``
    (drift over windows), ``n_total_err = hypot(n_stat, n_sys)``, ``n_range`` (smallest
    and largest window exponent) and ``reference`` (the reference :class:`HBFit`).
    """

    def records(self):
        """One plain dict per window."""
        keys = ["gmin", "gmax", "npoints", "n", "n_err", "sigma_y", "A", "redchi", "ok"]
        w = self.windows
        return [{k: (w[k][i].item() if hasattr(w[k][i], "item") else w[k][i]) for k in keys}
                for i in range(len(w["n"]))]

    def plot(self, ax=None, **kw):
        """Same as :func:`plot_windows`."""
        return plot_windows(self, ax=ax, **kw)


def window_scan(gammadot, sigma=None, sigma_err=None, *, min_points=5, residuals="relative",
                n_bounds=N_BOUNDS, max_span=None, reference=None, grid=81):
    """Fit every contiguous window of at least ``min_points`` points.

    Parameters
    ----------
    gammadot, sigma, sigma_err, residuals, n_bounds
        As in :func:`fit_hb`.
    min_points : int
        Smallest window, default 5 (>= 4 so every window has a degree of freedom).
    max_span : float, optional
        Largest window in decades of rate (default: no limit).
    reference : (float, float), optional
        ``(gammadot_min, gammadot_max)`` of the reference fit (default: all points).
    grid : int
        Profile grid per window (coarser than a single fit; Brent and Gauss–Newton
        refine each window anyway).

    Returns
    -------
    WindowScan
        ``n_ref`` and ``n_stat``: exponent and covariance error of the reference fit.
        ``n_sys``: systematic drift over the windows that converged (errors rescaled to
        one noise level pooled from the smallest windows), the random-effects
        (Paule–Mandel) spread ``s`` solving ``mean_w[(n_w - n_ref)**2 / (v_w + s**2)] = 1``
        with ``v_w = err_w**2 - err_ref**2`` (see Notes); 0 when noise explains the drift.
        ``n_total_err = hypot(n_stat, n_sys)`` is the error bar to quote.

    Notes
    -----
    For nested windows of the same data, the fitted exponents obey, to leading order,
    ``Var(n_w - n_ref) = err_w**2 - err_ref**2`` when the model holds (the wider fit is
    the more efficient estimator). The drift beyond that is the systematic part: on
    pure-HB noisy data ``n_sys`` is near zero, and on noise-free data with a crossover it
    is the rms drift itself.
    """
    t0 = time.perf_counter()
    k = int(min_points)
    if k < _NPARAMS + 1:
        raise ValueError(f"min_points must be >= {_NPARAMS + 1} (one degree of freedom), got {k}")
    x, y, err = _check(*_unpack(gammadot, sigma, sigma_err), residuals)
    order = np.argsort(x, kind="stable")
    x, y = x[order], y[order]
    err = None if err is None else err[order]
    N = x.size
    if N < k:
        raise ValueError(f"{N} points, fewer than min_points = {k}")
    lo, hi = float(n_bounds[0]), float(n_bounds[1])
    rows = []
    lx = np.log10(x)
    for i in range(N - k + 1):
        for j in range(i + k, N + 1):
            if max_span is not None and lx[j - 1] - lx[i] > max_span:
                break
            xs, ys = x[i:j], y[i:j]
            es = None if err is None else err[i:j]
            if np.unique(xs).size < _NPARAMS + 1:
                continue
            f = fit_hb(xs, ys, es, residuals=residuals, n_bounds=(lo, hi), grid=grid)
            rows.append((i, j, xs[0], xs[-1], j - i, f.n, f.n_err, f.sigma_y, f.A, f.redchi,
                         f.success and np.isfinite(f.n_err)))
    if not rows:
        raise ValueError(f"no window of >= {k} points with {_NPARAMS + 1} distinct rates")
    cols = list(zip(*rows))
    names = ["start", "stop", "gmin", "gmax", "npoints", "n", "n_err", "sigma_y", "A", "redchi", "ok"]
    windows = {nm: np.array(c) for nm, c in zip(names, cols)}
    windows["ok"] = windows["ok"].astype(bool)

    if reference is None:
        sel = np.ones(N, bool)
    else:
        sel = (x >= reference[0]) & (x <= reference[1])
    ref = fit_hb(x[sel], y[sel], None if err is None else err[sel], residuals=residuals,
                 n_bounds=(lo, hi))
    ok = windows["ok"]
    if ok.any():
        e_w, e_ref, noise = _pooled_errors(windows, ok, ref, k, scaled=err is None)
        n_sys = _excess_scatter(windows["n"][ok] - ref.n, e_w, e_ref)
        n_range = (float(windows["n"][ok].min()), float(windows["n"][ok].max()))
    else:
        n_sys, n_range = math.nan, (math.nan, math.nan)
    total = math.hypot(ref.n_err, n_sys)
    return WindowScan(
        windows=windows, nwindows=int(len(rows)), nok=int(ok.sum()), min_points=k,
        n_ref=ref.n, n_stat=ref.n_err, n_sys=n_sys, n_total_err=total, n_range=n_range,
        reference=ref, window=ref.window, residual_kind=ref.residual_kind,
        success=bool(ref.success and ok.any()),
        message=ref.message if ref.success else f"reference fit: {ref.message}",
        method="window-scan", error_estimate=total, wall_s=time.perf_counter() - t0,
    )


def _pooled_errors(windows, ok, ref, k, scaled):
    """Window errors of n with one shared noise level, for the drift test.

    A window's own rescaled error uses its own reduced chi-square, which for a 5-point
    window has 2 degrees of freedom and is often far too small; the drift test then
    mistakes noise for drift. The noise level is pooled instead: the mean reduced
    chi-square of the smallest windows, which follow the data locally and so measure
    scatter rather than model misfit. With given stress errors nothing is rescaled.
    """
    e = windows["n_err"][ok]
    if not scaled:
        return e, ref.n_err, None
    rc = windows["redchi"][ok]
    small = ok & (windows["npoints"] == k) & np.isfinite(windows["redchi"])
    noise = float(np.mean(windows["redchi"][small])) if small.any() else float("nan")
    if not (np.isfinite(noise) and noise > 0):
        return e, ref.n_err, None
    good = np.isfinite(rc) & (rc > 0)
    e = np.where(good, e * np.sqrt(noise / np.where(good, rc, 1.0)), e)
    e_ref = ref.n_err * math.sqrt(noise / ref.redchi) if ref.redchi > 0 else ref.n_err
    return e, e_ref, noise


def _excess_scatter(d, err, err_ref):
    """Spread of the window exponents beyond what their errors explain (Paule–Mandel).

    Solves ``mean(d**2 / (v + s2)) = 1`` for ``s2 >= 0``, with ``v`` the variance that
    noise alone gives ``d = n_w - n_ref`` for nested windows, ``err**2 - err_ref**2``,
    floored at ``err**2 / 4`` where the two nearly cancel (windows close to the reference).
    Weighting each window by ``1/(v + s2)`` keeps the few near-degenerate windows (huge
    ``err``) from swamping the estimate, unlike a plain mean of ``d**2 - v``.
    """
    from scipy.optimize import brentq
    d2 = np.asarray(d, float) ** 2
    v = np.maximum(np.asarray(err, float) ** 2 - err_ref ** 2, 0.25 * np.asarray(err, float) ** 2)
    v = np.maximum(v, np.finfo(float).tiny)
    g = lambda s2: float(np.mean(d2 / (v + s2))) - 1.0
    if g(0.0) <= 0:
        return 0.0
    hi = float(d2.max())
    return math.sqrt(brentq(g, 0.0, hi, xtol=1e-300, rtol=1e-10))


def local_slope(gammadot, sigma=None, sigma_y=None):
    """Local exponent ``d ln(sigma - sigma_y) / d ln gammadot`` from the data.

    Parameters
    ----------
    gammadot : array_like or HBFit
        Rates; or a fit, whose data and ``sigma_y`` are used.
    sigma : array_like
        Stresses (omit when passing a fit).
    sigma_y : float, optional
        Yield stress to subtract; default: from a relative-residual HB fit of the data.

    Returns
    -------
    Result
        ``gammadot`` (sorted), ``slope`` (NaN where ``sigma <= sigma_y`` at a point or a
        neighbour), ``sigma_y``, ``method``.

    Notes
    -----
    Second-order differences on the non-uniform grid in ``ln gammadot`` (``numpy.gradient``),
    first order at the ends. On exact HB data the slope equals ``n`` at every point.
    """
    if isinstance(gammadot, HBFit):
        fit = gammadot
        x, y = fit.gammadot, fit.sigma
        sigma_y = fit.sigma_y if sigma_y is None else sigma_y
    else:
        if sigma is None:
            raise ValueError("local_slope needs sigma (or an HBFit)")
        x, y, _ = _check(gammadot, sigma, None, "absolute")
        if sigma_y is None:
            sigma_y = fit_hb(x, y).sigma_y
    order = np.argsort(x, kind="stable")
    x, y = np.asarray(x, float)[order], np.asarray(y, float)[order]
    if np.unique(x).size != x.size:
        raise ValueError("local_slope needs distinct shear rates")
    excess = y - sigma_y
    with np.errstate(divide="ignore", invalid="ignore"):
        ly = np.where(excess > 0, np.log(np.where(excess > 0, excess, 1.0)), np.nan)
        slope = np.gradient(ly, np.log(x), edge_order=1) if x.size >= 2 else np.full(x.size, np.nan)
    return Result(gammadot=x, slope=slope, sigma_y=float(sigma_y),
                  method="central differences of ln(sigma - sigma_y) in ln(gammadot)")


# --- plots (matplotlib optional) ---------------------------------------------------------

def _axes(ax):
    if ax is not None:
        return ax
    try:
        import matplotlib.pyplot as plt
    except ImportError:  # pragma: no cover - depends on the environment
        raise ImportError("plotting needs matplotlib: pip install 'alys[plot]'") from None
    return plt.figure().add_subplot()


def plot_fit(fit, ax=None, band=2.0, show_yield=True):
    """Flow curve and its HB fit on log–log axes.

    Parameters
    ----------
    fit : HBFit
    ax : matplotlib Axes, optional
    band : float
        Half-width of the shaded model band in standard deviations (0: none).
    show_yield : bool
        Draw the fitted yield stress as a horizontal line.

    Returns
    -------
    matplotlib.axes.Axes
    """
    label = f"HB fit: n = {fit.n:.4g} ± {fit.n_err:.2g}"
    return plot_curve_fit(fit, label, band, ("σ_y", fit.sigma_y) if show_yield else None, ax)


def plot_curve_fit(fit, label, band, yield_line, ax=None):
    """Data with error bars, the fitted curve, its ``band``-sigma band and a yield line.

    ``fit`` has ``gammadot``, ``sigma``, optional ``sigma_err``, ``eval(x)`` and
    ``eval_uncertainty(x, sigma)``; ``yield_line`` is ``(name, value)`` or None.
    """
    ax = _axes(ax)
    x, y = fit.gammadot, fit.sigma
    if fit.get("sigma_err") is not None:
        ax.errorbar(x, y, yerr=fit.sigma_err, fmt="o", ms=4, label="data")
    else:
        ax.plot(x, y, "o", ms=4, label="data")
    xs = np.geomspace(x.min(), x.max(), 200)
    m = fit.eval(xs)
    ax.plot(xs, m, "-", label=label)
    if band:
        u = fit.eval_uncertainty(xs, sigma=band)
        ax.fill_between(xs, np.maximum(m - u, m * 1e-3), m + u, alpha=0.25, lw=0,
                        label=f"±{band:g}σ")
    if yield_line is not None and yield_line[1] > 0:
        ax.axhline(yield_line[1], ls=":", color="0.4", label=f"{yield_line[0]} = {yield_line[1]:.4g}")
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("shear rate γ̇")
    ax.set_ylabel("stress σ")
    ax.legend(fontsize="small")
    return ax


def plot_windows(scan, ax=None, cmap="viridis", colorbar=True, vmin=None, vmax=None):
    """Map of the fitted exponent over windows: ``gammadot_min`` vs ``gammadot_max``.

    Parameters
    ----------
    scan : WindowScan
    ax : matplotlib Axes, optional
    cmap : str
    colorbar : bool
    vmin, vmax : float, optional
        Colour range; default the 5th and 95th percentiles of n, so that a few short
        windows on the yield plateau (n poorly defined there) do not wash out the map.

    Returns
    -------
    matplotlib.axes.Axes
    """
    ax = _axes(ax)
    w = scan.windows
    ok = w["ok"]
    if ok.any():
        lo, hi = np.percentile(w["n"][ok], [5, 95])
        vmin = lo if vmin is None else vmin
        vmax = hi if vmax is None else vmax
    sc = ax.scatter(w["gmin"][ok], w["gmax"][ok], c=w["n"][ok], cmap=cmap, s=18, marker="s",
                    vmin=vmin, vmax=vmax)
    if (~ok).any():
        ax.scatter(w["gmin"][~ok], w["gmax"][~ok], c="none", edgecolors="r", s=18, marker="s",
                   label="failed fit")
        ax.legend(fontsize="small")
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("window start γ̇_min")
    ax.set_ylabel("window end γ̇_max")
    ax.set_title(f"n = {scan.n_ref:.4g} ± {scan.n_stat:.2g} (stat) ± {scan.n_sys:.2g} (window)",
                 fontsize="small")
    if colorbar:
        ax.figure.colorbar(sc, ax=ax, label="fitted n")
    return ax
