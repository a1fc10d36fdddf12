"""The package layers: what each import loads, and an import graph that never runs back up.

Layers (a module imports only modules of its own layer or below), read from the folders::

    L0  alys/core/          alys.core.*         (model, results, errors, I/O, progress, limits)
    L1  asymptotics/        alys.asymptotics.*  (the symbolic engine)
    L2  numerics/           alys.numerics.*
    L3  the rest of alys/   alys, alys.cli.*, alys.testing, alys.__main__ (the face and the CLI)

The only arrows that run down to up are none: the CLI sits on top and reads its ranges
and defaults from ``alys.core`` (light modules, no numpy), so it need not import upwards.

The import graph is read from the source (AST), imports inside functions included,
and must be acyclic. An import inside a function is allowed only to defer an optional
or heavy dependency: a third-party module in ``DEFERRABLE``, one of our modules that
pulls one in at import time, the symbolic engine from ``numerics``, or anything from a
CLI command module (its ``run`` imports what the command needs: parsing and ``--help``
must not load the solvers).
"""
from __future__ import annotations

import ast
import json
import os
import pathlib
import subprocess
import sys

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[1]
#: Folder -> import name of the package it holds.
FOLDERS = {"alys": "alys", "asymptotics": "alys.asymptotics", "numerics": "alys.numerics"}
#: Folder (relative to the repository) -> layer.
LAYER_FOLDERS = {"alys/core": 0, "asymptotics": 1, "numerics": 2, "alys": 3}

#: Third-party (or slow standard-library) modules that may be imported inside a function.
DEFERRABLE = {"matplotlib", "numba", "tqdm", "dask", "pyfftw", "pandas", "xarray", "scipy", "sympy",
              "importlib.metadata"}
#: Optional dependencies: a module of ours importing one at top level may itself be deferred.
OPTIONAL = {"matplotlib", "numba", "tqdm", "dask", "pyfftw", "pandas", "xarray"}


def layer(name):
    """Layer number of one of our modules: the first folder of :data:`LAYER_FOLDERS` that holds it."""
    rel = MODULES[name].relative_to(ROOT).as_posix()
    return next(n for folder, n in LAYER_FOLDERS.items() if rel.startswith(folder + "/"))


def _module_name(path):
    parts = list(path.relative_to(ROOT).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join([FOLDERS[parts[0]], *parts[1:]])


def _modules():
    out = {}
    for folder in FOLDERS:
        for path in sorted((ROOT / folder).rglob("*.py")):
            out[_module_name(path)] = path
    return out


MODULES = _modules()


def _is_package(name):
    return MODULES[name].name == "__init__.py"


def _resolve(importer, node):
    """Absolute names an import statement refers to (submodules where ``from P import M`` is one)."""
    if isinstance(node, ast.Import):
        return [a.name for a in node.names]
    if node.level:
        base = importer if _is_package(importer) else importer.rpartition(".")[0]
        for _ in range(node.level - 1):
            base = base.rpartition(".")[0]
        base = f"{base}.{node.module}" if node.module else base
    else:
        base = node.module
    names = []
    for alias in node.names:
        full = f"{base}.{alias.name}"
        names.append(full if full in MODULES else base)
    return names


def _imports(name):
    """``(target, deferred, lineno)`` for every import in module ``name``."""
    tree = ast.parse(MODULES[name].read_text(encoding="utf-8"), filename=str(MODULES[name]))
    deferred_nodes = set()
    for fn in ast.walk(tree):
        if isinstance(fn, (ast.FunctionDef, ast.AsyncFunctionDef, ast.Lambda)):
            deferred_nodes.update(id(n) for n in ast.walk(fn) if isinstance(n, (ast.Import, ast.ImportFrom)))
    out = []
    for node in ast.walk(tree):
        if isinstance(node, (ast.Import, ast.ImportFrom)):
            for target in _resolve(name, node):
                out.append((target, id(node) in deferred_nodes, node.lineno))
    return out


IMPORTS = {name: _imports(name) for name in MODULES}


def _ours(target):
    """The module of ours that ``target`` names (the nearest existing parent), or None."""
    while target and target not in MODULES:
        if target.split(".")[0] != "alys":
            return None
        target = target.rpartition(".")[0]
    return target or None


def _top_level_closure(name, seen=None):
    """Every module (ours and third-party) loaded at import time by ``name`` and its parent packages."""
    seen = set() if seen is None else seen
    chain = name.split(".")
    for k in range(1, len(chain) + 1):
        mod = ".".join(chain[:k])
        if mod in seen or mod not in MODULES:
            continue
        seen.add(mod)
        for target, deferred, _ in IMPORTS[mod]:
            if deferred:
                continue
            ours = _ours(target)
            if ours is None:
                seen.add(target)
            else:
                _top_level_closure(ours, seen)
    return seen


def _top(target):
    return target.split(".")[0]


def _side(name):
    """``core``, ``asymptotics``, ``numerics`` or the top, for one of our modules."""
    return {0: "core", 1: "asymptotics", 2: "numerics", 3: "top"}[layer(name)]


def _deferral_allowed(importer, target):
    if importer.startswith("alys.cli."):
        return True  # a command imports what it needs when it runs, not at parse time
    ours = _ours(target)
    if ours is None:  # third-party or standard library
        return _top(target) in DEFERRABLE or target in DEFERRABLE
    if _side(ours) == "asymptotics" and _side(importer) == "numerics":
        return True  # the symbolic engine, for the few numerics paths that need it
    loads = {_top(m) for m in _top_level_closure(ours)}
    return bool(loads & (OPTIONAL | {"sympy", "scipy"}))


def test_every_module_is_assigned_a_layer():
    assert {"alys", "alys.cli", "alys.core.errors", "alys.asymptotics", "alys.numerics"} <= set(MODULES)
    assert {layer(name) for name in MODULES} == {0, 1, 2, 3}


def test_no_module_imports_a_higher_layer():
    bad = []
    for name, imports in IMPORTS.items():
        for target, _, line in imports:
            ours = _ours(target)
            if ours is not None and layer(ours) > layer(name):
                bad.append(f"{MODULES[name].relative_to(ROOT)}:{line}: L{layer(name)} {name} "
                           f"imports L{layer(ours)} {ours}")
    assert not bad, "\n".join(bad)


def test_function_level_imports_only_defer_optional_or_heavy_dependencies():
    bad = []
    for name, imports in IMPORTS.items():
        for target, deferred, line in imports:
            if deferred and not _deferral_allowed(name, target):
                bad.append(f"{MODULES[name].relative_to(ROOT)}:{line}: {name} imports {target} inside a function")
    assert not bad, "\n".join(bad)


def _cycles(graph):
    """Strongly connected components with more than one module (Tarjan), or a self-import."""
    index, low, stack, on, out = {}, {}, [], set(), []

    def visit(v):
        index[v] = low[v] = len(index)
        stack.append(v)
        on.add(v)
        for w in graph.get(v, ()):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on.discard(w)
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1 or v in graph.get(v, ()):
                out.append(sorted(comp))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return out


def _graph():
    graph = {}
    for name, imports in IMPORTS.items():
        targets = {_ours(t) for t, _, _ in imports} - {None, name}
        graph[name] = sorted(targets)
    return graph


def test_cycle_finder_sees_a_cycle():
    assert _cycles({"a": ["b"], "b": ["c"], "c": ["a"], "d": ["a"]}) == [["a", "b", "c"]]
    assert _cycles({"a": ["b"], "b": []}) == []


def test_import_graph_is_acyclic():
    cycles = _cycles(_graph())
    assert not cycles, "import cycles:\n" + "\n".join(" <-> ".join(c) for c in cycles)


# --- what an import actually loads (fresh interpreters) ---------------------------------------

def _loaded_after(statement):
    code = f"import json, sys\n{statement}\nprint(json.dumps(sorted(sys.modules)))"
    env = {**os.environ, "PYTHONPATH": str(ROOT) + os.pathsep + os.environ.get("PYTHONPATH", "")}
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env,
                         cwd=str(ROOT), timeout=120)
    assert out.returncode == 0, out.stderr
    return set(json.loads(out.stdout.strip().splitlines()[-1]))


