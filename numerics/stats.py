"""Statistics shared by the solvers and the fits: errors of correlated series."""
from __future__ import annotations

import math

import numpy as np

__all__ = ["blocking_error"]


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
