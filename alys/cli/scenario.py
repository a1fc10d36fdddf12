"""``alys scenario``: the paper's test of the diffusive ALYS scenario on measured data.

``alys scenario FLOW --modulus G0_FILE [--time TAU_FILE] [--window LO HI] [--json]
[--plot FILE]`` fits psi1 and psi2 as power laws of G0(gammadot) and tau(gammadot),
predicts n = (1 + psi1 - psi2)/2, measures the flow curve's n over the same window and
gives PASS, FAIL or INCONCLUSIVE against n = 1/2 (:func:`alys.test_scenario`). Each file
is read as by ``alys fit``, with its units. ``--json`` keys: ``psi1``, ``psi1_err``,
``psi2``, ``psi2_err``, ``psi2_assumed``, ``n_predicted``, ``n_predicted_err``,
``n_measured``, ``n_measured_err``, ``alternative``, ``verdict``, ``needed_err``,
``window``, ``points``, ``valid``, ``condition``, ``message``, ``units``, ``provenance``.
The exit status is 0 for every verdict: a FAIL is a finding about the material.
"""
from __future__ import annotations

from .common import emit, format_table, real, save_plot


def add(sub):
    p = sub.add_parser("scenario", help="test n = (1+psi1-psi2)/2 on a flow curve, G0(gammadot) and tau(gammadot)")
    p.add_argument("flow", help="the flow curve (shear rate and stress columns, with units)")
    p.add_argument("--modulus", required=True, metavar="G0_FILE",
                   help="G0(gammadot) measured under flow (shear rate and modulus columns)")
    p.add_argument("--time", default=None, metavar="TAU_FILE",
                   help="tau(gammadot), the time of plastic events (shear rate and time columns); "
                        "without it psi2 = 0 is assumed")
    p.add_argument("--window", nargs=2, type=real("--window", 0, lo_open=True), default=None,
                   metavar=("LO", "HI"), help="shear rates (1/s) to test over (default: the range the files share)")
    p.add_argument("--json", action="store_true", help="print JSON")
    p.add_argument("--plot", metavar="FILE", default=None,
                   help="draw the three power laws and the fits to FILE (.png, .pdf, .svg; needs the plot extra)")
    p.set_defaults(func=run)


def run(args):
    from alys.numerics.fitting.scenario import test_scenario
    result = test_scenario(args.flow, args.modulus, args.time, window=args.window, show_progress=True)
    row = result.summary()
    lines = [f"# scenario test over shear rates [{row['window'][0]:.3g}, {row['window'][1]:.3g}] 1/s",
             f"# {row['message']}", f"# validity: {row['condition']}"]
    table = [{"quantity": k, "value": row[k], "error": row.get(k + "_err", "")}
             for k in ("psi1", "psi2", "n_predicted", "n_measured")]
    table.append({"quantity": "verdict", "value": row["verdict"], "error": ""})
    text = "\n".join(lines) + "\n" + format_table(table, ["quantity", "value", "error"], errors={"value": "error"})
    if args.plot:
        save_plot(result.plot, args.plot)
    emit(args, row, text, provenance=result.provenance())
    return 0
