"""alys.core.progress: the stderr bar (tqdm optional) and ``get_map`` over injected pools."""
from __future__ import annotations

import io
import sys
from concurrent.futures import ThreadPoolExecutor

import pytest

from alys.core.progress import _Bar, get_map, progress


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
    with pytest.raises(TypeError, match="pool must be"):
        get_map(bad)
