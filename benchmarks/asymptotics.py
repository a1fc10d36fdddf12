"""Timings of the symbolic expansion (cold, disk-cached, memory-cached) and its agreement
with the exact solver.

Run ``python benchmarks/asymptotics.py [--agreement]`` from the repository root. Cold
timings run in a fresh interpreter with an empty cache directory and include
``import asymptotics``; "disk" runs a fresh interpreter on the filled cache; "memory"
repeats the call in the same process.
"""
from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))

#: name -> (model constructor source, order). Orders: 1 gives sigma_Y, A, C1, C2.
CASES = {
    "HL sigma_Y, A, C1, C2": ("Model('0.3')", 1),
    "HL + O(Sigma) term": ("Model('0.3')", 2),
    "partial Dirac(0.3)": ("Model('0.2', residual=Dirac('0.3'))", 1),
    "partial Dirac(0.3) + O(Sigma)": ("Model('0.2', residual=Dirac('0.3'))", 2),
    "two thresholds": ("Model('0.5', thresholds=Discrete([1, 2], ['0.5', '0.5']))", 1),
    "two thresholds + O(Sigma)": ("Model('0.5', thresholds=Discrete([1, 2], ['0.5', '0.5']))", 2),
    "uniform residual": ("Model('0.25', residual=Uniform('-0.5', '0.5'))", 1),
    "uniform thresholds (quadrature)": ("Model('0.3', thresholds=Uniform(1, 2))", 1),
    "HL critical": ("Model('0.5')", 2),
    "HL above": ("Model('1')", 2),
}

_SNIPPET = """
import time
t0 = time.perf_counter()
from asymptotics import Model, Dirac, Discrete, Uniform, expand
ex = expand({model}, order={order})
t1 = time.perf_counter()
expand({model}, order={order})
print(t1 - t0, time.perf_counter() - t1, ex.cached)
"""


def _run(model, order, cache_dir):
    env = dict(os.environ, ALYS_CACHE_DIR=cache_dir, PYTHONPATH=ROOT)
    code = _SNIPPET.format(model=model, order=order)
    out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True,
                         check=True, cwd=ROOT)
    first, again, cached = out.stdout.split()
    return float(first), float(again), cached == "True"


def timings():
    rows = []
    for name, (model, order) in CASES.items():
        with tempfile.TemporaryDirectory() as cache_dir:
            cold, memory, _ = _run(model, order, cache_dir)
            disk, _, cached = _run(model, order, cache_dir)
        rows.append({"case": name, "order": order, "cold_s": cold, "disk_s": disk, "memory_s": memory,
                     "disk_hit": cached})
    return rows


def agreement_table(dps=40, points=8):
    from asymptotics import Dirac, Discrete, Model, expand
    from asymptotics.check import measure
    from asymptotics.coefficients import critical_alpha
    models = {
        "HL alpha=0.3": Model("0.3"),
        "partial Dirac(0.3) alpha=0.2": Model("0.2", residual=Dirac("0.3")),
        "two thresholds alpha=0.5": Model("0.5", thresholds=Discrete([1, 2], ["0.5", "0.5"])),
        "HL critical": Model("0.5"),
        "partial Dirac(0.3) critical": Model("1", residual=Dirac("0.3")),
        "two thresholds critical": Model("1", thresholds=Discrete([1, 2], ["0.5", "0.5"])),
        "HL above alpha=1": Model("1"),
    }
    rows = []
    for name, model in models.items():
        if name.endswith("critical"):
            model = model.replace(alpha=critical_alpha(model))
        t0 = time.perf_counter()
        for coef, (closed, measured, err) in measure(expand(model, order=2), dps=dps, points=points).items():
            rows.append({"model": name, "coefficient": coef, "closed": float(closed),
                         "rel_error": float(abs(closed - measured) / abs(measured)),
                         "extrapolation_error": float(err / abs(measured))})
        rows[-1]["check_s"] = time.perf_counter() - t0
    return rows


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--agreement", action="store_true", help="also compare with the exact solver")
    p.add_argument("--json", action="store_true")
    args = p.parse_args(argv)
    out = {"timings": timings()}
    if args.agreement:
        out["agreement"] = agreement_table()
    if args.json:
        print(json.dumps(out, indent=1))
        return
    print(f"{'case':34s} {'order':>5s} {'cold [s]':>9s} {'disk [s]':>9s} {'memory [s]':>11s}")
    for r in out["timings"]:
        print(f"{r['case']:34s} {r['order']:5d} {r['cold_s']:9.2f} {r['disk_s']:9.3f} {r['memory_s']:11.5f}"
              + ("" if r["disk_hit"] else "  (disk miss)"))
    if args.agreement:
        print(f"\n{'model':32s} {'coefficient':12s} {'closed form':>22s} {'rel. error':>10s} {'extrap.':>9s}")
        for r in out["agreement"]:
            print(f"{r['model']:32s} {r['coefficient']:12s} {r['closed']:22.16g} {r['rel_error']:10.1e} "
                  f"{r['extrapolation_error']:9.1e}")


if __name__ == "__main__":
    main()
