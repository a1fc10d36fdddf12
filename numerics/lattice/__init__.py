"""The 2-D elasto-plastic lattice model with the Eshelby propagator (section 5)."""
from .engine import LatticeModel, LatticeRun, LatticeState, propagator, real_space_propagator
from .sweep import LatticeFlowCurve, calibrate, collapse, flow_curve, flow_curves
from .sweep import _calibrated_test as calibrated_test

__all__ = ["LatticeModel", "LatticeRun", "LatticeState", "propagator", "real_space_propagator",
           "LatticeFlowCurve", "flow_curve", "flow_curves", "calibrate", "collapse", "calibrated_test"]
