"""The overstressed layer: exact exponential tails turned into Robin conditions at +-sigma_c.

Beyond ``|s| = c`` the backward (lifetime) operator of a slice, in units of ``tau`` and
scaled by ``d = D tau = eps**2``, is ``eps**2 (f'' + u f') - f`` with ``u = Sigma/d``. Its
decaying exponentials ``exp(kappa (s -+ c))`` solve ``eps**2 (kappa**2 + u kappa) = 1``, so
the layer is resolved exactly: for ``f = f_out + B exp(kappa (s - c))``

    f(c)  + rho_+ f'(c)  = f_out(c)  + rho_+ f_out'(c),
    f(-c) - rho_- f'(-c) = f_out(-c) - rho_- f_out'(-c),

with ``rho_+- = eps (r -+ u eps)/2`` and ``r = sqrt(4 + u**2 eps**2)``: the penetration depths
of the layer. In the paper's ansatz this is the layer profile ``R^(k)`` of width
``Sigma^(l/s) = eps`` (``l/s = 1/2`` below alpha_c, ``2/5`` at alpha_c).
"""
from __future__ import annotations

import sympy as sp

__all__ = ["penetration_depths", "RHO_PLUS", "RHO_MINUS"]

u_, eps_ = sp.symbols("u epsilon", positive=True)
#: Exact penetration depths, for the derivation record.
RHO_PLUS = eps_ * (sp.sqrt(4 + u_ ** 2 * eps_ ** 2) - u_ * eps_) / 2
RHO_MINUS = eps_ * (sp.sqrt(4 + u_ ** 2 * eps_ ** 2) + u_ * eps_) / 2


def penetration_depths(U, E):
    """Series of ``(rho_+, rho_-)`` given series ``U`` for ``u`` and ``E`` for ``eps``.

    ``r/2 = sqrt(1 + x**2/4)`` with ``x = u eps`` is summed by the binomial series, which
    terminates because ``x`` carries positive weight in every expansion used here.
    """
    x = U * E
    if x.constant != 0:
        raise ValueError("u*eps must vanish at the expansion point")
    half_r, term, n = x.const(1), x.const(1), 0
    x2 = x * x * sp.Rational(1, 4)
    while True:
        n += 1
        term = term * x2
        if not term.terms:
            break
        half_r = half_r + term * sp.binomial(sp.Rational(1, 2), n)
    depth = E * half_r
    drift = x * E * sp.Rational(1, 2)
    return depth - drift, depth + drift
