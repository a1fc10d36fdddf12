"""Flow curves of the lattice model: downward rate sweeps, HB fits, calibration, Fig. 3/4 data.

A flow curve sweeps ``gammadot`` downward; each rate starts from the final
configuration (and generator state) of the previous one. Several models (for
example several ``gamma_c`` or ``psi`` values) sweep together as one batch, each
member bitwise equal to its solo sweep.

The Herschel-Bulkley fit here (:func:`_hb_fit`) is deliberately small: the
exponent is found on a profile in which, for fixed ``n``, ``sigma_y`` and ``A``
solve a weighted linear least-squares problem; errors come from the full
Jacobian at the optimum. It can be swapped for ``numerics.fit`` later.
"""
from __future__ import annotations

import csv
import io
import math
import os
import time

import numpy as np
from scipy.optimize import minimize_scalar

from alys._version import __version__
from .engine import LatticeModel, _seed_record, _seed_sequence, run_members
from alys.result import Result
from alys.io import atomic_write, to_jsonable

__all__ = ["LatticeFlowCurve", "flow_curves", "flow_curve", "calibrate", "collapse", "figures",
           "figure3", "figure4", "FIG4_RATES", "analyse_fig3", "analyse_fig4",
           "DEFAULT_RATES"]

#: Default sweep, downward. Rates >= 0.05 carry a few-percent dt = 0.01 bias (see the dt study).
DEFAULT_RATES = (0.1, 0.05, 0.02, 0.01, 0.005, 0.002, 0.001, 5e-4, 2e-4, 1e-4)
#: Fig. 4 sweep: down to the bottom of the default HB window (the two lowest rates cost 2/3 of a sweep).
FIG4_RATES = DEFAULT_RATES[:8]


class LatticeFlowCurve(Result):
    """Array-backed lattice flow curve: ``.gammadot``, ``.sigma``, ``.sigma_err``, ``.method``.

    Also ``plastic_fraction``, ``G0`` and ``gamma_c_eff`` per rate, ``steps``,
    ``wall_s``, ``params`` (model), ``seed``, ``version``, ``runs`` (per-rate
    summaries) and ``final_state``.
    """

    def records(self):
        """One dict per rate."""
        keys = ["gammadot", "sigma", "sigma_err", "plastic_fraction", "G0", "gamma_c_eff", "steps", "wall_s"]
        return [{k: float(self[k][i]) for k in keys} for i in range(len(self.gammadot))]

    def to_csv(self, path=None):
        """CSV text of :meth:`records` (written atomically to ``path`` if given)."""
        buf = io.StringIO()
        rows = self.records()
        w = csv.DictWriter(buf, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)
        text = buf.getvalue()
        if path is not None:
            atomic_write(path, text)
        return text

    def plot(self, ax=None, **kw):
        """Errorbar plot of sigma_M(gammadot) on log-x axes; returns the Axes (matplotlib imported lazily)."""
        if ax is None:
            import matplotlib.pyplot as plt
            ax = plt.gca()
        ax.errorbar(self.gammadot, self.sigma, yerr=self.sigma_err, fmt="o-", **kw)
        ax.set_xscale("log")
        ax.set_xlabel(r"$\dot\gamma$")
        ax.set_ylabel(r"$\sigma_M$")
        return ax

    def to_json(self):
        out = {k: self[k] for k in self if k not in ("final_state",)}
        return to_jsonable(out)


