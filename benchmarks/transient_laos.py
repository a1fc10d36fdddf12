"""LAOS periodic orbits: shooting with Anderson acceleration against plain period stepping.

Run ``python -m benchmarks.transient_laos``; writes ``benchmarks/results/transient_laos.md``.

Every case is the orbit at ``omega = 1`` from ``steady:0.01`` with the defaults of
:func:`alys.numerics.transient.laos` (``rtol = 1e-9``, ``tol = 1e-7``). "Before" is the period
stepping that was there: the same loop with the acceleration and the resolution guard
switched off (``PLAIN_PERIODS`` and ``UNDERSHOOT_TOL`` set to infinity), capped at
``PERIODS_CAP`` periods. Wall times are single runs on a shared machine: noisy; the
period counts are not.
"""
from __future__ import annotations

import math
import sys
import time
from contextlib import contextmanager

import alys
from alys.core.model import Dirac, Discrete, Model
from alys.core.result import SolverError
from alys.numerics.transient import oscillatory

PERIODS_CAP = 30

CASES = [
    ("HL", Model(alpha=0.3), 0.5),
    ("partial (dirac:0.3)", Model(alpha=0.2, residual=Dirac(0.3)), 0.5),
    ("disorder (1@0.3, 2@0.7)", Model(alpha=0.5, thresholds=Discrete([1, 2], [0.3, 0.7])), 0.5),
    ("disorder (1@0.3, 2@0.7)", Model(alpha=0.5, thresholds=Discrete([1, 2], [0.3, 0.7])), 1.5),
]


@contextmanager
def _period_stepping():
    saved = oscillatory.PLAIN_PERIODS, oscillatory.UNDERSHOOT_TOL
    oscillatory.PLAIN_PERIODS, oscillatory.UNDERSHOOT_TOL = math.inf, math.inf
    try:
        yield
    finally:
        oscillatory.PLAIN_PERIODS, oscillatory.UNDERSHOOT_TOL = saved


def _run(model, gamma0, plain):
    started = time.perf_counter()
    try:
        if plain:
            with _period_stepping():
                r = oscillatory.laos(model, gamma0, 1.0, periods_max=PERIODS_CAP)
        else:
            r = oscillatory.laos(model, gamma0, 1.0, periods_max=PERIODS_CAP)
        outcome = (f"{r['periods']} ({r['shooting_iterations']} accelerated)", f"{r['periodicity_residual']:.1e}",
                   f"G1' = {r['G1_storage']:.6f}, G1'' = {r['G1_loss']:.6f}")
    except SolverError as e:
        diag = e.diagnostics
        why = str(e).split(" (")[0].split(":")[1].strip()
        res = diag.get("relative_residual")
        outcome = (f"fails at {diag.get('periods', '?')}", "-" if res is None or not math.isfinite(res)
                   else f"{res:.1e}", why)
    return outcome, time.perf_counter() - started


def main(argv=None):
    rows = []
    for name, model, gamma0 in CASES:
        for label, plain in (("before: period stepping", True), ("after: Anderson shooting", False)):
            (periods, residual, what), wall = _run(model, gamma0, plain)
            rows.append(f"| {name} | {gamma0} | {label} | {periods} | {residual} | {wall:.0f} | {what} |")
            print(rows[-1], flush=True)
    text = "\n".join([
        "# LAOS periodic orbits: Anderson shooting against period stepping",
        "",
        f"alys {alys.__version__}; omega = 1, initial steady:0.01, rtol 1e-9, tol 1e-7, cap {PERIODS_CAP} "
        "periods; `python -m benchmarks.transient_laos`. Single runs on a shared 2-core machine (wall "
        "times noisy, period counts not).",
        "",
        "| model | gamma0 | solver | periods | periodicity residual | wall (s) | result |",
        "|---|---|---|---|---|---|---|",
        *rows,
        "",
        "The disorder orbit at gamma0 = 0.5 arrests: D decays algebraically (D_max per period ~ 1/k), so no",
        "orbit with D > 0 exists and stepping only approaches the elastic one (G1' = g0, G1'' = 0). Period",
        "stepping crawls (residual ~1/k) until the upstream layer D tau/|Sigma| is thinner than the finest",
        "element, P and then D turn negative and the time step underflows (at period ~40 with the CLI's",
        "rtol 1e-8); the new solver stops at the first unresolved period with a SolverError that says so.",
        "",
    ])
    from alys.core.io import atomic_write
    atomic_write("benchmarks/results/transient_laos.md", text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
