"""The steady state as a renewal process, solved slice by slice in a truncated expansion.

A site is reset at ``y ~ Delta_+`` (after a yield at ``+sigma_c``) or ``-y`` (after one at
``-sigma_c``) with a fresh threshold ``c ~ rho``; it drifts (``Sigma``) and diffuses (``d``)
and is killed at rate ``1/tau`` once ``|s| > c``. In units of ``tau`` and with
``u = Sigma/d``, three backward functionals of the slice operator give everything:

* ``phi = d * (mean lifetime)``:        ``phi'' + u phi' = -1``,
* ``psi = d * (mean integral of s)``:   ``psi'' + u psi' = -s``,
* ``p   = P(killed beyond +c)``:         ``p'' + u p' = 0``,

inside ``|s| < c``, with the Robin conditions of :mod:`alys.asymptotics.layer` at ``+-c``.
Renewal-reward then gives ``g = Gamma tau = d/<phi>``, so the closure ``d = alpha g`` is
``alpha = <phi>`` and ``sigma_M = <psi>/<phi>``; the yield-side fractions ``pi_+-`` are the
stationary vector of the column-stochastic matrix of ``<p>`` (``<.>_+-`` averages over
``rho`` and ``Delta_+-``). This is the adjoint of the paper's forward problem (eq. 6): the
interior terms of ``<phi>`` are the masses of ``Q^(k)``, the boundary terms those of ``R^(k)``.

Two interiors are used:

``exponential``
    ``u`` exact (homogeneous basis ``1, exp(-u s)``), series in ``eps``: alpha < alpha_c.
``polynomial``
    series in ``u`` (basis ``1, s``; each order integrates the previous one), with
    ``eps`` exact (alpha > alpha_c) or also a series variable (alpha = alpha_c).
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache

import sympy as sp

from .domains import Expressions, RationalFunctions, as_basic, simplest
from .layer import penetration_depths
from alys.core.model import Uniform
from .series import CANCELLED, Series

__all__ = ["Frame", "FUNCTIONALS", "solve_slice", "renewal_relations", "coefficient_domain",
           "zero_shear_closure", "problem_statement",
           "u", "eps", "s", "y", "c"]

u, eps = sp.symbols("u epsilon", positive=True)
s, y, c = sp.symbols("s y c", real=True)


@dataclass(frozen=True)
class Functional:
    """A backward functional: interior source ``q``, outside value/slope on each side."""

    name: str
    source: object          # q(s) in f'' + u f' = -q
    exact_particular: object  # solves the exponential interior exactly (u symbolic)
    right: tuple            # (value(s), slope) of the outside particular solution beyond +c
    left: tuple


def _functionals():
    e2 = eps ** 2
    return {
        "phi": Functional("phi", sp.Integer(1), -s / u, (e2, 0), (e2, 0)),
        "psi": Functional("psi", s, -s ** 2 / (2 * u) + s / u ** 2,
                          (e2 * s + u * e2 ** 2, e2), (e2 * s + u * e2 ** 2, e2)),
        "p": Functional("p", sp.Integer(0), sp.Integer(0), (1, 0), (0, 0)),
    }


FUNCTIONALS = _functionals()


@dataclass(frozen=True)
class Frame:
    """Where the expansion is taken: which variables are series and how the interior is solved.

    Parameters
    ----------
    name : {'below', 'critical', 'above'}
    weights, order
        Series variables' weights and truncation weight.
    interior : {'exponential', 'polynomial'}
    """

    name: str
    weights: tuple
    order: int
    interior: str

    def algebra(self):
        return Series({}, self.weights, self.order)

    def U(self):
        """``u`` in this frame (a series variable unless the interior is exact in u)."""
        if self.interior == "exponential":
            return self.algebra().const(u)
        return Series.variable(0, self.weights, self.order)

    def E(self):
        """``eps = sqrt(d)`` in this frame."""
        if self.name == "below":
            return Series.variable(0, self.weights, self.order)
        if self.name == "critical":
            return Series.variable(1, self.weights, self.order)
        return self.algebra().const(eps)

    @classmethod
    def make(cls, name, order, eps_weight=2):
        """Frame ``name`` truncated at ``order``; at alpha_c, ``eps`` has weight ``eps_weight``
        against 1 for ``u`` (``eps ~ u^m`` for a defect of order ``m``)."""
        if name == "below":
            return cls(name, (1,), order, "exponential")
        if name == "critical":
            return cls(name, (1, eps_weight), order, "polynomial")
        if name == "above":
            return cls(name, (1,), order, "polynomial")
        raise ValueError(f"unknown frame {name!r}")


def _outside(frame, side, fun, rho):
    """Series of the right-hand side ``f_out(+-c) +- rho f_out'(+-c)`` of a Robin row."""
    value, slope = fun.right if side > 0 else fun.left
    val = _lift(frame, as_basic(value).subs(s, side * c))
    return val + rho * _lift(frame, as_basic(slope)) * side


