"""Steady state of the ALYS model by ``scipy.integrate.solve_bvp``, for any Delta+ and rho.

In units of ``tau``, on a threshold slice ``c = sigma_c`` of weight ``w``, eq. (6) reads

    d P'' - Sigma P' - theta(|s| - c) P + w (g+ Delta+(s) + g- Delta-(s)) = 0,

with ``d = D tau``, ``g+- = tau Gamma+-`` the overstressed masses, ``Delta-(s) = Delta+(-s)``,
the closure ``d = alpha (g+ + g-)`` and ``int int P = 1``.

Formulation
-----------
* **Exact tails.** For ``|s| > c`` the solution is ``P(+-c) exp(-k+- (|s| - c))`` with
  ``k+ = 2 / (Sigma + R)``, ``k- = (Sigma + R) / (2 d)``, ``R = sqrt(Sigma**2 + 4 d)``
  (the decaying roots of ``d l**2 -+ Sigma l - 1 = 0``, written without cancellation).
  They become Robin conditions at ``+-c``; tail masses and moments are closed form
  (``1/k+ + 1/k- = R``, ``1/k+ - 1/k- = Sigma``, ``k+ k- = 1/d``). Nothing is resolved
  in the layer of width ``sqrt(d)``.
* **Mirror split.** On ``0 <= s <= c`` the unknowns are the even and odd parts
  ``A = P(s) + P(-s)`` and ``B = P(s) - P(-s) = kappa * Bt``, with
  ``kappa = u cbar / (1 + u cbar)``, ``u = Sigma / d``. The odd part carries ``sigma_M``
  and the asymmetry ``g+ - g-``; solving for it directly keeps their relative accuracy
  where ``P`` is nearly even (``alpha > alpha_c``, ``Sigma -> 0``), instead of
  cancelling two O(1) halves. Dividing the source by ``d`` (``g+- / d = eta+- / alpha``)
  keeps every coefficient O(1) as ``Sigma -> 0``:

      A'' = u kappa Bt' - (Z w / alpha) (Delta+(s) + Delta+(-s)),
      Bt'' = (u / kappa) A' - (Z w / alpha) eps (Delta+(s) - Delta+(-s)),

  with ``eps = (g+ - g-) / (kappa g)`` and the density scale ``Z = cbar + Sigma`` (the
  unknowns are ``Z P``, which is O(1) at every ``Sigma``).
* **Sub-intervals.** ``[0, c]`` is split at the support edges and atoms of ``|Delta+|``;
  each piece is mapped onto ``[0, 1]`` and all pieces of all slices are stacked as one
  system ``(A, L A', Bt, L Bt')`` per piece, plus the running mass and first moment.
  Point masses of ``Delta+-`` are jumps of the derivatives at the piece ends.
* **Unknown parameters** ``p = (ln d, eps)``; the extra conditions are the normalisation
  and the definition of ``g+ - g-`` from the tails (``g+ + g- = d / alpha`` then follows
  from the flux balance).
* **Many slices.** solve_bvp's Jacobian blocks are dense (cost ~ components**2), so
  above :data:`SLICED_ABOVE` slices each slice is its own linear solve_bvp at fixed
  ``d`` (solved for ``eps = 0`` and ``1`` at once: the problem is affine in eps), and
  the normalisation is closed by a secant in ``ln d`` on ``ln(mass)``.
* **Continuous rho** is sampled at ``nodes`` Gauss-Legendre points (default
  :data:`RHO_NODES` = 8: 3e-14 against 64 nodes for rho = U(1, 2), 2e-11 for U(1, 10));
  the error estimate then includes the change with half the nodes (conservative).

The problem is linear in ``P`` at fixed ``p``, so Newton converges in a few steps once
``ln d`` is close; flow curves are continued in ``Sigma`` with ``ln d`` extrapolated in
``ln Sigma``.
"""
from __future__ import annotations

import copy
import math
import time
import warnings

import numpy as np
from scipy.integrate import solve_bvp

from alys.result import SolverError

from .exact import SteadyState

__all__ = ["steady_state", "RHO_NODES"]

#: Gauss-Legendre nodes over a continuous threshold density rho(sigma_c).
RHO_NODES = 8
#: Largest mesh solve_bvp may build (the system has 4 K + 2 components for K pieces).
MAX_NODES = 20000
#: Above this many threshold slices, slices are solved one by one at fixed d.
SLICED_ABOVE = 2
#: Continuation step in log10(Sigma) used when a lone point needs a path from Sigma = 1.
_PATH_DECADES = 1.0


# ----------------------------------------------------------------------------- geometry

def _density_function(dist):
    """Float pdf of a continuous distribution on its support."""
    if hasattr(dist, "pdf"):
        return dist.pdf
    lo, hi = float(dist.support[0]), float(dist.support[1])   # Uniform
    return lambda s: np.full(np.shape(s), 1.0 / (hi - lo))


