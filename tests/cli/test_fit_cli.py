"""``alys fit``: JSON and text output, provenance per sample, strict option parsing."""
import json
import math

import numpy as np
import pytest

from alys.cli import main
from alys.numerics.fitting.hb import hb
from alys.numerics.fitting.modelfit import model_stress

SIGMA_C, G0TAU = 30.0, 3.0


def truth(a, xi=0.0):
    """Physical parameters of a case given in units of sigma_c."""
    return dict(sigma_c=SIGMA_C, alpha=a * SIGMA_C ** 2, G0tau=G0TAU, x0=xi * SIGMA_C)


def _csv(path, x, y):
    path.write_text("shear_rate_1/s,stress_Pa\n" + "".join(f"{a:.17g},{b:.17g}\n" for a, b in zip(x, y)))
    return path


def test_cli_fit_model_json(tmp_path, capsys):
    t = truth(0.3)
    rng = np.random.default_rng(np.random.SeedSequence(5))
    x = np.geomspace(1e-3, 1e2, 8)
    y = model_stress(x, **t) * (1 + 0.01 * rng.standard_normal(x.size))
    path = _csv(tmp_path / "curve.csv", x, y)
    assert main(["fit", str(path), "--partial", "--json"]) == 0
    m = json.loads(capsys.readouterr().out)["samples"][0]["model"]
    for key in ("sigma_c", "sigma_c_err", "alpha", "alpha_err", "G0tau", "G0tau_err", "x0",
                "x0_err", "alpha_c", "alpha_over_alpha_c", "alpha_over_alpha_c_err", "regime",
                "redchi"):
        assert key in m, key
    assert abs(m["x0"]) <= 3 * m["x0_err"] and m["regime"] == "below"
    assert abs(m["alpha_over_alpha_c"] - 0.6) <= 3 * m["alpha_over_alpha_c_err"]
    assert main(["fit", str(path), "--model"]) == 0
    out = capsys.readouterr().out
    assert "mean-field model" in out and "alpha_over_alpha_c" in out


@pytest.fixture
def hb_file(tmp_path):
    rng = np.random.default_rng(np.random.SeedSequence(9))
    x = np.geomspace(1e-2, 1e2, 12)
    return _csv(tmp_path / "hb.csv", x, hb(x, 2.0, 1.0, 0.5) * (1 + 0.01 * rng.standard_normal(x.size)))


def test_json_is_an_object_of_samples_each_with_provenance(hb_file, capsys):
    assert main(["fit", str(hb_file), "--json", "--bootstrap", "20", "--seed", "7"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert isinstance(out, dict) and len(out["samples"]) == 1
    assert out["units"]["yield_stress"] == "Pa" and out["units"]["shear_rate"] == "1/s"
    row = out["samples"][0]
    for key in ("sample", "n", "n_err", "n_err_fit", "n_err_window", "yield_stress", "consistency",
                "windows", "bootstrap_std"):
        assert key in row, key
    # n_err is the total error: the fit's covariance and the window drift in quadrature
    assert row["n_err"] == pytest.approx(math.hypot(row["n_err_fit"], row["n_err_window"]), rel=1e-12)
    prov = row["provenance"]
    assert {"parameters", "method", "tol", "precision", "version", "seed"} <= set(prov)
    assert prov["seed"] == 7 and prov["parameters"]["bootstrap"] == 20
    assert prov["parameters"]["source"].endswith("hb.csv:" + str(row["sample"]))
    assert prov["window_scan"]["parameters"]["min_points"] == 5


@pytest.mark.parametrize("flag, value", [("--min-points", "3"), ("--min-points", "5.5"),
                                         ("--bootstrap", "-1"), ("--bootstrap", "1e3"),
                                         ("--seed", "-2"), ("--seed", "x")])
def test_bad_numbers_are_usage_errors(hb_file, capsys, flag, value):
    assert main(["fit", str(hb_file), flag, value]) == 2
    assert flag in capsys.readouterr().err
