"""The README's examples run and print what the README shows.

Rejects: a Python example that raises or prints something else than its shown output
(run as a doctest), a console example whose command fails or whose output differs, and
a README past 150 lines or without its two commands first.
"""
import doctest
import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
README = (ROOT / "README.md").read_text(encoding="utf-8")


def _blocks(lang):
    return re.findall(rf"^```{lang}\n(.*?)^```$", README, flags=re.S | re.M)


def test_the_readme_is_short_and_opens_with_its_two_commands():
    assert len(README.splitlines()) <= 150
    first = _blocks("bash")[0].strip().splitlines()
    assert first[0].startswith("pip install . && alys verify") and "pytest" in first[1]


def test_python_examples(monkeypatch):
    """The blocks run in order in one session, from the repository's root, as a reader would."""
    pytest.importorskip("pandas")
    monkeypatch.chdir(ROOT)
    session = {}
    runner = doctest.DocTestRunner(optionflags=doctest.NORMALIZE_WHITESPACE | doctest.ELLIPSIS)
    for k, block in enumerate(_blocks("python")):
        test = doctest.DocTestParser().get_doctest(block, session, f"README block {k}", "README.md", 0)
        runner.run(test, clear_globs=False)
        session.update(test.globs)        # a DocTest runs on a copy of the names it is given
    assert runner.summarize(verbose=False).failed == 0


@pytest.mark.parametrize("block", _blocks("console"))
def test_console_examples(block):
    lines = block.strip().splitlines()
    command = lines[0].removeprefix("$ ").split()
    assert command[0] == "alys"
    env = {**os.environ, "PYTHONPATH": str(ROOT) + os.pathsep + os.environ.get("PYTHONPATH", "")}
    out = subprocess.run([sys.executable, "-m", "alys", *command[1:]], capture_output=True, text=True,
                         cwd=ROOT, env=env, timeout=120)
    assert out.returncode == 0, out.stderr
    assert [ln.split() for ln in out.stdout.strip().splitlines()] == [ln.split() for ln in lines[1:]]
