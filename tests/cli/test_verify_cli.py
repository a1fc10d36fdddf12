"""``alys verify`` on the command line: exit status, output files, bad --out, resuming, signals."""
import json
import os
import signal
import subprocess
import sys
import textwrap
import time
from dataclasses import dataclass

import pytest

from alys import cli
from alys.numerics import verify as V
from alys.numerics.verify import catalog, checks
from alys.numerics.verify.table import MeanFieldRow

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))


def test_a_wrong_prediction_fails_the_exit_status(tmp_path, monkeypatch, capsys):
    real = checks.predicted_exponent

    def off_by_a_bit(model):
        n, ex = real(model)
        return n + 0.01, ex

    monkeypatch.setattr(checks, "predicted_exponent", off_by_a_bit)
    status = cli.main(["verify", "--quick", "--no-lattice", "--workers", "1", "--out", str(tmp_path), "--json"])
    assert status == 1
    payload = json.loads(capsys.readouterr().out)
    assert not payload["ok"] and not any(r["pass"] for r in payload["rows"])


def test_cli_writes_json_and_csv(tmp_path, capsys):
    status = cli.main(["verify", "--quick", "--no-lattice", "--workers", "1", "--out", str(tmp_path)])
    assert status == 0
    text = capsys.readouterr().out
    assert "PASS" in text and "FAIL" not in text and "INCONCLUSIVE" not in text
    payload = json.loads((tmp_path / "verify.json").read_text())
    assert {"rows", "ok", "provenance"} <= set(payload)
    row = payload["rows"][0]
    for key in ("prediction", "predicted", "measured", "error", "method", "pass", "window", "alternative",
                "verdict"):
        assert key in row
    assert all(r["verdict"] == "PASS" and r["pass"] for r in payload["rows"])
    assert "| verdict |" in (tmp_path / "verify.md").read_text().splitlines()[0]
    assert row["provenance"]["parameters"]["model"]["alpha"] == "3/10"
    lines = (tmp_path / "verify.csv").read_text().splitlines()
    header = [line for line in lines if line.startswith("#")]
    assert len(header) == 1 and header[0].startswith("# provenance {")
    prov = json.loads(header[0][len("# provenance "):])
    assert {"version", "parameters", "method", "tol", "seed"} <= set(prov)
    csv = [line for line in lines if not line.startswith("#")]
    assert csv[0].startswith("prediction,case,predicted,measured,error")
    assert len(csv) == 1 + len(payload["rows"])
    assert not any(p.name.startswith("verify.partial") for p in tmp_path.iterdir())     # the resume store is gone


@pytest.fixture
def no_work(monkeypatch):
    def fail(*args, **kwargs):
        raise AssertionError("verify started")
    monkeypatch.setattr(V, "verify", fail)


