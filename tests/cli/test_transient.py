"""``alys transient``: the JSON keys of the issue per protocol, equal to the library result;
bad input exits 2 in one line."""
from __future__ import annotations

import json

import pytest

from alys.cli import main
from alys.core.model import Model
from alys.numerics.transient import saos


def run(capsys, *argv):
    status = main(["transient", *argv])
    out, err = capsys.readouterr()
    return status, out, err


def test_startup_json_has_the_keys(capsys, tmp_path):
    out_file = tmp_path / "s.csv"
    status, out, err = run(capsys, "--alpha", "0.3", "--protocol", "startup", "--Sigma", "0.1", "--t-end", "20",
                           "--initial", "steady:0.2", "--rtol", "1e-6", "--json", "--out", str(out_file))
    assert status == 0
    doc = json.loads(out)
    for key in ("t", "sigma_M", "D", "Gamma", "strain"):
        assert isinstance(doc[key], list) and len(doc[key]) == len(doc["t"])
    assert set(doc["final"]) >= {"sigma_M", "D"}
    assert set(doc["overshoot"]) >= {"sigma_max", "strain_at_max"}
    assert "error_estimate" in doc and doc["provenance"]["protocol"] == "startup"
    assert out_file.read_text().splitlines()[1].startswith("t,sigma_M")


def test_creep_json_has_the_keys(capsys):
    status, out, err = run(capsys, "--alpha", "0.3", "--protocol", "creep", "--sigma", "0.2", "--t-end", "50",
                           "--initial", "steady:0.01", "--rtol", "1e-6", "--json")
    assert status == 0
    doc = json.loads(out)
    for key in ("t", "gammadot", "strain"):
        assert isinstance(doc[key], list)
    assert isinstance(doc["arrested"], bool) and set(doc["final"]) >= {"gammadot", "D"}
    assert "fluidisation_time" in doc


def test_saos_json_equals_the_library(capsys):
    status, out, err = run(capsys, "--alpha", "0.3", "--protocol", "saos", "--omega", "0.1", "1", "10",
                           "--around-Sigma", "0.1", "--json")
    assert status == 0
    doc = json.loads(out)
    lib = saos(Model("0.3"), [0.1, 1, 10], around_Sigma=0.1)
    assert doc["omega"] == [0.1, 1.0, 10.0]
    assert doc["G_storage"] == lib.G_storage.tolist() and doc["G_loss"] == lib.G_loss.tolist()


@pytest.mark.parametrize("argv, match", [
    (["--protocol", "startup", "--t-end", "1"], "--Sigma or --gammadot"),
    (["--protocol", "startup", "--Sigma", "0.1"], "--t-end"),
    (["--protocol", "creep", "--sigma", "-1", "--t-end", "1"], "--sigma"),
    (["--protocol", "startup", "--Sigma", "0.1", "--t-end", "1", "--initial", "hot"], "initial"),
    (["--protocol", "saos", "--omega", "0"], "--omega"),
    (["--protocol", "laos", "--gamma0", "0.1", "--omega", "1", "2"], "one --omega"),
])
def test_bad_input_exits_2_in_one_line(capsys, argv, match):
    status, out, err = run(capsys, "--alpha", "0.3", *argv)
    assert status == 2
    assert match in err and len(err.strip().splitlines()) == 1
