"""Running the checks: :func:`verify`, its worker pool, and the output files.

Work is spread over a ``pool`` as independent tasks: one per mean-field check and one
per lock-step batch of lattice curves (``lattice.curve_groups``). A lattice check is
measured in this process as soon as its curves are in. Every finished row goes to the resume store at once, so an interrupted
run loses only the tasks in flight.

Worker processes end with their parent: :func:`worker_pool` starts each worker with a
watchdog thread that exits the worker as soon as its parent process is gone (even after
SIGKILL, which no handler sees), and on any exception of the parent, a
KeyboardInterrupt from Ctrl-C or SIGTERM included, cancels the queued tasks and
terminates the workers.
"""
from __future__ import annotations

import io
import os
import signal
import threading
import time
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from contextlib import contextmanager

from alys.core.io import atomic_write
from alys.core.progress import get_map
from alys.core.result import make_provenance

from .catalog import select
from .figures import figures
from .lattice import curve_groups, curve_seeds, sweep_group
from .store import ResumeStore
from .table import PASS_SIGMAS, VerifyResult

__all__ = ["verify", "worker_pool", "write_outputs"]

#: Seconds between two checks of the watchdog of a worker.
WATCH_INTERVAL = 0.5


def verify(quick=False, lattice=True, pool=None, progress=None, out=None, checks=None):
    """Run every check; returns a :class:`~numerics.verify.table.VerifyResult`.

    Parameters
    ----------
    quick : bool
        The reduced set that runs in well under 30 s.
    lattice : bool
        Include the lattice rows (a few minutes on 2 cores at the default sizes).
    pool : Executor or map-like, optional
        Runs the tasks in parallel: a ``concurrent.futures.Executor`` (tasks are
        collected as they finish), or any map-like callable or object with ``.map``
        (see ``alys.core.progress.get_map``). Default: in this process.
    progress : callable, optional
        Called with each finished row (reused rows included), in the order they finish.
    out : str or ResumeStore, optional
        Resume store (or its file or folder): rows found there for the same check
        definition and package version are reused, and every new row is filed there.
    checks : sequence of Check, optional
        The checks to select from (default ``alys.numerics.verify.catalog.CHECKS``).

    Returns
    -------
    VerifyResult
        ``rows`` in table order, ``ok``, ``strict_ok``, ``wall_s``, ``reused``.
    """
    t0 = time.perf_counter()
    todo = select(quick, lattice, checks)
    store = out if isinstance(out, ResumeStore) or out is None else ResumeStore(out)
    seeds = curve_seeds([k for c in todo for k in c.curves()])
    keys = [None if store is None else store.key(c, [seeds[k].spawn_key for k in c.curves()]) for c in todo]
    rows = [None] * len(todo)

    def finish(i, row, new=True):
        rows[i] = row
        if new and store is not None:
            store.put(keys[i], row)
        if progress is not None:
            progress(row)

    for i, key in enumerate(keys):
        found = None if store is None else store.get(key)
        if found is not None:
            finish(i, found, new=False)
    reused = sum(r is not None for r in rows)
    _measure_pending(todo, rows, seeds, pool, finish)
    mean_ok = all(r["pass"] for r in rows if r.kind == "mean-field")
    result = VerifyResult(rows=rows, ok=mean_ok, strict_ok=mean_ok and all(r["pass"] for r in rows),
                          wall_s=time.perf_counter() - t0, reused=reused)
    lattice_seeds = sorted({k.settings.seed for c in todo for k in c.curves()})
    result._provenance = make_provenance(
        {"quick": quick, "lattice": lattice, "checks": [c.case for c in todo]}, "verify", tol=PASS_SIGMAS,
        seed=lattice_seeds[0] if len(lattice_seeds) == 1 else (lattice_seeds or None),
        pass_rule=f"PASS: |measured - predicted| <= {PASS_SIGMAS:g} error and |measured - alternative| > "
                  f"{PASS_SIGMAS:g} error; INCONCLUSIVE: within {PASS_SIGMAS:g} error of both; FAIL otherwise",
        error="hypot(fit covariance, drift over sub-windows of >= 5 points)")
    return result


def _measure(check):
    return check.measure()


