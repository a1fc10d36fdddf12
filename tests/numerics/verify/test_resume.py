"""Resuming ``verify``: the SQLite resume store, reuse, interruption, versions, progress and pools.

Every test here runs stand-in checks (``stand_in_check`` in tests/conftest.py, no
solver): a row costs microseconds, so the resume logic is tested without the real
quick verify (that one runs once, in test_verify.py).
"""
import json
import sqlite3
import warnings
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, replace

import pytest

from alys.core.errors import InputError
from alys.numerics import verify as V
from alys.numerics.verify import catalog
from alys.numerics.verify.store import LEGACY_NAME, PARTIAL_NAME
from alys.numerics.verify.table import MeanFieldRow

#: Cases measured, in order (the stand-ins run in this process with ``pool=None``).
CALLS = []


@pytest.fixture(scope="module")
def counted(stand_in_check):
    """A stand-in check that appends its case to :data:`CALLS` when measured."""

    @dataclass(frozen=True)
    class Counted(stand_in_check):
        measured: float = 0.5

        def measure(self, curves=None):
            CALLS.append(self.case)
            return MeanFieldRow.build(self, predicted=0.5, measured=self.measured, error=0.01, error_fit=0.01,
                                      error_window=0.0, window=self.window, wall_s=0.0)

    return Counted


@pytest.fixture
def calls():
    CALLS.clear()
    yield CALLS
    CALLS.clear()


@pytest.fixture
def three(counted):
    """Three stand-in rows, the last one failing."""
    return [counted("1/2", f"row {i}", measured=m, quick=True) for i, m in enumerate((0.5, 0.51, 0.6))]


def test_resume_reuses_every_finished_row(tmp_path, three, calls):
    """Rejects a rerun that recomputes a stored row, or reads back anything but what was filed."""
    first = V.verify(checks=three, out=str(tmp_path))
    assert calls == [c.case for c in three] and first.reused == 0
    assert (tmp_path / PARTIAL_NAME).is_file()
    calls.clear()
    again = V.verify(checks=three, out=str(tmp_path))
    assert calls == [] and again.reused == 3
    assert [dict(r) for r in again.rows] == [dict(r) for r in first.rows]
    assert [r.provenance() for r in again.rows] == [r.provenance() for r in first.rows]
    assert [r["pass"] for r in again.rows] == [True, True, False]


def test_an_interrupted_run_resumes_with_its_finished_rows(tmp_path, three, calls):
    """Rejects losing the rows finished before an interrupt, or recomputing them after."""
    def interrupt_after_two(row):
        if len(calls) == 2:
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        V.verify(checks=three, out=str(tmp_path), on_row=interrupt_after_two)
    with V.ResumeStore(tmp_path) as store:
        assert len(store) == 2
    calls.clear()
    result = V.verify(checks=three, out=str(tmp_path))
    assert result.reused == 2 and calls == [three[2].case]
    assert [r["case"] for r in result.rows] == [c.case for c in three]


def test_another_version_or_other_parameters_are_not_reused(tmp_path, three, calls):
    """Rejects reusing a row of another package version, or of a check whose parameters changed."""
    V.verify(checks=three, out=V.ResumeStore(tmp_path, version="1.0"))
    calls.clear()
    other = V.verify(checks=three, out=V.ResumeStore(tmp_path, version="1.1"))
    assert other.reused == 0 and calls == [c.case for c in three]
    calls.clear()
    changed = [replace(three[0], measured=0.52)] + three[1:]
    result = V.verify(checks=changed, out=V.ResumeStore(tmp_path, version="1.1"))
    assert result.reused == 2 and calls == [changed[0].case]
    assert result.rows[0]["measured"] == 0.52
    calls.clear()
    assert V.verify(checks=three, out=V.ResumeStore(tmp_path, version="1.0")).reused == 3 and calls == []


def test_the_store_file_is_sqlite_of_json_rows(tmp_path, three, calls):
    """Rejects a store that pickles, or whose rows are not the rows' own JSON records."""
    V.verify(checks=three, out=str(tmp_path))
    db = sqlite3.connect(tmp_path / PARTIAL_NAME)
    rows = db.execute("SELECT type, record, version FROM rows").fetchall()
    db.close()
    assert len(rows) == 3
    for kind, record, version in rows:
        assert kind == "MeanFieldRow" and json.loads(record)["type"] == kind and version


def test_the_json_file_of_an_earlier_version_is_refused_in_one_line(tmp_path):
    """Rejects silently reusing or overwriting the earlier JSON resume file."""
    (tmp_path / LEGACY_NAME).write_text('{"format": "alys-verify-partial/1", "rows": {}}')
    with pytest.raises(InputError) as info:
        V.ResumeStore(tmp_path)
    message = str(info.value)
    assert "\n" not in message and LEGACY_NAME in message and "delete it to start over" in message
    assert not (tmp_path / PARTIAL_NAME).exists()


