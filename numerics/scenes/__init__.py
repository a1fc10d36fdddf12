"""Scenes: one study in a small TOML file, what is asked rather than how to compute it.

``run_scene(path_or_dict)`` reads and checks a scene (:mod:`.spec`: ``[model]`` as the CLI
options, ``[protocol]`` with ``kind``, the grid, ``observables``, ``rtol``, optional
``method``; a ``[lattice]`` table for the lattice, :mod:`.lattice`) and runs it (:mod:`.run`).
Each ``kind`` is a class registered in :data:`KINDS` (:mod:`.registry`; the contract of a
kind: :mod:`.base`): ``flow_curve`` (:mod:`.meanfield`; without ``method`` each point comes
from the cheapest method whose error estimate meets ``rtol``, or from the lattice when an
observable needs space or fluctuations, :class:`.lattice.LatticeFlowCurve`), ``steady_state``
(:mod:`.steady_state`), and the transient protocols of eq. (1) ``startup``, ``creep``,
``relaxation``, ``saos``, ``laos`` (:mod:`.transient` and a module each), their arguments as
protocol keys, keeping the arrays asked for in ``observables`` (:func:`transient_record`).
List-valued keys make a grid of tasks (:meth:`Scene.expand`), which
:func:`alys.numerics.sweeps.sweep` runs on workers through a results store.
"""
from .base import Scene
from .registry import KINDS, register
from .result import SceneResult, TransientRun
from .run import run_scene, run_task
from .spec import load_scene
from .transient import transient_record

__all__ = ["run_scene", "run_task", "SceneResult", "TransientRun", "transient_record", "load_scene", "Scene",
           "KINDS", "register"]
