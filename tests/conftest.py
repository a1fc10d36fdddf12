"""Shared pytest setup: hypothesis profiles.

Profiles
--------
ci
    Few examples, no deadline (shared 2-core runners have noisy timing) and
    ``derandomize=True`` so a CI run is reproducible.
dev
    More examples, random, for local exploration.
thorough
    Many examples (2000; tests that set their own smaller ``max_examples`` get 20 times
    theirs), random, no deadline: for release checks, e.g.
    ``python -m pytest tests/properties --hypothesis-profile=thorough``.

Select one with ``--hypothesis-profile=NAME`` (hypothesis' pytest plugin) or
``HYPOTHESIS_PROFILE=NAME``; without either the profile is ``ci``, on every machine, so
that the suite a developer runs is the one CI runs (``dev`` and ``thorough`` are asked for).

Shared helpers
--------------
``private_cache``
    An empty derivation cache for one test module.
``stand_in_check`` (and :func:`stand_in_check_class`)
    The base of the ``alys verify`` stand-in checks that need no solver.
``flow_files``
    A small flow curve (:data:`CURVE_RATES`, :data:`CURVE_STRESS`) and the files of the
    data-import and ``alys fit`` tests.
"""
import functools
import os

import pytest
from hypothesis import HealthCheck, settings

settings.register_profile("ci", max_examples=25, deadline=None, derandomize=True,
                          suppress_health_check=[HealthCheck.too_slow])
settings.register_profile("dev", max_examples=200, deadline=None)
settings.register_profile("thorough", max_examples=2000, deadline=None,
                          suppress_health_check=[HealthCheck.too_slow])
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "ci"))


@pytest.fixture(scope="module")
def private_cache(tmp_path_factory):
    """An empty derivation cache for one test module (``ALYS_CACHE_DIR``)."""
    with pytest.MonkeyPatch.context() as mp:
        mp.setenv("ALYS_CACHE_DIR", str(tmp_path_factory.mktemp("alys-cache")))
        yield


@functools.cache
def stand_in_check_class():
    """The base of the stand-in ``alys verify`` checks: no solver, predicts 1/2 over ``(1e-3, 1e-2)``.

    A subclass (a frozen dataclass) adds its fields, which are its ``parameters()``, and
    says how to ``measure``. Built at the first call, since ``alys.numerics.verify`` loads the
    symbolic engine; a subprocess gets it with ``from conftest import stand_in_check_class``
    (this folder on its path).
    """
    from dataclasses import dataclass, fields

    from alys.numerics.verify import Check

    @dataclass(frozen=True)
    class StandInCheck(Check):
        method = "exact"

        @property
        def window(self):
            return (1e-3, 1e-2)

        def predicted(self):
            return 0.5

        def parameters(self):
            common = {f.name for f in fields(Check)}
            return {f.name: getattr(self, f.name) for f in fields(self) if f.name not in common}

    return StandInCheck


@pytest.fixture(scope="session")
def stand_in_check():
    """:func:`stand_in_check_class`."""
    return stand_in_check_class()


#: The small flow curve of the data-import tests: rates in 1/s and stresses in Pa.
CURVE_RATES = (0.01, 0.1, 1.0, 10.0, 100.0)
CURVE_STRESS = (10.3, 10.9, 12.9, 19.5, 41.0)


class FlowFiles:
    """Flow-curve files in one folder: the curve :data:`CURVE_RATES`, :data:`CURVE_STRESS` in layouts.

    ``rates`` and ``stress`` are lists (fresh for each test).
    """

    def __init__(self, folder):
        self.folder = folder
        self.rates, self.stress = list(CURVE_RATES), list(CURVE_STRESS)

    def write(self, text, name="curve.csv"):
        """Write ``text`` to ``name`` in the folder; returns the path (str)."""
        path = self.folder / name
        path.write_text(text)
        return str(path)

    def table(self, header, sep=",", rates=None, stress=None, fmt="{}"):
        """The text of a two-column table under ``header`` (default: the small curve)."""
        rates = self.rates if rates is None else rates
        stress = self.stress if stress is None else stress
        lines = [header] + [sep.join([fmt.format(x), fmt.format(y)]) for x, y in zip(rates, stress)]
        return "\n".join(lines) + "\n"

    def updown(self, name="curve.csv"):
        """A file of the curve swept up then down (the way down 2 % higher); returns its path."""
        rates = self.rates + self.rates[-2::-1]
        stress = self.stress + [y * 1.02 for y in self.stress[-2::-1]]
        return self.write(self.table("shear_rate,stress", rates=rates, stress=stress), name)


@pytest.fixture
def flow_files(tmp_path):
    """A :class:`FlowFiles` writing into this test's ``tmp_path``."""
    return FlowFiles(tmp_path)
