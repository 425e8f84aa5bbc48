"""``hipstab db``: build, describe, query and plot ingrowth databases (docs/spec.md §4, §9).

Exit codes follow :mod:`hipstab.cli.main`: bad input (unknown plugin, a store built for other
attributes, a damaged store) raises :class:`InputError` → exit 2.
"""

from __future__ import annotations

import argparse
import ast
import json
import sys
from pathlib import Path

from hipstab.support.errors import InputError

BRANCH_NAMES = {-1: "equilibrium", 0: "growth", 1: "resorption"}


def _pairs(items: list[str], option: str) -> dict:
    out = {}
    for item in items or ():
        name, sep, text = item.partition("=")
        if not sep or not name:
            raise InputError(f"expected NAME=VALUE, got {item!r}", field=option)
        try:
            out[name] = ast.literal_eval(text)
        except (ValueError, SyntaxError):
            out[name] = text
    return out


def _make(cls, values: dict, option: str):
    try:
        return cls(**values)
    except TypeError as exc:
        raise InputError(f"{exc}", field=option) from None
    except ValueError as exc:
        raise InputError(str(exc), field=option) from None


def model_and_settings(args):
    """The model instance and local settings the build options describe."""
    from hipstab.local import LocalSettings
    from hipstab.config.materials import BONE
    from hipstab.registry import get_registry
    from hipstab.science.remodeling import RemodelingLaw

    import attrs

    from hipstab.config.resolve import structure_params

    model = structure_params(get_registry().local_model(args.plugin), _pairs(args.param, "--param"),
                             None, "--param")
    law = _make(RemodelingLaw, _pairs(args.law, "--law"), "--law")
    bone = _make(type(BONE), {**attrs.asdict(BONE), **_pairs(args.bone, "--bone")}, "--bone")
    settings = _make(LocalSettings, {"law": law, "material": bone, "plan": args.plan,
                                     **_pairs(args.setting, "--setting")}, "--setting")
    return model, settings


def cmd_build(args) -> int:
    from hipstab.database.build import build_database

    model, settings = model_and_settings(args)
    if args.workers < 0:
        raise InputError("must be >= 0 (0: run in this process)", field="--workers")
    result = build_database(model, args.out, wall=args.wall, settings=settings,
                            step=args.step, workers=args.workers, scheduler=args.scheduler,
                            force=args.force, progress=not getattr(args, "quiet", False))
    for problem in result.problems:
        print(f"hipstab: warning: {args.out}: {problem} (recomputed)", file=sys.stderr)
    print(json.dumps({"path": str(result.path), "chunks_total": result.chunks_total,
                      "chunks_computed": result.chunks_computed,
                      "chunks_repaired": result.chunks_repaired,
                      "seconds": round(result.seconds, 3),
                      "status_counts": result.statuses}, indent=2))
    return 0


def cmd_info(args) -> int:
    from hipstab.database.info import database_info

    print(json.dumps(database_info(args.path), indent=2))
    return 0


def query(path, sigma_x: float, sigma_y: float, h: float, dt: float,
          micromotion: float = 0.0) -> dict:
    """One lookup as a JSON-able dict (what ``hipstab db query`` prints)."""
    import numpy as np

    from hipstab.database.lookup import DatabaseLookup

    if dt < 0:
        raise InputError(f"must be >= 0, got {dt}", field="--dt")
    lookup = DatabaseLookup.open(path)
    h_new, info = lookup.increment(h, sigma_x, sigma_y, micromotion, dt)
    ix, _, _ = lookup._axis(lookup.sigma_x, np.asarray([sigma_x], float))
    iy, _, _ = lookup._axis(lookup.sigma_y, np.asarray([sigma_y], float))
    corners = []
    for c, (di, dj) in enumerate(((0, 0), (1, 0), (0, 1), (1, 1))):
        corners.append({"sigma_x": float(lookup.sigma_x[ix[0] + di]),
                        "sigma_y": float(lookup.sigma_y[iy[0] + dj]),
                        "weight": float(info.weights[c]),
                        "branch": BRANCH_NAMES[int(info.branch[c])],
                        "final_h_growth_branch": float(lookup.final[ix[0] + di, iy[0] + dj, 0]),
                        "final_h_resorption_branch": float(lookup.final[ix[0] + di, iy[0] + dj, 1])})
    return {"h": h, "h_new": float(h_new), "dh": float(h_new) - h, "dt": dt,
            "sigma_x": sigma_x, "sigma_y": sigma_y, "micromotion": micromotion,
            "equilibrium": bool(info.equilibrium), "clamped": info.clamped,
            "corners": corners}


