"""The layer-fitted stress grid: spectral elements with breakpoints where P is not smooth.

Each threshold slice ``sigma_c = c`` has its own 1-d mesh on ``[-L, L]``. Element
boundaries sit at ``+-c`` (the killing rate jumps there: ``P''`` jumps), at the residual
atoms ``+-y`` (the Dirac sources of eq. (1) put a kink in ``P``) and at any extra point
asked for (``+-sigma_c_min`` of a quench). Element sizes grow geometrically away from
``+-c``, from ``h_min`` (a fraction of the thinnest layer ``sqrt(D tau)`` or ``Sigma``
the run will meet) by the factor ``ratio`` up to ``h_max``, so the layers and the
exponential tails are resolved at every width between the finest and the coarsest.
On each element ``P`` is a polynomial of degree ``p`` in Lagrange form on the
Gauss-Lobatto-Legendre (GLL) nodes; the GLL rule gives a diagonal mass matrix.
"""
from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from alys.core.errors import InputError

__all__ = ["gll", "SliceMesh", "graded", "slice_mesh", "tail_length"]


@lru_cache(maxsize=32)
def gll(p):
    """GLL nodes, weights and differentiation matrix of degree ``p`` on ``[-1, 1]``.

    Returns
    -------
    x, w : ndarray, shape (p + 1,)
    Dm : ndarray, shape (p + 1, p + 1)
        ``Dm[i, j] = l_j'(x_i)`` for the Lagrange basis ``l_j``.
    """
    leg = np.polynomial.legendre.Legendre.basis(p)
    x = np.concatenate([[-1.0], np.sort(leg.deriv().roots().real), [1.0]])
    for _ in range(3):   # polish the interior roots by Newton on P_p'
        d1, d2 = leg.deriv(1)(x[1:-1]), leg.deriv(2)(x[1:-1])
        x[1:-1] -= d1 / d2
    Lx = leg(x)
    w = 2.0 / (p * (p + 1) * Lx ** 2)
    diff = x[:, None] - x[None, :]
    np.fill_diagonal(diff, 1.0)
    Dm = Lx[:, None] / (Lx[None, :] * diff)
    np.fill_diagonal(Dm, 0.0)
    # the diagonal as minus the row sum: constants differentiate to zero in round-off,
    # which is what makes the discrete scheme conserve probability to round-off
    np.fill_diagonal(Dm, -Dm.sum(axis=1))
    return x, w, Dm


def tail_length(Sigma, d):
    """Decay length of the downstream tail, ``(|Sigma| + sqrt(Sigma^2 + 4 d)) / 2`` (tau units).

    It is the larger root of the tail equation ``d l^-2 - |Sigma| l^-1 - 1 = 0`` of eq. (5):
    ``sqrt(d)`` when diffusion dominates, ``|Sigma|`` when the drift does.
    """
    Sigma = abs(float(Sigma))
    return 0.5 * (Sigma + np.sqrt(Sigma * Sigma + 4.0 * max(float(d), 0.0)))


def graded(a, b, h_min, ratio, h_max, fine_left, fine_right):
    """Interior breakpoints of ``[a, b]`` graded geometrically from the ``fine`` ends."""
    length = b - a
    if fine_left and fine_right:
        mid = 0.5 * (a + b)
        return graded(a, mid, h_min, ratio, h_max, True, False) + [mid] + \
            graded(mid, b, h_min, ratio, h_max, False, True)
    if not (fine_left or fine_right):
        n = max(1, int(np.ceil(length / h_max - 1e-9)))
        return [a + length * k / n for k in range(1, n)]
    sizes, h = [], min(h_min, length)
    while sum(sizes) < length:
        sizes.append(h)
        h = min(h * ratio, h_max)
    sizes = np.array(sizes) * (length / sum(sizes))   # shrink to fit exactly
    edges = np.cumsum(sizes)[:-1]
    return list(a + edges) if fine_left else list(b - edges[::-1])


