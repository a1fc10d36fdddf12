"""``alys.cli.main``: exit statuses, one-line errors, bug logs, warnings, closed pipes."""
from __future__ import annotations

import os
import subprocess
import sys
import types
import warnings

import pytest

import alys.cli as cli
from alys.cli.common import UsageError, format_table, parse_integer, parse_real
from alys.core.errors import InputError, MissingExtra, SolverError

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))


def _command(name, action):
    """A fake command module ``name`` whose run calls ``action(args)``."""
    mod = types.ModuleType(f"alys.cli.{name}")

    def add(sub):
        p = sub.add_parser(name)
        p.add_argument("--json", action="store_true")
        p.set_defaults(func=action)
    mod.add = add
    return mod


@pytest.fixture
def run_with(monkeypatch, capsys, tmp_path):
    """Run ``main`` with one extra command ``boom`` doing ``action``; returns (status, out, err)."""
    monkeypatch.setenv(cli.LOG_DIR_ENV, str(tmp_path / "logs"))
    monkeypatch.delenv(cli.TRACEBACK_ENV, raising=False)

    def run(action, *extra):
        monkeypatch.setattr(cli, "COMMANDS", cli.COMMANDS + [_command("boom", action)])
        status = cli.main(["boom", *extra])
        out, err = capsys.readouterr()
        return status, out, err
    return run


def _raise(exc):
    def action(args):
        raise exc
    return action


def test_success_returns_zero_and_prints_to_stdout(run_with):
    status, out, err = run_with(lambda args: print("hello"))
    assert (status, out, err) == (0, "hello\n", "")


def test_command_status_is_passed_through(run_with):
    assert run_with(lambda args: 3)[0] == 3


@pytest.mark.parametrize("exc", [InputError("--x must be > 0, got -1"),
                                 InputError("data.csv:3: stress must be > 0\nsecond line"),
                                 MissingExtra("numba", "fast", "backend='numba'"),
                                 ImportError("backend='numba' needs numba: pip install 'alys[fast]'")])
def test_bad_input_is_one_line_and_exit_2(run_with, exc):
    status, out, err = run_with(_raise(exc))
    assert status == 2 and out == ""
    assert err.count("\n") == 1 and err.startswith("alys boom: error: ")
    assert "Traceback" not in err


def test_missing_extra_names_the_pip_hint(run_with):
    err = run_with(_raise(MissingExtra("numba", "fast", "backend='numba'")))[2]
    assert "pip install 'alys[fast]'" in err


def test_missing_file_is_bad_input(run_with, tmp_path):
    missing = str(tmp_path / "nothing.csv")
    status, _, err = run_with(lambda args: open(missing))
    assert status == 2 and missing in err and err.count("\n") == 1


def test_solver_error_exit_3_with_diagnostics(run_with):
    status, _, err = run_with(_raise(SolverError("no convergence", residual=1e-3, iterations=50)))
    assert status == 3
    assert err.count("\n") == 1 and "solver failed" in err
    assert "residual=0.001" in err and "iterations=50" in err


@pytest.mark.parametrize("exc", [ValueError("a bug of ours"), TypeError("bad operand"),
                                 ZeroDivisionError("division by zero"), KeyError("k"),
                                 ImportError("cannot import name 'x' from 'y'"),
                                 OSError("no file involved")])
def test_a_plain_exception_is_a_bug_exit_1_with_a_log(run_with, exc, tmp_path):
    status, out, err = run_with(_raise(exc))
    assert status == 1
    assert err.count("\n") == 1 and "Traceback" not in err
    assert "bug" in err and type(exc).__name__ in err
    logs = os.listdir(tmp_path / "logs")
    assert len(logs) == 1
    path = str(tmp_path / "logs" / logs[0])
    assert path in err
    text = open(path).read()
    assert "Traceback (most recent call last)" in text and "boom" in text
    assert type(exc).__name__ in text


@pytest.mark.parametrize("where", ["flag", "env"])
def test_traceback_on_request(run_with, monkeypatch, tmp_path, where):
    if where == "env":
        monkeypatch.setenv(cli.TRACEBACK_ENV, "1")
    status, _, err = run_with(_raise(ValueError("a bug of ours")), *(["--traceback"] if where == "flag" else []))
    assert status == 1
    assert "Traceback (most recent call last)" in err and "a bug of ours" in err
    assert not (tmp_path / "logs").exists()


def test_flag_before_command_prints_the_traceback(monkeypatch, capsys):
    monkeypatch.setattr(cli, "COMMANDS", cli.COMMANDS + [_command("boom", _raise(ValueError("x")))])
    assert cli.main(["--traceback", "boom"]) == 1
    assert "Traceback (most recent call last)" in capsys.readouterr().err


def test_unwritable_log_folder_still_one_line(run_with, monkeypatch, tmp_path):
    blocker = tmp_path / "file"
    blocker.write_text("")
    monkeypatch.setenv(cli.LOG_DIR_ENV, str(blocker / "logs"))  # a folder inside a file
    status, _, err = run_with(_raise(ValueError("x")))
    assert status == 1 and err.count("\n") == 1 and "--traceback" in err


def test_keyboard_interrupt_exit_130(run_with):
    status, _, err = run_with(_raise(KeyboardInterrupt()))
    assert status == 130 and err == "alys: interrupted\n"


