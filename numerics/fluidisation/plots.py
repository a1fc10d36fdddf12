"""Figures in the style of Divoux et al. (Soft Matter 2011): ``tau_f`` against ``gammadot`` and
against ``sigma - sigma_Y``, log-log, with the fitted power laws.

Each function takes one row of a study (:func:`alys.numerics.fluidisation.study.measure_case`,
or the same dict read back from JSON) and draws every definition of ``tau_f`` as
points, the reference one with its fit; matplotlib is imported on first use and
``ax=None`` makes a new figure. Each returns its Axes.
"""
from __future__ import annotations

import numpy as np

__all__ = ["plot_startup", "plot_creep"]

_MARKERS = {"within_0.01": "o", "within_0.001": "s", "peak": "^", "inflection": "v", "minimum": "D"}


def _axes(ax):
    if ax is None:
        import matplotlib.pyplot as plt
        ax = plt.figure().add_subplot()
    return ax


def _draw(ax, fit, label, xlabel, symbol):
    if not fit or fit.get("exponent") is None:
        return ax
    line = None
    for name, d in fit["per_definition"].items():
        x, tau = np.asarray(d["x"], float), np.asarray(d["tau"], float)
        kw = {"color": line.get_color()} if line is not None else {}
        pts, = ax.loglog(x, tau, _MARKERS.get(name, "x"), mfc="none" if name != fit["reference"] else None,
                         label=f"{label} {name}" if name == fit["reference"] else None, **kw)
        line = line or pts
        if name == fit["reference"]:
            xs = np.geomspace(x.min(), x.max(), 50)
            ax.loglog(xs, d["prefactor"] * xs ** -d["exponent"], "-", color=pts.get_color(), lw=1,
                      label=f"{symbol} = {fit['exponent']:.2f} ± {fit['error']:.2f}")
    ax.set_xlabel(xlabel)
    ax.set_ylabel(r"$\tau_f$")
    ax.legend(fontsize=6)
    return ax


def plot_startup(row, ax=None):
    """``tau_f`` against ``gammadot`` (start-up) with the fit of ``a``; returns the Axes."""
    return _draw(_axes(ax), row["a"], row["initial"], r"$\dot\gamma$", "a")


def plot_creep(row, ax=None):
    """``tau_f`` against ``sigma - sigma_Y`` (creep) with the fit of ``b``; returns the Axes."""
    return _draw(_axes(ax), row["b"], row["initial"], r"$\sigma - \sigma_Y$", "b")
