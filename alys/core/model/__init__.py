"""One description of an ALYS mean-field model, shared by the symbolic and numeric sides.

The steady state (eq. (5) of Agoritsas & Martens) of eq. (1) depends on

* the closure coefficient ``alpha`` (``D = alpha * Gamma``),
* the a-priori yield-threshold distribution ``rho(sigma_c)`` (``thresholds``),
* the residual-stress distribution ``Delta_+(sigma)`` after a yield at ``+sigma_c``
  (``residual``); ``Delta_-(sigma) = Delta_+(-sigma)``,
* the effective laws of eq. (3), ``G0(gammadot) = g0 gammadot**psi1`` and
  ``tau(gammadot) = tau0 gammadot**(-psi2)``, through ``Sigma = G0 gammadot tau``.

Every parameter is stored exactly (decimals become rationals: ``0.1 -> 1/10``), as an
:class:`~alys.core.model.numbers.ExactRational` that SymPy reads as its ``Rational``.
Numeric code asks for float or mpmath views. SymPy is loaded only for what needs it (a
continuous density, an irrational parameter, the symbolic engine), so a model of point
masses costs no SymPy import. Nothing here imports the symbolic engine
(:mod:`alys.asymptotics`) or the solvers (:mod:`alys.numerics`).

Modules
-------
numbers        exact(): the one reader of user numbers; to_mpf(): exact -> mpmath
distributions  the Distribution interface; Dirac, Discrete, Uniform
quadrature     Gauss-Legendre rules
continuous     Gaussian (truncated), Density (expression, text or callable)
expression     the safe parser of density text (never runs Python)
spec           parse_spec: text -> distribution
model          Laws, Model
"""
from importlib import import_module as _import_module

from .distributions import WEIGHT_SUM_TOL, Dirac, Discrete, Distribution, Uniform
from .model import Laws, Model
from .numbers import exact, to_mpf
from .spec import parse_spec

__all__ = [
    "exact", "to_mpf", "Distribution", "Dirac", "Discrete", "Uniform", "Gaussian", "Density",
    "parse_spec", "parse_expression", "Laws", "Model", "WEIGHT_SUM_TOL",
]


#: Names whose modules load SymPy, imported on first use.
_LAZY = {"Density": ".continuous", "Gaussian": ".continuous", "parse_expression": ".expression"}


def __getattr__(name):
    if name in _LAZY:
        value = getattr(_import_module(_LAZY[name], __name__), name)
        globals()[name] = value
        return value
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
