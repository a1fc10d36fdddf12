"""``alys verify``: every predicted exponent beside its measured value.

Modules (each imports only those above it)::

    table     rows (typed by kind), the verdict rule, VerifyResult and its table/CSV/JSON
    lattice   lattice sweeps and the three ways of reading an exponent off lattice curves
    checks    the kinds of check (MeanFieldCheck, LatticeCheck, CollapseCheck, CalibratedCheck)
    catalog   CHECKS, the one declared list, and select(quick, lattice)
    store     ResumeStore: finished rows of an interrupted run
    figures   the PNG figures (matplotlib)
    run       verify(), worker_pool(), write_outputs()
    agreement closed forms against the exact solver (Richardson extrapolation)
"""
from .catalog import CHECKS, select
from .checks import CalibratedCheck, Check, CollapseCheck, Grid, LatticeCheck, MeanFieldCheck
from .run import verify, worker_pool, write_outputs
from .store import ResumeStore
from .table import PASS_SIGMAS, VERDICTS, Row, VerifyResult, passes, verdict

__all__ = ["verify", "VerifyResult", "write_outputs", "worker_pool", "CHECKS", "select", "Check",
           "MeanFieldCheck", "LatticeCheck", "CollapseCheck", "CalibratedCheck", "Grid", "ResumeStore",
           "Row", "passes", "verdict", "VERDICTS", "PASS_SIGMAS"]