class _Geometry:
    """Slices, pieces and sources of a model (independent of Sigma)."""

    def __init__(self, model, rho_nodes):
        self.alpha = float(model.alpha)
        if model.thresholds.atomic:
            c, w = model.thresholds.nodes()
        else:
            c, w = model.thresholds.nodes(rho_nodes)
        self.c, self.w = np.asarray(c, float), np.asarray(w, float)
        self.w = self.w / self.w.sum()
        self.cbar = float(np.dot(self.w, self.c))
        res = model.residual
        c_min = float(self.c.min())
        if res.atomic:
            vals, wts = res.nodes()
            vals, wts = np.asarray(vals, float), np.asarray(wts, float)
            self.m0 = float(wts[vals == 0].sum())
            breaks = np.unique(np.abs(vals[vals != 0]))
            self.jsum = np.array([wts[vals == y].sum() + wts[vals == -y].sum() for y in breaks])
            self.jdiff = np.array([wts[vals == y].sum() - wts[vals == -y].sum() for y in breaks])
            self.pdf = None
            self.mean_shift = float(np.dot(vals, wts))
            self.second = float(np.dot(vals ** 2, wts))
        else:
            lo, hi = float(res.support[0]), float(res.support[1])
            self.lo, self.hi = lo, hi
            self.m0 = 0.0
            breaks = np.unique(np.abs([e for e in (lo, hi) if e != 0]))
            self.jsum = self.jdiff = np.zeros(breaks.size)
            self.pdf = _density_function(res)
            x, wq = res.nodes(32)
            self.mean_shift = float(np.dot(x, wq))
            self.second = float(np.dot(np.asarray(x) ** 2, wq))
        if breaks.size and breaks.max() >= c_min:
            raise ValueError("residual support must lie inside |sigma| < sigma_c_min")
        self.breaks = breaks
        # pieces: per slice [0, b1], [b1, b2], ..., [b_last, c_j]
        J, nb = self.c.size, breaks.size
        edges = np.concatenate([np.zeros((J, 1)), np.tile(breaks, (J, 1)), self.c[:, None]], axis=1)
        self.a = edges[:, :-1].ravel()
        self.L = np.diff(edges, axis=1).ravel()
        self.slice_of = np.repeat(np.arange(J), nb + 1)
        self.wk = self.w[self.slice_of]
        self.first = np.arange(J) * (nb + 1)
        self.last = self.first + nb
        self.K = self.a.size
        self.n = 4 * self.K + 2
        if self.pdf is not None:
            mid = self.a + self.L / 2
            self.in_plus = (mid > self.lo) & (mid < self.hi)       # piece inside supp Delta+
            self.in_minus = (-mid > self.lo) & (-mid < self.hi)    # mirrored piece inside

    @property
    def odd_source(self):
        """Whether the odd part is driven by ``eps`` (a continuous or off-centre source)."""
        return self.pdf is not None or bool(np.any(self.jdiff != 0))

    @property
    def sliced(self):
        """Solve slices one by one at fixed ``d`` (stacking them costs ~ slices**2)."""
        return self.c.size > SLICED_ABOVE

    def slice(self, j):
        """The geometry of slice ``j`` alone (same ``cbar``, ``alpha`` and sources)."""
        part = copy.copy(self)
        keep = self.slice_of == j
        part.c, part.w = self.c[j:j + 1], self.w[j:j + 1]
        for name in ("a", "L", "wk") + (("in_plus", "in_minus") if self.pdf is not None else ()):
            setattr(part, name, getattr(self, name)[keep])
        part.slice_of = np.zeros(int(keep.sum()), int)
        part.first, part.last = np.array([0]), np.array([int(keep.sum()) - 1])
        part.K = int(keep.sum())
        part.n = 4 * part.K + 2
        return part

    def sources(self, x):
        """``Delta+(s) + Delta+(-s)`` and ``Delta+(s) - Delta+(-s)`` on every piece, (K, m)."""
        s = self.a[:, None] + self.L[:, None] * x[None, :]
        plus = np.where(self.in_plus[:, None], self.pdf(np.clip(s, self.lo, self.hi)), 0.0)
        minus = np.where(self.in_minus[:, None], self.pdf(np.clip(-s, self.lo, self.hi)), 0.0)
        return plus + minus, plus - minus

    def guess_d(self, Sigma):
        """Crude analytic ``d``: deterministic drift to threshold, or the pure-diffusion
        self-sustained state of the HL model with the same ``alpha_c``."""
        drift = self.alpha * Sigma / (Sigma + max(self.cbar - self.mean_shift, 1e-3 * self.cbar))
        c2 = self.cbar ** 2 - self.second      # 2 alpha_c of a mean-field slice
        if self.alpha > c2 / 2:
            ce = math.sqrt(c2)
            sustained = (math.sqrt(self.alpha - c2 / 4) - ce / 2) ** 2
            return max(drift, sustained)
        return drift


# ------------------------------------------------------------------------- the system

