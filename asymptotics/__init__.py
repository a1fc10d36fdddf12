"""Symbolic side of alys: the matched asymptotic expansion of the ALYS steady state.

``expand(model)`` derives the regime, alpha_c, the layer exponents (l, s) and the
closed-form coefficients. The model description lives in :mod:`alys.core.model`
(``alys.asymptotics.model`` re-exports it under its former name). The engine is loaded on
first use, so importing the model does not load the derivation machinery.

Modules: balance (exponents l, s of the ansatz, eq. (7)), renewal and layer (the slice
problem of eqs. (5)-(6)), coefficients (the order-by-order solution), series and domains
(truncated series, exact normal forms), expansion (``expand``, ``Expansion``),
evaluation (closed forms to any precision), rates (eqs. (3)-(4)), record (the derivation
record), cache and serial (the disk cache, plain data only).
"""
from importlib import import_module

__all__ = ["expand", "Expansion"]


def __getattr__(name):
    if name in __all__:
        value = getattr(import_module("alys.asymptotics.expansion"), name)
        globals()[name] = value
        return value
    raise AttributeError(f"module 'asymptotics' has no attribute {name!r}")
