"""Lattice rows of ``alys verify`` and the verify figures (paper, Figs. 3 and 4).

All lattice curves of one verify run are swept together (one independent stream each,
spread over the ``pool``), then turned into rows:

* ``1/2`` for each ``gamma_c``: free Herschel-Bulkley exponent of ``sigma_M(gammadot)``;
* ``1/2`` for the collapse of ``(sigma_M - sigma_y)/sigma_y`` against ``G0 gammadot tau``
  with ``sigma_y`` and ``tau(gamma_c)`` calibrated per curve (the paper's Fig. 3b);
* ``(1+psi1-psi2)/2`` for rate-dependent ``G0 = g0 gammadot**psi1`` and
  ``gamma_c = gamma_c0 gammadot**(-psi2)`` (Fig. 4): free HB fits for two readings of
  where ``G0(gammadot)`` enters, and for ``psi2`` also the paper's calibrated rescaling
  (``sigma_y`` and ``tau`` interpolated from the constant-``gamma_c`` curves at
  ``gamma_c(gammadot)``). Both readings are reported; none is chosen to pass.

The error of a free exponent is the fit covariance (weighted by the block errors)
combined with its drift over sub-windows, as for the mean-field rows.
"""
from __future__ import annotations

import io
import os

import numpy as np

from alys.io import atomic_write
from .table import Check

__all__ = ["lattice_checks", "lattice_rows", "figures", "SETTINGS", "GAMMA_CS", "VARIANTS"]

#: Sizes of the default and quick runs: ~2 min and ~10 s on 2 cores.
SETTINGS = {
    "default": dict(L=32, rates=(0.05, 0.02, 0.01, 0.005, 0.002, 0.001), strain=2.0, discard=0.5,
                    first_strain=4.0, first_discard=2.0, seed=2024),
    "quick": dict(L=16, rates=(0.05, 0.02, 0.01, 0.005, 0.002, 0.001), strain=2.0, discard=0.5,
                  first_strain=4.0, first_discard=2.0, seed=2024),
}

GAMMA_CS = (0.01, 0.02, 0.04)
#: (psi1, psi2, where G0(gammadot) enters). 'full' is the paper read literally (G0 in the
#: drive, the recovery criterion and the threshold draw); 'loading' puts it in the drive only.
VARIANTS = ((0.2, 0.0, "loading"), (0.2, 0.0, "full"), (0.1, 0.05, "loading"), (0.0, 0.15, "full"))


def lattice_checks(quick=False):
    """The lattice checks of a verify run (all computed together by :func:`lattice_rows`)."""
    s = SETTINGS["quick" if quick else "default"]
    gcs = GAMMA_CS[:1] if quick else GAMMA_CS
    base = dict(s, psi1=0.0, psi2=0.0, g0_in="full")
    checks = [Check("1/2", f"lattice L={s['L']}, gamma_c={gc:g}", "lattice", gammadot=s["rates"],
                    lattice=dict(base, gamma_c=gc)) for gc in gcs]
    if quick:
        return checks
    checks.append(Check("1/2", f"lattice L={s['L']}, collapse over gamma_c in {list(gcs)}", "lattice",
                        gammadot=s["rates"], lattice=dict(base, collapse=gcs)))
    for p1, p2, where in VARIANTS:
        name = f"lattice L={s['L']}, gamma_c0=0.01, psi1={p1:g}, psi2={p2:g}" + (f", G0 in {where}" if p1 else "")
        checks.append(Check("(1+psi1-psi2)/2", name + ", free HB fit", "lattice", gammadot=s["rates"],
                            lattice=dict(s, gamma_c=0.01, psi1=p1, psi2=p2, g0_in=where)))
    checks.append(Check("(1+psi1-psi2)/2", f"lattice L={s['L']}, gamma_c0=0.01, psi1=0, psi2=0.15, "
                        "sigma_y and tau(gamma_c) calibrated on the constant-gamma_c curves", "lattice",
                        gammadot=s["rates"], lattice=dict(s, gamma_c=0.01, psi1=0.0, psi2=0.15, g0_in="full",
                                                          calibrated=gcs)))
    return checks