class _System:
    """ODE right-hand side, boundary conditions and their Jacobians at one ``Sigma``."""

    def __init__(self, geo, Sigma):
        self.g, self.Sigma = geo, float(Sigma)
        self.Z = geo.cbar + self.Sigma
        K = geo.K
        self.iA, self.ia, self.iB, self.ib = (np.arange(K) + j * K for j in range(4))
        self.iM, self.iS = 4 * K, 4 * K + 1
        self.src = self.Z * geo.wk / geo.alpha               # (K,)
        self._bc_cache = {}

    def coefficients(self, p):
        """``d, u, kappa, u kappa, u/kappa, R, Ks = R/d`` and their ln-d derivatives."""
        cb, S = self.g.cbar, self.Sigma
        d = math.exp(p[0])
        u = S / d
        kap = u * cb / (1 + u * cb)
        R = math.sqrt(S * S + 4 * d)
        return dict(d=d, u=u, kap=kap, ukap=u * kap, u_kap=1 / cb + u, R=R, Ks=R / d,
                    d_ukap=-u * u * cb * (2 + u * cb) / (1 + u * cb) ** 2, d_u_kap=-u)

    # --- ODE
    def fun(self, x, y, p):
        g = self.g
        q = self.coefficients(p)
        L = g.L[:, None]
        f = np.empty_like(y)
        f[self.iA] = y[self.ia]
        f[self.ia] = L * q["ukap"] * y[self.ib]
        f[self.iB] = y[self.ib]
        f[self.ib] = L * q["u_kap"] * y[self.ia]
        if g.pdf is not None:
            ssum, sdiff = g.sources(x)
            coef = (g.L ** 2 * self.src)[:, None]
            f[self.ia] -= coef * ssum
            f[self.ib] -= coef * p[1] * sdiff
        s = g.a[:, None] + L * x[None, :]
        f[self.iM] = (L * y[self.iA]).sum(axis=0)
        f[self.iS] = (L * s * y[self.iB]).sum(axis=0)
        return f

    def fun_jac(self, x, y, p):
        g, n, m = self.g, self.g.n, x.size
        q = self.coefficients(p)
        dfdy = np.zeros((n, n, m))
        dfdy[self.iA, self.ia] = 1.0
        dfdy[self.ia, self.ib] = (g.L * q["ukap"])[:, None]
        dfdy[self.iB, self.ib] = 1.0
        dfdy[self.ib, self.ia] = (g.L * q["u_kap"])[:, None]
        dfdy[self.iM, self.iA] = g.L[:, None]
        dfdy[self.iS, self.iB] = g.L[:, None] * (g.a[:, None] + g.L[:, None] * x[None, :])
        dfdp = np.zeros((n, 2, m))
        dfdp[self.ia, 0] = g.L[:, None] * q["d_ukap"] * y[self.ib]
        dfdp[self.ib, 0] = g.L[:, None] * q["d_u_kap"] * y[self.ia]
        if g.pdf is not None:
            _, sdiff = g.sources(x)
            dfdp[self.ib, 1] = -(g.L ** 2 * self.src)[:, None] * sdiff
        return dfdy, dfdp

    # --- boundary conditions: linear in (ya, yb) at fixed p
    def _bc_matrices(self, p):
        key = (float(p[0]), float(p[1]))
        hit = self._bc_cache.get(key)
        if hit is not None:
            return hit
        g, n = self.g, self.g.n
        J, nb = g.c.size, g.breaks.size
        q = self.coefficients(p)
        Ca, Cb, c0 = np.zeros((n + 2, n)), np.zeros((n + 2, n)), np.zeros(n + 2)
        r = 0
        rows = np.arange(J)
        first, last = g.first, g.last
        # s = 0: odd part vanishes; even part's slope is the point mass at 0
        Ca[r + rows, self.iB[first]] = 1.0
        r += J
        Ca[r + rows, self.ia[first]] = 1.0 / g.L[first]
        c0[r + rows] = self.src[first] * g.m0
        r += J
        # junctions between pieces k and k+1 at each break y_i: continuity and jumps
        for i in range(nb):
            k = g.first + i
            for comp in (self.iA, self.iB):
                Cb[r + rows, comp[k]] = 1.0
                Ca[r + rows, comp[k + 1]] = -1.0
                r += J
            for comp, jump in ((self.ia, g.jsum[i]), (self.ib, g.jdiff[i] * p[1])):
                Cb[r + rows, comp[k]] = 1.0 / g.L[k]
                Ca[r + rows, comp[k + 1]] = -1.0 / g.L[k + 1]
                c0[r + rows] = -self.src[k] * jump
                r += J
        # s = c: Robin conditions of both tails, in even/odd form
        scale = 1.0 / (1.0 + q["Ks"])
        Cb[r + rows, self.ia[last]] = 2 * scale / g.L[last]
        Cb[r + rows, self.iA[last]] = q["Ks"] * scale
        Cb[r + rows, self.iB[last]] = -q["ukap"] * scale
        r += J
        Cb[r + rows, self.ib[last]] = 2 * scale / g.L[last]
        Cb[r + rows, self.iA[last]] = -q["u_kap"] * scale
        Cb[r + rows, self.iB[last]] = q["Ks"] * scale
        r += J
        Ca[r, self.iM] = 1.0
        Ca[r + 1, self.iS] = 1.0
        r += 2
        # normalisation: interior mass + tail masses (A R + kappa Bt Sigma) / 2
        Cb[r, self.iM] = 1.0 / self.Z
        Cb[r, self.iA[last]] = q["R"] / (2 * self.Z)
        Cb[r, self.iB[last]] = q["kap"] * self.Sigma / (2 * self.Z)
        c0[r] = -1.0
        # asymmetry: (g+ - g-) / (kappa d / alpha) = eps
        Cb[r + 1, self.iA[last]] = g.alpha * q["u_kap"] / (2 * self.Z)
        Cb[r + 1, self.iB[last]] = g.alpha * q["Ks"] / (2 * self.Z)
        c0[r + 1] = -p[1]
        if len(self._bc_cache) > 64:
            self._bc_cache.clear()
        self._bc_cache[key] = (Ca, Cb, c0)
        return Ca, Cb, c0

    def bc(self, ya, yb, p):
        Ca, Cb, c0 = self._bc_matrices(p)
        return Ca @ ya + Cb @ yb + c0

    def bc_jac(self, ya, yb, p):
        Ca, Cb, _ = self._bc_matrices(p)
        dp = np.empty((self.g.n + 2, 2))
        for j in range(2):
            h = 1e-6 * max(1.0, abs(p[j]))
            hi, lo = np.array(p, float), np.array(p, float)
            hi[j] += h
            lo[j] -= h
            dp[:, j] = (self.bc(ya, yb, hi) - self.bc(ya, yb, lo)) / (2 * h)
        return Ca, Cb, dp

    # --- observables
    def observables(self, sol):
        """``sigma_M``, ``g+``, ``g-`` and the normalisation from a converged solution."""
        g, p = self.g, sol.p
        q = self.coefficients(p)
        yb = sol.y[:, -1]
        A, B = yb[self.iA[g.last]], yb[self.iB[g.last]]
        S, R, kap, c = self.Sigma, q["R"], q["kap"], g.c
        Rm = 4 * q["d"] / (R + S)                 # R - Sigma without cancellation
        tail_moment = (A / 2) * (c * S + S * R) + (kap * B / 2) * (c * R + (R * R + S * S) / 2)
        sigma_M = (kap * yb[self.iS] + tail_moment.sum()) / self.Z
        g_plus = ((A + kap * B) * (R + S)).sum() / (4 * self.Z)
        g_minus = ((A - kap * B) * Rm).sum() / (4 * self.Z)
        mass = (yb[self.iM] + ((A * R + kap * B * S) / 2).sum()) / self.Z
        return dict(sigma_M=sigma_M, D=q["d"], Gamma_plus=g_plus, Gamma_minus=g_minus,
                    mass=mass, Gamma=q["d"] / g.alpha)

    def density(self, sol, sigma, slice=None):
        """``P(sigma)`` summed over slices (or on one slice) from the piecewise solution."""
        g = self.g
        q = self.coefficients(sol.p)
        sigma = np.asarray(sigma, float)
        s = np.abs(sigma)
        out = np.zeros(sigma.shape)
        k_plus, k_minus = 2 / (self.Sigma + q["R"]), (self.Sigma + q["R"]) / (2 * q["d"])
        slices = range(g.c.size) if slice is None else [slice]
        for j in slices:
            pieces = range(g.first[j], g.last[j] + 1)
            for k in pieces:
                inside = (s >= g.a[k]) & ((s < g.a[k] + g.L[k]) | ((k == g.last[j]) & (s <= g.c[j])))
                if not inside.any():
                    continue
                y = sol.sol((s[inside] - g.a[k]) / g.L[k])
                A, B = y[self.iA[k]], q["kap"] * y[self.iB[k]]
                out[inside] += np.where(sigma[inside] >= 0, A + B, A - B) / 2
            yc = sol.sol(np.array([1.0]))[:, 0]
            A, B = yc[self.iA[g.last[j]]], q["kap"] * yc[self.iB[g.last[j]]]
            right, left = sigma > g.c[j], sigma < -g.c[j]
            out[right] += (A + B) / 2 * np.exp(-k_plus * (sigma[right] - g.c[j]))
            out[left] += (A - B) / 2 * np.exp(-k_minus * (-sigma[left] - g.c[j]))
        return out / self.Z


