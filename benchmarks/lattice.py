"""Lattice model: speed benchmark, dt study and the Fig. 3 / Fig. 4 data.

Run from the repository root::

    python -m benchmarks.lattice bench            # speed table -> benchmarks/results/lattice.md
    python -m benchmarks.lattice dt               # dt study    -> benchmarks/results/lattice_dt.json
    python -m benchmarks.lattice reference        # the L=32 reference run, several seeds
    python -m benchmarks.lattice fig3 --L 32 --strain 4
    python -m benchmarks.lattice fig4 --L 32 --strain 4
    python -m benchmarks.lattice point --L 128 --gammadot 0.01
    python -m benchmarks.lattice all --strain 3 --discard 1 --workers 2   # Fig. 3 (L=32) + Fig. 4, 2 processes
    python -m benchmarks.lattice fig4lr --strain 3 --discard 1 --workers 2   # third G0 reading
    python -m benchmarks.lattice fs --L 64 --strain 3 --discard 1   # finite size: gamma_c=0.01 curve at L=64
    python -m benchmarks.lattice summary          # markdown digest -> benchmarks/results/lattice_summary.md

Results are written atomically under ``benchmarks/results/lattice*``.
"""
from __future__ import annotations

import argparse
import json
import math
import os
import time

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
from alys.io import atomic_write
from benchmarks.lattice_figures import all_figures, fig3_inputs, figure3, figure4, log as _log
from numerics.lattice import LatticeModel, flow_curve, propagator
from numerics.lattice.analysis import hb_fit
from numerics.lattice.sweep import FIG4_RATES

RESULTS = os.path.join(HERE, "results")


# ----------------------------------------------------------------------------- naive reference

def naive_step(sig, n, sc, acc, Ghat, load, dt, gc, rng, E_mean=1e-3, E_min=1e-4):
    """A straightforward numpy step (numpy.fft, float64, a fresh array per operation), same model."""
    yield_ = (~n) & (np.abs(sig) >= sc)
    recover = n & (acc >= gc)
    k = int(yield_.sum())
    if k:
        sc = sc.copy()
        sc[yield_] = np.sqrt(4.0 * (E_min + rng.exponential(E_mean, size=k)))
    acc = np.where(yield_, 0.0, acc)
    n = (n | yield_) & ~recover
    p = np.where(n, sig, 0.0) * dt
    ds = np.fft.irfft2(Ghat * np.fft.rfft2(p), s=sig.shape) + load
    sig = sig + ds
    acc = acc + np.where(n, np.abs(ds + p), 0.0)
    return sig, n, sc, acc, float(sig.mean()), float(n.mean())


_STATES = {}


def _steady_state(L, seed=3, strain=1.0, dtype=np.float64):
    key = (L, seed, strain, np.dtype(dtype).name)
    if key not in _STATES:
        m = LatticeModel(L, dtype=dtype)
        _STATES[key] = (m, m.run(0.01, strain, seed, discard=0.5, progress=False).final_state)
    return _STATES[key]


def bench_naive(L, steps, seed=3):
    m, st = _steady_state(L, seed)
    sig, n = st.sigma.copy(), st.plastic.copy()
    sc, acc = st.threshold.copy(), st.strain_since_yield.copy()
    Ghat = propagator(L)
    rng = np.random.default_rng(seed)
    t0 = time.perf_counter()
    for _ in range(steps):
        sig, n, sc, acc, _, _ = naive_step(sig, n, sc, acc, Ghat, 0.01 * 0.01, 0.01, 0.01, rng)
    return (time.perf_counter() - t0) / steps


def bench_fast(L, steps, B=1, dtype=np.float64, seed=3, backend="numpy"):
    m, st = _steady_state(L, seed, dtype=dtype)
    m = m._with(backend=backend)
    strain = steps * 0.01 * 0.01
    t0 = time.perf_counter()
    runs = m.run_batch([0.01] * B, strain, seed, 0.0, states=[st] * B, progress=False, sample=strain)
    wall = time.perf_counter() - t0
    return wall / steps, runs