def _call(task):
    fn, *args = task
    return fn(*args)


def _measure_pending(todo, rows, seeds, pool, finish):
    """Measure the checks without a row: standalone ones as tasks, lattice ones from swept curves."""
    pending = [i for i, r in enumerate(rows) if r is None]
    lattice = [i for i in pending if todo[i].curves()]
    needed = list(dict.fromkeys(k for i in lattice for k in todo[i].curves()))
    tasks = [("row", i, (_measure, todo[i])) for i in pending if not todo[i].curves()]
    tasks += [("curves", g, (sweep_group, g, [seeds[k] for k in g])) for g in curve_groups(needed)]
    curves = {}
    for (what, ref, _), value in _completed(pool, tasks):
        if what == "row":
            finish(ref, value)
            continue
        curves.update(zip(ref, value))
        for i in lattice:
            if rows[i] is None and all(k in curves for k in todo[i].curves()):
                finish(i, todo[i].measure(curves))


def _completed(pool, tasks):
    """``(task, result)`` pairs, as they finish on an Executor, else in order through ``get_map(pool)``."""
    if not hasattr(pool, "submit"):
        yield from zip(tasks, get_map(pool)(_call, [t[2] for t in tasks]))
        return
    futures = {pool.submit(_call, t[2]): t for t in tasks}
    try:
        todo = set(futures)
        while todo:
            done, todo = wait(todo, return_when=FIRST_COMPLETED)
            for f in [f for f in futures if f in done]:      # submission order within a batch
                yield futures[f], f.result()
    finally:
        for f in futures:
            f.cancel()


def _watch_parent():
    """Pool initializer: exit this worker once its parent is gone; leave Ctrl-C to the parent.

    SIGTERM gets its default action back: a handler inherited from the parent would turn
    ``terminate()`` into an exception that the pool's worker loop catches and survives.
    """
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_DFL)
    parent = os.getppid()

    def watch():
        while os.getppid() == parent:
            time.sleep(WATCH_INTERVAL)
        os._exit(1)

    threading.Thread(target=watch, name="alys-parent-watchdog", daemon=True).start()


@contextmanager
def worker_pool(workers):
    """A process pool whose workers never outlive this process (None for ``workers <= 1``).

    Each worker runs a watchdog thread that exits it within ``WATCH_INTERVAL`` s of its
    parent's death, whatever killed the parent. If the ``with`` block raises (Ctrl-C,
    SIGTERM turned into an exception, an error), queued tasks are cancelled and the
    workers are terminated at once, not left to finish their tasks.
    """
    if workers <= 1:
        yield None
        return
    pool = ProcessPoolExecutor(workers, initializer=_watch_parent)
    try:
        yield pool
    except BaseException:
        _terminate(pool)
        raise
    pool.shutdown(wait=True)


def _terminate(pool):
    # ProcessPoolExecutor has no public way to stop running workers before Python 3.14
    # (terminate_workers); its process table is read before shutdown clears it.
    processes = list((getattr(pool, "_processes", None) or {}).values())
    pool.shutdown(wait=False, cancel_futures=True)
    for p in processes:
        p.terminate()
    for p in processes:
        p.join(5)
        if p.is_alive():
            p.kill()
            p.join(1)


def write_outputs(result, out):
    """Write ``verify.json``, ``verify.csv``, ``verify.md`` and the figures (with matplotlib) to ``out``.

    Returns
    -------
    written : list of str
        Paths written.
    note : str or None
        Why the figures were skipped.
    """
    os.makedirs(out, exist_ok=True)
    atomic_write(os.path.join(out, "verify.json"), result.to_json())
    result.to_csv(os.path.join(out, "verify.csv"))
    atomic_write(os.path.join(out, "verify.md"), result.markdown() + "\n")
    written = [os.path.join(out, name) for name in ("verify.json", "verify.csv", "verify.md")]
    try:
        drawn = figures(result)
    except ImportError:
        return written, "matplotlib not installed: figures skipped (pip install 'alys[plot]')"
    for name, data in drawn:
        buf = io.BytesIO()
        data.savefig(buf, format="png", dpi=110)
        written.append(atomic_write(os.path.join(out, name), buf.getvalue(), mode="wb"))
    return written, None
