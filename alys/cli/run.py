"""``alys run SCENE.toml``: run a scene (a TOML study: model, protocol, observables, rtol).

Prints a table of the points (method and reason per point); ``--json`` prints the scene's
JSON object (``points``, each with the keys of a ``flowcurve`` point plus ``reason``, and
``provenance``); ``--out DIR`` also writes it to ``DIR/scene.json``.
"""
from __future__ import annotations

from .common import emit, format_table


def add(sub):
    p = sub.add_parser("run", help="run a scene: a TOML file with [model] and [protocol] (see examples/)")
    p.add_argument("scene", help="the scene file (TOML)")
    p.add_argument("--json", action="store_true", help="print JSON: {points: [...], provenance: {...}}")
    p.add_argument("--out", default=None, help="folder to write scene.json into")
    p.set_defaults(func=run)


def run(args):
    from numerics.scenes import run_scene
    result = run_scene(args.scene)
    payload = result.to_json()
    if args.out is not None:
        result.save(args.out)
    cols = ["Sigma", "sigma_M", "D", "error_estimate", "method", "reason"]
    text = f"# {result.curve.model.key()}  rtol={result.rtol:g}\n" + format_table(result["points"], cols)
    if "exponent" in result:
        text += f"\n# exponent {result['exponent']:g}"
    provenance = payload.pop("provenance")
    emit(args, payload, text, provenance=provenance)
