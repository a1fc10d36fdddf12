"""Tests of numerics.data (flow-curve import) and the ``alys fit`` command."""
import json
import os
import subprocess
import sys

import numpy as np
import pytest

from alys.cli import main
from numerics.fitting.data import parse_flow_curves, read_flow_curves
from numerics.fitting.hb import fit_hb

DATA = os.path.join(os.path.dirname(__file__), "..", "..", "data")
DINK = os.path.join(DATA, "dinkgreve2015_fig2.csv")
CARBOPOL = os.path.join(DATA, "caggioni_pg_carbopol_2pct.csv")
ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", "..", ".."))

RATES = [0.01, 0.1, 1.0, 10.0, 100.0]
STRESS = [10.3, 10.9, 12.9, 19.5, 41.0]


def _write(tmp_path, text, name="curve.csv"):
    p = tmp_path / name
    p.write_text(text)
    return str(p)


def _table(header, sep=",", rates=RATES, stress=STRESS, fmt="{}"):
    lines = [header] + [sep.join([fmt.format(x), fmt.format(y)]) for x, y in zip(rates, stress)]
    return "\n".join(lines) + "\n"


# --- the shipped real data --------------------------------------------------------------

def test_reads_rheodata_layout():
    t = read_flow_curves(DINK)
    assert [s.sample for s in t.samples] == ["phi_0.8", "phi_0.76", "phi_0.72", "phi_0.7",
                                             "phi_0.68", "phi_0.66", "phi_0.65"]
    assert t.columns == {"x": "shear_rate_1/s", "y": "stress_Pa", "group": "sample_id", "err": None}
    assert t.units["x"] == "1/s" and t.units["y"] == "Pa"
    assert sum(len(s.gammadot) for s in t.samples) == 146
    assert t.samples[0].lines[0] == 2 and all(s.branch == "up" for s in t.samples)


def test_real_carbopol_curve_fits():
    s = read_flow_curves(CARBOPOL).samples[0]
    f = fit_hb(s.gammadot, s.sigma)
    assert f.success and len(s.gammadot) == 61
    assert 0.5 < f.n < 0.7 and f.n_err < 0.02
    assert f.sigma_y == pytest.approx(22.0, rel=0.05)


def test_dinkgreve_matches_rheofit_reference_values():
    """rheofit 1.1.0 (effort='thorough', seed 0) on phi = 0.8: sigma_y 45.578955, K 9.8437433, n 0.62724141.

    Both minimise the same relative-residual cost, so the optima must agree to many digits.
    """
    s = read_flow_curves(DINK).samples[0]
    f = fit_hb(s.gammadot, s.sigma)
    assert f.n == pytest.approx(0.62724141, abs=2e-8)
    assert f.A == pytest.approx(9.8437433, rel=1e-7)
    assert f.sigma_y == pytest.approx(45.578955, rel=1e-7)
    assert f.n_err == pytest.approx(0.0091253777, rel=1e-6)     # rheofit's stderr for n


# --- header and unit detection ----------------------------------------------------------

@pytest.mark.parametrize("header, sep, xunit, yunit, yfac", [
    ("shear_rate,stress", ",", None, None, 1.0),
    ("Shear rate (1/s),Stress [Pa]", ",", "1/s", "Pa", 1.0),
    ("gammadot stress", " ", None, None, 1.0),
    ("Shear rate / 1/s;Stress / Pa", ";", "1/s", "Pa", 1.0),
    ("Shear Rate [s-1]\tShear Stress [mPa]", "\t", "s-1", "mPa", 1e-3),
    ("shear_rate_1/s,Stress_Pa", ",", "1/s", "Pa", 1.0),
    ("rate_1/s,stress_kPa", ",", "1/s", "kPa", 1e3),
    ("Shear rate (1/s),Shear stress (dyn/cm2)", ",", "1/s", "dyn/cm2", 0.1),
    ("γ̇ (1/s),σ (Pa)", ",", "1/s", "Pa", 1.0),
])
def test_header_variants(tmp_path, header, sep, xunit, yunit, yfac):
    t = read_flow_curves(_write(tmp_path, _table(header, sep)))
    s = t.samples[0]
    np.testing.assert_allclose(s.gammadot, RATES)
    np.testing.assert_allclose(s.sigma, np.array(STRESS) * yfac)
    assert t.units["x"] == xunit and t.units["y"] == yunit
    assert s.sample == "curve"


