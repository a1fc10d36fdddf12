"""``alys run SCENE.toml``: run a scene (a TOML study: model, protocol, observables, rtol).

Prints a table of the points (method and reason per point); ``--json`` prints the scene's
JSON object (``points``, each with the keys of a ``flowcurve`` point plus ``reason``, and
``provenance``); ``--out DIR`` also writes it to ``DIR/scene.json``. A lattice scene
(``[lattice]`` table, ``method = "lattice"``) prints one row per rate and seed; a transient
kind (startup, creep, relaxation, saos, laos) one row per time or frequency and its summary
(``final``, ``overshoot``, ``arrested``, ...), and ``--json`` the keys of ``alys transient
--json`` but the arrays not in ``observables``; swept
(list-valued) keys run one task after the other (``alys sweep`` runs them on workers,
with a results store).
"""
from __future__ import annotations

from .common import emit, format_table

#: Columns of the text table, mean field and lattice.
MEAN_FIELD_COLUMNS = ["Sigma", "sigma_M", "D", "error_estimate", "method", "reason"]
LATTICE_COLUMNS = ["seed", "gammadot", "sigma_M", "sigma_M_err", "error_estimate", "method", "reason"]
#: Summary lines of a transient kind's text (as ``alys transient``).
TRANSIENT_SUMMARY = {"startup": ["final", "overshoot", "steady_error", "error_estimate"],
                     "creep": ["arrested", "fluidisation_time", "final", "steady_gammadot", "error_estimate"],
                     "relaxation": ["final", "t_half", "error_estimate"], "saos": ["base", "base_residual"],
                     "laos": ["G1_storage", "G1_loss", "harmonics", "periods", "periodicity_residual"]}


def add(sub):
    p = sub.add_parser("run", help="run a scene: a TOML file with [model] and [protocol] (see examples/)")
    p.add_argument("scene", help="the scene file (TOML)")
    p.add_argument("--json", action="store_true", help="print JSON: {points: [...], provenance: {...}}")
    p.add_argument("--out", default=None, help="folder to write scene.json into")
    p.set_defaults(func=run)


def columns(points, axes):
    """The text table's columns: the swept keys, then the method's columns."""
    lattice = any(p.get("method") == "lattice" for p in points)
    cols = LATTICE_COLUMNS if lattice else MEAN_FIELD_COLUMNS
    return [a for a in axes if a not in cols] + cols


def transient_text(scene, result):
    """The text of a transient kind: a table of its arrays, then its summary per task."""
    axis = "omega" if scene.kind == "saos" else "t"
    cols = scene.axis_names() + [axis] + [o for o in result.observables if o != "harmonics"]
    rtol = "" if scene.kind == "saos" else f"  rtol={result.rtol:g}"
    lines = [f"# {result.curve.model.key()}  {scene.kind}{rtol}", format_table(result["points"], cols)]
    for record in result.get("tasks", [result]):
        head = f"# {record['values']}" if "values" in record else "#"
        lines += [head] + [f"{k}: {record.get(k)}" for k in TRANSIENT_SUMMARY[scene.kind]]
    return "\n".join(lines)


def run(args):
    from alys.numerics.scenes import load_scene, run_scene
    scene = load_scene(args.scene)
    result = run_scene(scene)
    payload = result.to_json()
    if args.out is not None:
        result.save(args.out)
    if scene.transient is not None:
        provenance = payload.pop("provenance")
        emit(args, payload, transient_text(scene, result), provenance=provenance)
        return
    model = result.curve.model.key() if scene.runs != "lattice" else f"lattice L={scene.lattice['L']}"
    if scene.axes:
        model = f"{len(result['curves'])} tasks over {', '.join(scene.axis_names())}, first: {model}"
    text = (f"# {model}  rtol={result.rtol:g}\n"
            + format_table(result["points"], columns(result["points"], scene.axis_names())))
    if "exponent" in result:
        text += f"\n# exponent {result['exponent']:g}"
    provenance = payload.pop("provenance")
    emit(args, payload, text, provenance=provenance)
