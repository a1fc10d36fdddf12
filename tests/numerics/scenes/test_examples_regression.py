"""Every example scene gives, bit for bit, what the code at 103dad1 gave (before scene kinds
became registered classes): its tasks and store keys, its result, curves and provenance,
and the text and JSON of ``alys run``.

The snapshots were written by ``record_examples.py`` (in this folder) at 103dad1; the test
runs the same function on the code under test. It rejects any change in the last bit of a
number, in a dtype, in a key or its order, in a task's parameters or store key (an old
store would no longer be reused), or in a line of the CLI's output. Wall-clock times are
left out. The figure scenes run at a tiny size (the full-size tasks are compared too).
"""
from __future__ import annotations

import importlib.util
import json
import pathlib

import pytest

HERE = pathlib.Path(__file__).resolve().parent
STORED = json.loads((HERE / "data" / "examples_103dad1.json").read_text())["examples"]


def recorder():
    spec = importlib.util.spec_from_file_location("alys_record_examples", HERE / "record_examples.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


RECORD = recorder()


def test_every_example_is_recorded():
    assert sorted(STORED) == RECORD.names()


@pytest.mark.parametrize("name", sorted(STORED))
def test_example_is_bitwise_the_old_code(name):
    old = STORED[name]
    new = json.loads(json.dumps(RECORD.snapshot(name)))
    assert new.keys() == old.keys()
    for part in old:                          # one part at a time: the failure names it
        assert new[part] == old[part], part
