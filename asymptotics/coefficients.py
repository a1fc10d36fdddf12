"""Coefficients of the flow curve, solved order by order from the renewal relations.

Below alpha_c the closure ``alpha = F(u, eps)`` is expanded in ``eps = sqrt(D tau)`` at fixed
``u = Sigma/(D tau)``; with ``Sigma = u eps**2`` and ``t = Sigma^(1/2)``, ``eps = t u^(-1/2)``
and ``u = u_0 + u_1 t + u_2 t**2 + ...``. Order ``t^0`` is transcendental,
``alpha = F_0(u_0)``, so ``u_0`` is kept as the auxiliary parameter; every higher order
is linear in the next ``u_j`` with the same coefficient ``F_0'(u_0)``.

At alpha_c, ``u -> 0`` too: ``u = t v``, ``eps = t^m v^(-1/2)`` with ``t = Sigma^(1/(2m+1))``
and the defect balance ``F_m0 v_0^m + F_01 v_0^(-1/2) = 0`` fixes ``v_0`` in closed form.

Above alpha_c, ``eps -> eps_0 > 0`` with ``alpha = F(0, eps_0)`` (a quadratic) and the
Newtonian viscosity is ``d sigma_M / d Sigma = G_1(eps_0) / eps_0**2``.

The inversions are done on placeholder symbols (``F_k^(j)`` for the Taylor coefficients,
``u_j`` for the unknowns), so each linear solve involves a few symbols only; the actual
coefficient functions are substituted at the end, in the coefficient domain of the
renewal relations (:mod:`alys.asymptotics.domains`).
"""
from __future__ import annotations

import sympy as sp

from .balance import balance_exponents
from .domains import Expressions, simplest
from .record import Eq as _Eq
from .renewal import Frame, eps, renewal_relations, u, zero_shear_closure
from .series import CANCELLED, Series

__all__ = ["critical_alpha", "derive_below", "derive_critical", "derive_above", "t", "alpha_"]

#: ``Sigma^(1/s)``, the expansion variable of the flow curve.
t = sp.Symbol("t", positive=True)
v = sp.Symbol("v_0", positive=True)
Sigma = sp.Symbol("Sigma", positive=True)
alpha_ = sp.Symbol("alpha", positive=True)

#: Series of polynomials in placeholder symbols, kept expanded.
PLACEHOLDERS = Expressions(sp.expand)

#: Highest order ``t^j`` of the flow curve brought into normal form (sigma_Y, A and C2).
NORMALISED_ORDER = 1


def _binomial(x, q):
    """``(1 + x)**q`` for a series ``x`` without constant term."""
    out, term, n = x.const(1), x.const(1), 0
    while True:
        n += 1
        term = term * x
        if not term.terms:
            return out
        out = out + term * sp.binomial(q, n)


def critical_alpha(model, record=None):
    """alpha_c from the zero-shear, zero-layer limit of the closure: ``F(0, 0)``."""
    a_c, notes = zero_shear_closure(model)
    if record is not None:
        record.add("zero-shear limit (alpha_c)",
                   equations=(_Eq(sp.Function("phi")(sp.Symbol("y")).diff(sp.Symbol("y"), 2), -1),),
                   action="pure diffusion inside, phi(+-sigma_c) = 0 (layer of zero width), "
                          "pi_+ = pi_- = 1/2 by symmetry; alpha_c = <phi>_(rho, Delta), "
                          "i.e. (<sigma_c^2> - <y^2>)/2",
                   result=_Eq(sp.Symbol("alpha_c"), a_c), note="; ".join(notes))
    return a_c


def _solve_sequence(series, unknowns, record, what):
    """Solve ``series[j] == 0`` for ``unknowns[j - 1]``, j = 1, 2, ... in turn."""
    values = {}
    for j, U in enumerate(unknowns, start=1):
        coeff = sp.expand(series[j].subs(values))
        slope = coeff.diff(U)
        values[U] = sp.expand(-coeff.subs(U, 0) / slope)
    if record is not None:
        record.add(what, action="matched order by order; each order is linear in the next unknown",
                   result=dict(values))
    return values