# ------------------------------------------------------------------------------ solving

class _Point:
    """A converged steady state at one ``Sigma``: (system, solution) parts and ``p``."""

    def __init__(self, Sigma, parts, p):
        self.Sigma, self.parts, self.p = Sigma, parts, np.array(p, float)

    def observables(self):
        """Additive observables summed over the parts (slices)."""
        total = {}
        for system, sol in self.parts:
            for key, value in system.observables(sol).items():
                total[key] = total.get(key, 0.0) + value
        total["D"] = math.exp(self.p[0])
        total["Gamma"] = total["D"] / self.parts[0][0].g.alpha
        return total

    @property
    def nodes(self):
        return int(sum(sol.x.size for _, sol in self.parts))

    def density(self, sigma, slice=None):
        if len(self.parts) == 1:
            system, sol = self.parts[0]
            return system.density(sol, sigma, slice)
        chosen = self.parts if slice is None else [self.parts[slice]]
        return sum(system.density(sol, sigma) for system, sol in chosen)

    def meshes(self, thin=True):
        """Per-part ``(x, y)`` to seed another solve; solve_bvp only adds nodes, so the
        mesh is halved to let it follow layers that move with ``Sigma``."""
        out = []
        for _, sol in self.parts:
            x = np.union1d(sol.x[::2], [1.0]) if thin else sol.x
            out.append((x, sol.sol(x)))
        return out


