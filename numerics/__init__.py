"""Numerical side of alys, one subpackage per idea.

meanfield   steady states of eq. (1): the exact solver, the BVP solver and flow curves
lattice     the 2-D elasto-plastic lattice model of section 5, eqs. (9)-(10)
fitting     Herschel-Bulkley and model fits, rheometer data import
verify      every predicted exponent beside its measured value
"""
from alys.core._version import __version__

__all__ = ["__version__"]