def _expressions(rel):
    """The closure and stress series of ``rel`` with SymPy-expression coefficients."""
    to_expr = rel["domain"].to_expr
    return rel["alpha"].map(to_expr, CANCELLED), rel["stress"].map(to_expr, CANCELLED)


def _placeholder(name, k, mm):
    return sp.Symbol(f"{name}_{k}^({mm})")


def derive_below(model, order, record):
    """Coefficients for alpha < alpha_c as functions of ``u = u_0`` (see module docstring)."""
    frame = Frame.make("below", order)
    rel = renewal_relations(model, frame)
    F, G, exps, dom = rel["alpha"], rel["stress"], rel["exponentials"], rel["domain"]
    record.add("closure and mean stress in the layer expansion",
               equations=tuple(_Eq(sp.Symbol(f"F_{k}"), exps.restore(dom.to_expr(F[k])))
                               for k in range(order + 1))
               + tuple(_Eq(sp.Symbol(f"G_{k}"), exps.restore(dom.to_expr(G[k])))
                       for k in range(order + 1)),
               action="Robin conditions expanded in eps, 2x2 solve per order and slice; "
                      "alpha = F(u, eps) = <phi>, sigma_M = G(u, eps)/alpha with G = <psi>",
               note="; ".join(rel["notes"]))
    Us = sp.symbols(f"u_1:{order + 1}")
    T = Series.variable(0, (1,), order, PLACEHOLDERS)
    delta = sum((T ** j * U for j, U in enumerate(Us, start=1)), T.const(0))
    eps_t = T * _binomial(delta * (1 / u), sp.Rational(-1, 2)) * u ** sp.Rational(-1, 2)

    def composed(name):
        out = T.const(0)
        eps_k = T.const(1)
        for k in range(order + 1):
            taylor, dm = T.const(0), T.const(1)
            for mm in range(order + 1 - k):
                taylor = taylor + dm * (_placeholder(name, k, mm) / sp.factorial(mm))
                dm = dm * delta
            out = out + eps_k * taylor
            eps_k = eps_k * eps_t
        return out

    alpha_series = composed("F")
    values = _solve_sequence(alpha_series, Us, record, "closure alpha = F(u(t), eps(t)) solved for u_j")
    sigma_series = composed("G").map(lambda e: sp.expand(e.subs(values)))

    derivatives = {}

    def derivative(name, k, mm):
        """``d^mm/du^mm`` of ``F_k`` or ``G_k`` in the domain (each derivative once).

        Only orders ``k + mm <= NORMALISED_ORDER`` enter a normal form; the others are
        left unreduced (the gcd of the quotient rule is most of their cost).
        """
        key = (name, k, mm)
        if key not in derivatives:
            derivatives[key] = ({"F": F, "G": G}[name][k] if mm == 0
                                else dom.ddu(derivative(name, k, mm - 1),
                                             reduce=k + mm <= NORMALISED_ORDER))
        return derivatives[key]

    slots = {_placeholder(name, k, mm): (name, k, mm)
             for name in "FG" for k in range(order + 1) for mm in range(order + 1 - k)}

    def actual(e, j, over=None):
        """Placeholder expression ``e`` of order ``t^j`` with the actual coefficients, ``/ over``.

        Up to ``t^1`` (sigma_Y, A, C2) the result is a normal form: ``e`` is a sum of
        monomials in the placeholders (negative powers of ``F_0^(1)`` from the solves), and
        since every ``t`` comes with ``u^(-1/2)`` (``eps = t u^(-1/2) (1 + ...)``),
        ``u^(j/2) e`` is rational in u and is summed in the domain. Higher orders stay
        composed of the normalised pieces: their normal form is large and slow to reach.
        """
        if j > NORMALISED_ORDER:
            reps = {sym: dom.to_expr(derivative(*slot)) for sym, slot in slots.items()
                    if e.has(sym)}
            out = e.xreplace(reps)
            return out if over is None else out / dom.to_expr(over)
        out = dom.zero
        for term in sp.Add.make_args(sp.expand(e * u ** sp.Rational(j, 2))):
            coef, mono = term.as_independent(*slots, as_Add=False)
            value = dom.from_expr(coef)
            for sym, p in mono.as_powers_dict().items():
                if sym != 1:
                    value = value * derivative(*slots[sym]) ** int(p)
            out = out + value
        if over is not None:
            out = out / over
        return u ** sp.Rational(-j, 2) * dom.to_expr(out)

    u_terms = [actual(values[U], j) for j, U in enumerate(Us, start=1)]
    sigma_terms = [actual(sigma_series[j], j, over=F[0]) for j in range(order + 1)]   # / alpha
    C2 = -u_terms[0] / u if order >= 1 else None
    alpha_of_u = dom.to_expr(F[0])
    shown = exps.restore
    record.add("coefficients below alpha_c",
               equations=(_Eq(alpha_, shown(alpha_of_u)),),
               action="alpha = F_0(u) is transcendental: u = Sigma/(D tau) at Sigma -> 0 is the "
                      "auxiliary parameter; sigma_M = sigma_Y + A Sigma^(1/2) + O(Sigma), eq. (8)",
               result={sp.Symbol("sigma_Y"): shown(sigma_terms[0]),
                       sp.Symbol("A"): shown(sigma_terms[1]) if order >= 1 else None,
                       sp.Symbol("C1"): 1 / u, sp.Symbol("C2"): shown(C2) if order >= 1 else None})
    return {"parameter": u, "alpha_of_parameter": alpha_of_u, "sigma_terms": sigma_terms,
            "u_terms": u_terms, "C1": 1 / u, "C2": C2, "notes": rel["notes"],
            "exponentials": exps}