def test_decimal_commas_and_preamble_and_units_row(tmp_path):
    text = ("Project: carbopol\nOperator: me\n"
            "Shear rate;Shear stress;Viscosity\n1/s;Pa;Pa·s\n"
            + "".join(f"{x};{y};{y / x}\n".replace(".", ",") for x, y in zip(RATES, STRESS)))
    t = read_flow_curves(_write(tmp_path, text, "export.txt"))
    s = t.samples[0]
    np.testing.assert_allclose(s.sigma, STRESS)
    assert t.decimal_comma and t.delimiter == ";" and t.units["y"] == "Pa"
    assert any("preamble" in w for w in t.warnings)
    assert t.columns["y"] == "Shear stress"             # not the viscosity


def test_whitespace_table_with_spaced_headers():
    text = "Shear rate (1/s)    Shear stress (kPa)\n" + "".join(
        f"{x}   {y}\n" for x, y in zip(RATES, STRESS))
    t = parse_flow_curves(text)
    assert t.units["y"] == "kPa" and t.delimiter == "whitespace"
    np.testing.assert_allclose(t.samples[0].sigma, np.array(STRESS) * 1e3)


def test_ambiguous_mpa_is_reported(tmp_path):
    t = read_flow_curves(_write(tmp_path, _table("shear_rate,stress_mpa")))
    assert any("ambiguous" in w for w in t.warnings)
    np.testing.assert_allclose(t.samples[0].sigma, np.array(STRESS) * 1e-3)


def test_no_header_takes_columns_by_position(tmp_path):
    text = "".join(f"{x} {y}\n" for x, y in zip(RATES, STRESS))
    t = read_flow_curves(_write(tmp_path, text, "plain.dat"))
    np.testing.assert_allclose(t.samples[0].gammadot, RATES)
    assert any("no header" in w for w in t.warnings)


def test_comments_and_blank_lines_are_skipped(tmp_path):
    text = "# exported\n\n" + _table("shear_rate,stress").replace("\n1,", "\n# note\n1,")
    t = read_flow_curves(_write(tmp_path, text))
    assert len(t.samples[0].gammadot) == 5


def test_overrides_by_name_and_position(tmp_path):
    text = "time,a,b,who\n" + "".join(f"{i},{x},{y},s{i % 2}\n"
                                       for i, (x, y) in enumerate(zip(RATES * 2, STRESS * 2)))
    p = _write(tmp_path, text)
    with pytest.raises(ValueError, match="cannot tell which column is the shear-rate"):
        read_flow_curves(p)
    t = read_flow_curves(p, x_col="a", y_col=3, group_col="who")
    assert [s.sample for s in t.samples] == ["s0", "s1"]
    with pytest.raises(ValueError, match="no stress column named 'c'"):
        read_flow_curves(p, x_col="a", y_col="c")
    with pytest.raises(ValueError, match="out of range"):
        read_flow_curves(p, x_col=9)


def test_group_and_error_columns(tmp_path):
    text = "sample_id,shear_rate,stress,stress_err\n" + "".join(
        f"{g},{x},{y},{0.01 * y}\n" for g in ("A", "B") for x, y in zip(RATES, STRESS))
    p = _write(tmp_path, text)
    t = read_flow_curves(p)
    assert [s.sample for s in t.samples] == ["A", "B"]
    np.testing.assert_allclose(t.samples[1].sigma_err, 0.01 * np.array(STRESS))
    assert read_flow_curves(p, err_col="none").samples[0].sigma_err is None


# --- sweep branches ---------------------------------------------------------------------

def _updown(tmp_path):
    xs = RATES + RATES[-2::-1]
    ys = STRESS + [y * 1.02 for y in STRESS[-2::-1]]
    return _write(tmp_path, _table("shear_rate,stress", rates=xs, stress=ys))


def test_up_down_sweep_is_split(tmp_path):
    t = read_flow_curves(_updown(tmp_path))
    assert [(s.sample, s.branch, len(s.gammadot)) for s in t.samples] == [
        ("curve/up", "up", 5), ("curve/down", "down", 4)]
    assert t.samples[1].lines == [7, 8, 9, 10]
    assert any("up and down" in w for w in t.warnings)