def flow_curves(models, gammadot=DEFAULT_RATES, strain=3.0, discard=1.0, seed=0, *, first_strain=None,
                first_discard=None, sample=1e-3, progress=None, log=None, batch=False, pool=None):
    """Downward sweeps for several models (one independent stream per model).

    Parameters
    ----------
    models : sequence of LatticeModel
        Same ``L``, ``dt``, dtype and wavevector form when ``batch=True``.
    gammadot : sequence of float
        Rates, swept in decreasing order; each rate starts from the previous
        rate's final configuration and generator state.
    strain, discard : float
        Strain per rate and its discarded transient. ``first_strain`` and
        ``first_discard`` apply to the first (highest) rate, which starts from
        sigma = 0.
    seed : int or SeedSequence
        Spawned into one stream per model.
    batch : bool
        Advance all models in one (B, L, L) array. Results are bitwise the same
        either way; batching pays at high rates and small L, but at low rates the
        members' elastic jumps desynchronise them and solo sweeps are faster.
    pool : Executor or map-like, optional
        Distributes solo sweeps (``batch=False``) over processes.
    log : callable, optional
        Called with a one-line message after each rate.

    Returns
    -------
    list of LatticeFlowCurve
    """
    models = list(models)
    gds = tuple(sorted((float(g) for g in gammadot), reverse=True))
    ss = _seed_sequence(seed)
    seeds = ss.spawn(len(models)) if len(models) > 1 else [ss]
    opts = dict(first_strain=first_strain, first_discard=first_discard, sample=sample, progress=progress, log=log)
    if batch or len(models) == 1:
        per = _sweep(models, gds, strain, discard, seeds, **opts)
    else:
        from alys.progress import get_map
        opts["log"] = None if pool is not None else log
        jobs = [([m], gds, strain, discard, [s], opts) for m, s in zip(models, seeds)]
        per = [p[0] for p in get_map(pool)(_sweep_job, jobs)]
    return [_curve(m, per[b], strain, discard, seeds[b], gds) for b, m in enumerate(models)]


def _sweep_job(job):
    models, gds, strain, discard, seeds, opts = job
    return _sweep(models, gds, strain, discard, seeds, **opts)


def _sweep(models, gds, strain, discard, seeds, first_strain=None, first_discard=None, sample=1e-3,
           progress=None, log=None):
    states = None
    per = [[] for _ in models]
    for j, gd in enumerate(gds):
        s_j = first_strain if (j == 0 and first_strain) else strain
        d_j = first_discard if (j == 0 and first_discard is not None) else discard
        t0 = time.perf_counter()
        runs = run_members(models, [gd] * len(models), s_j, seeds, d_j, states=states, sample=sample,
                           progress=progress)
        states = [r.final_state for r in runs]
        for b, r in enumerate(runs):
            r.pop("transient", None)
            per[b].append(r)
        if log is not None:
            log(f"gammadot={gd:g} " + " ".join(f"{r.sigma_M:.6f}+-{r.sigma_M_err:.1e}" for r in runs)
                + f"  ({time.perf_counter() - t0:.1f}s)")
    return per


def _curve(m, rs, strain, discard, seed, gds):
    return LatticeFlowCurve(
        gammadot=np.array(gds), sigma=np.array([r.sigma_M for r in rs]),
        sigma_err=np.array([r.sigma_M_err for r in rs]),
        plastic_fraction=np.array([r.plastic_fraction_mean for r in rs]),
        G0=np.array([r.params["G0"] for r in rs]), gamma_c_eff=np.array([r.params["gamma_c_eff"] for r in rs]),
        steps=np.array([r.steps for r in rs]), wall_s=np.array([r.wall_s for r in rs]),
        plateau=np.array([r.blocking["plateau"] for r in rs]),
        success=all(r.success for r in rs), message="; ".join(sorted({r.message for r in rs})),
        method="lattice", params=m.params(), strain=strain, discard=discard, seed=_seed_record(seed),
        version=__version__, error_estimate=float(np.max([r.sigma_M_err for r in rs])),
        final_state=rs[-1].final_state)


def flow_curve(model, gammadot=DEFAULT_RATES, strain=3.0, discard=1.0, seed=0, **kw):
    """Downward sweep of one model; see :func:`flow_curves`."""
    return flow_curves([model], gammadot, strain, discard, seed, **kw)[0]


# ----------------------------------------------------------------------------- fits

def _linear(x_n, y, w):
    """Weighted LSQ of y = a + b x_n; returns (a, b, chi2)."""
    A = np.stack([np.ones_like(x_n), x_n], axis=1) * w[:, None]
    coef, *_ = np.linalg.lstsq(A, y * w, rcond=None)
    r = (A @ coef - y * w)
    return coef[0], coef[1], float(r @ r)