@pytest.mark.parametrize("where", ["file", "under a file"])
def test_out_that_is_not_a_writable_folder_exits_2_before_any_work(tmp_path, capsys, no_work, where):
    target = tmp_path / "taken"
    target.write_text("not a folder")
    out = target if where == "file" else target / "sub"
    assert cli.main(["verify", "--quick", "--no-lattice", "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--out" in err[0]
    assert target.read_text() == "not a folder"


@pytest.mark.parametrize("value", ["0", "-1", "1.5", "two"])
def test_workers_must_be_a_whole_number_at_least_1(value, capsys, no_work):
    try:
        status = cli.main(["verify", "--workers", value])
    except SystemExit as exit_:             # argparse's own exit
        status = exit_.code
    assert status == 2 and "--workers" in capsys.readouterr().err


@pytest.fixture
def stand_ins(stand_in_check, monkeypatch):
    """The catalog replaced by three quick stand-in checks (no solver); yields the cases measured."""
    measured = []

    @dataclass(frozen=True)
    class Quick(stand_in_check):
        def measure(self, curves=None):
            measured.append(self.case)
            return MeanFieldRow.build(self, predicted=0.5, measured=0.5, error=0.01, error_fit=0.01,
                                      error_window=0.0, window=self.window, wall_s=0.0)

    monkeypatch.setattr(catalog, "CHECKS", [Quick("1/2", f"stand-in {i}", quick=True) for i in range(3)])
    return measured


def test_a_rerun_says_how_many_rows_it_reused(tmp_path, capsys, stand_ins):
    """Rejects a rerun that recomputes the rows of the interrupted run, or does not say it reused them."""
    def stop_after_two(row):
        if len(stand_ins) == 2:
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        V.verify(quick=True, lattice=False, out=str(tmp_path), on_row=stop_after_two)
    stand_ins.clear()
    assert cli.main(["verify", "--quick", "--no-lattice", "--workers", "1", "--out", str(tmp_path)]) == 0
    captured = capsys.readouterr()
    assert "2 finished rows" in captured.err and "2 reused" in captured.out
    assert stand_ins == ["stand-in 2"]
    assert not (tmp_path / "verify.partial.sqlite").exists()


def test_an_earlier_json_resume_file_exits_2_in_one_line(tmp_path, capsys, no_work):
    """Rejects a traceback, or a run that ignores the earlier resume file."""
    (tmp_path / "verify.partial.json").write_text("{}")
    assert cli.main(["verify", "--quick", "--no-lattice", "--out", str(tmp_path)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "verify.partial.json" in err[0] and "delete it" in err[0]


def test_a_damaged_resume_store_exits_2_in_one_line(tmp_path, capsys, stand_ins):
    """Rejects a traceback on a resume store whose rows were damaged."""
    import sqlite3
    V.verify(quick=True, out=str(tmp_path))
    with sqlite3.connect(tmp_path / "verify.partial.sqlite") as db:
        db.execute("UPDATE rows SET record = 'garbage'")
    assert cli.main(["verify", "--quick", "--no-lattice", "--workers", "1", "--out", str(tmp_path)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert "Traceback" not in "".join(err) and "holds 3 finished rows" in err[0]
    assert len(err) == 2 and "verify.partial.sqlite" in err[1] and "malformed JSON" in err[1]
    assert "delete it to start over" in err[1]


# ----------------------------------------------------------------------------- worker processes

SLOW_CHECK = '''
import os, time
from dataclasses import dataclass
from conftest import stand_in_check_class

@dataclass(frozen=True)
class SlowCheck(stand_in_check_class()):
    """Writes worker-PID into ``marker`` and sleeps: a task that is still running."""
    marker: str = ""

    def measure(self, curves=None):
        open(os.path.join(self.marker, "worker-%d" % os.getpid()), "w").close()
        time.sleep(120)
'''

RUNNER = '''
import sys
from alys.numerics.verify import catalog
from slowcheck import SlowCheck
catalog.CHECKS[:] = [SlowCheck("1/2", "slow %d" % i, marker=sys.argv[1], quick=True) for i in range(2)]
from alys.cli import main
sys.exit(main(["verify", "--quick", "--no-lattice", "--workers", "2", "--out", sys.argv[2]]))
'''


def _alive(pid):
    try:
        with open(f"/proc/{pid}/stat") as fh:
            return fh.read().rsplit(")", 1)[1].split()[0] != "Z"     # a zombie has ended
    except FileNotFoundError:
        return False


def _wait_for(predicate, seconds):
    deadline = time.monotonic() + seconds
    while time.monotonic() < deadline:
        if predicate():
            return True
        time.sleep(0.1)
    return predicate()


@pytest.fixture
def running_verify(tmp_path):
    """An ``alys verify`` subprocess whose two workers are busy; yields (process, worker pids)."""
    (tmp_path / "slowcheck.py").write_text(textwrap.dedent(SLOW_CHECK))
    (tmp_path / "runner.py").write_text(textwrap.dedent(RUNNER))
    marker = tmp_path / "markers"
    marker.mkdir()
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([str(tmp_path), ROOT, os.path.join(ROOT, "tests")]))
    proc = subprocess.Popen([sys.executable, str(tmp_path / "runner.py"), str(marker), str(tmp_path / "out")],
                            env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    try:
        assert _wait_for(lambda: len(os.listdir(marker)) == 2, 120), "workers did not start"
        pids = [int(name.split("-")[1]) for name in os.listdir(marker)]
        yield proc, pids
    finally:
        if proc.poll() is None:
            proc.kill()
        proc.communicate()
        for pid in pids if "pids" in locals() else []:
            if _alive(pid):
                os.kill(pid, signal.SIGKILL)


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="reads /proc")
def test_sigterm_ends_the_workers_at_once(running_verify):
    proc, pids = running_verify
    assert all(_alive(pid) for pid in pids)
    proc.send_signal(signal.SIGTERM)
    assert proc.wait(60) == 128 + signal.SIGTERM
    assert "interrupted" in proc.stderr.read().decode()
    assert not any(_alive(pid) for pid in pids)


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="reads /proc")
def test_workers_end_after_their_parent_is_killed(running_verify):
    proc, pids = running_verify
    proc.kill()
    proc.wait(60)
    assert _wait_for(lambda: not any(_alive(pid) for pid in pids), 30)
