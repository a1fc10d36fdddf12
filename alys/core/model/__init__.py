"""One description of an ALYS mean-field model, shared by the symbolic and numeric sides.

The steady state (eq. (5) of Agoritsas & Martens) of eq. (1) depends on

* the closure coefficient ``alpha`` (``D = alpha * Gamma``),
* the a-priori yield-threshold distribution ``rho(sigma_c)`` (``thresholds``),
* the residual-stress distribution ``Delta_+(sigma)`` after a yield at ``+sigma_c``
  (``residual``); ``Delta_-(sigma) = Delta_+(-sigma)``,
* the effective laws of eq. (3), ``G0(gammadot) = g0 gammadot**psi1`` and
  ``tau(gammadot) = tau0 gammadot**(-psi2)``, through ``Sigma = G0 gammadot tau``.

Every parameter is stored exactly, as a SymPy number (decimals become Rationals:
``0.1 -> 1/10``). Numeric code asks for float or mpmath views. Nothing here imports
the symbolic engine (:mod:`alys.asymptotics`) or the solvers (:mod:`alys.numerics`).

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
from .continuous import Density, Gaussian
from .distributions import WEIGHT_SUM_TOL, Dirac, Discrete, Distribution, Uniform
from .expression import parse_expression
from .model import Laws, Model
from .numbers import exact, to_mpf
from .spec import parse_spec

__all__ = [
    "exact", "to_mpf", "Distribution", "Dirac", "Discrete", "Uniform", "Gaussian", "Density",
    "parse_spec", "parse_expression", "Laws", "Model", "WEIGHT_SUM_TOL",
]
