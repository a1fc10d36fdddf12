"""Fits of flow curves: Herschel-Bulkley with window error bars, the HL model, data import."""
from .data import parse_flow_curves, read_flow_curves
from .hb import HBFit, WindowScan, fit_hb, window_scan
from .modelfit import ModelFit, fit_model

__all__ = ["fit_hb", "HBFit", "window_scan", "WindowScan", "fit_model", "ModelFit",
           "read_flow_curves", "parse_flow_curves"]