def _base_mesh(geo, Sigma, d, extra=1):
    """Mesh on [0, 1]: uniform, plus geometric clusters at both ends where the drift
    layer ``exp(+-u s)`` of width ``1/u`` is thin compared with the longest piece."""
    x = np.linspace(0.0, 1.0, 12 * extra)
    uL = Sigma / d * geo.L.max()
    h = min(0.05, 0.3 / max(uL, 1e-300)) / extra
    if h < 0.05:
        ramp = np.geomspace(h, 0.5, int(np.ceil(np.log(0.5 / h) / np.log(1.0 + 0.5 / extra))) + 2)
        x = np.union1d(x, np.concatenate([ramp, 1.0 - ramp]))
    return x


def _initial_profile(geo, x):
    """A tent-shaped even part (the problem is linear in P, so Newton corrects it at once)."""
    y = np.zeros((geo.n, x.size))
    K = geo.K
    s = geo.a[:, None] + geo.L[:, None] * x[None, :]
    c = geo.c[geo.slice_of][:, None]
    y[:K] = geo.wk[:, None] * 2 * (c - s) / c ** 2 * geo.cbar
    y[K:2 * K] = -geo.wk[:, None] * 2 * geo.L[:, None] / c ** 2 * geo.cbar
    return y


def _fresh_tries(geo, Sigma, parts):
    """Retry seeds: fresh meshes, refined, with ``ln d`` shifted around the crude guess."""
    lnd0 = math.log(geo.guess_d(Sigma))
    for extra, shift in ((1, 0.0), (2, 0.0), (2, 1.0), (2, -1.0), (4, 2.5), (4, -2.5)):
        meshes = []
        for part in parts:
            x = _base_mesh(part, Sigma, math.exp(lnd0 + shift), extra)
            meshes.append((x, _initial_profile(part, x)))
        yield meshes, np.array([lnd0 + shift, 0.5])


def _bvp(fun, bc, x, y, p, fun_jac, bc_jac, tol, max_nodes):
    """solve_bvp, with a Newton step out of float range reported as a failure (None)."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        try:
            return solve_bvp(fun, bc, x, y, p=p, fun_jac=fun_jac, bc_jac=bc_jac, tol=tol,
                             bc_tol=tol, max_nodes=max_nodes)
        except (ArithmeticError, ValueError, np.linalg.LinAlgError):
            return None


def _physical(obs, tol):
    floor = -10 * tol * obs["Gamma"]    # a yield side may be exponentially rare
    return abs(obs["mass"] - 1) < 1e-6 and min(obs["Gamma_plus"], obs["Gamma_minus"]) >= floor


def _failure(Sigma, last, what):
    if last is None:
        return SolverError(f"{what}: stepped out of float range at every retry", Sigma=float(Sigma),
                           status=-1, residual=float("nan"), nodes=0)
    residual = float(np.max(last.rms_residuals)) if last.rms_residuals.size else float("nan")
    message = last.message if last.status else "converged to an unphysical state"
    return SolverError(f"{what}: {message}", Sigma=float(Sigma), status=int(last.status),
                       residual=residual, nodes=int(last.x.size))


def _solve_stacked(geo, Sigma, tol, seed, max_nodes):
    """All pieces of all slices in one solve_bvp, ``p = (ln d, eps)`` unknown."""
    system = _System(geo, Sigma)
    tries = ([seed] if seed is not None else [])
    last = None
    for meshes, p in (*tries, *_fresh_tries(geo, Sigma, [geo])):
        (x, y), = meshes
        sol = _bvp(system.fun, system.bc, x, y, p, system.fun_jac, system.bc_jac, tol, max_nodes)
        if sol is not None and sol.success and np.all(np.isfinite(sol.y)):
            point = _Point(Sigma, [(system, sol)], sol.p)
            if _physical(point.observables(), tol):
                return point
        last = sol if sol is not None else last
    raise _failure(Sigma, last, "solve_bvp did not converge")


class _Combined:
    """The slice solution ``y0 + eps (y1 - y0)`` of the two stacked affine copies."""

    def __init__(self, sol, n, p):
        self.x, self.p, self.n = sol.x, np.array(p, float), n
        self.y = self._mix(sol.y)
        self._sol = sol.sol

    def _mix(self, Y):
        return Y[:self.n] + self.p[1] * (Y[self.n:] - Y[:self.n])

    def sol(self, x):
        return self._mix(self._sol(x))


def _doubled(interpolant):
    return lambda x: np.vstack([interpolant(x)] * 2)


def _slice_solve(system, lnd, x, Y, tol, max_nodes):
    """At fixed ``ln d``, one slice for ``eps = 0`` and ``eps = 1`` (the problem is affine in
    eps): returns the solution and the slice's (mass, eps term) for both copies."""
    n = system.g.n
    p0, p1 = np.array([lnd, 0.0]), np.array([lnd, 1.0])
    if not system.g.odd_source:   # eps enters nowhere: one copy is both
        sol = _bvp(lambda x, y: system.fun(x, y, p0), lambda ya, yb: system.bc(ya, yb, p0)[:n],
                   x, Y[:n], None, lambda x, y: system.fun_jac(x, y, p0)[0],
                   lambda ya, yb: tuple(C[:n] for C in system._bc_matrices(p0)[:2]), tol, max_nodes)
        if sol is None or not sol.success:
            return sol, None
        r = system.bc(sol.y[:, 0], sol.y[:, -1], p0)[n:] + np.array([1.0, 0.0])
        sol.y = np.vstack([sol.y, sol.y])
        sol.sol = _doubled(sol.sol)
        return sol, (r, r)

    def fun(x, Y):
        return np.vstack([system.fun(x, Y[:n], p0), system.fun(x, Y[n:], p1)])

    def fun_jac(x, Y):
        J = np.zeros((2 * n, 2 * n, x.size))
        J[:n, :n] = J[n:, n:] = system.fun_jac(x, Y[:n], p0)[0]
        return J

    def bc(ya, yb):
        return np.concatenate([system.bc(ya[:n], yb[:n], p0)[:n], system.bc(ya[n:], yb[n:], p1)[:n]])

    def bc_jac(ya, yb):
        Ca, Cb, _ = system._bc_matrices(p0)
        Da, Db = np.zeros((2 * n, 2 * n)), np.zeros((2 * n, 2 * n))
        Da[:n, :n] = Da[n:, n:] = Ca[:n]
        Db[:n, :n] = Db[n:, n:] = Cb[:n]
        return Da, Db

    sol = _bvp(fun, bc, x, Y, None, fun_jac, bc_jac, tol, max_nodes)
    if sol is None or not sol.success:
        return sol, None
    ya, yb = sol.y[:, 0], sol.y[:, -1]
    r0 = system.bc(ya[:n], yb[:n], p0)[n:] + np.array([1.0, 0.0])
    r1 = system.bc(ya[n:], yb[n:], p1)[n:] + np.array([1.0, 1.0])
    return sol, (r0, r1)


