"""Fits of flow curves: Herschel-Bulkley with window error bars, the mean-field model, data import.

hb             the Herschel-Bulkley law (eq. 4) and ``fit_hb`` (n free or fixed)
window         ``window_scan`` (exponent drift over fitting windows) and ``local_slope``
modelfit       ``fit_model``: the mean-field (Hebraud-Lequeux, eq. 1) flow curve fitted to data
least_squares  what the fits share: input checks, weights, bootstrap summary, report text
plots          matplotlib views (lazy import), each returning its Axes
data           reading measured flow curves (CSV, text)
"""
from importlib import import_module

from .data import parse_flow_curves, read_flow_curves
from .hb import HBFit, fit_hb
from .window import WindowScan, local_slope, window_scan

__all__ = ["fit_hb", "HBFit", "window_scan", "WindowScan", "local_slope", "fit_model", "ModelFit",
           "read_flow_curves", "parse_flow_curves"]


def __getattr__(name):
    # the model fit needs the model description (SymPy) and the exact solver: load on first use,
    # so an HB fit starts without them
    if name in ("fit_model", "ModelFit"):
        return getattr(import_module(".modelfit", __name__), name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
