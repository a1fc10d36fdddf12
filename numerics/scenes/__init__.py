"""Scenes: one study in a small TOML file, what is asked rather than how to compute it.

``run_scene(path_or_dict)`` reads and checks a scene (:mod:`.spec`: ``[model]`` as the CLI
options, ``[protocol]`` with ``kind``, the grid, ``observables``, ``rtol``, optional
``method``; a ``[lattice]`` table for the lattice, :mod:`.lattice`) and runs it (:mod:`.run`);
without ``method`` each point comes from the cheapest method whose error estimate meets
``rtol`` (:mod:`alys.numerics.meanfield.auto`), or from the lattice when an observable needs
space or fluctuations. The transient kinds (``startup``, ``creep``, ``relaxation``,
``saos``, ``laos``) run one protocol of eq. (1) with :mod:`alys.numerics.transient`, its
arguments as protocol keys, keeping the arrays asked for in ``observables``
(:func:`.run.transient_record`). List-valued keys make a grid of tasks
(:meth:`Scene.expand`), which :func:`alys.numerics.sweeps.sweep` runs on workers through a
results store.
"""
from .run import SceneResult, TransientRun, run_scene, run_task, transient_record
from .spec import Scene, load_scene

__all__ = ["run_scene", "run_task", "SceneResult", "TransientRun", "transient_record", "load_scene", "Scene"]
