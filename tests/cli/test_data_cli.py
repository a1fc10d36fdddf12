"""``alys fit`` on data files: the shipped real curves, vendor exports and bad files."""
import json
import re
import os
import subprocess
import sys

import pytest

from alys.cli import main

DATA = os.path.join(os.path.dirname(__file__), "..", "data")
DINK = os.path.join(DATA, "dinkgreve2015_fig2.csv")
CARBOPOL = os.path.join(DATA, "caggioni_pg_carbopol_2pct.csv")
ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", ".."))

def test_cli_fit_json(capsys):
    assert main(["fit", DINK, "--json", "--min-points", "8"]) == 0
    out = json.loads(capsys.readouterr().out)["samples"]
    assert len(out) == 7
    row = out[0]
    for key in ("sample", "yield_stress", "consistency", "n", "n_err", "windows"):
        assert key in row
    assert row["sample"] == "phi_0.8"
    k = 21 - 8 + 1
    assert len(row["windows"]) == k * (k + 1) // 2
    assert {"gmin", "gmax", "n", "n_err"} <= set(row["windows"][0])
    assert row["n_err"] >= row["n_err_fit"]


def test_cli_fit_text_and_options(capsys, flow_files):
    p = flow_files.updown()
    status = main(["fit", p, "--min-points", "4", "--residuals", "absolute", "--bootstrap", "20"])
    cap = capsys.readouterr()
    assert status == 0
    assert "curve/up" in cap.out and "curve/down" in cap.out
    assert "warning" in cap.err and "up and down" in cap.err


def test_cli_fit_bad_file_exits_2_with_one_line(capsys, flow_files):
    p = flow_files.write("shear_rate,stress\n1,2\n-1,3\n2,4\n3,5\n")
    assert main(["fit", p]) == 2
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0 and ":3:" in err and "shear rate must be > 0" in err


def test_python_m_alys_fit():
    env = dict(os.environ, PYTHONPATH=ROOT)
    out = subprocess.run([sys.executable, "-m", "alys", "fit", CARBOPOL, "--min-points", "20"],
                         capture_output=True, text=True, env=env, timeout=120)
    assert out.returncode == 0, out.stderr
    assert "carbopol_2pct" in out.stdout and "n_err" in out.stdout


def test_cli_fit_reads_an_anton_paar_utf16_export(capsys):
    """UTF-16 with BOM, tab, decimal commas, preamble, units row, footer (tests/data/README.md)."""
    assert main(["fit", os.path.join(DATA, "hb_antonpaar_utf16.txt"), "--json"]) == 0
    cap = capsys.readouterr()
    (row,) = json.loads(cap.out)["samples"]
    assert row["npoints"] == 21 and row["n"] == pytest.approx(0.5, abs=1e-5)
    assert row["consistency"] == pytest.approx(3.0, rel=1e-4)
    assert "after the table" in cap.err


@pytest.mark.parametrize("make, match", [
    (lambda f: str(f.folder / "missing.csv"), "no such file"),
    (lambda f: str(f.folder), "is a directory"),
    (lambda f: f.write("", "empty.csv"), "empty file"),
    (lambda f: (f.folder / "b.bin").write_bytes(bytes(range(256)) * 8) and str(f.folder / "b.bin"), "binary file"),
    (lambda f: f.write("shear_rate,stress\n2,10\n2,11\n2,12\n", "eq.csv"), r":2: .*all 3 shear rates are equal"),
])
def test_cli_fit_unreadable_files_exit_2_with_one_line(capsys, flow_files, make, match):
    path = make(flow_files)
    assert main(["fit", path]) == 2
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0 and path in err
    assert re.search(match, err), err