def _hb_fit(gammadot, sigma, sigma_err, window=None, n=None, n_bounds=(0.05, 2.0)):
    """Herschel-Bulkley fit ``sigma = sigma_y + A gammadot**n`` (private-quality helper).

    Parameters
    ----------
    gammadot, sigma, sigma_err : array_like
    window : (lo, hi), optional
        Rates used, inclusive.
    n : float, optional
        Fix the exponent (then only sigma_y and A are fitted).

    Returns
    -------
    Result
        ``sigma_y, A, n`` and ``*_err`` (from the Jacobian covariance, scaled by
        ``max(1, redchi)``), ``cov``, ``chi2``, ``dof``, ``redchi``, ``window``,
        ``npoints``.
    """
    g, s, e = (np.asarray(v, float) for v in (gammadot, sigma, sigma_err))
    sel = np.isfinite(s) & np.isfinite(e) & (e > 0)
    if window is not None:
        sel &= (g >= window[0] * (1 - 1e-12)) & (g <= window[1] * (1 + 1e-12))
    g, s, e = g[sel], s[sel], e[sel]
    w = 1.0 / e
    lg = np.log(g)

    def chi2(nn):
        return _linear(np.exp(nn * lg), s, w)[2]

    if n is None:
        grid = np.linspace(*n_bounds, 80)
        c = [chi2(x) for x in grid]
        i = int(np.argmin(c))
        lo, hi = grid[max(i - 1, 0)], grid[min(i + 1, len(grid) - 1)]
        nn = float(minimize_scalar(chi2, bounds=(lo, hi), method="bounded",
                                   options={"xatol": 1e-10}).x) if hi > lo else float(grid[i])
    else:
        nn = float(n)
    sy, A, c2 = _linear(np.exp(nn * lg), s, w)
    cols = [np.ones_like(g), g ** nn] + ([A * g ** nn * lg] if n is None else [])
    J = np.stack(cols, axis=1) * w[:, None]
    dof = max(len(g) - J.shape[1], 1)
    try:
        cov = np.linalg.inv(J.T @ J)
    except np.linalg.LinAlgError:
        cov = np.full((J.shape[1],) * 2, np.nan)
    red = c2 / dof
    covs = cov * max(1.0, red)
    diag = np.diag(covs)
    errs = np.where(diag >= 0, np.sqrt(np.abs(diag)), np.nan)        # negative: ill-conditioned fit
    return Result(sigma_y=float(sy), A=float(A), n=nn, sigma_y_err=float(errs[0]), A_err=float(errs[1]),
                  n_err=float(errs[2]) if n is None else 0.0, cov=covs, chi2=c2, dof=dof, redchi=red,
                  window=None if window is None else [float(window[0]), float(window[1])], npoints=int(len(g)),
                  n_fixed=n is not None)


def calibrate(curve, window=None, n=0.5):
    """sigma_y and tau of one constant-gamma_c curve from ``sigma_M = sigma_y (1 + (tau gammadot)^n)``.

    With ``n`` fixed (default 1/2, as in the paper), ``tau = (A / sigma_y)^(1/n)``;
    the error is propagated from the fit covariance.
    """
    f = _hb_fit(curve.gammadot, curve.sigma, curve.sigma_err, window=window, n=n)
    sy, A = f.sigma_y, f.A
    tau = (A / sy) ** (1 / f.n)
    # d tau = tau/n (dA/A - dsy/sy)
    gA, gs = tau / (f.n * A), -tau / (f.n * sy)
    c = f.cov
    var = gs * gs * c[0, 0] + gA * gA * c[1, 1] + 2 * gs * gA * c[0, 1]
    return Result(sigma_y=sy, sigma_y_err=f.sigma_y_err, tau=float(tau), tau_err=float(math.sqrt(max(var, 0))),
                  n=f.n, fit=f, gamma_c=float(curve.params["gamma_c"]))


def collapse(curves, calibrations, G0=1.0, window=None):
    """Rescaled data ``x = G0 gammadot tau``, ``y = (sigma_M - sigma_y)/sigma_y`` and a pooled power-law slope.

    The slope is a weighted LSQ of ``log y`` on ``log x`` over points with
    ``y > 3 dy`` and, if given, ``gammadot`` inside ``window``.
    """
    xs, ys, es, gs = [], [], [], []
    for c, cal in zip(curves, calibrations):
        x = np.asarray(c.G0 if G0 is None else G0) * c.gammadot * cal.tau
        y = (c.sigma - cal.sigma_y) / cal.sigma_y
        dy = c.sigma_err / cal.sigma_y
        xs.append(x), ys.append(y), es.append(dy), gs.append(np.asarray(c.gammadot, float))
    x, y, dy, g = (np.concatenate(v) for v in (xs, ys, es, gs))
    ok = y > 3 * dy
    if window is not None:
        ok &= (g >= window[0] * 0.999) & (g <= window[1] * 1.001)
    lx, ly, dly = np.log(x[ok]), np.log(y[ok]), dy[ok] / y[ok]
    a, b, c2 = _linear(lx, ly, 1 / dly)
    A = np.stack([np.ones_like(lx), lx], 1) / dly[:, None]
    cov = np.linalg.inv(A.T @ A)
    dof = max(ok.sum() - 2, 1)
    return Result(x=x, y=y, y_err=dy, slope=float(b), slope_err=float(math.sqrt(cov[1, 1] * max(1, c2 / dof))),
                  redchi=c2 / dof, npoints=int(ok.sum()))


