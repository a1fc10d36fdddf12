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
``HYPOTHESIS_PROFILE=NAME``; without either the profile is ``ci`` when the environment
variable ``CI`` is set and ``dev`` otherwise.
"""
import os

import pytest
from hypothesis import HealthCheck, settings

settings.register_profile("ci", max_examples=25, deadline=None, derandomize=True,
                          suppress_health_check=[HealthCheck.too_slow])
settings.register_profile("dev", max_examples=200, deadline=None)
settings.register_profile("thorough", max_examples=2000, deadline=None,
                          suppress_health_check=[HealthCheck.too_slow])
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "ci" if os.environ.get("CI") else "dev"))


@pytest.fixture(scope="module")
def private_cache(tmp_path_factory):
    """An empty derivation cache for one test module (``ALYS_CACHE_DIR``)."""
    with pytest.MonkeyPatch.context() as mp:
        mp.setenv("ALYS_CACHE_DIR", str(tmp_path_factory.mktemp("alys-cache")))
        yield
