"""Every docstring example of the library runs, under the module's import name (``alys.numerics.*``).

pytest's ``--doctest-modules`` would import ``numerics/...`` under a second name beside
``alys.numerics...`` (two copies of each registry); this collects the modules by name instead.
"""
import doctest
import importlib
import pkgutil

import pytest

import alys

#: Modules whose import needs an optional extra, with that extra's module.
_NEEDS = {"alys.numerics.testing": "hypothesis", "alys.numerics.testing.strategies": "hypothesis",
          "alys.numerics.testing.assertions": "hypothesis"}


def _module_names():
    names = ["alys"]
    for info in pkgutil.walk_packages(alys.__path__, "alys."):
        names.append(info.name)
    for side in ("alys.asymptotics", "alys.numerics"):
        package = importlib.import_module(side)
        names.append(side)
        names.extend(info.name for info in pkgutil.walk_packages(package.__path__, side + "."))
    return sorted(set(names))


MODULES = _module_names()


def test_the_walk_sees_every_side():
    assert {"alys.core.model", "alys.asymptotics.expansion", "alys.numerics.meanfield.exact",
            "alys.cli"} <= set(MODULES)


@pytest.mark.parametrize("name", MODULES)
def test_docstring_examples(name):
    if name in _NEEDS:
        pytest.importorskip(_NEEDS[name])
    module = importlib.import_module(name)
    finder = doctest.DocTestFinder(exclude_empty=True)
    runner = doctest.DocTestRunner(optionflags=doctest.ELLIPSIS | doctest.NORMALIZE_WHITESPACE)
    for test in finder.find(module, name):
        runner.run(test)
    result = runner.summarize(verbose=False)
    assert result.failed == 0, f"{result.failed} of {result.attempted} examples failed in {name}"
