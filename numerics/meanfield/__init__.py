"""Mean-field steady states of eq. (1): exact (the reference), BVP, and flow curves."""
from .exact import SteadyState, steady_state
from .flow import METHODS, FlowCurve, flow_curve, solver

__all__ = ["steady_state", "SteadyState", "flow_curve", "FlowCurve", "METHODS", "solver"]