@dataclass(frozen=True)
class SliceMesh:
    """The elements and nodes of one slice.

    Attributes
    ----------
    c : float
        The threshold of the slice.
    edges : ndarray, shape (E + 1,)
        Element boundaries on ``[-L, L]``.
    p : int
        Polynomial degree per element.
    x : ndarray, shape (E p + 1,)
        Global nodes (shared element ends counted once).
    """

    c: float
    edges: np.ndarray
    p: int

    @property
    def n_elements(self):
        return len(self.edges) - 1

    @property
    def x(self):
        xi = gll(self.p)[0]
        a, b = self.edges[:-1, None], self.edges[1:, None]
        local = 0.5 * (a + b) + 0.5 * (b - a) * xi[None, :]
        return np.concatenate([local[:, :-1].ravel(), self.edges[-1:]])

    def element_nodes(self, e):
        """Global node indices of element ``e``."""
        return np.arange(e * self.p, e * self.p + self.p + 1)

    def node_of(self, value):
        """The index of the element edge at ``value`` (an exact breakpoint)."""
        k = int(np.argmin(np.abs(self.edges - value)))
        if abs(self.edges[k] - value) > 1e-12 * max(1.0, abs(value)):
            raise ValueError(f"{value} is not an element boundary")
        return k * self.p

    def evaluate(self, values, sigma):
        """The piecewise polynomial with nodal ``values`` at points ``sigma`` (0 outside ``[-L, L]``)."""
        sigma = np.asarray(sigma, float)
        xi = gll(self.p)[0]
        bw = _barycentric_weights(self.p)
        e = np.clip(np.searchsorted(self.edges, sigma, side="right") - 1, 0, self.n_elements - 1)
        a, b = self.edges[e], self.edges[e + 1]
        t = (2.0 * sigma - a - b) / (b - a)
        vals = values[e[:, None] * self.p + np.arange(self.p + 1)[None, :]]
        diff = t[:, None] - xi[None, :]
        exact = np.isclose(diff, 0.0, atol=1e-15, rtol=0)
        diff = np.where(exact, 1.0, diff)
        terms = bw[None, :] / diff
        out = (terms * vals).sum(axis=1) / terms.sum(axis=1)
        hit = exact.any(axis=1)
        out[hit] = vals[hit][exact[hit]]
        inside = (sigma >= self.edges[0]) & (sigma <= self.edges[-1])
        return np.where(inside, out, 0.0)


@lru_cache(maxsize=32)
def _barycentric_weights(p):
    xi = gll(p)[0]
    diff = xi[:, None] - xi[None, :]
    np.fill_diagonal(diff, 1.0)
    return 1.0 / diff.prod(axis=1)


def slice_mesh(c, atoms, L, p, h_min, ratio, h_max, extra=()):
    """The mesh of the slice with threshold ``c``.

    Parameters
    ----------
    c : float
        Threshold; ``+-c`` are breakpoints with graded elements on both sides.
    atoms : sequence of float
        Residual-stress atoms ``y`` (``|y| < c``); ``+-y`` become breakpoints.
    L : float
        Half-width of the domain, ``> c``.
    p : int
        Degree per element (>= 2).
    h_min, ratio, h_max : float
        Smallest element (at ``+-c``), growth factor (> 1) and largest element.
    extra : sequence of float
        More breakpoints anywhere in ``(-L, L)`` (mirrored too).

    Returns
    -------
    SliceMesh
    """
    if not L > c:
        raise InputError(f"domain half-width L must be > sigma_c = {c}, got {L}")
    points = {-L, L, -c, c}
    for y in atoms:
        if abs(y) < c and abs(abs(y) - c) > 1e-12:
            points.update((float(y), -float(y)))
    points = np.array(sorted(points))
    keep = np.concatenate([[True], np.diff(points) > 1e-13 * max(1.0, L)])
    points = points[keep]
    edges = [points[0]]
    for a, b in zip(points[:-1], points[1:]):
        fine_a, fine_b = bool(np.isclose(abs(a), c)), bool(np.isclose(abs(b), c))
        outer = a >= c - 1e-12 or b <= -c + 1e-12   # a tail: let the elements keep growing
        edges += graded(a, b, h_min, ratio, np.inf if outer else h_max, fine_a, fine_b) + [b]
    edges = np.array(edges)
    for y in extra:   # split the elements that hold them, keeping the grading
        for q in (float(y), -float(y)):
            if abs(q) < L and np.min(np.abs(edges - q)) > 1e-12 * max(1.0, L):
                edges = np.sort(np.append(edges, q))
    return SliceMesh(float(c), edges, int(p))