def _lift(frame, expr):
    """A polynomial in ``u`` and ``eps`` as a series of the frame."""
    U, E = frame.U(), frame.E()
    poly = sp.Poly(sp.expand(expr), u, eps)
    out = frame.algebra()
    for (i, j), coef in poly.terms():
        out = out + (U ** i) * (E ** j) * coef
    return out


@lru_cache(maxsize=None)
def _depths(frame):
    return penetration_depths(frame.U(), frame.E())


def _antiderivative(expr):
    """``int_0^s expr ds`` of a polynomial in ``s`` (cheaper than ``integrate``)."""
    return sp.Poly(expr, s).integrate().as_expr() if expr != 0 else sp.Integer(0)


@lru_cache(maxsize=None)
def solve_slice(frame, name):
    """Solve functional ``name`` on a slice of symbolic threshold ``c``, order by order.

    The result depends on neither the model nor the start point (``y`` stays symbolic), so
    it is computed once per frame and functional and shared by every model.

    Returns
    -------
    Series
        Coefficients are functions of ``c``, the start point ``y`` and ``u`` or ``eps``.
    """
    fun, cval = FUNCTIONALS[name], c
    alg = frame.algebra()
    rho_p, rho_m = _depths(frame)
    out_r = _outside(frame, +1, fun, rho_p).subs(c, cval)
    out_l = _outside(frame, -1, fun, rho_m).subs(c, cval)
    if frame.interior == "exponential":
        basis = (sp.Integer(1), sp.exp(-u * s))
    else:
        basis = (sp.Integer(1), s)
    d_basis = tuple(sp.diff(b, s) for b in basis)
    r0p, r0m = rho_p.constant, rho_m.constant

    def at(expr, point):
        return expr.subs(s, point)

    ccv = as_basic(cval)
    M = sp.Matrix([[at(b, ccv) + r0p * at(db, ccv) for b, db in zip(basis, d_basis)],
                   [at(b, -ccv) - r0m * at(db, -ccv) for b, db in zip(basis, d_basis)]])
    det = sp.cancel(M.det())
    solved = {}                                         # monomial -> f_m(s)
    for m in alg.monomials():
        if frame.interior == "exponential":
            P = fun.exact_particular if not any(m) else sp.Integer(0)
        elif m[0] == 0:
            P = -_antiderivative(_antiderivative(fun.source)) if not any(m) else sp.Integer(0)
        else:
            P = -_antiderivative(solved.get((m[0] - 1,) + m[1:], sp.Integer(0)))
        dP = sp.diff(P, s)
        rhs_r = out_r[m] - at(P, ccv) - r0p * at(dP, ccv)
        rhs_l = out_l[m] - at(P, -ccv) + r0m * at(dP, -ccv)
        for beta, rb in rho_p.terms.items():
            gamma = tuple(a - b for a, b in zip(m, beta))
            if any(beta) and min(gamma) >= 0 and gamma in solved:
                rhs_r -= rb * at(sp.diff(solved[gamma], s), ccv)
        for beta, rb in rho_m.terms.items():
            gamma = tuple(a - b for a, b in zip(m, beta))
            if any(beta) and min(gamma) >= 0 and gamma in solved:
                rhs_l += rb * at(sp.diff(solved[gamma], s), -ccv)
        # normalised once numbers are in (_average_residual): cheaper than with symbolic c
        a = (rhs_r * M[1, 1] - rhs_l * M[0, 1]) / det
        b = (M[0, 0] * rhs_l - M[1, 0] * rhs_r) / det
        f = P + a * basis[0] + b * basis[1]
        if f != 0:
            solved[m] = sp.expand(f) if frame.interior == "polynomial" else f
    return Series({m: f.subs(s, y) for m, f in solved.items()}, alg.weights, alg.order)


