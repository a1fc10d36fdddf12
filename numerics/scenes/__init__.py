"""Scenes: one study in a small TOML file, what is asked rather than how to compute it.

``run_scene(path_or_dict)`` reads and checks a scene (:mod:`.spec`: ``[model]`` as the CLI
options, ``[protocol]`` with ``kind``, the grid, ``observables``, ``rtol``, optional
``method``) and runs it (:mod:`.run`); without ``method`` each point comes from the cheapest
method whose error estimate meets ``rtol`` (:mod:`numerics.meanfield.auto`).
"""
from .run import SceneResult, run_scene
from .spec import Scene, load_scene

__all__ = ["run_scene", "SceneResult", "load_scene", "Scene"]
