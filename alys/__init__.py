"""alys: athermal local-yield-stress (ALYS) models of yield-stress fluids.

The public face over both sides of the package, loaded lazily so that
``import alys`` stays cheap: a name is imported from its home module the first
time it is used.

Layers (each imports only the ones above it in this list)::

    alys.model, alys.result, alys.io, alys.progress   model description and shared infrastructure
    asymptotics                                       matched asymptotic expansion (SymPy)
    numerics                                          solvers, lattice, fitting, verification
    alys (this face), alys.cli                        the public API and the command line

Examples
--------
>>> import alys
>>> model = alys.Model(0.3)
>>> round(float(alys.steady_state(model, 1e-6).sigma_M[0]), 6)
0.220828
"""
from importlib import import_module

from ._version import __version__

#: Public name -> home module.
_HOME = {
    "Model": "alys.model", "Laws": "alys.model", "Distribution": "alys.model",
    "Dirac": "alys.model", "Discrete": "alys.model", "Uniform": "alys.model",
    "Gaussian": "alys.model", "Density": "alys.model", "parse_spec": "alys.model",
    "Result": "alys.result", "SolverError": "alys.result",
    "expand": "asymptotics.expansion", "Expansion": "asymptotics.expansion",
    "steady_state": "numerics.meanfield", "SteadyState": "numerics.meanfield",
    "flow_curve": "numerics.meanfield", "FlowCurve": "numerics.meanfield",
    "fit_hb": "numerics.fitting", "window_scan": "numerics.fitting", "HBFit": "numerics.fitting",
    "WindowScan": "numerics.fitting", "fit_model": "numerics.fitting", "ModelFit": "numerics.fitting",
    "read_flow_curves": "numerics.fitting",
    "LatticeModel": "numerics.lattice",
    "verify": "numerics.verify",
}

__all__ = sorted(_HOME) + ["__version__"]


def __getattr__(name):
    try:
        home = _HOME[name]
    except KeyError:
        raise AttributeError(f"module 'alys' has no attribute {name!r}") from None
    value = getattr(import_module(home), name)
    globals()[name] = value
    return value


def __dir__():
    return __all__
