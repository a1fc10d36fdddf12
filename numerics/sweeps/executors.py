"""Running sweep tasks on the user's pool: the one pool convention (:mod:`alys.core.pool`).

:func:`runner` turns what a user passes as ``pool=`` into one interface: ``run(fn, items)``
takes an iterator of ``(task, payload)`` and yields ``(task, outcome)`` as tasks finish.

- ``None``: in this process, one task after the other;
- an object with ``.submit`` (``concurrent.futures`` executors, dask's
  ``client.get_executor()`` or ``Client`` itself, ``mpi4py.futures.MPIPoolExecutor``): a few
  tasks in flight per worker, each result handed back the moment it is done;
- an object with ``.map``, or any callable with ``map``'s signature (``multiprocessing.Pool``,
  ``schwimmbad``): results in input order.

Items are drawn lazily, so a task is claimed in the store only just before it is
handed to a worker. A worker that dies or a future that raises gives a failed outcome
for its task (:func:`.worker.failed`), never an exception out of the sweep; queued
tasks are cancelled when the sweep stops early.
"""
from __future__ import annotations

from typing import Any, Optional

from alys.core.pool import IN_FLIGHT, POLL_S, Pool, as_pool, pool_keyword, workers_of

from .worker import failed

__all__ = ["runner", "workers_of", "IN_FLIGHT", "POLL_S"]


class _Runner:
    """A :class:`alys.core.pool.Pool` whose failing tasks give failed outcomes."""

    def __init__(self, pool: Pool):
        self.pool = pool
        self.name = pool.name

    def run(self, fn, items):
        """``(task, outcome)`` pairs as tasks finish; a failure is a :func:`.worker.failed` outcome."""
        return self.pool.run(fn, items, on_error=failed)


def runner(pool: Any = None, window: Optional[int] = None, name: str = "pool", *, map: Any = None) -> _Runner:
    """The runner of ``pool``.

    Parameters
    ----------
    pool : None, callable, or object with ``.submit`` or ``.map``
        See the module docstring (:func:`alys.core.pool.as_pool`).
    window : int, optional
        Tasks in flight on a submit-style executor (default two per worker).
    name : str
        The keyword named in the error message.
    map : deprecated
        The earlier name of ``pool`` (a ``DeprecationWarning``; removed in the next version).

    Returns
    -------
    object
        With ``run(fn, items)`` and ``name`` (``"serial"``, ``"submit"`` or ``"map"``).

    Raises
    ------
    InputError
        ``pool`` is none of these.
    """
    if map is not None:
        pool, name = pool_keyword(pool, map, "map", "runner"), "map"
    return _Runner(as_pool(pool, window, name=name))
