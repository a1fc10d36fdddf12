"""The relation of Divoux, Barentin and Manneville between the fluidisation exponents and ``n``.

With ``tau_f ~ gammadot**(-a)`` under imposed shear rate and ``tau_f ~ (sigma -
sigma_Y)**(-b)`` under imposed stress, Divoux et al. (Soft Matter 7, 8409, 2011, arXiv
1012.0693) found in carbopol microgels that the Herschel-Bulkley exponent of the steady
flow curve ``sigma - sigma_Y ~ gammadot**n`` is ``n = a / b`` (their ``alpha / beta``).
It holds exactly if ``tau_f`` is one function of the distance to the yield stress
through the steady flow curve: ``tau_f ~ gammadot**(-a) = ((sigma - sigma_Y)**(1/n))**(-a)``.

:func:`relation_test` compares the measured ratio with the measured (or predicted) ``n``
by the verdict rules of :mod:`alys.numerics.verify.table`: PASS when ``|a/b - n| <= 3 err``
and ``|a/b - alternative| > 3 err``; INCONCLUSIVE when both agree; FAIL otherwise.
"""
from __future__ import annotations

import math

from alys.core.errors import InputError
from alys.core.result import Result, make_provenance
from alys.numerics.stats import PASS_SIGMAS, verdict

__all__ = ["ratio", "relation_test", "RelationTest"]


class RelationTest(Result):
    """Keys: ``a``, ``a_err``, ``b``, ``b_err``, ``ratio`` (``a/b``), ``ratio_err``, ``n``,
    ``n_err``, ``error`` (``hypot(ratio_err, n_err)``), ``alternative``, ``verdict``,
    ``pass``, ``pull`` (``(a/b - n) / error``)."""


def _num(x, name):
    try:
        x = float(x)
    except (TypeError, ValueError):
        raise InputError(f"{name} must be a number, got {x!r}") from None
    if math.isnan(x):
        raise InputError(f"{name} must not be NaN")
    return x


def ratio(a, a_err, b, b_err, cov=0.0):
    """``a / b`` and its first-order error, ``cov`` the covariance of ``a`` and ``b``."""
    a, a_err, b, b_err = (_num(v, k) for v, k in ((a, "a"), (a_err, "a_err"), (b, "b"), (b_err, "b_err")))
    if b == 0:
        raise InputError("b must be nonzero")
    if a_err < 0 or b_err < 0:
        raise InputError(f"a_err and b_err must be >= 0, got {a_err}, {b_err}")
    r = a / b
    var = (a_err / b) ** 2 + (a * b_err / b ** 2) ** 2 - 2 * a / b ** 3 * float(cov)
    return r, math.sqrt(max(var, 0.0))


def relation_test(a, a_err, b, b_err, n, n_err=0.0, alternative=1.0, cov=0.0):
    """Test ``n = a / b``.

    Parameters
    ----------
    a, a_err, b, b_err : float
        The fluidisation exponents and their errors (independent runs: ``cov = 0``).
    n, n_err : float
        The HB exponent of the same model (predicted: ``n_err = 0``; or fitted).
    alternative : float
        The value of ``a/b`` the test must tell apart from ``n``: for instance 1 (a
        fluidisation controlled by strain in both protocols, ``a = b``) or the HL value
        1/2 when ``n != 1/2``.

    Returns
    -------
    RelationTest
    """
    r, r_err = ratio(a, a_err, b, b_err, cov)
    n, n_err, alternative = _num(n, "n"), _num(n_err, "n_err"), _num(alternative, "alternative")
    err = math.hypot(r_err, n_err)
    v = verdict(r, n, err, alternative)
    out = RelationTest(a=float(a), a_err=float(a_err), b=float(b), b_err=float(b_err), ratio=r, ratio_err=r_err,
                       n=n, n_err=n_err, error=err, alternative=alternative, verdict=v, **{"pass": v == "PASS"},
                       pull=(r - n) / err if err > 0 else (0.0 if r == n else math.copysign(math.inf, r - n)))
    out._provenance = make_provenance({"a": a, "b": b, "n": n, "alternative": alternative}, "n =? a/b",
                                      tol=PASS_SIGMAS, precision="float64")
    return out