class Exponentials:
    """Names the exponentials ``exp(u x)`` of the atoms ``x`` (thresholds, residual stresses).

    Slices are solved with symbolic ``c`` and ``y``; each ``exp(u (a c + b y))`` then
    becomes the monomial ``Z_c**a * Z_y**b`` of independent symbols before the numbers are
    substituted. Coefficients stay rational functions of low degree in these symbols
    (``exp(u/10)`` as a common base would give degrees of tens); atoms that
    are small multiples of one base share its symbol (``exp(2u) = Z**2``), and
    ``d/du`` follows from ``dZ_x/du = x Z_x`` (:meth:`diff`).
    """

    #: Largest power of a common base used for commensurate atoms (1 and 2: exp(2u) = Z**2).
    MAX_POWER = 4

    def __init__(self, atoms=()):
        self.symbols = {}                  # base value x > 0 -> Z symbol
        values = sorted({abs(simplest(a)) for a in atoms} - {0})
        self.base = None
        if values and all(v.is_Rational for v in values):
            base = sp.Rational(math.gcd(*[v.p for v in values]), math.lcm(*[v.q for v in values]))
            if max(values) / base <= self.MAX_POWER:
                self.base = base

    @classmethod
    def from_state(cls, base, symbols):
        """The naming with a given ``base`` and ``{value: Z symbol}`` (the derivation cache)."""
        out = cls()
        out.base, out.symbols = base, dict(symbols)
        return out

    def monomial(self, value):
        value = simplest(value)
        if value == 0:
            return sp.Integer(1)
        key, power = abs(value), sp.sign(value)
        if self.base is not None and (key / self.base).is_Integer:
            key, power = self.base, power * key / self.base
        if key not in self.symbols:
            self.symbols[key] = sp.Symbol(f"Z_{len(self.symbols)}", positive=True)
        return self.symbols[key] ** power

    def rationalize(self, expr, values):
        """Replace ``exp(u * linear form)`` by Z monomials, then substitute ``values``."""
        names = list(values)
        reps = {}
        for atom in expr.atoms(sp.exp):
            form = sp.expand(atom.args[0] / u)
            poly = sp.Poly(form, *names)
            if poly.total_degree() > 1 or form.has(u):
                raise ValueError(f"exponential {atom} is not exp(u * linear form in {names})")
            rest = poly.coeff_monomial(1)          # a continuous threshold c stays exp(u c)
            mono = sp.exp(u * rest) if rest != 0 else sp.Integer(1)
            for name in names:
                mono = mono * self.monomial(values[name]) ** poly.coeff_monomial(name)
            reps[atom] = mono
        return expr.xreplace(reps).subs(values)

    def diff(self, expr, order=1):
        """``d^order/du^order`` with ``dZ_x/du = x Z_x``."""
        for _ in range(order):
            expr = sp.diff(expr, u) + sp.Add(*[x * Z * sp.diff(expr, Z) for x, Z in self.symbols.items()])
        return expr

    def restore(self, expr):
        """Back to ``exp(u x)`` for display and mpmath evaluation."""
        return expr.xreplace({Z: sp.exp(u * x) for x, Z in self.symbols.items()})


ya, yb = sp.symbols("y_a y_b", real=True)


@lru_cache(maxsize=None)
def _y_integral(monomial):
    """``int_{y_a}^{y_b}`` of one ``y**k exp(beta y + gamma)`` piece.

    By parts, ``int y^k e^(beta y) = e^(beta y) sum_i (-1)^i k!/(k-i)! y^(k-i)/beta^(i+1)``
    (``y^(k+1)/(k+1)`` for ``beta = 0``): exact, and without SymPy's Risch algorithm,
    which took most of the time of a Uniform Delta. ``expand`` may have moved an
    ``exp(u y)`` into a denominator (``1/(D exp(u y))``); it is taken out again. Other
    shapes go to ``integrate``.
    """
    k, arg, scale = 0, sp.Integer(0), sp.Integer(1)
    for factor in sp.Mul.make_args(monomial):
        base, power = factor.as_base_exp()
        if base == y and power.is_Integer and power > 0:
            k += int(power)
        elif isinstance(factor, sp.exp):
            arg += factor.args[0]
        elif base.is_Add and power.is_Integer and power < 0:
            rest, dependent = sp.factor_terms(base).as_independent(y, as_Add=False)
            exps = sp.Mul.make_args(dependent)
            if not all(isinstance(x, sp.exp) for x in exps):
                return sp.integrate(monomial, (y, ya, yb), conds="none")
            arg += power * sp.Add(*[x.args[0] for x in exps])
            scale *= rest ** power
        else:
            return sp.integrate(monomial, (y, ya, yb), conds="none")
    beta = sp.expand(sp.diff(arg, y))
    if beta.has(y):
        return sp.integrate(monomial, (y, ya, yb), conds="none")
    if beta == 0:
        return scale * sp.exp(arg) * (yb ** (k + 1) - ya ** (k + 1)) / (k + 1)
    primitive = sp.exp(arg) * sp.Add(*[(-1) ** i * sp.factorial(k) / sp.factorial(k - i)
                                       * y ** (k - i) / beta ** (i + 1) for i in range(k + 1)])
    return scale * (primitive.subs(y, yb) - primitive.subs(y, ya))


