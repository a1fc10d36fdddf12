"""What runs on a worker: one task from plain data, every failure caught and returned.

:func:`compute` takes and returns JSON-ready dicts, so it travels through any executor
(process pools, dask, mpi4py) and its result goes to the store as it is. It never
raises for a failing task: the error is returned, recorded and retried on request.
"""
from __future__ import annotations

import datetime
import socket
import time
import warnings

from alys.core.io import to_jsonable

import alys.numerics.scenes as scenes

__all__ = ["compute", "failed"]


def now():
    """The time as ISO 8601 UTC text."""
    return datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="milliseconds")


def failed(error, started=None, wall_s=None, host=None):
    """The outcome of a task that failed with ``error`` (an exception or text)."""
    text = f"{type(error).__name__}: {error}" if isinstance(error, BaseException) else str(error)
    return {"status": "failed", "error": " ".join(text.split())[:2000], "points": [], "extras": {},
            "started": started or now(), "ended": now(), "wall_s": wall_s, "host": host or socket.gethostname()}


def compute(payload):
    """Run one task.

    Parameters
    ----------
    payload : dict
        :meth:`alys.numerics.sweeps.grid.Task.payload`: ``scene`` (the task's tables), ``source``, ``key``.

    Returns
    -------
    dict
        ``status`` (``"done"`` or ``"failed"``), ``points``, ``extras``, ``error``,
        ``started``, ``ended``, ``wall_s``, ``host``; JSON-ready.
    """
    started, t0, host = now(), time.perf_counter(), socket.gethostname()
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)      # overflow inside numpy, handled by the solvers
            scene = scenes.load_scene(payload["scene"], source=payload.get("source"))
            points, extras, _ = scenes.run_task(scene)
    except Exception as err:                                     # recorded, never aborts the sweep
        return failed(err, started, time.perf_counter() - t0, host)
    return to_jsonable({"status": "done", "error": None, "points": points, "extras": extras, "started": started,
                        "ended": now(), "wall_s": time.perf_counter() - t0, "host": host})