#: Highest u-order searched for the solvability defect at alpha_c.
DEFECT_PROBE = 4


def derive_critical(model, order, record):
    """Coefficients at alpha = alpha_c: prefactors of Sigma^(1/s) and of D tau ~ Sigma^(2l/s)."""
    # the pure-diffusion defect F(u, 0) - alpha_c alone: eps weighted out of the probe
    probe, _ = _expressions(renewal_relations(model, Frame.make("critical", DEFECT_PROBE,
                                                                 eps_weight=DEFECT_PROBE + 1)))
    defect = [probe[(j, 0)] for j in range(1, DEFECT_PROBE + 1)]
    if not any(d != 0 for d in defect):
        raise NotImplementedError(f"no solvability defect up to u^{DEFECT_PROBE} at alpha_c")
    m = next(j for j, d in enumerate(defect, start=1) if d != 0)
    frame = Frame.make("critical", m + max(order, 1) - 1, eps_weight=m)
    rel = renewal_relations(model, frame)
    F, G = _expressions(rel)
    F_m0, F_01 = F[(m, 0)], F[(0, 1)]
    record.add("solvability defect at alpha_c",
               equations=(_Eq(alpha_ - sp.Symbol("alpha_c"),
                                F_m0 * u ** m + F_01 * eps + sp.Symbol("O(u^3, u eps, eps^2)")),),
               action="pure-diffusion closure expanded in u = Sigma/(D tau) and eps = sqrt(D tau); "
                      f"first non-zero u-order m = {m}",
               result={sp.Symbol("m"): sp.Integer(m), sp.Symbol("F_m0"): F_m0, sp.Symbol("F_01"): F_01},
               note="; ".join(rel["notes"]))
    if not (F_m0 * F_01 < 0):
        raise NotImplementedError(
            f"defect and layer correction have the same sign (F_m0={F_m0}, F_01={F_01}): "
            "alpha_c is not the edge of the yield-stress branch")
    bal = balance_exponents("critical", m=m, record=record)
    v0 = (-F_01 / F_m0) ** sp.Rational(2, 2 * m + 1)
    N = frame.order
    T = Series.variable(0, (1,), N, PLACEHOLDERS)
    Vs = sp.symbols(f"v_1:{N + 1}")
    w = sum((T ** j * (V / v) for j, V in enumerate(Vs, start=1)), T.const(0))

    def composed(src):
        out = T.const(0)
        for (j, k), coef in src.terms.items():
            q = sp.Integer(j) - sp.Rational(k, 2)
            out = out + (T ** (j + m * k)) * _binomial(w, q) * (coef * v ** q)
        return out

    alpha_series = composed(F)
    lowest = sp.expand(alpha_series[m])
    record.add("leading balance at alpha_c", equations=(_Eq(lowest, 0),),
               action="solved for v_0 = lim u/Sigma^(1/s)", result=_Eq(v, v0))
    # order t^(m+n) fixes v_n
    shifted = {n: alpha_series[m + n] for n in range(1, N - m + 1)}
    values = {}
    for n in range(1, N - m + 1):
        coeff = sp.expand(shifted[n].subs(values).subs(v, v0))
        values[Vs[n - 1]] = simplest(sp.expand(-coeff.subs(Vs[n - 1], 0) / coeff.diff(Vs[n - 1])))
    sigma_series = composed(G).map(lambda e: sp.expand(e.subs(values).subs(v, v0)) / F[(0, 0)])
    sigma_terms = [sigma_series[j] for j in range(N - m + 2)]
    prefactor = sigma_terms[1]
    D_prefactor = 1 / v0
    record.add("coefficients at alpha_c",
               result={sp.Symbol("sigma_M(0)"): sigma_terms[0], sp.Symbol("prefactor"): prefactor,
                       sp.Symbol("D_prefactor"): D_prefactor, **values})
    return {"m": m, "v0": v0, "prefactor": prefactor, "D_prefactor": D_prefactor,
            "sigma_terms": sigma_terms, "balance": bal, "notes": rel["notes"]}