def _average_residual(series, residual, exps, cval, domain):
    """Average the start point ``y`` over ``residual`` (atoms, or an exact SymPy integral).

    The slice series holds expressions; the averages are brought into ``domain``.
    """
    at_c = {c: cval} if cval != c else {}
    if residual.atomic:
        vals, wts = residual.atoms()
        return series.map(lambda e: domain.from_expr(sp.Add(*[
            w * exps.rationalize(e, {**at_c, y: v}) for v, w in zip(vals, wts)])), domain)
    a, b = residual.support

    def integral(e):
        terms = [term.as_independent(y, as_Add=False) for term in sp.Add.make_args(sp.expand(e))]
        val = sp.Add(*[coef * _y_integral(dep) for coef, dep in terms]) / (yb - ya)
        return domain.from_expr(exps.rationalize(val, {**at_c, ya: a, yb: b}))
    return series.map(integral, domain)


def _average_thresholds(frame, per_slice, thresholds, notes):
    """Average slice series over ``rho``; continuous rho stays an integral where needed."""
    if thresholds.atomic:
        vals, wts = thresholds.atoms()
        out = None
        for v, w in zip(vals, wts):
            term = per_slice(v) * w
            out = term if out is None else out + term
        return out
    a, b = thresholds.support
    ser = per_slice(c)
    if frame.interior == "polynomial":
        notes.add("thresholds: exact SymPy integrals over Uniform rho")
        return ser.map(lambda e: sp.cancel(sp.integrate(sp.apart(sp.cancel(e), c), (c, a, b),
                                                        conds="none") / (b - a)))
    notes.add("thresholds: integrals over Uniform rho left unevaluated (evaluated by quadrature)")
    return ser.map(lambda e: sp.Integral(e, (c, a, b)) / (b - a))


def _atoms(model):
    """Threshold and residual values entering exponentials (atoms, or Uniform endpoints)."""
    out = []
    for dist in (model.thresholds, model.residual):
        out += list(dist.atoms()[0]) if dist.atomic else list(dist.support)
    return out


def _check_supported(model):
    """Continuous distributions are averaged with a uniform weight: only Uniform qualifies."""
    for name in ("thresholds", "residual"):
        dist = getattr(model, name)
        if not dist.atomic and not isinstance(dist, Uniform):
            raise NotImplementedError(f"{name} {dist.spec()}: the expansion handles point masses "
                                      "and Uniform; other continuous densities are not implemented")


def coefficient_domain(model, exps, frame):
    """Where the averaged coefficients of ``frame`` live for ``model``.

    With point-mass thresholds every average is a rational function of the variables the
    frame keeps exact (``u`` or ``eps``) and of the exponential symbols (also after an
    exact integral over a Uniform Delta), so the series algebra runs in that field; an
    integral over a Uniform rho is not one, and stays a SymPy expression.
    """
    if not model.thresholds.atomic:
        return Expressions(sp.cancel, exps)
    for atom in _atoms(model):                 # the field needs all its symbols up front
        exps.monomial(atom)
    exact = {"below": (u,), "critical": (), "above": (eps,)}[frame.name]
    return RationalFunctions(exact, exps)