@pytest.mark.parametrize("damage, match", [
    ("UPDATE rows SET record = '{not json'", "malformed JSON"),
    ("UPDATE rows SET type = 'NoSuchRow'", "not a verify row of a known type"),
    ("UPDATE rows SET record = '{\"type\": \"MeanFieldRow\"}'", "does not rebuild"),
])
def test_a_damaged_row_is_refused_in_one_line(tmp_path, three, calls, damage, match):
    """Rejects a traceback, or a silent recompute, on a row the store did not write."""
    V.verify(checks=three, out=str(tmp_path))
    db = sqlite3.connect(tmp_path / PARTIAL_NAME)
    db.execute(damage)
    db.commit()
    db.close()
    with pytest.raises(InputError, match=match) as info:
        V.verify(checks=three, out=str(tmp_path))
    assert "\n" not in str(info.value) and PARTIAL_NAME in str(info.value)


@pytest.mark.parametrize("make", ["text", "sweep store", "foreign sqlite"])
def test_a_file_that_is_not_a_verify_store_is_refused_and_left_untouched(tmp_path, make):
    """Rejects writing into (or reading rows from) a file that is not a verify resume store."""
    path = tmp_path / PARTIAL_NAME
    if make == "text":
        path.write_text("not a store\n" * 20)
    elif make == "sweep store":
        from alys.numerics.sweeps import ResultsStore
        ResultsStore(path).close()
    else:
        with sqlite3.connect(path) as db:
            db.execute("CREATE TABLE rows (key TEXT)")
    before = path.read_bytes()
    with pytest.raises(InputError, match="left untouched") as info:
        V.ResumeStore(tmp_path)
    assert "\n" not in str(info.value)
    if make == "sweep store":
        assert "sweep results store" in str(info.value)
    assert path.read_bytes() == before


def test_clear_deletes_the_store(tmp_path, three, calls):
    """Rejects a finished run that leaves its resume file behind."""
    store = V.ResumeStore(tmp_path)
    V.verify(checks=three, out=store)
    assert len(store) == 3
    store.clear()
    assert not any(p.name.startswith("verify.partial") for p in tmp_path.iterdir())


# ----------------------------------------------------------------------------- progress= and pool=

def test_progress_is_done_and_total(tmp_path, three, calls):
    """Rejects a progress callable that is not called (done, total) once per row, reused rows included."""
    seen, rows = [], []
    V.verify(checks=three[:2], out=str(tmp_path))
    V.verify(checks=three, out=str(tmp_path), progress=lambda done, total: seen.append((done, total)),
             on_row=rows.append)
    assert seen == [(1, 3), (2, 3), (3, 3)]
    assert [r["case"] for r in rows] == [c.case for c in three]


def test_a_one_argument_progress_callable_still_gets_rows_with_a_warning(three, calls):
    """Rejects breaking callers of the earlier per-row progress callable without a warning."""
    rows = []
    with pytest.warns(DeprecationWarning, match="progress"):
        V.verify(checks=three, progress=rows.append)
    assert [r["case"] for r in rows] == [c.case for c in three]


def test_progress_true_draws_and_a_bad_progress_is_refused(three, calls, capsys, monkeypatch):
    """Rejects progress=True drawing nothing, and an unusable progress= accepted."""
    import alys.core.progress as P
    monkeypatch.setattr(P, "_bar", lambda total, desc, delay, stream: P._Bar(total, desc, 0.0, stream))
    V.verify(checks=three, progress=True)
    assert "verify [" in capsys.readouterr().err
    with pytest.raises(InputError, match="progress must be"):
        V.verify(checks=three, progress="yes")


@pytest.mark.parametrize("kind", ["map-like", "executor", "object with .map"])
def test_pool_is_a_map_like_callable_an_executor_or_has_map(three, calls, kind):
    """Rejects rows out of table order, or a pool that is not used."""
    used = []

    class Mapper:
        def map(self, fn, items):
            used.append(kind)
            return map(fn, items)

    def mapper(fn, items):
        used.append(kind)
        return map(fn, items)

    with ThreadPoolExecutor(2) as executor:
        pool = {"map-like": mapper, "executor": executor, "object with .map": Mapper()}[kind]
        result = V.verify(checks=three, pool=pool)
    assert [r["case"] for r in result.rows] == [c.case for c in three]
    assert [r["pass"] for r in result.rows] == [True, True, False]
    assert used == ([] if kind == "executor" else [kind])


def test_a_bad_pool_is_refused_before_any_work(three, calls):
    """Rejects measuring anything when the pool is unusable."""
    with pytest.raises(InputError, match="pool must be"):
        V.verify(checks=three, pool=42)
    assert calls == []


def test_a_raising_task_stops_the_run_and_keeps_the_finished_rows(tmp_path, counted, calls):
    """Rejects losing the rows filed before a check raised."""
    @dataclass(frozen=True)
    class Broken(counted):
        def measure(self, curves=None):
            raise RuntimeError("broken check")

    todo = [counted("1/2", "fine", quick=True), Broken("1/2", "broken", quick=True)]
    with pytest.raises(RuntimeError, match="broken check"):
        V.verify(checks=todo, out=str(tmp_path))
    with V.ResumeStore(tmp_path) as store:
        assert len(store) == 1


def test_the_catalog_is_used_when_no_checks_are_given(three, calls, monkeypatch, tmp_path):
    """Rejects a resume keyed on anything but the selected checks (here: the catalog's)."""
    monkeypatch.setattr(catalog, "CHECKS", three)
    first = V.verify(quick=True, out=str(tmp_path))
    calls.clear()
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        again = V.verify(quick=True, out=str(tmp_path))
    assert first.reused == 0 and again.reused == 3 and calls == []