def derive_above(model, order, record):
    """Newtonian viscosity above alpha_c, with ``eps_0 = sqrt(D tau)`` at zero shear.

    ``order`` is accepted for symmetry; the O(Sigma) viscosity needs the first u-order only
    (sigma_M is odd in Sigma). The closed forms are kept as functions of alpha too.
    """
    frame = Frame.make("above", 1)
    rel = renewal_relations(model, frame)
    F, G = _expressions(rel)
    closure = _Eq(alpha_, F[0])
    roots = [r for r in sp.solve(closure, eps) if r.subs(alpha_, model.alpha).is_positive]
    if len(roots) != 1:
        raise ValueError(f"no unique positive root of the zero-shear closure {closure}: {roots}")
    e0_of_alpha = roots[0]
    eta_of_alpha = sp.cancel(G[1] / (alpha_ * eps ** 2)).subs(eps, e0_of_alpha)
    e0 = sp.radsimp(e0_of_alpha.subs(alpha_, model.alpha))
    viscosity = simplest(sp.radsimp(eta_of_alpha.subs(alpha_, model.alpha)))
    record.add("zero-shear closure above alpha_c", equations=(closure,),
               action="solved for eps_0 = sqrt(D tau) at Sigma = 0", result=_Eq(eps, e0_of_alpha),
               note="; ".join(rel["notes"]))
    record.add("Newtonian viscosity", equations=(_Eq(sp.Symbol("G_1"), G[1]),),
               action="sigma_M = G_1(eps_0) u / alpha + O(u^3), u = Sigma/eps_0^2",
               result={sp.Symbol("eta"): eta_of_alpha, sp.Symbol("eta(alpha)"): viscosity})
    return {"eps0": e0, "D0": sp.radsimp(e0 ** 2), "viscosity": viscosity,
            "of_alpha": {"viscosity": eta_of_alpha, "D0": e0_of_alpha ** 2}, "notes": rel["notes"]}