def _predicted(psi1, psi2):
    from asymptotics import expand
    from alys.model import Laws, Model
    ex = expand(Model(0.3, laws=Laws(psi1=psi1, psi2=psi2)))
    return float(ex.rates["n"])


def lattice_rows(checks, pool=None):
    """Sweep every distinct lattice model of ``checks`` once, then measure each check."""
    from numerics.lattice.engine import LatticeModel
    from numerics.lattice.sweep import flow_curves
    if not checks:
        return []
    s = checks[0].lattice
    keys = []
    for c in checks:
        lat = c.lattice
        keys += [(gc, 0.0, 0.0, "full") for gc in lat.get("collapse", ()) + lat.get("calibrated", ())]
        if "collapse" not in lat:
            keys.append(_key(lat))
    keys = list(dict.fromkeys(keys))
    models = [LatticeModel(s["L"], gc, psi1=p1, psi2=p2, g0_in=where) for gc, p1, p2, where in keys]
    curves = flow_curves(models, s["rates"], s["strain"], s["discard"], s["seed"],
                         first_strain=s["first_strain"], first_discard=s["first_discard"],
                         progress=False, pool=pool)
    by_key = dict(zip(keys, curves))
    return [_row(c, by_key) for c in checks]


def _key(lat):
    return (lat["gamma_c"], lat["psi1"], lat["psi2"], lat["g0_in"])


def _row(check, curves):
    from numerics.fitting.hb import window_scan
    from numerics.lattice.sweep import _calibrated_test, calibrate, collapse
    lat = check.lattice
    if "collapse" in lat:
        group = [curves[(gc, 0.0, 0.0, "full")] for gc in lat["collapse"]]
        cals = [calibrate(c) for c in group]
        col = collapse(group, cals)
        return {"predicted": _predicted(0.0, 0.0), "measured": col.slope, "error": col.slope_err,
                "error_fit": col.slope_err, "error_window": 0.0,
                "window": [float(min(c.gammadot.min() for c in group)), float(max(c.gammadot.max() for c in group))],
                "tau": [c.tau for c in cals], "tau_err": [c.tau_err for c in cals],
                "sigma_y": [c.sigma_y for c in cals], "gamma_c": list(lat["collapse"]),
                "collapse_x": col.x, "collapse_y": col.y, "collapse_y_err": col.y_err, "redchi": col.redchi}
    curve = curves[_key(lat)]
    info = {"gamma_c": lat["gamma_c"], "psi1": lat["psi1"], "psi2": lat["psi2"], "g0_in": lat["g0_in"],
            "gammadot": curve.gammadot, "sigma": curve.sigma, "sigma_err": curve.sigma_err,
            "params": curve.params, "seed": lat["seed"], "lattice_wall_s": float(np.sum(curve.wall_s))}
    if "calibrated" in lat:
        cals = [calibrate(curves[(gc, 0.0, 0.0, "full")]) for gc in lat["calibrated"]]
        t = _calibrated_test(curve, cals)
        return info | {"predicted": _predicted(lat["psi1"], lat["psi2"]), "measured": t["slope_vs_gd"],
                       "error": t["slope_vs_gd_err"], "error_fit": t["slope_vs_gd_err"], "error_window": 0.0,
                       "window": [float(curve.gammadot.min()), float(curve.gammadot.max())],
                       "sigma_y": float("nan"), "slope_vs_G0_gd_tau": t["slope_vs_G0_gd_tau"],
                       "slope_vs_G0_gd_tau_err": t["slope_vs_G0_gd_tau_err"], "calibrated_points": t["calibrated_points"]}
    scan = window_scan(curve.gammadot, curve.sigma, curve.sigma_err, min_points=4)
    return {"predicted": _predicted(lat["psi1"], lat["psi2"]), "measured": float(scan.n_ref),
            "error": float(scan.n_total_err), "error_fit": float(scan.n_stat), "error_window": float(scan.n_sys),
            "window": [float(curve.gammadot.min()), float(curve.gammadot.max())],
            "sigma_y": float(scan.reference.sigma_y)} | info


