"""alys.core.progress: the one meaning of ``progress=`` (reporter), the stderr bar (tqdm
optional), and ``get_map`` kept for earlier code over the one pool convention."""
from __future__ import annotations

import io
import sys
from concurrent.futures import ThreadPoolExecutor

import warnings

import pytest

from alys.core.errors import InputError
from alys.core.progress import _Bar, get_map, legacy_callback, progress, reporter


def _square(x):
    return x * x


def test_plain_bar_draws_after_the_delay_and_ends_the_line():
    stream = io.StringIO()
    with progress(4, "run", delay=0.0, stream=stream) as bar:
        for _ in range(4):
            bar.update()
    text = stream.getvalue()
    assert text.startswith("\rrun [") and "100.0%" in text and text.endswith("\n")
    assert "#" * 30 in text


def test_plain_bar_is_silent_before_the_delay():
    stream = io.StringIO()
    with progress(4, "run", delay=3600.0, stream=stream) as bar:
        bar.update(4)
    assert bar.n == 4 and stream.getvalue() == ""


def test_disabled_bar_never_draws(monkeypatch):
    stream = io.StringIO()
    monkeypatch.setattr(sys, "stderr", stream)
    with progress(2, "run", enabled=False, delay=0.0) as bar:
        bar.update(2)
    assert stream.getvalue() == ""


def test_bar_never_exceeds_100_percent():
    stream = io.StringIO()
    bar = _Bar(2, "x", delay=0.0, stream=stream)
    bar.update(5)
    bar.close()
    assert "100.0%" in stream.getvalue() and "250" not in stream.getvalue()


def test_without_tqdm_falls_back_to_the_plain_bar(monkeypatch):
    monkeypatch.setitem(sys.modules, "tqdm", None)  # import tqdm now raises ImportError
    monkeypatch.setitem(sys.modules, "tqdm.auto", None)
    assert isinstance(progress(3), _Bar)


def test_with_tqdm_uses_it():
    tqdm = pytest.importorskip("tqdm")
    bar = progress(3, delay=3600.0)
    assert isinstance(bar, tqdm.tqdm)
    bar.close()


def test_get_map_default_is_builtin_map():
    assert get_map() is map
    assert list(get_map(None)(_square, [1, 2, 3])) == [1, 4, 9]


def test_get_map_takes_an_executor():
    with ThreadPoolExecutor(2) as pool:
        assert list(get_map(pool)(_square, range(5))) == [0, 1, 4, 9, 16]


def test_get_map_takes_a_map_like_callable():
    calls = []

    def my_map(fn, items):
        calls.append(fn)
        return [fn(x) for x in items]
    assert get_map(my_map)(_square, [3]) == [9] and calls == [_square]


def test_get_map_prefers_the_map_method():
    class Pool:
        def map(self, fn, items):
            return ["pool"] * len(list(items))

        def __call__(self, *a):  # pragma: no cover - must not be used
            raise AssertionError
    assert get_map(Pool())(_square, [1, 2]) == ["pool", "pool"]


@pytest.mark.parametrize("bad", [3, "map", object()])
def test_get_map_rejects_what_cannot_map(bad):
    """Rejects a pool that cannot map accepted (one-line InputError naming pool=)."""
    with pytest.raises(InputError, match="pool must be") as info:
        get_map(bad)
    assert "\n" not in str(info.value)


# ----------------------------------------------------------------------------- progress=: one meaning

def test_reporter_true_draws_a_bar(monkeypatch):
    """Rejects progress=True drawing nothing once the delay has passed."""
    stream = io.StringIO()
    with reporter(True, 2, "job", delay=0.0, stream=stream) as r:
        r.update()
        r.update()
    assert r.n == 2 and "job [" in stream.getvalue() and stream.getvalue().endswith("\n")


@pytest.mark.parametrize("off", [False, None])
def test_reporter_false_and_none_are_silent(off, monkeypatch):
    """Rejects progress=False or None writing anything."""
    stream = io.StringIO()
    monkeypatch.setattr(sys, "stderr", stream)
    with reporter(off, 3, "job", delay=0.0) as r:
        r.update(3)
    assert r.n == 3 and stream.getvalue() == ""


def test_reporter_calls_a_callable_with_done_and_total():
    """Rejects a callable called with anything but (done, total) after every unit."""
    seen = []
    with reporter(lambda done, total: seen.append((done, total)), 3) as r:
        r.update()
        r.update(2)
    assert seen == [(1, 3), (3, 3)]


@pytest.mark.parametrize("bad", ["yes", 1, 0.5, [1]])
def test_reporter_refuses_what_is_no_progress(bad):
    """Rejects progress= values that are neither a bool, None nor a callable (1 is not True)."""
    with pytest.raises(InputError, match="progress must be True, False or a callable"):
        reporter(bad, 1)


def test_legacy_callback_tells_one_argument_callables():
    """Rejects mistaking a (done, total) callable for the earlier one-argument kind, or the reverse."""
    with pytest.warns(DeprecationWarning, match="progress"):
        assert legacy_callback(lambda row: None, "the row", "f") is not None
    with pytest.warns(DeprecationWarning):
        assert legacy_callback([].append, "the row", "f") is not None
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        for new in (lambda done, total: None, lambda *a: None, print, True, False, None):
            assert legacy_callback(new, "the row", "f") is None
