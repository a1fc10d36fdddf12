"""Symbolic side of alys: the ALYS model description and its matched asymptotic expansion."""
from .model import Dirac, Discrete, Distribution, Laws, Model, Uniform, parse_spec
from .expansion import Expansion, expand

__all__ = ["Model", "Laws", "Distribution", "Dirac", "Discrete", "Uniform", "parse_spec",
           "expand", "Expansion"]