@pytest.mark.parametrize("mode, expect", [("flag", [("curve", "mixed", 9)]),
                                          ("up", [("curve", "up", 5)]),
                                          ("down", [("curve", "down", 4)])])
def test_branch_modes(tmp_path, mode, expect):
    t = read_flow_curves(_updown(tmp_path), branches=mode)
    assert [(s.sample, s.branch, len(s.gammadot)) for s in t.samples] == expect


def test_branch_error_mode_and_down_only(tmp_path):
    with pytest.raises(ValueError, match="changes sweep direction"):
        read_flow_curves(_updown(tmp_path), branches="error")
    down = _write(tmp_path, _table("shear_rate,stress", rates=RATES[::-1], stress=STRESS[::-1]), "d.csv")
    assert read_flow_curves(down).samples[0].branch == "down"


# --- bad files: one line, naming the problem and the line -------------------------------

@pytest.mark.parametrize("text, match", [
    ("", "empty file"),
    ("name,comment\nfoo,bar\nbaz,qux\n", "no numeric columns"),
    ("shear_rate,stress\n1,2\n-1,3\n2,4\n3,5\n", r":3: shear rate must be > 0, got -1"),
    ("shear_rate,stress\n1,2\n0,3\n2,4\n3,5\n", r":3: shear rate must be > 0, got 0"),
    ("shear_rate,stress\n1,2\n2,nan\n3,4\n4,5\n", r":3: 'nan' is NaN or inf in column 'stress'"),
    ("shear_rate,stress\n1,2\n2,abc\n3,4\n4,5\n", r":3: cannot read 'abc' as a number"),
    ("shear_rate,stress\n1,2\n2,3\n", r":3: sample 'curve' \(lines 2-3\) has 2 point\(s\), fewer than the 3"),
    ("shear_rate,stress\n1,2\n2,3\n3\n4,5\n", r":4: expected 2 fields"),
    ("shear_rate,stress\n1,2\n2,0\n3,4\n4,5\n", r":3: stress must be > 0"),
    ("shear_rate,stress\n1,2\n2,\n3,4\n4,5\n", r":3: empty cell in column 'stress'"),
])
def test_bad_files(tmp_path, text, match):
    p = _write(tmp_path, text)
    with pytest.raises(ValueError, match=match) as info:
        read_flow_curves(p)
    assert "\n" not in str(info.value)
    assert str(info.value).startswith(p)


def test_parse_text_directly():
    t = parse_flow_curves(_table("gammadot,sigma"), default_sample="s")
    assert t.samples[0].sample == "s" and t.path == "<text>"


# --- the alys fit command ---------------------------------------------------------------

def test_cli_fit_json(capsys):
    assert main(["fit", DINK, "--json", "--min-points", "8"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert len(out) == 7
    row = out[0]
    for key in ("sample", "sigma_y", "A", "n", "n_err", "windows"):
        assert key in row
    assert row["sample"] == "phi_0.8"
    k = 21 - 8 + 1
    assert len(row["windows"]) == k * (k + 1) // 2
    assert {"gmin", "gmax", "n", "n_err"} <= set(row["windows"][0])
    assert row["n_err_total"] >= row["n_err"]


def test_cli_fit_text_and_options(capsys, tmp_path):
    p = _updown(tmp_path)
    status = main(["fit", p, "--min-points", "4", "--residuals", "absolute", "--bootstrap", "20"])
    cap = capsys.readouterr()
    assert status == 0
    assert "curve/up" in cap.out and "curve/down" in cap.out
    assert "warning" in cap.err and "up and down" in cap.err


def test_cli_fit_bad_file_exits_2_with_one_line(capsys, tmp_path):
    p = _write(tmp_path, "shear_rate,stress\n1,2\n-1,3\n2,4\n3,5\n")
    assert main(["fit", p]) == 2
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0 and ":3:" in err and "shear rate must be > 0" in err


def test_python_m_alys_fit():
    env = dict(os.environ, PYTHONPATH=ROOT)
    out = subprocess.run([sys.executable, "-m", "alys", "fit", CARBOPOL, "--min-points", "20"],
                         capture_output=True, text=True, env=env, timeout=120)
    assert out.returncode == 0, out.stderr
    assert "carbopol_2pct" in out.stdout and "n_err" in out.stdout