def _marginal(per_step, n):
    """(per-step cost, one-off cost) from runs of ``n`` and ``4 n`` steps; ``per_step(k)`` is wall/k."""
    t1, t4 = per_step(n) * n, per_step(4 * n) * 4 * n
    return (t4 - t1) / (3 * n), max(t1 - (t4 - t1) / 3, 0.0)


def bench(sizes=(32, 64, 128, 256), reps=5, out=os.path.join(RESULTS, "lattice.md")):
    """Speed table: naive vs the numpy and numba engines per step, float32, batched throughput.

    The variants are interleaved and repeated ``reps`` times; the table reports
    the minimum of each (the least disturbed estimate on a shared machine) and
    the median speed-up of the paired repetitions. Without numba the compiled
    columns are left empty.
    """
    from numerics.lattice import kernels as lattice_numba
    compiled = lattice_numba.available()
    best = "numba" if compiled else "numpy"
    rows = []
    for L in sizes:
        steps = {32: 2000, 64: 1000, 128: 300, 256: 80}.get(L, 80)
        B = 8 if L <= 64 else 4
        for dt_ in (np.float64, np.float32):
            _steady_state(L, dtype=dt_)
            for backend in ("numpy", best):      # compile and warm up outside the timings
                bench_fast(L, 20, dtype=dt_, backend=backend)
        tn, tf, tc, t32, tb, over = [], [], [], [], [], []
        for _ in range(reps):
            # Per-step cost as the marginal cost between runs of n and 4n steps, for every
            # variant: a run's one-off setup (engine, buffers, result and blocking analysis)
            # is not a per-step cost. The numpy engine's setup is reported separately.
            tn.append(_marginal(lambda k: bench_naive(L, k), steps)[0])
            per, setup = _marginal(lambda k: bench_fast(L, k)[0], steps)
            tf.append(per)
            over.append(setup)
            if compiled:
                tc.append(_marginal(lambda k: bench_fast(L, k, backend="numba")[0], steps)[0])
            t32.append(_marginal(lambda k: bench_fast(L, k, dtype=np.float32, backend=best)[0], steps)[0])
            tb.append(_marginal(lambda k: bench_fast(L, k, B=B, backend=best)[0], max(steps // B, 20))[0])
        tn, tf, tc = np.array(tn), np.array(tf), np.array(tc)
        N = L * L
        row = dict(L=L, naive_us=tn.min() * 1e6, fast_us=tf.min() * 1e6, speedup=tn.min() / tf.min(),
                   speedup_median=float(np.median(tn / tf)), f32_us=min(t32) * 1e6, B=B,
                   batch_us_per_member=min(tb) / B * 1e6, naive_Msites=N / tn.min() / 1e6,
                   fast_Msites=N / tf.min() / 1e6, batch_Msites=B * N / min(tb) / 1e6,
                   fast_setup_ms=float(np.median(over)) * 1e3)
        if compiled:
            row.update(numba_us=tc.min() * 1e6, numba_speedup=tn.min() / tc.min(),
                       numba_speedup_median=float(np.median(tn / tc)), numba_Msites=N / tc.min() / 1e6)
        rows.append(row)
        print(row, flush=True)
    acc = float32_cost()

    def cell(r, key, fmt):
        return format(r[key], fmt) if key in r else "-"
    lines = ["# Lattice model speed (one step = transitions + rfft2/irfft2 round trip + updates)", "",
             f"Measured {time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())}, numpy {np.__version__}, "
             f"numba {_numba_version()}, 1 thread, in a steady state at gammadot=0.01 (gamma_c=0.01, defaults). "
             "'naive' = straightforward numpy (numpy.fft, float64, fresh arrays, same model); 'numpy engine' = "
             "LatticeModel(backend='numpy') (pocketfft r2c/c2r with out= buffers, workers=1, in-place updates, "
             "thresholds set to +inf on plastic sites so that the yield test is one comparison, lockstep fast "
             "path); 'numba engine' = backend='numba' (the same steps with the element-wise passes fused into "
             "three compiled loops; bitwise-identical results). Per-step cost = marginal cost between runs of n "
             "and 4n steps (one-off setup excluded, for every implementation; the numpy engine's setup per run is "
             f"the last column). Variants interleaved, {reps} repetitions, minimum reported; load average "
             f"{os.getloadavg()[0]:.1f} on {os.cpu_count()} cores at the end of the run; the median paired "
             f"speed-up is given too. float32 and batched columns use the {best} engine.", "",
             "| L | naive us/step | numpy engine us/step | speed-up (min / median pair) | numba engine us/step "
             "| speed-up (min / median pair) | float32 us/step | B | batched us/step/member | naive Msite/s "
             "| best Msite/s | batched Msite/s | setup ms/run |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        num = (f"{r['numba_speedup']:.2f}x / {r['numba_speedup_median']:.2f}x" if "numba_us" in r else "-")
        lines.append(f"| {r['L']} | {r['naive_us']:.1f} | {r['fast_us']:.1f} | {r['speedup']:.2f}x / "
                     f"{r['speedup_median']:.2f}x | {cell(r, 'numba_us', '.1f')} | {num} | {r['f32_us']:.1f} | "
                     f"{r['B']} | {r['batch_us_per_member']:.1f} | {r['naive_Msites']:.1f} | "
                     f"{r.get('numba_Msites', r['fast_Msites']):.1f} | {r['batch_Msites']:.1f} | "
                     f"{r['fast_setup_ms']:.1f} |")
    lines += ["", "float32 accuracy cost (L=32, gammadot=0.01, strain 6, discard 3, seeds 1-3):", "",
              "| seed | sigma_M float64 | sigma_M float32 | difference | float64 error bar |", "|---|---|---|---|---|"]
    for a in acc:
        lines.append(f"| {a['seed']} | {a['f64']:.6f} | {a['f32']:.6f} | {a['f32'] - a['f64']:+.2e} | "
                     f"{a['err']:.1e} |")
    text = "\n".join(lines) + "\n"
    atomic_write(out, text)
    atomic_write(os.path.join(RESULTS, "lattice_bench.json"), {"rows": rows, "float32": acc})
    print(text)
    return rows


def _numba_version():
    try:
        import numba
    except ImportError:
        return "not installed"
    return numba.__version__


def float32_cost(seeds=(1, 2, 3)):
    out = []
    for s in seeds:
        a = LatticeModel(32).run(0.01, 6, s, discard=3, progress=False)
        b = LatticeModel(32, dtype=np.float32).run(0.01, 6, s, discard=3, progress=False)
        out.append(dict(seed=s, f64=a.sigma_M, f32=b.sigma_M, err=a.sigma_M_err))
    return out


# ----------------------------------------------------------------------------- studies

def dt_study(L=32, rates=(0.1, 0.05, 0.01), dts=(0.04, 0.02, 0.01, 0.005, 0.0025), strain=4.0, discard=2.0,
             seed=11, out=os.path.join(RESULTS, "lattice_dt.json")):
    """sigma_M(dt) at several rates (same seed per rate)."""
    rows = []
    for gd in rates:
        for dt in dts:
            r = LatticeModel(L, dt=dt).run(gd, strain, seed, discard=discard, progress=False)
            rows.append(dict(gammadot=gd, dt=dt, sigma_M=r.sigma_M, sigma_M_err=r.sigma_M_err, steps=r.steps,
                             wall_s=r.wall_s))
            print(rows[-1], flush=True)
    atomic_write(out, {"L": L, "strain": strain, "discard": discard, "seed": seed, "rows": rows})
    return rows


def reference(L=32, seeds=(1, 2, 3, 4, 5), out=os.path.join(RESULTS, "lattice_reference.json")):
    """The issue's reference run: gamma_c=0.01, gammadot=0.01, strain 6, discard 3, from sigma=0."""
    rows = []
    for s in seeds:
        r = LatticeModel(L).run(0.01, 6, s, discard=3, progress=False)
        rows.append(dict(seed=s, sigma_M=r.sigma_M, sigma_M_err=r.sigma_M_err,
                         plastic_fraction=r.plastic_fraction_mean, steps=r.steps, wall_s=r.wall_s))
        print(rows[-1], flush=True)
    m = np.array([r["sigma_M"] for r in rows])
    e = np.array([r["sigma_M_err"] for r in rows])
    summary = dict(mean=float(m.mean()), sem_between_seeds=float(m.std(ddof=1) / np.sqrt(len(m))),
                   mean_blocking_err=float(e.mean()), ratio_scatter_to_blocking=float(m.std(ddof=1) / e.mean()))
    atomic_write(out, {"L": L, "rows": rows, "summary": summary})
    print(summary)
    return rows


def point(L=128, gammadot=0.01, strain=4.0, discard=2.0, seed=5, gamma_c=0.01):
    r = LatticeModel(L, gamma_c).run(gammadot, strain, seed, discard=discard, progress=False)
    out = os.path.join(RESULTS, f"lattice_point_L{L}_gd{gammadot:g}_gc{gamma_c:g}.json")
    atomic_write(out, r.summary())
    print(json.dumps({k: r[k] for k in ("sigma_M", "sigma_M_err", "plastic_fraction_mean", "steps", "wall_s")}))
    return r


def finite_size(L=64, gamma_c=0.01, strain=3.0, discard=1.0, seed=1, window=(5e-4, 2e-2)):
    """The gamma_c = 0.01 flow curve at a larger L (rates down to 5e-4), compared with L = 32 (Fig. 3 data)."""
    path = os.path.join(RESULTS, f"lattice_fs_L{L}_gc{gamma_c:g}.json")
    d = _load(os.path.basename(path))
    if d is None:
        c = flow_curve(LatticeModel(L, gamma_c), FIG4_RATES, strain, discard, seed, first_strain=strain + 2,
                       first_discard=discard + 2, progress=False, log=_log)
        d = c.to_json()
    g, s, e = (np.asarray(d[k], float) for k in ("gammadot", "sigma", "sigma_err"))
    f = hb_fit(g, s, e, window=window)
    d["hb"] = {k: v for k, v in f.items() if k != "cov"}
    ref = _load(f"lattice_fig3_L32_gc{gamma_c:g}.json")
    if ref is not None:
        g32, s32, e32 = (np.asarray(ref[k], float) for k in ("gammadot", "sigma", "sigma_err"))
        common = [i for i, x in enumerate(g32) if np.any(np.isclose(g, x))]
        d["compare_L32"] = [{"gammadot": float(g32[i]), "sigma_L32": float(s32[i]), "err_L32": float(e32[i]),
                             "sigma_L": float(s[np.isclose(g, g32[i])][0]),
                             "err_L": float(e[np.isclose(g, g32[i])][0])} for i in common]
    atomic_write(path, d)
    print(json.dumps({"hb": d["hb"], "compare_L32": d.get("compare_L32")}, indent=1, default=str))
    return d


def _load(name):
    path = os.path.join(RESULTS, name)
    if not os.path.exists(path):
        return None
    with open(path) as fh:
        return json.load(fh)


def summary(out=os.path.join(RESULTS, "lattice_summary.md")):
    """Markdown digest of every lattice result JSON present (reference, dt, Fig. 3, Fig. 4)."""
    L = ["# Lattice model results (generated by `python -m benchmarks.lattice summary`)", ""]
    _summary_runs(L)
    _summary_fig3(L)
    _summary_fig4(L)
    text = "\n".join(L) + "\n"
    atomic_write(out, text)
    print(text)


def _summary_runs(L):
    """Reference, points, finite size and dt study sections."""
    ref = _load("lattice_reference.json")
    if ref:
        s = ref["summary"]
        L += ["## Reference run (gamma_c = gammadot = 0.01, L = 32, strain 6, discard 3, from sigma = 0)", "",
              "| seed | sigma_M | block error | plastic fraction | wall s |", "|---|---|---|---|---|"]
        L += [f"| {r['seed']} | {r['sigma_M']:.6f} | {r['sigma_M_err']:.1e} | {r['plastic_fraction']:.4f} | "
              f"{r['wall_s']:.1f} |" for r in ref["rows"]]
        L += ["", f"mean over seeds {s['mean']:.6f} +- {s['sem_between_seeds']:.1e} (scatter between seeds); "
              f"mean block error {s['mean_blocking_err']:.1e}; scatter/blocking = {s['ratio_scatter_to_blocking']:.2f}",
              ""]
    for name in sorted(os.listdir(RESULTS)):
        if name.startswith("lattice_point_"):
            d = _load(name)
            L += [f"Point {name[14:-5]}: sigma_M = {d['sigma_M']:.6f} +- {d['sigma_M_err']:.1e}, plastic fraction "
                  f"{d['plastic_fraction']:.4f}, {d['steps']} steps, {d['wall_s']:.0f} s", ""]
    for name in sorted(os.listdir(RESULTS)):
        if name.startswith("lattice_fs_"):
            d = _load(name)
            h = d["hb"]
            L += [f"## Finite size: {name[11:-5]} (HB window {h['window']})", "",
                  f"free HB n = {h['n']:.3f} +- {h['n_err']:.3f}, sigma_y = {h['sigma_y']:.5f} +- "
                  f"{h['sigma_y_err']:.5f} (redchi {h['redchi']:.2f})", "",
                  "| gammadot | sigma_M L=32 | sigma_M this L | difference / combined error |", "|---|---|---|---|"]
            for r in d.get("compare_L32") or []:
                L.append(f"| {r['gammadot']:g} | {r['sigma_L32']:.5f} +- {r['err_L32']:.1e} | {r['sigma_L']:.5f} +- "
                         f"{r['err_L']:.1e} | {(r['sigma_L'] - r['sigma_L32']) / np.hypot(r['err_L'], r['err_L32']):+.1f} |")
            L.append("")
    dt = _load("lattice_dt.json")
    if dt:
        L += [f"## dt study (L = {dt['L']}, strain {dt['strain']}, discard {dt['discard']}, seed {dt['seed']})", "",
              "| gammadot | dt | sigma_M | error | relative to smallest dt |", "|---|---|---|---|---|"]
        for gd in sorted({r["gammadot"] for r in dt["rows"]}, reverse=True):
            rows = sorted((r for r in dt["rows"] if r["gammadot"] == gd), key=lambda r: -r["dt"])
            ref_s = rows[-1]["sigma_M"]
            L += [f"| {gd:g} | {r['dt']:g} | {r['sigma_M']:.6f} | {r['sigma_M_err']:.1e} | "
                  f"{(r['sigma_M'] / ref_s - 1) * 100:+.2f} % |" for r in rows]
        L.append("")


def _summary_fig3(L):
    """Fig. 3 sections, one per L."""
    for Ls in (32, 64, 128):
        f3 = _load(f"lattice_fig3_L{Ls}.json")
        if not f3:
            continue
        L += [f"## Fig. 3, L = {Ls} (HB window {f3['window']})", "",
              "| gamma_c | free n | sigma_y (free) | redchi | sigma_y (n=1/2) | tau (n=1/2) | redchi (n=1/2) |",
              "|---|---|---|---|---|---|---|"]
        for f, c in zip(f3["hb_free"], f3["calibration"]):
            L.append(f"| {f['gamma_c']:g} | {f['n']:.3f} +- {f['n_err']:.3f} | {f['sigma_y']:.5f} +- "
                     f"{f['sigma_y_err']:.5f} | {f['redchi']:.2f} | {c['sigma_y']:.5f} +- {c['sigma_y_err']:.5f} | "
                     f"{c['tau']:.3g} +- {c['tau_err']:.2g} | {c['redchi']:.2f} |")
        col, lin = f3["collapse"], f3["tau_linear"]
        L += ["", f"Collapse slope of (sigma_M - sigma_y)/sigma_y vs G0 gammadot tau over the HB window, points with y > 3 dy: "
              f"{col['slope']:.3f} +- {col['slope_err']:.3f} (redchi {col['redchi']:.1f}, {col['npoints']} points).",
              f"tau(gamma_c) = a + b gamma_c: a = {lin['intercept']:.3g} +- {lin['intercept_err']:.2g}, "
              f"b = {lin['slope']:.4g} +- {lin['slope_err']:.2g}, chi2 = {lin['chi2']:.2f} ({lin['dof']} dof); "
              f"tau = b gamma_c: chi2 = {f3['tau_proportional']['chi2']:.1f} ({f3['tau_proportional']['dof']} dof); "
              f"tau ~ gamma_c^k: k = {f3['tau_power']['exponent']:.3f} +- {f3['tau_power']['exponent_err']:.3f} "
              f"(chi2 {f3['tau_power']['chi2']:.2f}, 1 dof).", "",
              "Free HB exponent by window:", "", "| window | " + " | ".join(
                  f"gamma_c={c['gamma_c']:g}" for c in f3["calibration"]) + " |",
              "|---|" + "---|" * len(f3["calibration"])]
        wins = []
        for r in f3["hb_by_window"]:
            if r["window"] not in wins:
                wins.append(r["window"])
        for w in wins:
            cells = [f"{r['n']:.3f} +- {r['n_err']:.3f} (redchi {r['redchi']:.1f})" for r in f3["hb_by_window"]
                     if r["window"] == w]
            L.append(f"| {w[0]:g}-{w[1]:g} | " + " | ".join(cells) + " |")
        L.append("")
        base = _load("lattice_fig3_L32.json") if Ls != 32 else None
        if base:
            L += [f"Finite size, L = {Ls} against L = 32 (same rates and protocol): "
                  "(sigma_L - sigma_32) / combined error", "",
                  "| gammadot | " + " | ".join(f"gamma_c={c['params']['gamma_c']:g}" for c in f3["curves"]) + " |",
                  "|---|" + "---|" * len(f3["curves"])]
            for i, gd in enumerate(f3["curves"][0]["gammadot"]):
                cells = []
                for c, c32 in zip(f3["curves"], base["curves"]):
                    d = (c["sigma"][i] - c32["sigma"][i]) / math.hypot(c["sigma_err"][i], c32["sigma_err"][i])
                    cells.append(f"{c['sigma'][i]:.5f} vs {c32['sigma'][i]:.5f} ({d:+.1f})")
                L.append(f"| {gd:g} | " + " | ".join(cells) + " |")
            L.append("")


def _summary_fig4(L):
    """Fig. 4 sections."""
    figs4 = [(f"lattice_fig4_L{Ls}.json", "Fig. 4", Ls) for Ls in (32, 64, 128)]
    figs4.append(("lattice_fig4lr_L32.json", "Fig. 4, reading loading+recovery", 32))
    for f4name, title, Ls in figs4:
        f4 = _load(f4name)
        if f4:
            base = next((r for r in f4["table"] if r["variant"] == "psi1=0,psi2=0"), None)
            L += [f"## {title}, L = {Ls} (HB window {f4['window']})", "",
                  "The 'n0 (1+psi1-psi2)' column scales the lattice's own constant-parameter exponent n0 "
                  "(the psi1 = psi2 = 0 row) instead of 1/2: for G0 in the loading only, the model is exactly "
                  "the constant-G0 model at rate G0 gammadot, so n = n0 (1 + psi1) if that curve is HB.", "",
                  "| variant | predicted (1+psi1-psi2)/2 | free HB n | (n - pred)/err | n0 (1+psi1-psi2) | "
                  "(n - that)/err | slope vs G0 gd tau (calibrated) | slope vs gd (calibrated) | sigma_y (free) "
                  "| monotonic |", "|---|---|---|---|---|---|---|---|---|---|"]
            for r in f4["table"]:
                r = {k: (float(v) if v in ("nan", "inf", "-inf") else v) for k, v in r.items()}
                dev = r.get("deviation_in_err", float("nan"))
                scaled = scaled_dev = float("nan")
                if base is not None and r is not base and r["variant"] != "psi1=0,psi2=0":
                    k = 2 * r["predicted_n"]
                    scaled = base["n"] * k
                    scaled_dev = (r["n"] - scaled) / math.hypot(r["n_err"], base["n_err"] * k)
                L.append(f"| {r['variant']} | {r['predicted_n']:.3f} | {r['n']:.3f} +- {r['n_err']:.3f} | "
                         f"{dev if isinstance(dev, str) else f'{dev:+.1f}'} | {scaled:.3f} | {scaled_dev:+.1f} | "
                         f"{r.get('slope_vs_G0_gd_tau', float('nan')):.3f} +- {r.get('slope_vs_G0_gd_tau_err', float('nan')):.3f} | "
                         f"{r.get('slope_vs_gd', float('nan')):.3f} +- {r.get('slope_vs_gd_err', float('nan')):.3f} | "
                         f"{r['sigma_y']:.5f} | {r.get('monotonic', '')} |")
            L.append("")


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("what", choices=["bench", "dt", "reference", "fig3", "fig4", "fig4lr", "point", "all", "summary",
                                      "fs"])
    p.add_argument("--L", type=int, default=None)
    p.add_argument("--strain", type=float, default=4.0)
    p.add_argument("--discard", type=float, default=1.0)
    p.add_argument("--gammadot", type=float, default=0.01)
    p.add_argument("--gamma-c", type=float, default=0.01)
    p.add_argument("--workers", type=int, default=1, help="processes for independent sweeps")
    a = p.parse_args(argv)
    if a.what == "bench":
        bench()
    elif a.what == "dt":
        dt_study()
    elif a.what == "reference":
        reference()
    elif a.what == "fig3":
        figure3(os.path.join(RESULTS, "lattice_fig3"), L=a.L or 32, strain=a.strain, discard=a.discard)
    elif a.what in ("fig4", "fig4lr"):
        L = a.L or 32
        f3 = os.path.join(RESULTS, f"lattice_fig3_L{L}.json")
        base = cal = None
        if os.path.exists(f3):
            with open(f3) as fh:
                d = json.load(fh)
            base, cal = fig3_inputs(d)
        pool = None
        if a.workers > 1:
            from concurrent.futures import ProcessPoolExecutor
            pool = ProcessPoolExecutor(a.workers)
        if a.what == "fig4":
            figure4(os.path.join(RESULTS, "lattice_fig4"), L=L, strain=a.strain, discard=a.discard,
                    base_curve=base, calibration=cal, pool=pool)
        else:   # the third G0 reading: G0(gammadot) in the drive and the recovery criterion, not the thresholds
            figure4(os.path.join(RESULTS, "lattice_fig4lr"), L=L, strain=a.strain, discard=a.discard,
                    readings=("loading+recovery",), psi2s=(), base_curve=base, calibration=cal, pool=pool)
    elif a.what == "fs":
        finite_size(L=a.L or 64, strain=a.strain, discard=a.discard)
    elif a.what == "summary":
        summary()
    elif a.what == "all":
        all_figures(RESULTS, workers=a.workers, strain=a.strain, discard=a.discard)
    elif a.what == "point":
        point(L=a.L or 128, gammadot=a.gammadot, strain=a.strain, discard=a.discard, gamma_c=a.gamma_c)


if __name__ == "__main__":
    main()
