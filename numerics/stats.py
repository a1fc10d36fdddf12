"""Statistics shared by the solvers and the fits.

blocking_error
    Mean and standard error of a correlated series (lattice time series).
covariance
    Parameter covariance of a least-squares fit from its Jacobian; an undetermined
    direction has an infinite variance.
propagate
    Delta-method map ``T C T^T`` of such a covariance, keeping infinite variances infinite.
residual_bootstrap
    Residual bootstrap of a weighted least-squares fit, seeded by ``SeedSequence``.
passes, verdict, nearest
    The pass rule of a measured exponent against a prediction and the alternative it
    must reject (used by ``alys verify`` and the fluidisation relation).
"""
from __future__ import annotations

import math

import numpy as np

__all__ = ["blocking_error", "covariance", "propagate", "residual_bootstrap", "PASS_SIGMAS", "VERDICTS", "passes",
           "verdict", "nearest"]

#: A row passes when the measured exponent is within this many error bars.
PASS_SIGMAS = 3.0

#: The verdicts of a row.
VERDICTS = ("PASS", "FAIL", "INCONCLUSIVE")


def blocking_error(x, min_blocks=4, alpha=0.01):
    """Mean and block-averaged standard error of a correlated series (Flyvbjerg-Petersen).

    The series is repeatedly halved by averaging neighbouring pairs (a trailing
    odd sample is dropped at each level). At level ``k`` with ``n_k`` blocks the
    naive error is ``s_k = sqrt(var_k / n_k)``; it grows with ``k`` until the
    blocks are uncorrelated and then stays on a plateau. The plateau level is
    chosen automatically with Jonsson's test (Phys. Rev. E 98, 043304, 2018):
    the first level ``k`` at which ``M_k = sum_{j >= k} n_j (gamma_j / var_j)^2``
    (``gamma_j`` the lag-1 autocovariance of the blocks) is below the ``1 - alpha``
    quantile of chi-square with as many degrees of freedom as levels summed.

    Parameters
    ----------
    x : array_like, shape (n,)
    min_blocks : int
        Deepest level used has at least this many blocks.
    alpha : float
        Level of the decorrelation test.

    Returns
    -------
    mean : float
    err : float
        Standard error of the mean (NaN if ``n < 2``).
    info : dict
        ``level``, ``plateau`` (the test passed at some level), ``errors`` per
        level, ``tau_int`` (integrated autocorrelation time in samples,
        ``(err / s_0)^2 / 2``).
    """
    from scipy.stats import chi2
    x = np.asarray(x, dtype=np.float64)
    n = x.size
    if n < 2:
        return (float(x.mean()) if n else float("nan")), float("nan"), {"level": 0, "plateau": False,
                                                                          "errors": [], "tau_int": float("nan")}
    mean = float(x.mean())
    errs, terms = [], []
    y = x
    while y.size >= max(2, min_blocks):
        m = y.size
        mu = y.mean()
        var = float(np.mean((y - mu) ** 2))
        gam = float(np.sum((y[:-1] - mu) * (y[1:] - mu)) / m)
        errs.append(math.sqrt(var / m) if var > 0 else 0.0)
        terms.append(m * (gam / var) ** 2 if var > 0 else 0.0)
        m2 = m // 2
        y = 0.5 * (y[0:2 * m2:2] + y[1:2 * m2:2])
    if not errs:
        s = math.sqrt(float(x.var()) / n)
        return mean, s, {"level": 0, "plateau": False, "errors": [s], "tau_int": 0.5}
    d = len(errs)
    M = np.cumsum(np.asarray(terms)[::-1])[::-1]
    level, plateau = d - 1, False
    for k in range(d):
        if M[k] < chi2.ppf(1 - alpha, d - k):
            level, plateau = k, True
            break
    err = errs[level]
    tau = 0.5 * (err / errs[0]) ** 2 if errs[0] > 0 else float("nan")
    return mean, err, {"level": level, "plateau": bool(plateau), "errors": errs, "tau_int": tau}


def covariance(J, scale=1.0):
    """Covariance ``scale * (J^T J)^-1`` of least-squares parameters, via the SVD of ``J``.

    Parameters
    ----------
    J : ndarray, shape (N, k)
        Jacobian of the weighted residuals at the optimum.
    scale : float
        Factor of the covariance (the reduced chi-square when the residual weights are
        relative, 1 when they are absolute one-sigma errors).

    Returns
    -------
    cov : ndarray, shape (k, k)
        Singular values below ``eps * max(N, k) * s_max`` count as zero: the data do not
        determine that direction, and every parameter with a component along it (above
        ``sqrt(eps)`` of the unit null vector) gets an infinite variance (its covariances with others are ``inf`` or NaN). Nothing is
        reported as known when it is not.
    cond : float
        Condition number ``s_max / s_min`` of ``J`` (``inf`` if singular).
    """
    J = np.asarray(J, dtype=float)
    _, sv, Vt = np.linalg.svd(J, full_matrices=False)
    if sv.size == 0 or sv[0] == 0:
        return np.full((J.shape[1], J.shape[1]), np.inf), math.inf
    keep = sv > np.finfo(float).eps * max(J.shape) * sv[0]
    inv = np.where(keep, 1.0 / np.where(keep, sv, 1.0) ** 2, 0.0)
    cov = (Vt.T * inv) @ Vt * scale
    if not keep.all():
        # components below sqrt(eps) of a unit null vector are round-off of the SVD
        V0 = np.where(np.abs(Vt[~keep]) > math.sqrt(np.finfo(float).eps), Vt[~keep], 0.0)
        touched = np.abs(V0).T @ np.abs(V0) > 0         # pairs with a component along one
        with np.errstate(invalid="ignore"):
            cov = np.where(touched, (V0.T @ V0) * np.inf, cov)
    cond = float(sv[0] / sv[-1]) if sv[-1] > 0 else math.inf
    return cov, cond