def cmd_query(args) -> int:
    print(json.dumps(query(args.path, args.sigma_x, args.sigma_y, args.h, args.dt,
                           args.micromotion), indent=2))
    return 0


def cmd_verify(args) -> int:
    from hipstab.database.verify import verify_database

    if args.samples < 1:
        raise InputError(f"must be >= 1, got {args.samples}", field="--samples")
    report = verify_database(args.path, samples=args.samples, seed=args.seed)
    if report["problems"] and args.repair:
        from hipstab.database.verify import repair_database

        result = repair_database(args.path, workers=args.workers)
        report["repaired"] = {"chunks_computed": result.chunks_computed,
                              "problems": list(report["problems"])}
        report.update({k: v for k, v in verify_database(args.path, samples=args.samples,
                                                        seed=args.seed).items()})
    print(json.dumps(report, indent=2))
    if report["problems"]:
        raise InputError(f"{len(report['problems'])} corrupt chunk(s), the first: "
                         f"{report['problems'][0]}; recompute them with 'hipstab db verify "
                         f"{args.path} --repair'", file=str(args.path), field="integrity")
    worst = max(report["max_abs_diff"].values())
    if worst > args.tolerance or report["status_mismatches"]:
        raise InputError(f"stored trajectories differ from this code's by up to {worst:.3g} "
                         f"(tolerance {args.tolerance:g}; {len(report['status_mismatches'])} stop "
                         "reasons differ): rebuild it with 'hipstab db build ... --force'",
                         file=str(args.path), field="verify")
    return 0


def cmd_plot(args) -> int:
    from hipstab.database.plot import plot_final_ingrowth

    print(plot_final_ingrowth(args.path, args.out))
    return 0


def cmd_list(args) -> int:
    from hipstab.database.cache import cache_dir
    from hipstab.database.listing import format_table, list_databases

    root = args.cache or cache_dir()
    entries = list_databases(root)
    print(json.dumps(entries, indent=2) if args.json else format_table(entries, root))
    return 0


def cmd_path(args) -> int:
    from hipstab.database.listing import case_database_paths

    entries = case_database_paths(args.case, args.local)
    if args.json:
        print(json.dumps(entries, indent=2))
        return 0
    if not entries:
        print(f"{args.case}: uses no database (direct mode or only smooth segments)")
    for e in entries:
        print(f"{e['plugin']} {e['wall']} {e['step_MPa']:g} MPa (segments "
              f"{', '.join(map(str, e['segments']))}): {e['state']}: {e['path']}")
        if "build" in e:
            print(f"  build it with: {e['build']}")
    return 0


