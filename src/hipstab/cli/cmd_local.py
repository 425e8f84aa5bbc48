"""``hipstab local run``: one local remodeling simulation (docs/spec.md §9).

Writes ``trajectory.csv`` (t, h_b, h_m), ``summary.json`` (h_b, h_m, status, steps, ...)
and ``shapes.png`` (initial, intermediate and final fronts) into ``--out`` and prints the
final h_b. Bad input (unknown plugin, h0 outside the model's range, a bad setting) raises
:class:`hipstab.support.errors.InputError` (exit 2).
"""

from __future__ import annotations

import json
import math
from pathlib import Path

from hipstab.support.errors import InputError
from hipstab.config.local_defaults import SAMPLING_DEPTH_MM


def run_local(plugin: str, sigma_x: float, sigma_y: float, h0: float, out, *,
              wall: str = "roller", plan: str = "default", sampling_depth_mm: float = SAMPLING_DEPTH_MM,
              params: dict | None = None, max_step_mm: float | None = None,
              max_steps: int | None = None, plot: bool = True):
    """Run one local simulation and write its outputs; returns the LocalResult.

    >>> import tempfile
    >>> r = run_local("screw", 0.0, -10.0, 0.3, tempfile.mkdtemp(), max_steps=2, plot=False)
    >>> r.steps
    2
    """
    import numpy as np

    from hipstab.local import LocalSettings, simulate
    from hipstab.config.units import LOCAL_TRAJECTORY_UNITS
    from hipstab.protocols import describe
    from hipstab.registry import get_registry

    from hipstab.config.resolve import structure_params

    model = structure_params(get_registry().local_model(plugin), dict(params or {}), None, "--param")
    if not all(math.isfinite(v) for v in (sigma_x, sigma_y, h0)):
        raise InputError("stresses and h0 must be finite numbers")
    if not model.h_min <= h0 <= model.h_max:
        raise InputError(f"{h0} mm is outside [{model.h_min:.6g}, {model.h_max:.6g}] mm of {plugin}",
                         field="--h0")
    from hipstab.support.outdir import check_writable

    check_writable(out, "--out")
    extra = {k: v for k, v in (("max_step_mm", max_step_mm), ("max_steps", max_steps))
             if v is not None}
    try:
        settings = LocalSettings(plan=plan, sampling_depth_mm=sampling_depth_mm, **extra)
    except (TypeError, ValueError) as exc:
        raise InputError(str(exc), field="settings") from None
    if wall not in ("roller", "fixed", "free"):
        raise InputError(f"must be roller, fixed or free, got {wall!r}", field="--wall")
    result = simulate(model, sigma_x, sigma_y, h0, wall, settings)

    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    np.savetxt(out / "trajectory.csv", np.column_stack([result.t, result.h_b, result.h_m]),
               delimiter=",", header="t,h_b,h_m", comments="", fmt="%.9g")
    summary = {
        "h_b": float(result.h_b[-1]), "h_m": float(result.h_m[-1]), "status": result.status,
        "steps": result.steps, "t": float(result.t[-1]), "model": describe(model),
        "sigma_x": sigma_x, "sigma_y": sigma_y, "h0": h0, "wall": wall, "plan": plan,
        "sampling_depth_mm": sampling_depth_mm,
        "stimulus_final_front": [float(s) for s in result.stimulus],
        "units": {**LOCAL_TRAJECTORY_UNITS, "trajectory.csv": "t [T], h_b [mm], h_m [mm]",
                  "sigma_x": "MPa", "sigma_y": "MPa", "h0": "mm", "stimulus_final_front": "1"},
    }
    (out / "summary.json").write_text(json.dumps(summary, indent=2, default=str))
    if plot:
        from hipstab.local.plot import plot_shapes

        plot_shapes(model, result, out / "shapes.png",
                    title=f"{plugin}: σx={sigma_x:g}, σy={sigma_y:g} MPa, h0={h0:g} mm, {wall} "
                          f"→ {result.status}")
    return result


def _cmd_run(args) -> int:
    params = {}
    for item in args.param or ():
        name, sep, text = item.partition("=")
        if not sep:
            raise InputError(f"expected NAME=VALUE, got {item!r}", field="--param")
        try:
            params[name] = float(text)
        except ValueError:
            params[name] = text
    result = run_local(args.plugin, args.sigma_x, args.sigma_y, args.h0, args.out,
                       wall=args.wall, plan=args.plan, sampling_depth_mm=args.sampling_depth,
                       params=params, max_step_mm=args.max_step, max_steps=args.max_steps)
    print(f"{result.h_b[-1]:.6f}")  # stdout: the final h_b alone (docs/spec.md §9), for scripts
    import sys

    print(f"hipstab: {args.plugin}: final h_b = {result.h_b[-1]:.6f} mm, h_m = "
          f"{result.h_m[-1]:.6f} mm ({result.status} after {result.steps} steps, remodeling time "
          f"{result.t[-1]:.4g} T); wrote trajectory.csv, summary.json, shapes.png to {args.out}",
          file=sys.stderr)
    return 0


def register(subparsers) -> None:
    """Add the ``local`` command group (``run``) to ``subparsers``."""
    local = subparsers.add_parser("local", help="local (BEM) remodeling simulations")
    sub = local.add_subparsers(dest="local_command", required=True, metavar="LOCAL_COMMAND")
    p = sub.add_parser("run", help="one local simulation: trajectory.csv, summary.json, shapes.png")
    p.add_argument("plugin", metavar="PLUGIN", help="a registered local model (screw, bead, slot)")
    p.add_argument("--sigma-x", type=float, required=True, metavar="SX",
                   help="stress on the cell side, parallel to the implant (MPa, compression < 0)")
    p.add_argument("--sigma-y", type=float, required=True, metavar="SY",
                   help="stress on the top, normal to the implant (MPa)")
    p.add_argument("--h0", type=float, required=True, metavar="H", help="initial ingrowth (mm)")
    p.add_argument("--wall", choices=("roller", "fixed", "free"), default="roller",
                   help="bone on the implant wall: frictionless (roller) or bonded (fixed)")
    p.add_argument("--plan", choices=("default", "fine"), default="default", help="BEM mesh plan")
    p.add_argument("--sampling-depth", type=float, default=SAMPLING_DEPTH_MM, metavar="MM",
                   help=f"depth d_s at which front nodes sample the stimulus (default {SAMPLING_DEPTH_MM})")
    p.add_argument("--max-step", type=float, default=None, metavar="MM",
                   help="front movement limit per step (default 0.005)")
    p.add_argument("--max-steps", type=int, default=None, metavar="N", help="step limit")
    p.add_argument("--param", action="append", metavar="NAME=VALUE",
                   help="model parameter override, e.g. corner=sharp (repeatable)")
    p.add_argument("--out", type=Path, required=True, metavar="DIR", help="output directory")
    p.set_defaults(func=_cmd_run)