def propagate(T, cov):
    """Covariance ``T @ cov @ T.T`` of derived quantities (delta method), ``inf``-aware.

    An infinite entry of ``cov`` (an undetermined direction, see :func:`covariance`)
    reaches exactly the derived quantities that depend on it: ``0 * inf`` counts as 0,
    so a derived quantity independent of the undetermined parameter keeps a finite
    variance. With a finite ``cov`` this is the plain product.
    """
    T = np.atleast_2d(np.asarray(T, dtype=float))
    cov = np.asarray(cov, dtype=float)
    with np.errstate(over="ignore", invalid="ignore"):
        if np.all(np.isfinite(cov)):
            return T @ cov @ T.T
        bad = ~np.isfinite(cov)
        out = T @ np.where(bad, 0.0, cov) @ T.T
        reach = (np.abs(T) @ bad.astype(float) @ np.abs(T).T) > 0
        out = np.where(reach, np.nan, out)
        d = np.diag_indices_from(out)
        out[d] = np.where(np.diag(reach), np.inf, out[d])
    return out


def residual_bootstrap(model, r, c, relative, nparams, nboot, seed, refit, failures=(ValueError,)):
    """Residual bootstrap of a weighted least-squares fit ``r = c * (model - y)``.

    Each resample draws ``N`` weighted residuals with replacement from the centred pool
    ``(r - mean r) * sqrt(N / (N - nparams))`` (inflated for the fitted degrees of
    freedom), rebuilds data from the fitted ``model`` and refits.

    Parameters
    ----------
    model : ndarray, shape (N,)
        Fitted model values (in the units of ``y``).
    r, c : ndarray, shape (N,)
        Weighted residuals at the optimum and their weights.
    relative : bool
        Relative residuals ``r = (model - y)/y``: data are rebuilt as
        ``model / (1 + r*)`` (floored at ``1e-3`` to stay positive), otherwise
        ``model - r*/c``.
    nparams : int
        Number of fitted parameters.
    nboot : int
        Number of resamples.
    seed : int, sequence of int or numpy.random.SeedSequence
        Seed of the resampling.
    refit : callable
        ``refit(ystar) -> sequence of float``, the parameters of one refit.
    failures : tuple of exception types
        Exceptions of ``refit`` counted as a failed resample (``nfail``).

    Returns
    -------
    samples : list of tuple
        The parameters of each successful refit.
    nfail : int
    seed : int or None
        The integer seed (the entropy of a ``SeedSequence``), for the record.
    """
    ss = seed if isinstance(seed, np.random.SeedSequence) else np.random.SeedSequence(seed)
    rng = np.random.default_rng(ss)
    N = r.size
    pool = (r - r.mean()) * math.sqrt(N / max(N - nparams, 1))
    out, nfail = [], 0
    for _ in range(nboot):
        rs = pool[rng.integers(0, N, N)]
        ystar = model / np.maximum(1.0 + rs, 1e-3) if relative else model - rs / c
        try:
            out.append(tuple(refit(ystar)))
        except failures:
            nfail += 1
    if isinstance(seed, np.random.SeedSequence):
        seed = ss.entropy if isinstance(ss.entropy, int) else None
    return out, nfail, seed


def passes(measured, predicted, error):
    """Agreement: ``|measured - predicted| <= PASS_SIGMAS * error`` with a finite ``error``.

    A NaN measurement or error fails.
    """
    return bool(math.isfinite(error) and abs(measured - predicted) <= PASS_SIGMAS * error)


def verdict(measured, predicted, error, alternative):
    """``"PASS"``, ``"FAIL"`` or ``"INCONCLUSIVE"``.

    PASS when the measurement agrees with ``predicted`` (:func:`passes`) and is more than
    ``PASS_SIGMAS`` error bars from ``alternative``; INCONCLUSIVE when it agrees with
    both (the row cannot tell them apart); FAIL otherwise (NaN included).
    """
    if not passes(measured, predicted, error):
        return "FAIL"
    return "INCONCLUSIVE" if passes(measured, alternative, error) else "PASS"


def nearest(measured, alternatives):
    """The alternative nearest to ``measured`` (the first one for a NaN measurement)."""
    alternatives = [float(a) for a in alternatives]
    if not math.isfinite(measured):
        return alternatives[0]
    return min(alternatives, key=lambda a: abs(measured - a))
