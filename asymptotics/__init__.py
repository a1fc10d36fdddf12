"""Symbolic side of alys: the matched asymptotic expansion of the ALYS steady state.

``expand(model)`` derives the regime, alpha_c, the layer exponents (l, s) and the
closed-form coefficients. The model description lives in :mod:`alys.model`
(``asymptotics.model`` is the same module under its former name). The engine is
loaded on first use, so importing the model does not load SymPy's series machinery.
"""
from importlib import import_module

__all__ = ["expand", "Expansion"]


def __getattr__(name):
    if name in __all__:
        value = getattr(import_module("asymptotics.expansion"), name)
        globals()[name] = value
        return value
    raise AttributeError(f"module 'asymptotics' has no attribute {name!r}")