def figures(result, out):
    """PNG figures of a verify run; returns the paths written.

    ``verify_exponents.png``: every row, measured against predicted, with error bars.
    ``verify_fig3.png``: lattice flow curves per ``gamma_c`` and their collapse.
    ``verify_fig4.png``: lattice flow curves with rate-dependent parameters.
    """
    import matplotlib.pyplot as plt
    paths = []
    rows = result.rows
    fig, ax = plt.subplots(figsize=(11, 0.35 * len(rows) + 1.5))
    for i, r in enumerate(rows):
        color = "tab:green" if r["pass"] else "tab:red"
        ax.errorbar(r["measured"] - r["predicted"], i, xerr=r["error"], fmt="o", color=color)
    ax.axvline(0, color="k", lw=0.8)
    ax.set_yticks(range(len(rows)))
    ax.set_yticklabels([f"{r['prediction']}  {r['case']} [{r['method']}]" for r in rows], fontsize=7)
    ax.set_xlabel("measured − predicted exponent (error bars: fit ⊕ window drift)")
    fig.subplots_adjust(left=0.45, right=0.98, top=0.97, bottom=0.12)
    paths.append(_save(fig, out, "verify_exponents.png"))

    lat = [r for r in rows if r["kind"] == "lattice"]
    const = [r for r in lat if "gammadot" in r and r.get("psi1") == 0 and r.get("psi2") == 0]
    coll = [r for r in lat if "collapse_x" in r]
    if const:
        fig, axes = plt.subplots(1, 2, figsize=(10, 4))
        for r in const:
            axes[0].errorbar(r["gammadot"], r["sigma"], yerr=r["sigma_err"], fmt="o-", label=f"γc={r['gamma_c']:g}")
        axes[0].set_xscale("log")
        axes[0].set_xlabel(r"$\dot\gamma$")
        axes[0].set_ylabel(r"$\sigma_M$")
        axes[0].legend()
        if coll:
            c = coll[0]
            x, y, dy = (np.asarray(c[k]) for k in ("collapse_x", "collapse_y", "collapse_y_err"))
            axes[1].errorbar(x, y, yerr=dy, fmt="o")
            xs = np.geomspace(x.min(), x.max(), 20)
            axes[1].plot(xs, y[np.argmax(x)] * (xs / x.max()) ** 0.5, "k--", label="slope 1/2")
            axes[1].set_xscale("log")
            axes[1].set_yscale("log")
            axes[1].set_xlabel(r"$G_0\dot\gamma\tau(\gamma_c)$")
            axes[1].set_ylabel(r"$(\sigma_M-\sigma_y)/\sigma_y$")
            axes[1].legend()
        fig.tight_layout()
        paths.append(_save(fig, out, "verify_fig3.png"))
    rate = [r for r in lat if "gammadot" in r and (r.get("psi1") or r.get("psi2")) and np.isfinite(r["sigma_y"])]
    if rate:
        fig, ax = plt.subplots(figsize=(5, 4))
        for r in rate:
            y = (np.asarray(r["sigma"]) - r["sigma_y"]) / r["sigma_y"]
            ax.plot(r["gammadot"], y, "o-", label=f"ψ1={r['psi1']:g}, ψ2={r['psi2']:g}, {r['g0_in']}: "
                                                  f"n={r['measured']:.2f}±{r['error']:.2f}")
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xlabel(r"$\dot\gamma$")
        ax.set_ylabel(r"$(\sigma_M-\sigma_y)/\sigma_y$")
        ax.legend(fontsize=7)
        fig.tight_layout()
        paths.append(_save(fig, out, "verify_fig4.png"))
    return paths


def _save(fig, out, name):
    import matplotlib.pyplot as plt
    path = os.path.join(out, name)
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=110)
    plt.close(fig)
    atomic_write(path, buf.getvalue(), mode="wb")
    return path