def register(subparsers) -> None:
    """Add the ``db`` command group (build, list, path, info, query, verify, plot) to ``subparsers``."""
    db = subparsers.add_parser("db", help="ingrowth databases: build, list, path, info, query, verify, plot")
    sub = db.add_subparsers(dest="db_command", required=True, metavar="DB_COMMAND")

    p = sub.add_parser("build", help="build (or resume building) a database on dask")
    p.add_argument("plugin", metavar="PLUGIN", help="a registered local model (screw, bead, ...)")
    p.add_argument("--step", type=float, default=1.0, metavar="MPA",
                   help="stress grid step over -30…30 MPa (default 1)")
    p.add_argument("--wall", choices=("roller", "fixed", "free"), default="roller")
    p.add_argument("--plan", choices=("default", "fine"), default="default",
                   help="BEM mesh plan")
    p.add_argument("--out", type=Path, required=True, metavar="PATH", help="zarr store to write")
    p.add_argument("--scheduler", metavar="ADDR", help="a running dask scheduler, tcp://host:port")
    p.add_argument("--workers", type=int, default=2, metavar="N",
                   help="local worker processes (default 2; 0 = in this process; --scheduler: dask's)")
    p.add_argument("--force", action="store_true",
                   help="overwrite a store built for other attributes, or a damaged one")
    p.add_argument("--param", action="append", metavar="NAME=VALUE",
                   help="model parameter override (repeatable)")
    p.add_argument("--law", action="append", metavar="NAME=VALUE",
                   help="remodeling law override: s0_minus, s0_plus, rate_K, ...")
    p.add_argument("--bone", action="append", metavar="NAME=VALUE",
                   help="bone material override: E_MPa, nu")
    p.add_argument("--setting", action="append", metavar="NAME=VALUE",
                   help="local simulation setting: sampling_depth_mm, max_step_mm, ...")
    p.add_argument("--quiet", action="store_true", default=argparse.SUPPRESS,
                   help="no progress bar")
    p.set_defaults(func=cmd_build)

    p = sub.add_parser("list", help="the databases in the cache: plugin, wall, step, "
                       "parameters, complete or not, size, path",
                       description="List the ingrowth databases in the cache directory "
                       "($HIPSTAB_CACHE, else ~/.cache/hipstab/db). Parameters shown are those "
                       "that differ from the plugin's defaults.")
    p.add_argument("--cache", type=Path, metavar="DIR", help="another cache directory")
    p.add_argument("--json", action="store_true", help="machine-readable output")
    p.set_defaults(func=cmd_list)

    p = sub.add_parser("path", help="the databases a case uses, and whether they are built",
                       description="Resolve a case file and print the cache path of each "
                       "ingrowth database its coated segments use (one per local model and "
                       "wall), with its state (complete, unfinished, missing) and the command "
                       "that builds a missing one.")
    p.add_argument("case", type=Path, metavar="CASE.toml")
    p.add_argument("--local", choices=("database", "direct"), default=None,
                   help="as for hipstab run (direct mode uses no database)")
    p.add_argument("--json", action="store_true", help="machine-readable output")
    p.set_defaults(func=cmd_path)

    p = sub.add_parser("info", help="grid, parameters, completeness and size (JSON)")
    p.add_argument("path", type=Path, metavar="PATH")
    p.set_defaults(func=cmd_info)

    p = sub.add_parser("query", help="one ingrowth increment (JSON)")
    p.add_argument("path", type=Path, metavar="PATH")
    p.add_argument("--sigma-x", type=float, required=True, metavar="SX", help="MPa")
    p.add_argument("--sigma-y", type=float, required=True, metavar="SY", help="MPa")
    p.add_argument("--h", type=float, required=True, metavar="H", help="current ingrowth, mm")
    p.add_argument("--dt", type=float, required=True, metavar="DT", help="remodeling time")
    p.add_argument("--micromotion", type=float, default=0.0, metavar="M", help="mm")
    p.set_defaults(func=cmd_query)

    p = sub.add_parser("verify", help="decode every chunk and re-simulate a sample of stored "
                       "trajectories with this code; report corrupt chunks and the largest "
                       "difference (exit 2 for either); --repair recomputes corrupt chunks")
    p.add_argument("path", type=Path, metavar="PATH")
    p.add_argument("--samples", type=int, default=8, metavar="N",
                   help="grid points to re-simulate, both starts each (default 8)")
    p.add_argument("--seed", type=int, default=0, help="seed of the random sample")
    p.add_argument("--tolerance", type=float, default=1e-9, metavar="MM",
                   help="largest accepted difference (default 1e-9; a build is deterministic)")
    p.add_argument("--repair", action="store_true",
                   help="recompute the chunks found corrupt or missing (the store's own model, "
                   "settings and grid), then verify again")
    p.add_argument("--workers", type=int, default=0, metavar="N",
                   help="with --repair: local worker processes (default 0 = in this process)")
    p.set_defaults(func=cmd_verify)

    p = sub.add_parser("plot", help="final ingrowth over the stress grid, per branch (PNG)")
    p.add_argument("path", type=Path, metavar="PATH")
    p.add_argument("--out", type=Path, required=True, metavar="PNG")
    p.set_defaults(func=cmd_plot)
