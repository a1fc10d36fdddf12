"""Matplotlib views of the fits (matplotlib is optional and imported only here, lazily).

Every function takes ``ax=None`` (a new figure then) and returns the Axes it drew on.
"""
from __future__ import annotations

import numpy as np

from alys.core.errors import MissingExtra

__all__ = ["plot_fit", "plot_windows", "plot_curve_fit", "plot_flow_curve"]


def _axes(ax):
    if ax is not None:
        return ax
    try:
        import matplotlib.pyplot as plt
    except ImportError:  # pragma: no cover - depends on the environment
        raise MissingExtra("matplotlib", "plot", "plotting") from None
    return plt.figure().add_subplot()


def plot_flow_curve(curve, ax=None, **kw):
    """Errorbar plot of ``curve.sigma_M`` against ``curve.gammadot`` on log-x axes; returns the Axes.

    ``curve`` is any flow curve with ``gammadot``, ``sigma_M`` and ``sigma_M_err``; ``kw`` go
    to ``Axes.errorbar``.
    """
    ax = _axes(ax)
    ax.errorbar(curve.gammadot, curve.sigma_M, yerr=curve.sigma_M_err, **{"fmt": "o-", **kw})
    ax.set_xscale("log")
    ax.set_xlabel(r"$\dot\gamma$")
    ax.set_ylabel(r"$\sigma_M$")
    return ax


def plot_fit(fit, ax=None, band=2.0, show_yield=True):
    """Flow curve and its Herschel–Bulkley fit on log–log axes.

    Parameters
    ----------
    fit : HBFit
    ax : matplotlib Axes, optional
    band : float
        Half-width of the shaded model band in standard deviations (0: none).
    show_yield : bool
        Draw the fitted yield stress as a horizontal line.

    Returns
    -------
    matplotlib.axes.Axes
    """
    label = f"HB fit: n = {fit.n:.4g} ± {fit.n_err:.2g}"
    return plot_curve_fit(fit, label, band, ("σ_y", fit.sigma_y) if show_yield else None, ax)


def plot_curve_fit(fit, label, band=2.0, yield_line=None, ax=None):
    """Data with error bars, the fitted curve, its ``band``-sigma band and a yield line.

    Parameters
    ----------
    fit : HBFit or ModelFit
        Anything with ``gammadot``, ``sigma_M``, optional ``sigma_M_err``, ``eval(x)``
        and ``eval_uncertainty(x, sigma)``.
    label : str
        Legend entry of the fitted curve.
    band : float
        Half-width of the band in standard deviations (0: none).
    yield_line : (str, float), optional
        Name and value of a horizontal line (drawn when the value is > 0).
    ax : matplotlib Axes, optional

    Returns
    -------
    matplotlib.axes.Axes
    """
    ax = _axes(ax)
    x, y = fit.gammadot, fit.sigma_M
    if fit.get("sigma_M_err") is not None:
        ax.errorbar(x, y, yerr=fit.sigma_M_err, fmt="o", ms=4, label="data")
    else:
        ax.plot(x, y, "o", ms=4, label="data")
    xs = np.geomspace(x.min(), x.max(), 200)
    m = fit.eval(xs)
    ax.plot(xs, m, "-", label=label)
    if band:
        u = fit.eval_uncertainty(xs, sigma=band)
        ax.fill_between(xs, np.maximum(m - u, m * 1e-3), m + u, alpha=0.25, lw=0,
                        label=f"±{band:g}σ")
    if yield_line is not None and yield_line[1] > 0:
        ax.axhline(yield_line[1], ls=":", color="0.4", label=f"{yield_line[0]} = {yield_line[1]:.4g}")
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("shear rate γ̇")
    ax.set_ylabel("stress σ")
    ax.legend(fontsize="small")
    return ax


def plot_windows(scan, ax=None, cmap="viridis", colorbar=True, vmin=None, vmax=None):
    """Map of the fitted exponent over windows: ``gammadot_min`` vs ``gammadot_max``.

    Parameters
    ----------
    scan : WindowScan
    ax : matplotlib Axes, optional
    cmap : str
    colorbar : bool
    vmin, vmax : float, optional
        Colour range; default the 5th and 95th percentiles of n, so that a few short
        windows on the yield plateau (n poorly defined there) do not wash out the map.

    Returns
    -------
    matplotlib.axes.Axes
    """
    ax = _axes(ax)
    w = scan.windows
    ok = w["ok"]
    if ok.any():
        lo, hi = np.percentile(w["n"][ok], [5, 95])
        vmin = lo if vmin is None else vmin
        vmax = hi if vmax is None else vmax
    sc = ax.scatter(w["gmin"][ok], w["gmax"][ok], c=w["n"][ok], cmap=cmap, s=18, marker="s",
                    vmin=vmin, vmax=vmax)
    if (~ok).any():
        ax.scatter(w["gmin"][~ok], w["gmax"][~ok], c="none", edgecolors="r", s=18, marker="s",
                   label="failed fit")
        ax.legend(fontsize="small")
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("window start γ̇_min")
    ax.set_ylabel("window end γ̇_max")
    ax.set_title(f"n = {scan.n_ref:.4g} ± {scan.n_stat:.2g} (stat) ± {scan.n_sys:.2g} (window)",
                 fontsize="small")
    if colorbar:
        ax.figure.colorbar(sc, ax=ax, label="fitted n")
    return ax