def _linear_fit(x, y, e):
    x, y, e = (np.asarray(v, float) for v in (x, y, e))
    a, b, c2 = _linear(x, y, 1 / e)
    A = np.stack([np.ones_like(x), x], 1) / e[:, None]
    cov = np.linalg.inv(A.T @ A) * max(1.0, c2 / max(len(x) - 2, 1))
    return Result(intercept=float(a), slope=float(b), intercept_err=float(math.sqrt(cov[0, 0])),
                  slope_err=float(math.sqrt(cov[1, 1])), chi2=c2, dof=len(x) - 2)


# ----------------------------------------------------------------------------- figures

def _log(msg):
    print(time.strftime("%H:%M:%S"), msg, flush=True)


def _curve_cached(path, make):
    """Load a finished flow curve from ``path`` (JSON) or compute and store it."""
    if os.path.exists(path):
        import json
        with open(path) as fh:
            d = json.load(fh)
        for k in ("gammadot", "sigma", "sigma_err", "plastic_fraction", "G0", "gamma_c_eff", "steps", "wall_s"):
            d[k] = np.asarray(d[k], float)
        return LatticeFlowCurve(d)
    return None


def figure3(out="benchmarks/results/lattice_fig3", L=32, gamma_cs=(0.01, 0.02, 0.04), rates=DEFAULT_RATES,
            strain=3.0, discard=1.0, seed=1, window=(5e-4, 2e-2), log=_log, pool=None):
    """Fig. 3 data: flow curves for each gamma_c (one batch), HB fits, calibration, collapse, tau(gamma_c).

    Writes ``{out}_L{L}.json`` and ``{out}_L{L}.csv``; cached per curve so a
    rerun only computes what is missing.
    """
    tag = f"{out}_L{L}"
    curves = [_curve_cached(f"{tag}_gc{gc:g}.json", None) for gc in gamma_cs]
    if any(c is None for c in curves):           # the batch is recomputed whole (same seeds)
        models = [LatticeModel(L, gc) for gc in gamma_cs]
        curves = flow_curves(models, rates, strain, discard, seed, first_strain=strain + 2,
                             first_discard=discard + 2, log=log, progress=False, pool=pool)
        for gc, c in zip(gamma_cs, curves):
            atomic_write(f"{tag}_gc{gc:g}.json", c.to_json())
    return analyse_fig3(curves, window, tag)


WINDOWS = ((5e-4, 2e-2), (1e-4, 2e-2), (1e-3, 5e-2), (2e-4, 5e-3), (1e-4, 1e-1))


def analyse_fig3(curves, window, tag=None):
    free = [_hb_fit(c.gammadot, c.sigma, c.sigma_err, window=window) for c in curves]
    by_window = [{"window": list(w), "gamma_c": float(c.params["gamma_c"]),
                  **{k: v for k, v in _hb_fit(c.gammadot, c.sigma, c.sigma_err, window=w).items() if k != "cov"}}
                 for w in WINDOWS for c in curves]
    cals = [calibrate(c, window=window) for c in curves]
    col = collapse(curves, cals, window=window)
    gcs = [cal.gamma_c for cal in cals]
    lin = _linear_fit(gcs, [c.tau for c in cals], [c.tau_err for c in cals])
    powr = _linear_fit(np.log(gcs), [math.log(c.tau) for c in cals], [c.tau_err / c.tau for c in cals])
    prop = float(np.sum([c.tau * g / c.tau_err**2 for c, g in zip(cals, gcs)])
                 / np.sum([g * g / c.tau_err**2 for c, g in zip(cals, gcs)]))
    prop_chi2 = float(np.sum([((c.tau - prop * g) / c.tau_err) ** 2 for c, g in zip(cals, gcs)]))
    out = {"window": list(window), "curves": [c.to_json() for c in curves],
           "hb_free": [dict(f, gamma_c=g) for f, g in zip(free, gcs)],
           "calibration": [{k: v for k, v in cal.items() if k != "fit"} | {"redchi": cal.fit.redchi}
                           for cal in cals],
           "collapse": col, "tau_linear": lin, "hb_by_window": by_window,
           "tau_power": {"exponent": powr.slope, "exponent_err": powr.slope_err, "chi2": powr.chi2},
           "tau_proportional": {"slope": prop, "chi2": prop_chi2, "dof": len(gcs) - 1}}
    if tag is not None:
        atomic_write(f"{tag}.json", out)
        rows = ["gamma_c,gammadot,sigma_M,sigma_M_err,plastic_fraction,x_G0_gd_tau,y_rel"]
        for c, cal in zip(curves, cals):
            for i in range(len(c.gammadot)):
                x = c.gammadot[i] * cal.tau
                y = (c.sigma[i] - cal.sigma_y) / cal.sigma_y
                rows.append(f"{cal.gamma_c:g},{c.gammadot[i]:g},{c.sigma[i]:.10g},{c.sigma_err[i]:.4g},"
                            f"{c.plastic_fraction[i]:.6g},{x:.6g},{y:.6g}")
        atomic_write(f"{tag}.csv", "\n".join(rows) + "\n")
    return Result(out)