@pytest.mark.parametrize("argv, hint", [
    ([], "see alys --help"),
    (["nope"], "see alys --help"),
    (["flowcurve"], "see alys flowcurve --help"),
    (["fit", "x.csv", "--bogus"], "see alys fit --help"),
    (["flowcurve", "--alpha", "0.3", "--reduced-rate", "1e-3", "--precision", "many"], "see alys flowcurve --help"),
    (["lattice", "--backend", "cuda"], "see alys lattice --help"),
])
def test_usage_errors_are_one_line_exit_2(capsys, argv, hint):
    assert cli.main(argv) == 2
    out, err = capsys.readouterr()
    assert out == "" and err.count("\n") == 1
    assert err.startswith("alys: error: ") and err.rstrip().endswith(hint)


def test_help_and_version_return_0(capsys):
    assert cli.main(["--help"]) == 0
    assert "fit" in capsys.readouterr().out
    assert cli.main(["fit", "--help"]) == 0
    assert "--traceback" in capsys.readouterr().out
    assert cli.main(["--version"]) == 0
    from alys import __version__
    assert capsys.readouterr().out == f"alys {__version__}\n"


def _warn(args):
    warnings.warn("overflow encountered in exp", RuntimeWarning)
    print("done")


def test_runtime_warnings_hidden_by_default(run_with, monkeypatch):
    monkeypatch.setattr(sys, "warnoptions", [])
    with warnings.catch_warnings():
        warnings.simplefilter("always")  # what a user's terminal would otherwise show
        status, out, err = run_with(_warn)
    assert (status, out, err) == (0, "done\n", "")


def test_runtime_warnings_shown_with_flag(run_with, monkeypatch):
    monkeypatch.setattr(sys, "warnoptions", [])
    with warnings.catch_warnings(record=True) as seen:
        warnings.simplefilter("always")
        status = run_with(_warn, "--warnings")[0]
    assert status == 0
    assert any(issubclass(w.category, RuntimeWarning) for w in seen)


def test_explicit_pythonwarnings_filters_stand(run_with, monkeypatch):
    monkeypatch.setattr(sys, "warnoptions", ["always"])
    with warnings.catch_warnings(record=True) as seen:
        warnings.simplefilter("always")
        run_with(_warn)
    assert any(issubclass(w.category, RuntimeWarning) for w in seen)


def test_main_leaves_the_warning_filters_as_they_were(run_with):
    before = list(warnings.filters)
    run_with(_warn)
    assert warnings.filters == before


# --- closed pipes (a real process, stdout a pipe whose reader is gone) ------------------------

def _closed_pipe_run(args):
    """Run ``python args`` with stdout a pipe already closed at the reading end."""
    read, write = os.pipe()
    os.close(read)
    env = {**os.environ, "PYTHONPATH": ROOT + os.pathsep + os.environ.get("PYTHONPATH", "")}
    try:
        proc = subprocess.run([sys.executable, *args], stdout=write, stderr=subprocess.PIPE,
                              text=True, env=env, cwd=ROOT, timeout=120)
    finally:
        os.close(write)
    return proc.returncode, proc.stderr


def test_closed_pipe_help_is_quiet():
    status, err = _closed_pipe_run(["-m", "alys", "fit", "--help"])
    assert err == ""
    assert status in (cli.EXIT_OK, cli.EXIT_PIPE)  # argparse itself ignores a failed help write


#: A program whose command ``many`` prints 200000 lines (for the closed-pipe tests).
MANY_LINES = ("import alys.cli as c, types\n"
              "m = types.ModuleType('alys.cli.many')\n"
              "def run(a):\n"
              "    for i in range(200000): print(i)\n"
              "m.add = lambda sub: sub.add_parser('many').set_defaults(func=run)\n"
              "c.COMMANDS.append(m)\n"
              "raise SystemExit(c.main(['many']))\n")


def test_closed_pipe_long_output_is_quiet():
    code = MANY_LINES
    status, err = _closed_pipe_run(["-c", code])
    assert (status, err) == (cli.EXIT_PIPE, "")


def test_closed_pipe_real_command_is_quiet():
    status, err = _closed_pipe_run(["-m", "alys", "flowcurve", "--alpha", "0.3", "--reduced-rate", "1e-6"])
    assert "Traceback" not in err and err == ""
    assert status == cli.EXIT_PIPE


def test_head_reads_one_line_then_closes():
    env = {**os.environ, "PYTHONPATH": ROOT + os.pathsep + os.environ.get("PYTHONPATH", "")}
    code = MANY_LINES
    proc = subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, env=env, cwd=ROOT)
    assert proc.stdout.readline() == b"0\n"
    proc.stdout.close()
    err = proc.stderr.read().decode()
    assert proc.wait(timeout=120) == cli.EXIT_PIPE
    assert err == ""


# --- shared helpers of the commands (alys.cli.common) -----------------------------------------


def test_format_table_without_rows_is_the_header():
    assert format_table([], ["sample", "n"]) == "sample  n"


@pytest.mark.parametrize("text", ["1_0", "\uff11", "\u0661", "nan", "inf", "1/0", "1e1000000000", "1e999",
                                  "", " ", "0x10", "1,5", "--", "1e", "."])
def test_parse_real_rejects_what_is_not_a_finite_decimal(text):
    with pytest.raises(UsageError, match="--tol"):
        parse_real(text, "--tol")


def test_parse_real_range_message_names_the_interval():
    assert parse_real(" 2.5e-3 ", "--tol", 0, 1, lo_open=True) == 2.5e-3
    with pytest.raises(UsageError, match=r"--tol must be in \(0, 1\], got 0.0"):
        parse_real("0", "--tol", 0, 1, lo_open=True)


@pytest.mark.parametrize("text", ["5.0", "1e3", "\uff15", "1_0", "9" * 30, "", "x"])
def test_parse_integer_rejects_what_is_not_a_plain_whole_number(text):
    with pytest.raises(UsageError, match="--L"):
        parse_integer(text, "--L", 4)
