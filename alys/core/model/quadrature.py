"""Gauss-Legendre rules for expectations over continuous distributions."""
from __future__ import annotations

from functools import lru_cache

import mpmath
import numpy as np

from alys.core.errors import InputError

__all__ = ["gauss_legendre", "weighted_legendre", "DEFAULT_NODES"]

#: Nodes of a continuous rule when ``n`` is not given.
DEFAULT_NODES = 32


@lru_cache(maxsize=64)
def gauss_legendre(n, dps):
    """Gauss-Legendre nodes and weights on [-1, 1] (mpmath for ``dps``, else numpy).

    The mpmath rule is Newton on ``P_n`` from Tricomi's initial guesses, at ``dps + 10``
    digits, so the nodes are correct to ``dps``.
    """
    if dps is None:
        return np.polynomial.legendre.leggauss(n)
    with mpmath.workdps(dps + 10):
        xs, ws = [], []
        for k in range(1, n + 1):
            x = mpmath.cos(mpmath.pi * (k - mpmath.mpf(1) / 4) / (n + mpmath.mpf(1) / 2))
            for _ in range(100):
                p0, p1 = mpmath.mpf(1), x
                for j in range(2, n + 1):
                    p0, p1 = p1, ((2 * j - 1) * x * p1 - (j - 1) * p0) / j
                dp = n * (x * p1 - p0) / (x * x - 1)
                dx = p1 / dp
                x -= dx
                if abs(dx) < mpmath.mpf(10) ** (-(dps + 8)):
                    break
            xs.append(x)
            ws.append(2 / ((1 - x * x) * dp * dp))
        return tuple(xs[::-1]), tuple(ws[::-1])


def node_count(n):
    """The number of nodes: ``n`` (a whole number >= 1) or :data:`DEFAULT_NODES`."""
    if n is None:
        return DEFAULT_NODES
    if isinstance(n, (bool, np.bool_)) or not isinstance(n, (int, np.integer)) or n < 1:
        raise InputError(f"quadrature nodes n must be a whole number >= 1, got {n!r}")
    return int(n)


def weighted_legendre(lo, hi, density, n, dps):
    """``n``-point Gauss-Legendre rule on ``[lo, hi]`` weighted by ``density``.

    The weights are renormalised to sum to 1, which makes the rule exact for constants
    (a probability distribution stays one after quadrature).
    """
    x, w = gauss_legendre(node_count(n), dps)
    if dps is None:
        pts = 0.5 * (hi - lo) * x + 0.5 * (hi + lo)
        wts = 0.5 * (hi - lo) * w * density(pts)
        return pts, wts / wts.sum()
    with mpmath.workdps(dps):
        lo, hi = mpmath.mpf(lo), mpmath.mpf(hi)
        pts = [(hi - lo) / 2 * xi + (hi + lo) / 2 for xi in x]
        wts = [(hi - lo) / 2 * wi * density(p) for p, wi in zip(pts, w)]
        total = mpmath.fsum(wts)
        return pts, [wi / total for wi in wts]
