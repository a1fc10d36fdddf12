"""The quantity table (alys.core.quantities) against the CLI, the JSON and the README.

Rejects: an old spelling (``--Sigma``, ``--gammadot``) shown in ``--help``; two visible
flags of one command that differ only in case (``--Sigma`` beside ``--sigma``); a
quantity flag that is not the table's; a JSON key of ``alys fit`` under an old name;
a README table out of step with the module.
"""
import argparse
import json
import pathlib

import pytest

from alys.cli import build_parser, main
from alys.core.quantities import OLD_NAMES, QUANTITIES, by_name, flag, markdown_table

ROOT = pathlib.Path(__file__).resolve().parents[1]


def _commands():
    sub = next(a for a in build_parser()._actions if isinstance(a, argparse._SubParsersAction))
    return sub.choices


def _visible_flags(parser):
    return [o for a in parser._actions if a.help != argparse.SUPPRESS for o in a.option_strings
            if o.startswith("--")]


def test_the_table_is_consistent():
    names = [q.name for q in QUANTITIES]
    assert len(names) == len(set(names))
    assert not set(OLD_NAMES) & set(names) - {"n_err"}, "an old spelling is a current name"
    assert flag("shear_rate") == "--shear-rate" and by_name("reduced_rate").old == ("Sigma",)
    with pytest.raises(KeyError):
        by_name("Sigma")


@pytest.mark.parametrize("command", sorted(_commands()))
def test_no_visible_flag_is_an_old_spelling_or_differs_only_in_case(command):
    flags = _visible_flags(_commands()[command])
    old = {"--" + o.replace("_", "-") for o in OLD_NAMES}
    assert not [f for f in flags if f in old], f"alys {command} shows old spellings"
    lowered = [f.lower() for f in flags]
    assert len(lowered) == len(set(lowered)), f"alys {command}: flags that differ only in case: {flags}"


@pytest.mark.parametrize("command, name", [("flowcurve", "reduced_rate"), ("flowcurve", "shear_rate"),
                                           ("lattice", "shear_rate")])
def test_quantity_flags_are_the_tables(command, name):
    assert flag(name) in _visible_flags(_commands()[command])


def test_an_old_spelling_still_works_with_one_deprecation_line(capsys):
    assert main(["flowcurve", "--alpha", "0.3", "--Sigma", "1e-6", "--json"]) == 0
    cap = capsys.readouterr()
    assert cap.err.strip() == "alys: --Sigma is deprecated and goes in the next version; use --reduced-rate"
    old = json.loads(cap.out)
    assert main(["flowcurve", "--alpha", "0.3", "--reduced-rate", "1e-6", "--json"]) == 0
    cap = capsys.readouterr()
    assert cap.err == "" and json.loads(cap.out)["points"] == old["points"]


def test_fit_json_keys_follow_the_table(flow_files, capsys):
    path = flow_files.write(flow_files.table("shear rate [1/s],stress [Pa]"))
    assert main(["fit", path, "--json", "--min-points", "4"]) == 0
    out = json.loads(capsys.readouterr().out)
    row = out["samples"][0]
    assert not set(row) & set(OLD_NAMES), "alys fit --json uses old names"
    for key in ("yield_stress", "consistency", "n", "n_err"):
        assert key in row and key.split("_err")[0] in [q.name for q in QUANTITIES] + ["n"]
    assert out["units"] == {"shear_rate": "1/s", "stress": "Pa", "yield_stress": "Pa",
                            "consistency": "Pa s^n", "tau": "s"}


def test_readme_holds_the_table():
    assert markdown_table() in (ROOT / "README.md").read_text(encoding="utf-8")