def _under(modules, *prefixes):
    return sorted(m for m in modules if any(m == p or m.startswith(p + ".") for p in prefixes))


ENGINE = "alys.asymptotics"


@pytest.mark.parametrize("statement", ["import alys.core.model", "import alys.asymptotics.model"])
def test_model_loads_no_solver_and_no_symbolic_engine(statement):
    loaded = _loaded_after(statement)
    assert _under(loaded, "alys.numerics") == []
    engine = [m for m in _under(loaded, ENGINE) if m not in ("alys.asymptotics", "alys.asymptotics.model")]
    assert engine == []


def test_import_alys_is_cheap():
    loaded = _loaded_after("import alys")
    assert _under(loaded, "alys.numerics", "alys.asymptotics", "numpy", "scipy", "sympy", "mpmath") == []
    assert _under(loaded, "alys") == ["alys"]
    assert {m.split(".")[0] for m in loaded} & {"numerics", "asymptotics"} == set()


def test_cli_parsing_loads_no_library():
    loaded = _loaded_after("import alys.cli; alys.cli.build_parser().parse_args(['fit', 'x.csv'])")
    assert _under(loaded, "alys.numerics", "alys.asymptotics", "numpy", "scipy", "sympy", "mpmath",
                  "alys.core.model", "importlib.metadata") == []


@pytest.mark.parametrize("statement", [
    "import alys.numerics.fitting.data, alys.numerics.fitting.hb",                    # alys fit
    "import alys.core.model, alys.numerics.meanfield.flow",                           # alys flowcurve
    "import alys.numerics.lattice.engine",                                       # alys lattice
])
def test_commands_without_symbolic_work_load_no_engine(statement):
    assert _under(_loaded_after(statement), ENGINE) in ([], ["alys.asymptotics", "alys.asymptotics.model"])


def test_public_names_resolve():
    import alys
    assert sorted(alys.__all__) == alys.__all__
    missing = [n for n in alys.__all__ if getattr(alys, n, None) is None]
    assert not missing
    for name in ("Model", "expand", "steady_state", "flow_curve", "fit_hb", "window_scan", "fit_model",
                 "LatticeModel", "verify", "InputError", "SolverError", "__version__"):
        assert name in alys.__all__
    assert issubclass(alys.InputError, ValueError)
    assert isinstance(alys.__version__, str)
    with pytest.raises(AttributeError):
        alys.no_such_name


@pytest.mark.parametrize("statement, unneeded", [
    # alys fit: a Herschel-Bulkley fit needs no symbolic algebra (the model fit, --model, does)
    ("import alys.numerics.fitting.data, alys.numerics.fitting.hb", ["sympy", "scipy.integrate"]),
    # alys flowcurve (exact method): the BVP solver's scipy.integrate only when it is asked for
    ("import alys.core.model, alys.numerics.meanfield.flow", ["scipy.integrate", "scipy.optimize"]),
])
def test_start_up_loads_only_what_the_command_needs(statement, unneeded):
    loaded = _loaded_after(statement)
    assert [m for m in unneeded if m in loaded] == []
