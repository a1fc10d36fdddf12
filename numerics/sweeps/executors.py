"""Running tasks on the executors users already have.

:func:`runner` turns what a user passes as ``map=`` into one interface: ``run(fn, items)``
takes an iterator of ``(task, payload)`` and yields ``(task, outcome)`` as tasks finish.

- ``None``: the built-in ``map``, in this process, one task after the other;
- an object with ``.submit`` (``concurrent.futures`` executors, dask's
  ``client.get_executor()`` or ``Client`` itself, ``mpi4py.futures.MPIPoolExecutor``): a few
  tasks in flight per worker, each result handed back the moment it is done;
- an object with ``.map``, or any callable with ``map``'s signature (``multiprocessing.Pool``,
  ``schwimmbad``): results in input order.

Items are drawn lazily, so a task is claimed in the store only just before it is
handed to a worker. A worker that dies or a future that raises gives a failed outcome
for its task, never an exception out of the sweep.
"""
from __future__ import annotations

import builtins
import concurrent.futures as cf
import os
import time

from alys.core.errors import InputError

from .worker import failed

__all__ = ["runner", "workers_of"]

#: Tasks in flight per worker of a submit-style executor.
IN_FLIGHT = 2
#: Seconds between polls of futures that are not ``concurrent.futures`` futures.
POLL_S = 0.05


def workers_of(executor):
    """The number of workers of ``executor`` when it can be told, else ``os.cpu_count()``."""
    n = getattr(executor, "_max_workers", None)
    client = getattr(executor, "_client", None) or (executor if hasattr(executor, "nthreads") else None)
    if n is None and client is not None:
        try:
            n = sum(client.nthreads().values())
        except Exception:                     # a client without workers yet, or not dask's
            n = None
    return max(int(n or os.cpu_count() or 1), 1)


class _Serial:
    name = "serial"

    def run(self, fn, items):
        for task, payload in items:
            yield task, fn(payload)


class _Map:
    name = "map"

    def __init__(self, mapfn):
        self.mapfn = mapfn

    def run(self, fn, items):
        order = []

        def payloads():
            for task, payload in items:
                order.append(task)
                yield payload
        n = 0
        try:
            for outcome in self.mapfn(fn, payloads()):
                yield order[n], outcome
                n += 1
        except Exception as err:              # the map itself broke: its remaining tasks fail
            for task in order[n:]:
                yield task, failed(err)


class _Submit:
    name = "submit"

    def __init__(self, executor, window=None):
        self.executor = executor
        self.window = window or IN_FLIGHT * workers_of(executor)

    def _submit(self, fn, task, payload, pending):
        try:
            pending[self.executor.submit(fn, payload)] = task
        except Exception as err:              # a broken pool refuses new work
            return task, failed(err)
        return None

    def run(self, fn, items):
        pending = {}
        items = iter(items)
        more = True
        while more or pending:
            while more and len(pending) < self.window:
                item = next(items, None)
                if item is None:
                    more = False
                    break
                refused = self._submit(fn, *item, pending)
                if refused is not None:
                    yield refused
            for future in _wait(list(pending)):
                task = pending.pop(future)
                try:
                    outcome = future.result()
                except Exception as err:      # the worker died or the result could not travel
                    outcome = failed(err)
                yield task, outcome


def _wait(futures):
    """Some finished futures (blocks until at least one is, when there are any)."""
    if not futures:
        return []
    if all(isinstance(f, cf.Future) for f in futures):
        done, _ = cf.wait(futures, return_when=cf.FIRST_COMPLETED)
        return [f for f in futures if f in done]
    while True:
        done = [f for f in futures if f.done()]
        if done:
            return done
        time.sleep(POLL_S)


def runner(map=None, window=None):
    """The runner of ``map``.

    Parameters
    ----------
    map : None, callable, or object with ``.submit`` or ``.map``
        See the module docstring.
    window : int, optional
        Tasks in flight on a submit-style executor (default two per worker).

    Returns
    -------
    object
        With ``run(fn, items)`` and ``name`` (``"serial"``, ``"submit"`` or ``"map"``).

    Raises
    ------
    InputError
        ``map`` is none of these.
    """
    if map is None or map is builtins.map:
        return _Serial()
    if callable(getattr(map, "submit", None)):
        return _Submit(map, window)
    if callable(getattr(map, "map", None)):
        return _Map(map.map)
    if callable(map):
        return _Map(map)
    raise InputError(f"map must be None, a map-like callable, or an executor with .submit or .map, got {map!r}")