def renewal_relations(model, frame):
    """The closure relation and the mean stress as series of ``frame``.

    Returns
    -------
    dict
        ``alpha`` (the series of ``<phi>``, equal to alpha on the steady branch),
        ``stress`` (``<psi>``; ``sigma_M = <psi>/<phi> = <psi>/alpha`` on the branch),
        ``pi_plus``, all with coefficients in ``domain`` (see :func:`coefficient_domain`;
        ``domain.to_expr`` gives SymPy expressions),
        ``exponentials`` (the :class:`Exponentials` naming ``exp(u x)``) and ``notes``.
    """
    _check_supported(model)
    notes = set()
    exps = Exponentials(_atoms(model))
    domain = coefficient_domain(model, exps, frame)
    res_p, res_m = model.residual, model.residual.mirror()
    symmetric = res_p == res_m

    def averaged(name, residual):
        return _average_thresholds(
            frame, lambda cv: _average_residual(solve_slice(frame, name), residual, exps, cv, domain),
            model.thresholds, notes)

    phi_p, psi_p = averaged("phi", res_p), averaged("psi", res_p)
    if symmetric:
        pi_plus = phi_p.const(sp.Rational(1, 2))
        phi, psi = phi_p, psi_p
    else:
        phi_m, psi_m = averaged("phi", res_m), averaged("psi", res_m)
        p_pp, p_pm = averaged("p", res_p), averaged("p", res_m)
        pi_plus = p_pm / (1 - p_pp + p_pm)
        pi_minus = 1 - pi_plus
        phi = pi_plus * phi_p + pi_minus * phi_m
        psi = pi_plus * psi_p + pi_minus * psi_m
    if not model.residual.atomic:
        notes.add("residual: exact SymPy integrals over Uniform Delta")
    return {"alpha": phi, "stress": psi, "pi_plus": pi_plus, "domain": domain,
            "exponentials": exps, "notes": sorted(notes)}


def zero_shear_closure(model):
    """``<phi>`` at ``Sigma = 0`` and zero layer width: the value of alpha at alpha_c.

    At ``Sigma = 0`` the problem is invariant under ``s -> -s`` with ``Delta_+ <-> Delta_-``,
    so ``pi_+ = pi_- = 1/2`` and ``alpha_c = (<phi>_+ + <phi>_-)/2``.
    """
    _check_supported(model)
    frame, notes = Frame.make("critical", 0), set()
    exps = Exponentials()
    halves = [_average_thresholds(frame, lambda cv: _average_residual(
        solve_slice(frame, "phi"), res, exps, cv, CANCELLED), model.thresholds, notes).constant
        for res in (model.residual, model.residual.mirror())]
    return simplest((halves[0] + halves[1]) / 2), sorted(notes)


def problem_statement():
    """The equations the engine solves, as SymPy ``Eq`` objects (for the derivation record)."""
    from .layer import RHO_MINUS, RHO_PLUS
    from .record import Eq
    P, phi, psi, p = (sp.Function(n) for n in ("P", "phi", "psi", "p"))
    d, Sig, g_p, g_m, w = sp.symbols("d Sigma g_+ g_- w", positive=True)
    Dp, Dm = sp.Function("Delta_+"), sp.Function("Delta_-")
    kappa = sp.Symbol("kappa")
    rho_p, rho_m = sp.symbols("rho_+ rho_-", positive=True)
    f = sp.Function("f")
    avg = sp.Function("E")
    return (
        Eq(d * P(s).diff(s, 2) - Sig * P(s).diff(s) - sp.Heaviside(sp.Abs(s) - c) * P(s)
           + w * (g_p * Dp(s) + g_m * Dm(s)), 0),
        Eq(phi(s).diff(s, 2) + u * phi(s).diff(s), -1),
        Eq(psi(s).diff(s, 2) + u * psi(s).diff(s), -s),
        Eq(p(s).diff(s, 2) + u * p(s).diff(s), 0),
        Eq(eps ** 2 * (kappa ** 2 + u * kappa), 1),
        Eq(f(c) + rho_p * f(s).diff(s).subs(s, c), sp.Symbol("f_out(c) + rho_+ f_out'(c)")),
        Eq(f(-c) - rho_m * f(s).diff(s).subs(s, -c), sp.Symbol("f_out(-c) - rho_- f_out'(-c)")),
        Eq(rho_p, RHO_PLUS), Eq(rho_m, RHO_MINUS),
        Eq(sp.Symbol("alpha"), avg(phi(y))), Eq(sp.Symbol("sigma_M"), avg(psi(y)) / avg(phi(y))),
        Eq(sp.Symbol("pi_+"), avg(p(-y)) / (1 - avg(p(y)) + avg(p(-y)))),
    )
