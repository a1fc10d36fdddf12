"""Nothing read from a file or a user's string is ever executed (issue 11).

An AST scan of every module of alys/, asymptotics/ and numerics/: it fails on an import
of pickle (or its relatives), a call of the builtins ``eval``, ``exec`` or ``compile``,
any call of ``sympify``, ``parse_expr`` or ``sympy.S(...)`` (all of which run Python on
text), and ``allow_pickle=True``. ``obj.eval(x)`` (a fit's model curve) is a method and
not flagged.

ALLOWED lists ``(path, name)`` exceptions with the reason each is safe; it is empty:
prefer removing a use to adding one.
"""
import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = ("alys", "asymptotics", "numerics")  # folders

BANNED_MODULES = {"pickle", "cPickle", "_pickle", "dill", "cloudpickle", "marshal", "shelve", "joblib"}
BANNED_BUILTINS = {"eval", "exec", "compile", "__import__"}
BANNED_ANYWHERE = {"sympify", "parse_expr", "read_pickle", "unsafe_load"}

#: (path relative to the repository, name) -> why it is safe. Keep it empty if you can.
ALLOWED = {}


def _modules():
    for package in PACKAGES:
        yield from sorted((ROOT / package).rglob("*.py"))


def _findings(path):
    tree = ast.parse(path.read_text(encoding="utf-8"), filename=str(path))
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            for alias in node.names:
                if alias.name.split(".")[0] in BANNED_MODULES:
                    yield node.lineno, f"import {alias.name}"
        elif isinstance(node, ast.ImportFrom):
            if (node.module or "").split(".")[0] in BANNED_MODULES:
                yield node.lineno, f"from {node.module} import"
            for alias in node.names:
                if alias.name in BANNED_ANYWHERE:
                    yield node.lineno, f"import of {alias.name}"
        elif isinstance(node, ast.Call):
            func = node.func
            if isinstance(func, ast.Name) and func.id in BANNED_BUILTINS | BANNED_ANYWHERE:
                yield node.lineno, f"{func.id}("
            elif isinstance(func, ast.Attribute) and (func.attr in BANNED_ANYWHERE or func.attr == "S"):
                yield node.lineno, f".{func.attr}("
            for kw in node.keywords:
                if kw.arg == "allow_pickle" and not (isinstance(kw.value, ast.Constant) and kw.value.value is False):
                    yield node.lineno, "allow_pickle not False"


def test_the_scan_sees_every_package():
    found = {p.relative_to(ROOT).parts[0] for p in _modules()}
    assert found == set(PACKAGES)


def test_the_scan_catches_what_it_bans(tmp_path):
    bad = tmp_path / "bad.py"
    bad.write_text("import pickle\nimport sympy as sp\nx = sp.sympify(s)\ny = eval(s)\n"
                   "from sympy.parsing.sympy_parser import parse_expr\nz = np.load(f, allow_pickle=True)\n"
                   "w = sp.S('1')\nfit.eval(x)\n")
    got = [what for _, what in _findings(bad)]
    assert got.count("import pickle") == 1 and ".sympify(" in got and "eval(" in got
    assert "import of parse_expr" in got and "allow_pickle not False" in got and ".S(" in got
    assert ".eval(" not in got


@pytest.mark.parametrize("path", list(_modules()), ids=lambda p: str(p.relative_to(ROOT)))
def test_no_code_execution_of_untrusted_text(path):
    rel = str(path.relative_to(ROOT))
    bad = [f"{rel}:{line}: {what}" for line, what in _findings(path)
           if (rel, what.strip(".(")) not in ALLOWED]
    assert not bad, "code that can run text as Python:\n" + "\n".join(bad)