def figure4(out="benchmarks/results/lattice_fig4", L=32, psi1s=(0.05, 0.1, 0.15, 0.2), psi2s=(0.05, 0.1, 0.15),
            readings=("loading", "full"), gamma_c0=0.01, rates=FIG4_RATES, strain=3.0, discard=1.0, seed=2,
            window=(5e-4, 2e-2), base_curve=None, calibration=None, log=_log, pool=None):
    """Fig. 4 data: psi1 series (for each G0 reading) and psi2 series, free HB exponents vs (1+psi1-psi2)/2.

    ``base_curve`` is the psi1 = psi2 = 0 curve (gamma_c = gamma_c0), e.g. from
    :func:`figure3`. ``calibration`` (list of :func:`calibrate` results over
    gamma_c) enables the calibrated Delta sigma / sigma_y vs G0 gammadot tau test
    for the psi2 series.
    """
    tag = f"{out}_L{L}"
    variants = [(f"psi1={p:g},{r}", dict(psi1=p, g0_in=r)) for r in readings for p in psi1s]
    variants += [(f"psi2={p:g}", dict(psi2=p)) for p in psi2s]
    curves = {}
    for name, kw in variants:
        c = _curve_cached(f"{tag}_{name.replace(',', '_').replace('=', '')}.json", None)
        if c is not None:
            curves[name] = c
    if len(curves) < len(variants):              # the batch is recomputed whole (same seeds)
        todo = variants
        models = [LatticeModel(L, gamma_c0, **kw) for _, kw in todo]
        new = flow_curves(models, rates, strain, discard, seed, first_strain=strain + 2,
                          first_discard=discard + 2, log=log, progress=False, pool=pool)
        for (name, _), c in zip(todo, new):
            atomic_write(f"{tag}_{name.replace(',', '_').replace('=', '')}.json", c.to_json())
            curves[name] = c
    return analyse_fig4(curves, variants, window, base_curve, calibration, tag)


def analyse_fig4(curves, variants, window, base_curve=None, calibration=None, tag=None):
    rows, rows_w = [], []
    if base_curve is not None:
        f = _hb_fit(base_curve.gammadot, base_curve.sigma, base_curve.sigma_err, window=window)
        rows.append({"variant": "psi1=0,psi2=0", "psi1": 0.0, "psi2": 0.0, "predicted_n": 0.5,
                     "n": f.n, "n_err": f.n_err, "sigma_y": f.sigma_y, "redchi": f.redchi})
    for name, kw in variants:
        c = curves[name]
        f = _hb_fit(c.gammadot, c.sigma, c.sigma_err, window=window)
        p1, p2 = kw.get("psi1", 0.0), kw.get("psi2", 0.0)
        row = {"variant": name, "psi1": p1, "psi2": p2, "g0_in": kw.get("g0_in", "n/a"),
               "predicted_n": (1 + p1 - p2) / 2, "n": f.n, "n_err": f.n_err, "sigma_y": f.sigma_y,
               "sigma_y_err": f.sigma_y_err, "redchi": f.redchi,
               "deviation_in_err": (f.n - (1 + p1 - p2) / 2) / f.n_err if f.n_err > 0 else float("nan"),
               "monotonic": bool(np.all(np.diff(c.sigma[::-1]) > -2 * np.hypot(c.sigma_err[1:], c.sigma_err[:-1])[::-1]))}
        if calibration is not None:
            row.update(_calibrated_test(c, calibration, window))
        rows.append(row)
    for name, kw in variants:
        c = curves[name]
        for w in WINDOWS:
            f = _hb_fit(c.gammadot, c.sigma, c.sigma_err, window=w)
            rows_w.append({"variant": name, "window": list(w), "n": f.n, "n_err": f.n_err, "redchi": f.redchi})
    out = {"window": list(window), "table": rows, "by_window": rows_w, "curves": {k: v.to_json() for k, v in curves.items()}}
    if tag is not None:
        atomic_write(f"{tag}.json", out)
        cols = list(rows[-1].keys())
        text = ",".join(cols) + "\n" + "\n".join(",".join(str(r.get(k, "")) for k in cols) for r in rows) + "\n"
        atomic_write(f"{tag}.csv", text)
    return Result(out)


