"""``alys verify``: rows, pass rule, outputs and exit status."""
import json

import pytest

from alys import cli
from numerics.verify import table as V


def test_pass_rule_is_three_error_bars():
    check = V.Check("1/2", "case", "exact")
    row = V._finish({"predicted": 0.5, "measured": 0.529, "error": 0.01}, check, 1.0)
    assert row["pass"]
    row = V._finish({"predicted": 0.5, "measured": 0.5301, "error": 0.01}, check, 1.0)
    assert not row["pass"]
    row = V._finish({"predicted": 0.5, "measured": 0.5, "error": float("nan")}, check, 1.0)
    assert not row["pass"]


def test_quick_mean_field_rows_pass_and_are_labelled():
    result = V.verify(quick=True, lattice=False)
    assert result.ok and result.rows
    labels = {r["prediction"] for r in result.rows}
    assert labels == {"1/2", "1/5", "(1+psi1-psi2)/2"}
    for r in result.rows:
        assert r["method"] in {"exact", "bvp", "lattice"}
        assert abs(r["measured"] - r["predicted"]) <= 3 * r["error"]
        # the window drift dominates the covariance for noise-free numerics
        assert r["error_window"] >= r["error_fit"]
    by = {r["case"]: r for r in result.rows}
    assert by["HL alpha=0.3, psi1=0.2, psi2=0"]["predicted"] == pytest.approx(0.6, abs=1e-15)


def test_a_wrong_prediction_fails_the_exit_status(tmp_path, monkeypatch, capsys):
    real = V.predicted_exponent

    def off_by_a_bit(check):
        n, ex = real(check)
        return n + 0.01, ex

    monkeypatch.setattr(V, "predicted_exponent", off_by_a_bit)
    status = cli.main(["verify", "--quick", "--no-lattice", "--workers", "1", "--out", str(tmp_path), "--json"])
    assert status == 1
    payload = json.loads(capsys.readouterr().out)
    assert not payload["ok"] and not any(r["pass"] for r in payload["rows"])


def test_cli_writes_json_and_csv(tmp_path, capsys):
    status = cli.main(["verify", "--quick", "--no-lattice", "--workers", "1", "--out", str(tmp_path)])
    assert status == 0
    text = capsys.readouterr().out
    assert "PASS" in text and "FAIL" not in text
    payload = json.loads((tmp_path / "verify.json").read_text())
    assert {"rows", "ok", "provenance"} <= set(payload)
    row = payload["rows"][0]
    for key in ("prediction", "predicted", "measured", "error", "method", "pass", "window"):
        assert key in row
    csv = (tmp_path / "verify.csv").read_text().splitlines()
    assert csv[0].startswith("prediction,case,predicted,measured,error")
    assert len(csv) == 1 + len(payload["rows"])


def test_lattice_rows_do_not_change_the_exit_status_unless_strict(monkeypatch):
    from numerics.verify import lattice as lattice_checks

    def disagreeing(checks, pool=None):
        return [{"predicted": 0.5, "measured": 0.9, "error": 0.01, "window": [1e-3, 5e-2]} for _ in checks]

    monkeypatch.setattr(lattice_checks, "lattice_rows", disagreeing)
    result = V.verify(quick=True, lattice=True)
    lattice = [r for r in result.rows if r["kind"] == "lattice"]
    assert lattice and not any(r["pass"] for r in lattice)
    assert result.ok and not result.strict_ok