def _solve_sliced(geo, Sigma, tol, seed, max_nodes, maxiter=40):
    """Slices solved independently at fixed ``d`` (cost linear in their number); the
    asymmetry ``eps`` follows linearly and the normalisation is closed by secant in ln d."""
    parts = [geo.slice(j) for j in range(geo.c.size)]
    systems = [_System(part, Sigma) for part in parts]
    tries = ([seed] if seed is not None else [])
    last = None
    for meshes, p in (*tries, *_fresh_tries(geo, Sigma, parts)):
        state = [(x, np.vstack([y, y])) for x, y in meshes]

        def closure(lnd, tol):
            """``ln`` of the total mass at ``ln d``, with ``eps`` solved; None on failure."""
            nonlocal last
            mass, epsterm = np.zeros(2), np.zeros(2)
            sols = []
            for k, (system, (x, Y)) in enumerate(zip(systems, state)):
                sol, terms = _slice_solve(system, lnd, x, Y, tol, max_nodes)
                if terms is None:
                    last = sol if sol is not None else last
                    return None
                state[k] = (sol.x, sol.y)
                sols.append(sol)
                mass += [terms[0][0], terms[1][0]]
                epsterm += [terms[0][1], terms[1][1]]
            slope = epsterm[1] - epsterm[0]
            eps = epsterm[0] / (1.0 - slope)
            total = mass[0] + eps * (mass[1] - mass[0])
            return (math.log(total), eps, sols) if total > 0 else None

        # a loose pass finds ln d cheaply on small meshes; the pass at tol then polishes it
        loose = max(tol, 1e-4)
        point = _secant(lambda v: closure(v, loose), float(p[0]), loose, maxiter, 0.01)
        if point is not None and loose > tol:
            point = _secant(lambda v: closure(v, tol), point[0], tol, maxiter, 1e-4)
        if point is None:
            continue
        lnd, eps, sols = point
        solved = _Point(Sigma, [(s, _Combined(sol, s.g.n, (lnd, eps))) for s, sol in zip(systems, sols)],
                        (lnd, eps))
        if _physical(solved.observables(), tol):
            return solved
    raise _failure(Sigma, last, "slice solve_bvp or the ln d secant did not converge")


def _secant(closure, lnd, tol, maxiter, first_step):
    """Secant on ``closure(ln d)[0] = 0``, steps capped at 2 in ln d; None if it fails."""
    target = max(1e-3 * tol, 1e-14)
    a = closure(lnd)
    if a is None:
        return None
    x0, f0 = lnd, a[0]
    x1 = lnd + (first_step if f0 < 0 else -first_step)
    b = closure(x1)
    for _ in range(maxiter):
        if b is None:
            return None
        if b[0] == f0:
            return None
        step = -b[0] * (x1 - x0) / (b[0] - f0)
        # mesh refinements make the residual step-wise at the tol level: a step far
        # below tol in ln d means converged as well
        if abs(b[0]) < target or abs(step) < target:
            return x1, b[1], b[2]
        x0, f0 = x1, b[0]
        x1 = x1 + max(-2.0, min(2.0, step))
        b = closure(x1)
    return None


