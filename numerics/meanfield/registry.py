"""The steady-state solvers by name, like ``scipy.integrate.solve_ivp``'s ``METHODS``.

Adding a method is adding one module with a :class:`~.base.SteadySolver` subclass and
one entry here.
"""
from __future__ import annotations

from alys.core.errors import InputError

from .bvp import BVPSolver
from .exact import ExactSolver

__all__ = ["METHODS", "solver", "steady_state"]

#: Steady-state solvers by name; each has ``solve(model, Sigma, **options) -> SteadyState``.
METHODS = {"exact": ExactSolver(), "bvp": BVPSolver()}


def solver(method):
    """The steady-state solver registered as ``method``.

    Raises
    ------
    InputError
        Naming ``method`` and the registered names.
    """
    try:
        return METHODS[method]
    except (KeyError, TypeError):
        raise InputError(f"method must be one of {sorted(METHODS)}, got {method!r}") from None


def steady_state(model, Sigma, method="exact", **options):
    """Steady state (eq. (5)) of ``model`` at effective rate(s) ``Sigma`` by ``method``.

    Parameters
    ----------
    model : alys.core.model.Model
    Sigma : float or array_like, shape (N,)
        Effective shear rate ``G0 gammadot tau``; ``(0, inf)`` for every method
        (``exact`` also takes ``Sigma < 0``, reversed shear). Empty gives an empty result.
    method : {"exact", "bvp"}
    **options
        The method's options (``METHODS[method].options``): ``dps``, ``nodes``, ``tol``
        for ``exact``; ``tol``, ``guess``, ``nodes``, ``estimate``, ``max_nodes`` for ``bvp``.

    Returns
    -------
    SteadyState
        Arrays of shape (N,).

    Raises
    ------
    InputError
        An unknown method or option, or a value out of its range.
    SolverError
        The method could not solve valid input.
    """
    return solver(method).solve(model, Sigma, **options)