def _calibrated_test(curve, calibration, window=None):
    """Delta sigma/sigma_y(gamma_c) against G0 gammadot tau(gamma_c) and against gammadot.

    ``sigma_y`` and ``tau`` come from the constant-gamma_c calibration (Fig. 3),
    interpolated at the curve's ``gamma_c(gammadot)`` (log-linear for sigma_y, the
    linear fit for tau). Returns the log-log slope against ``x = G0 gammadot tau``
    (mean-field: 1/2) and against ``gammadot`` (prediction: (1+psi1-psi2)/2), on
    points inside the calibrated gamma_c range, the window, and with y > 3 dy.
    """
    gc = np.array([c["gamma_c"] if isinstance(c, dict) else c.gamma_c for c in calibration])
    sy = np.array([c["sigma_y"] for c in calibration])
    lin = _linear_fit(gc, [c["tau"] for c in calibration], [c["tau_err"] for c in calibration])
    g = np.asarray(curve.gamma_c_eff, float)
    inside = (g >= gc.min() * 0.999) & (g <= gc.max() * 1.001)
    if window is not None:
        inside &= (curve.gammadot >= window[0] * 0.999) & (curve.gammadot <= window[1] * 1.001)
    sy_i = np.interp(np.log(g), np.log(gc), sy)
    tau_i = lin.intercept + lin.slope * g
    x = curve.G0 * curve.gammadot * tau_i
    y = (curve.sigma - sy_i) / sy_i
    dy = curve.sigma_err / sy_i
    ok = inside & (y > 3 * dy)
    out = {"calibrated_points": int(ok.sum())}
    if ok.sum() < 3:
        return out | {"slope_vs_G0_gd_tau": float("nan"), "slope_vs_G0_gd_tau_err": float("nan"),
                      "slope_vs_gd": float("nan"), "slope_vs_gd_err": float("nan")}
    f = _linear_fit(np.log(x[ok]), np.log(y[ok]), dy[ok] / y[ok])
    h = _linear_fit(np.log(curve.gammadot[ok]), np.log(y[ok]), dy[ok] / y[ok])
    return out | {"slope_vs_G0_gd_tau": f.slope, "slope_vs_G0_gd_tau_err": f.slope_err,
                  "slope_vs_gd": h.slope, "slope_vs_gd_err": h.slope_err}


def figures(out_dir="benchmarks/results", L=(32, 64), strain=3.0, discard=1.0, window=(5e-4, 2e-2), log=_log):
    """Produce the Fig. 3 (for each L) and Fig. 4 (at L[0]) data under ``out_dir``."""
    res = {}
    for l in L:
        res[f"fig3_L{l}"] = figure3(os.path.join(out_dir, "lattice_fig3"), L=l, strain=strain, discard=discard,
                                    window=window, log=log)
    f3 = res[f"fig3_L{L[0]}"]
    base = LatticeFlowCurve(f3["curves"][0])
    for k in ("gammadot", "sigma", "sigma_err", "plastic_fraction", "G0", "gamma_c_eff"):
        base[k] = np.asarray(base[k], float)
    cals = [Result(c) for c in f3["calibration"]]
    res["fig4"] = figure4(os.path.join(out_dir, "lattice_fig4"), L=L[0], strain=strain, discard=discard,
                          window=window, base_curve=base, calibration=cals, log=log)
    return res