def _solve(geo, Sigma, tol, seed, max_nodes):
    solver = _solve_sliced if geo.sliced else _solve_stacked
    return solver(geo, Sigma, tol, seed, max_nodes)


def _path_to(geo, Sigma, tol, max_nodes):
    """Continuation from ``Sigma = 1`` when a lone point fails from the crude guess."""
    steps = max(1, int(np.ceil(abs(np.log10(Sigma)) / _PATH_DECADES)))
    history = []
    for S in np.geomspace(1.0, Sigma, steps + 1):
        history = (history + [_solve(geo, S, max(tol, 1e-6), _extrapolate(history, S, geo), max_nodes)])[-2:]
    return _extrapolate(history, Sigma, geo)


def _extrapolate(history, Sigma, geo=None):
    """Seed from the last one or two points: ``ln d`` extrapolated in ``ln Sigma``."""
    if not history:
        return None
    last = history[-1]
    p = last.p.copy()
    if len(history) > 1 and history[-2].Sigma != last.Sigma:
        prev = history[-2]
        slope = (last.p[0] - prev.p[0]) / (math.log(last.Sigma) - math.log(prev.Sigma))
        p[0] += min(max(slope, 0.0), 1.5) * (math.log(Sigma) - math.log(last.Sigma))
    elif geo is not None:   # one point: follow the crude guess's trend
        p[0] += math.log(geo.guess_d(Sigma) / geo.guess_d(last.Sigma))
    return last.meshes(), p


