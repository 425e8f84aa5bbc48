"""The ``hipstab`` command line (docs/spec.md §9).

Exit codes: 0 a completed command (a mechanical failure is a result), 2 bad input (one
line naming file, field and reason), 1 an internal error, or a full disk (one line: free
space and run the command again, or ``hipstab resume``). Heavy modules (matplotlib,
dask, the engines) are imported inside the commands so ``hipstab --help`` stays quick.
"""

from __future__ import annotations

import argparse
import importlib
import json
import os
import shlex
import sys

# Small dense solves (BEM cells) run several times slower with multi-threaded BLAS on a
# busy machine; the parallelism hipstab wants is across processes (dask workers).
for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")
from pathlib import Path

from hipstab.support.errors import InputError
from hipstab.support.outdir import DISK_FULL, disk_full_message
from hipstab.support.stopping import StopRequested, raising

EPILOG = """\
The loop: a global FEM analysis (rest = interference fit, peak = fit + hip load) gives the
stress amplitudes at every interface node; each segment's local model (screw, bead, slot)
turns them into ingrowth increments; ingrowth sets the effective friction; free bone
surfaces remodel by the strain-rate law; repeat until equilibrium, failure or distortion.
"""


def _cmd_plugins(args) -> int:
    from hipstab.registry import get_registry, model_parameters

    reg = get_registry()
    data = {
        kind: {name: {"version": cls.version, "parameters": model_parameters(cls)}
               for name, cls in sorted(table.items())}
        for kind, table in (("local", reg.local_models), ("global", reg.global_models))
    }
    data["stimulus"] = sorted(reg.stimuli)
    data["not_loaded"] = dict(reg.problems)
    data["segment_models"] = {"smooth": "built into core: a polished surface, no ingrowth, "
                              "constant friction f = coulomb_f"}
    if args.json:
        print(json.dumps(data, indent=2, default=str))
        return 0
    for kind in ("local", "global"):
        print(f"{kind} models:")
        for name, info in data[kind].items():
            print(f"  {name} (version {info['version']})")
            for p in info["parameters"]:
                unit = f" [{p['unit']}]" if p["unit"] else ""
                rng = f" in {p['range']}" if p.get("range") else ""
                print(f"      {p['name']} = {p['default']!r}{unit}{rng}  {p['doc']}")
        if kind == "local":
            print("  smooth (built into core)\n      a polished segment: no ingrowth, constant "
                  "friction f = coulomb_f; a segment's model like the local plugins above")
    print("stimulus functions: " + ", ".join(data["stimulus"]))
    for name, why in data["not_loaded"].items():
        print(f"not loaded: {name}: {why}")
    return 0


def _cmd_validate(args) -> int:
    from hipstab.config.case import load_case
    from hipstab.config.resolve import resolve

    case = load_case(args.case)
    resolve(case, str(args.case))
    n = len(case.interface.segments)
    print(f"{args.case}: ok ({case.global_.model}, {n} interface segment{'s' * (n != 1)})"
          + (f" — {case.title}" if case.title else ""))
    return 0


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="hipstab",
        description="Predict the long-term stability of cementless hip implants "
                    "(local BEM ingrowth + global FEM contact + remodeling feedback).",
        epilog=EPILOG, formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")

    p = sub.add_parser("plugins", help="list registered local and global models with parameters")
    p.add_argument("--json", action="store_true", help="machine-readable output")
    p.set_defaults(func=_cmd_plugins)

    p = sub.add_parser("validate", help="check a case file (exit 2 and one line if it is bad)")
    p.add_argument("case", type=Path, metavar="CASE.toml")
    p.set_defaults(func=_cmd_validate)

    for name in COMMAND_MODULES:
        importlib.import_module(name).register(sub)
    return parser


COMMAND_MODULES = ("hipstab.cli.cmd_local", "hipstab.cli.cmd_db", "hipstab.cli.cmd_analyze",
                   "hipstab.cli.cmd_run", "hipstab.cli.cmd_sweep", "hipstab.cli.cmd_calibrate",
                   "hipstab.cli.cmd_ensemble")
"""Modules whose ``register(subparsers)`` adds their commands (imported when parsing)."""


def _continue_command(args, argv: list[str]) -> str:
    """The command that continues a stopped command: ``hipstab resume DIR`` for a run whose
    directory holds its record, else the same command line."""
    run_dir = getattr(args, "dir", None) if args.command == "resume" else (
        getattr(args, "out", None) if args.command == "run" else None)
    if run_dir is not None and ((Path(run_dir) / "run.json").is_file()
                                or (Path(run_dir) / "history.zarr").exists()):
        return shlex.join(["hipstab", "resume", str(run_dir)])
    return shlex.join(["hipstab", *argv])


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    argv = sys.argv[1:] if argv is None else list(argv)
    args = parser.parse_args(argv)
    try:
        with raising():  # SIGTERM, like SIGINT, unwinds (locks released) and is reported
            return int(args.func(args) or 0)
    except InputError as exc:
        print(f"hipstab: error: {exc}", file=sys.stderr)
        return 2
    except BrokenPipeError:  # output piped into e.g. `head`: not an error of ours
        sys.stdout = open(os.devnull, "w")
        return 0
    except OSError as exc:
        if exc.errno not in DISK_FULL:
            raise
        again = (f"run 'hipstab resume {args.out}'" if args.command == "run"
                 else "run the same command again")
        print(f"hipstab: error: {disk_full_message(exc, again)}", file=sys.stderr)
        return 1
    except StopRequested as exc:
        print(f"hipstab: {exc.line(_continue_command(args, argv))}", file=sys.stderr)
        return 128 + exc.signum
    except KeyboardInterrupt:
        print("hipstab: interrupted (run the same command again to resume)", file=sys.stderr)
        return 130


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
