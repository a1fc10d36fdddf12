"""Parameter sweeps past one machine, through a results store that loses nothing.

``sweep(scene, store, pool=None)`` runs the grid of a scene (every list-valued ``[model]``
or ``[lattice]`` key, one task per combination) on the user's pool (the one pool
convention of :mod:`alys.core.pool`: None, a ``concurrent.futures`` executor, or anything
with ``.map`` or ``.submit``, such as dask's ``client.get_executor()`` or
``mpi4py.futures``), writing each result to a :class:`ResultsStore` (one SQLite file per
study, an :class:`alys.core.store.Store`) in its own transaction. A rerun skips
what is done; a killed sweep resumes with nothing lost and nothing computed twice.

Modules: :mod:`.grid` (tasks and their parameter hash), :mod:`.store` (the SQLite store),
:mod:`.views` (rows, CSV/JSON exports, flow-curve views), :mod:`.executors` (the pool, failures as outcomes),
:mod:`.worker` (one task from plain data), :mod:`.run` (the driver and its progress).
"""
from .grid import Task, tasks
from .run import Progress, SweepResult, sweep
from .store import SCHEMA_VERSION, ResultsStore
from .views import StoredFlowCurve

__all__ = ["sweep", "SweepResult", "ResultsStore", "StoredFlowCurve", "Task", "tasks", "Progress",
           "SCHEMA_VERSION"]