def steady_state(model, Sigma, tol=1e-8, guess=None, *, nodes=RHO_NODES, estimate=True,
                 max_nodes=MAX_NODES, dps=None):
    """Steady state of an ALYS model by ``solve_bvp`` at one or many ``Sigma``.

    Parameters
    ----------
    model : asymptotics.model.Model
        Any threshold density ``rho`` (atomic or continuous) and any residual-stress
        density ``Delta+`` (atomic or continuous).
    Sigma : float or array_like, shape (N,)
        Effective shear rate ``G0 gammadot tau`` (> 0). An array is solved by
        continuation in the given order, each solution seeding the next.
    tol : float
        Relative collocation-residual tolerance of ``solve_bvp`` (also its boundary
        tolerance). The residual is O(h**3) while the solution error is O(h**4), so the
        error of ``sigma_M`` is typically far below ``tol`` (see ``benchmarks/bvp.py``).
    guess : float or SteadyState, optional
        ``D tau`` for the first point, or a previous bvp result whose last point seeds
        the first one. By default a crude analytic ``d`` (drift or pure diffusion).
    nodes : int
        Gauss-Legendre nodes for a continuous ``rho(sigma_c)`` (ignored otherwise).
    estimate : bool
        Estimate the relative error of ``sigma_M`` as its change from a solve at
        ``10 tol`` (whose mesh, with every interval halved, seeds the solve at ``tol``;
        the change bounds the error of the returned, finer solve), and, for a continuous
        ``rho``, from a solve with ``nodes // 2`` slices. When False the estimate is
        ``tol`` and only one solve is made per point.
    max_nodes : int
        Mesh-size limit passed to ``solve_bvp``.
    dps : None
        Accepted for the common solver interface; the BVP is float64 only.

    Returns
    -------
    SteadyState
        Fields as the exact solver (``Sigma, sigma_M, D, Gamma, Gamma_plus,
        Gamma_minus, error_estimate``, ...) plus ``nodes`` (mesh size per point),
        ``normalization_residual``, ``closure_residual`` (``(g+ + g-) alpha / d - 1``),
        ``point_wall_s``; ``method='bvp'``. ``P(sigma, point=0, slice=None)`` evaluates
        the density.

    Raises
    ------
    ValueError
        For ``Sigma <= 0``, NaN or infinite, or a bad ``tol``/``nodes``/``guess``.
    SolverError
        If a point does not converge after the retries (refined meshes, shifted
        ``ln d``, a continuation path from ``Sigma = 1``); it carries ``Sigma``,
        ``status``, ``residual`` and ``nodes``. No unconverged number is returned.

    Examples
    --------
    >>> from asymptotics.model import Model
    >>> ss = steady_state(Model(0.3), [1e-6, 1e-2])
    >>> ss.sigma_M.round(6)
    array([0.220828, 0.263606])
    """
    t0 = time.perf_counter()
    if dps is not None:
        raise ValueError(f"the bvp method is float64 only; got dps={dps!r} (use method='exact')")
    scalar = np.ndim(Sigma) == 0 and not isinstance(Sigma, (list, tuple))
    S = _check_sigma(Sigma)
    if not (np.isfinite(tol) and 1e-13 <= tol < 1e-1):
        raise ValueError(f"tol must be in [1e-13, 0.1), got {tol!r}")
    if int(nodes) < 2:
        raise ValueError(f"nodes must be >= 2, got {nodes!r}")
    geo = _Geometry(model, int(nodes))
    half = None if model.thresholds.atomic or not estimate else _Geometry(model, int(nodes) // 2)
    fields = {k: np.empty(S.size) for k in ("sigma_M", "D_tau", "Gamma_tau", "Gamma_plus_tau", "Gamma_minus_tau",
                                            "error_estimate", "normalization_residual",
                                            "closure_residual", "point_wall_s")}
    mesh = np.empty(S.size, int)
    history, half_history, points = _initial_history(guess, geo, S[0]), [], []
    for i, Sig in enumerate(S):
        ti = time.perf_counter()
        first_tol = 10 * tol if estimate else tol
        try:
            point = _solve(geo, Sig, first_tol, _extrapolate(history, Sig, geo), max_nodes)
        except SolverError as failure:
            if history:
                raise
            try:
                path = _path_to(geo, Sig, tol, max_nodes)
            except SolverError:
                raise failure from None   # report the requested point, not the path's
            point = _solve(geo, Sig, first_tol, path, max_nodes)
        history = (history + [point])[-2:]
        err = tol
        if estimate:
            loose = point.observables()["sigma_M"]
            # halve every interval so the two solves never share a discretisation
            meshes = []
            for _, sol in point.parts:
                x = np.sort(np.concatenate([sol.x, (sol.x[1:] + sol.x[:-1]) / 2]))
                meshes.append((x, sol.sol(x)))
            point = _solve(geo, Sig, tol, (meshes, point.p), max_nodes)
            sigma_M = point.observables()["sigma_M"]
            err = abs(sigma_M - loose) / abs(sigma_M)
            if half is not None:
                hseed = _extrapolate(half_history, Sig, half) or _reseed(half, Sig, point.p)
                coarse = _solve(half, Sig, tol, hseed, max_nodes)
                half_history = (half_history + [coarse])[-2:]
                err = max(err, abs(coarse.observables()["sigma_M"] - sigma_M) / abs(sigma_M))
        obs = point.observables()
        for key in ("sigma_M", "D", "Gamma", "Gamma_plus", "Gamma_minus"):
            fields[key if key == "sigma_M" else key + "_tau"][i] = obs[key]
        fields["error_estimate"][i] = max(err, 1e-16)
        fields["normalization_residual"][i] = obs["mass"] - 1
        fields["closure_residual"][i] = (obs["Gamma_plus"] + obs["Gamma_minus"]) / obs["Gamma"] - 1
        fields["point_wall_s"][i] = time.perf_counter() - ti
        mesh[i] = point.nodes
        points.append(point)
    out = SteadyState(Sigma=S, **fields, nodes=mesh, slices=geo.c, slice_weights=geo.w,
                      method="bvp", precision="float64", tol=tol,
                      quadrature_nodes=None if model.thresholds.atomic else int(nodes),
                      success=True, message="solve_bvp converged at every Sigma", model=model)
    out._density = lambda sigma, point=0, slice=None: points[point].density(sigma, slice)
    out._seed = history[-1]
    out["wall_s"] = time.perf_counter() - t0
    out["scalar"] = scalar
    return out


def _reseed(geo, Sigma, p):
    """Seed for another slice layout: parameters ``p`` on fresh meshes."""
    parts = [geo.slice(j) for j in range(geo.c.size)] if geo.sliced else [geo]
    meshes = []
    for part in parts:
        x = _base_mesh(part, Sigma, math.exp(p[0]))
        meshes.append((x, _initial_profile(part, x)))
    return meshes, np.array(p, float)


def _initial_history(guess, geo, Sigma0):
    """Turn ``guess`` into a continuation history of ``_Point``-like seeds."""
    if guess is None:
        return []
    if isinstance(guess, dict):
        if getattr(guess, "_seed", None) is None:
            raise ValueError("guess must be D tau (> 0) or a result of numerics.bvp.steady_state")
        return [guess._seed]
    d = float(guess)
    if not (math.isfinite(d) and d > 0):
        raise ValueError(f"guess (D tau) must be finite and > 0, got {guess!r}")
    return [_Guess(geo, Sigma0, d)]


class _Guess:
    """Stands in for a converged point: fresh meshes, tent profiles and ``ln d``."""

    def __init__(self, geo, Sigma, d):
        self.Sigma = Sigma
        self._seed = _reseed(geo, Sigma, (math.log(d), 0.5))
        self.p = self._seed[1]

    def meshes(self):
        return self._seed[0]


def _check_sigma(Sigma):
    try:
        S = np.atleast_1d(np.asarray(Sigma, dtype=float)).ravel()
    except (TypeError, ValueError):
        raise ValueError(f"Sigma must be numbers, got {Sigma!r}") from None
    if S.size == 0:
        raise ValueError("Sigma must not be empty")
    if np.isnan(S).any():
        raise ValueError("Sigma must not be NaN")
    if np.isinf(S).any() or (S <= 0).any():
        raise ValueError("Sigma must be finite and > 0 (use the symmetry Sigma -> -Sigma)")
    return S
