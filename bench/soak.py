"""Fault soak: kill -9 at random moments, resume, compare with an uninterrupted run.

For ``hipstab run``, ``hipstab db build`` and ``hipstab sweep`` (the real command line, each
in its own process group): one uninterrupted reference, then the same command killed with
SIGKILL of the whole process group after a random delay until N kills have landed, resumed
after every kill (``hipstab resume`` once a run has a history, else the same command), and
finished; an attempt that finishes before its kill is compared too and starts a fresh
chain. The results are compared with the reference array by array: histories (every
array, the timing scalars ``t_global_s``/``t_local_s`` aside), databases (every array; the
``created`` attribute aside), ``sweep.csv`` and ``sweep.json`` byte for byte. A process left
behind in a killed group counts as an orphan.

With ``--remeshed-kills N`` also a remeshed run (the coarse side-plate femur remeshed every
2 iterations: a remesh is under way at many moments), killed N times, the first within its
first second, resumed each time by ``hipstab resume`` (the run directory's ``run.json`` is
written before any work, so also a run killed before its history exists resumes).

Then, with ``--faults``: a disk that fills up mid-run (a 700 kB tmpfs, enlarged afterwards:
needs root), a read-only output directory (a read-only tmpfs) for run, build and sweep,
and a truncated history chunk and database chunk, each of which must be reported by name.

Usage (counts printed as a table, or JSON with ``--json``)::

    nice -n 10 python bench/soak.py --kills 10 --faults          # the soak
    python bench/soak.py --kills 2 --json                        # the CI version (a test)
    nice -n 10 python bench/soak.py --only-remeshed --remeshed-kills 20   # issue 35
"""

from __future__ import annotations

import argparse
import json
import os
import random
import shutil
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import zarr

CASE = """
title = "soak: coarse axisymmetric screw"
[global]
model = "global_axisym"
mesh = "coarse"
implant_material = "steel"
[loads]
axial_N = 10000.0
[interface]
interference_mm = 0.01
[[interface.segments]]
model = "screw"
initial_ingrowth_mm = 0.25
[run]
max_iterations = {iterations}
database_step_MPa = {step}
"""

REMESHED = """
title = "soak: coarse side-plate femur, remeshed every 2 iterations"
[global]
model = "global_sideplate"
mesh = "coarse"
implant_material = "titanium"
[interface]
interference_mm = 0.01
[[interface.segments]]
model = "screw"
initial_ingrowth_mm = 0.25
[remodeling]
max_step_free_mm = 0.5
[run]
max_iterations = {iterations}
database_step_MPa = {step}
capacity_every = -1
remesh = true
remesh_every = 2
remesh_size_mm = 3.0
"""

SWEEP = """
title = "soak sweep"
base = "case.toml"
[parameters]
"interface.segments.0.initial_ingrowth_mm" = [0.1, 0.4]
"run.max_iterations" = [{iterations}]
"""

TIMING = {"scalars/t_global_s", "scalars/t_local_s"}


def hipstab_command() -> list[str]:
    script = Path(sys.executable).with_name("hipstab")
    if script.exists():
        return [str(script)]
    return [sys.executable, "-c", "import sys; from hipstab.cli.main import main; sys.exit(main())"]


class Soak:
    """Runs commands in their own process groups and keeps the counts."""

    def __init__(self, work: Path, seed: int, env: dict):
        self.work, self.rng, self.env = work, random.Random(seed), env
        self.cmd = hipstab_command()
        self.log: list[str] = []

    def run(self, args, check=True, timeout=900) -> subprocess.CompletedProcess:
        proc = subprocess.run(self.cmd + args, env=self.env, capture_output=True, text=True,
                              timeout=timeout, cwd=self.work)
        if check and proc.returncode != 0:
            raise RuntimeError(f"{' '.join(args)} failed ({proc.returncode}): {proc.stderr[-2000:]}")
        return proc

    def killed(self, args, delay: float) -> bool:
        """Start ``args``; SIGKILL its process group after ``delay`` s. True if it was killed
        (False: it finished first). Raises if a process of the group survives."""
        proc = subprocess.Popen(self.cmd + args, env=self.env, cwd=self.work,
                                stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
                                start_new_session=True)
        try:
            proc.wait(timeout=delay)
            err = proc.stderr.read().decode()
            if proc.returncode != 0:
                raise RuntimeError(f"{' '.join(args)} failed ({proc.returncode}): {err[-2000:]}")
            return False
        except subprocess.TimeoutExpired:
            pass
        os.killpg(proc.pid, signal.SIGKILL)
        proc.wait()
        proc.stderr.close()
        deadline = time.time() + 10
        while time.time() < deadline:
            try:
                os.killpg(proc.pid, 0)
            except ProcessLookupError:
                return True
            time.sleep(0.05)
        raise RuntimeError(f"processes of the killed group {proc.pid} survived SIGKILL")

    def timed(self, args) -> float:
        t0 = time.perf_counter()
        self.run(args)
        return time.perf_counter() - t0

    def soak(self, name: str, first: list[str], again, kills: int, span: float, compare,
             reset, first_second: bool = False) -> dict:
        """Kill ``first`` (then ``again()``) at random moments in [0, span] s until ``kills``
        kills have landed, resuming after each; finish with ``again()`` and ``compare()``.
        An attempt that finishes before its kill is compared too, then ``reset()`` starts
        a fresh chain (so every counted kill interrupts real work). ``first_second``: the
        first kill lands in the first second. The moments are reported (``moments_s``)."""
        counts = {"command": name, "kills": 0, "resumes": 0, "finished_before_kill": 0,
                  "arrays_compared": 0, "mismatches": 0, "mismatched": [], "moments_s": []}

        def check():
            n, bad = compare()
            counts["arrays_compared"] += n
            counts["mismatches"] += len(bad)
            counts["mismatched"] += bad

        args, attempts = first, 0
        while counts["kills"] < kills and attempts < 4 * kills:
            attempts += 1
            early = first_second and not counts["moments_s"]
            delay = self.rng.uniform(0.0, 1.0 if early else span)
            if self.killed(args, delay):
                counts["kills"] += 1
                counts["moments_s"].append(round(delay, 2))
                args = again()
                counts["resumes"] += 1
            else:
                counts["finished_before_kill"] += 1
                check()
                reset()
                args = first
        self.run(args)
        check()
        return counts


# --- comparisons -----------------------------------------------------------------------

def _arrays(path: Path) -> dict[str, zarr.Array]:
    root = zarr.open_group(str(path), mode="r")
    return {name: node for name, node in root.members(max_depth=None) if isinstance(node, zarr.Array)}


def compare_zarr(a: Path, b: Path, skip_arrays=(), skip_attrs=()) -> tuple[int, list[str]]:
    """(arrays compared, mismatching names) of two zarr stores, decoded values byte for byte."""
    xa, xb = _arrays(a), _arrays(b)
    bad = sorted(set(xa) ^ set(xb))
    compared = 0
    for name in sorted(set(xa) & set(xb)):
        if name in skip_arrays:
            continue
        compared += 1
        va, vb = np.asarray(xa[name][...]), np.asarray(xb[name][...])
        if va.dtype != vb.dtype or va.shape != vb.shape or va.tobytes() != vb.tobytes():
            bad.append(name)
    ga, gb = (zarr.open_group(str(p), mode="r").attrs.asdict() for p in (a, b))
    for key in sorted(set(ga) | set(gb)):
        if key not in skip_attrs and ga.get(key) != gb.get(key):
            bad.append(f"attrs.{key}")
    return compared, bad


def compare_run(a: Path, b: Path) -> tuple[int, list[str]]:
    n, bad = compare_zarr(a / "history.zarr", b / "history.zarr", skip_arrays=TIMING)
    sa, sb = (json.loads((p / "summary.json").read_text()) for p in (a, b))
    sa.pop("timings", None), sb.pop("timings", None)
    if sa != sb:
        bad.append(f"{b.name}/summary.json")
    return n + 1, bad


def compare_sweep(a: Path, b: Path) -> tuple[int, list[str]]:
    n, bad = 0, []
    for name in ("sweep.csv", "sweep.json"):
        n += 1
        ta = (a / name).read_bytes()
        tb = (b / name).read_bytes().replace(str(b).encode(), str(a).encode())
        if ta != tb:
            bad.append(name)
    for case in sorted(p.name for p in a.glob("case*")):
        m, wrong = compare_run(a / case, b / case)
        n += m
        bad += [f"{case}/{w}" for w in wrong]
    return n, bad


# --- the soak --------------------------------------------------------------------------

def continue_run(target: Path, first: list[str]) -> list[str]:
    """``hipstab resume`` once the run directory holds its record (``run.json``, written
    before any work) or a history, else ``first`` again (killed before it got that far)."""
    if (target / "run.json").exists() or (target / "history.zarr").exists():
        return ["resume", str(target), "--quiet"]
    return first


def remeshed_soak(soak: Soak, kills: int, iterations: int, step: float) -> dict:
    """A remeshed run (coarse side-plate femur, remeshed every 2 iterations) killed at
    ``kills`` random moments, the first within its first second, resumed after each."""
    work = soak.work
    (work / "remeshed.toml").write_text(REMESHED.format(iterations=iterations, step=step))
    soak.run(["run", "remeshed.toml", "--out", "ref_remeshed_warm", "--quiet"])  # database built
    span = soak.timed(["run", "remeshed.toml", "--out", "ref_remeshed", "--quiet"])
    target = work / "soak_remeshed"
    first = ["run", "remeshed.toml", "--out", str(target), "--quiet"]
    out = soak.soak("hipstab run (remeshed)", first, lambda: continue_run(target, first), kills,
                    span, lambda: compare_run(work / "ref_remeshed", target),
                    lambda: shutil.rmtree(target), first_second=True)
    out["span_s"] = round(span, 1)
    out["remeshes"] = int(np.nansum(zarr.open_group(str(work / "ref_remeshed" / "history.zarr"),
                                                    mode="r")["scalars/remeshed"][:]))
    return out


def kill_soak(soak: Soak, kills: int, iterations: int, step: float, sweep_workers: int,
              build_workers: int = 2) -> list[dict]:
    work = soak.work
    (work / "case.toml").write_text(CASE.format(iterations=iterations, step=step))
    (work / "sweep.toml").write_text(SWEEP.format(iterations=max(2, iterations // 2)))
    results = []

    # build: reference straight into the cache path the run will use
    from hipstab.database.cache import database_path
    from hipstab.feedback.lookups import local_settings
    from hipstab.config.case import load_case
    from hipstab.registry import get_registry

    case = load_case(work / "case.toml")
    screw = get_registry().local_model("screw")()
    cached = database_path(screw, "roller", local_settings(case), step,
                           root=Path(soak.env["HIPSTAB_CACHE"]))
    build = ["db", "build", "screw", "--step", f"{step:g}", "--workers", str(build_workers), "--quiet"]
    span = soak.timed(build + ["--out", str(cached)])
    out = work / "soak.zarr"
    results.append(soak.soak("hipstab db build", build + ["--out", str(out)],
                             lambda: build + ["--out", str(out)], kills, span,
                             lambda: compare_zarr(cached, out, skip_attrs=("created",)),
                             lambda: shutil.rmtree(out)))

    # run: reference, then killed and resumed
    span = soak.timed(["run", "case.toml", "--out", "ref_run", "--quiet"])
    target = work / "soak_run"
    first = ["run", "case.toml", "--out", str(target), "--quiet"]
    results.append(soak.soak(
        "hipstab run", first, lambda: continue_run(target, first), kills, span,
        lambda: compare_run(work / "ref_run", target), lambda: shutil.rmtree(target)))

    # sweep
    sweep = ["sweep", "sweep.toml", "--workers", str(sweep_workers), "--quiet", "--out"]
    span = soak.timed(sweep + ["ref_sweep"])
    results.append(soak.soak(
        "hipstab sweep", sweep + ["soak_sweep"], lambda: sweep + ["soak_sweep"], kills, span,
        lambda: compare_sweep(work / "ref_sweep", work / "soak_sweep"),
        lambda: shutil.rmtree(work / "soak_sweep")))
    return results


def _mount(path: Path, options: str) -> None:
    path.mkdir(parents=True, exist_ok=True)
    subprocess.run(["mount", "-t", "tmpfs", "-o", options, "tmpfs", str(path)], check=True)


def fault_checks(soak: Soak, disk_kb: int = 700) -> list[dict]:
    """Disk full mid-run, read-only output directories, truncated chunks (needs root)."""
    work = soak.work
    out = []
    # disk full: a small tmpfs fills up after a few history rows, then is enlarged
    disk = work / "disk"
    _mount(disk, f"size={disk_kb}k")
    try:
        p = soak.run(["run", "case.toml", "--out", str(disk / "run"), "--quiet"], check=False)
        lines = p.stderr.strip().splitlines()
        committed = int(np.asarray(zarr.open_group(str(disk / "run" / "history.zarr"), mode="r")
                                   ["committed"][:]).sum()) if (disk / "run" / "history.zarr").exists() else 0
        subprocess.run(["mount", "-o", "remount,size=64m", str(disk)], check=True)
        q = soak.run(["resume", str(disk / "run"), "--quiet"], check=False)
        n, mism = compare_run(work / "ref_run", disk / "run") if q.returncode == 0 else (0, ["resume failed"])
        out.append({"check": "disk full mid-run", "exit": p.returncode, "stderr_lines": len(lines),
                    "message": lines[-1] if lines else "", "rows_before_full": committed,
                    "resume_exit": q.returncode, "arrays_compared": n, "mismatches": len(mism)})
    finally:
        subprocess.run(["umount", str(disk)], check=False)
    # read-only output directory
    ro = work / "readonly"
    _mount(ro, "ro,size=1m")
    try:
        for name, args in (("run", ["run", "case.toml", "--out", str(ro / "run")]),
                           ("db build", ["db", "build", "screw", "--step", "30", "--workers", "0",
                                         "--out", str(ro / "db.zarr")]),
                           ("sweep", ["sweep", "sweep.toml", "--workers", "0", "--out", str(ro / "sw")])):
            t0 = time.perf_counter()
            p = soak.run(args + ["--quiet"], check=False)
            lines = p.stderr.strip().splitlines()
            out.append({"check": f"read-only output ({name})", "exit": p.returncode,
                        "stderr_lines": len(lines), "message": lines[-1] if lines else "",
                        "seconds": round(time.perf_counter() - t0, 2),
                        "written": sorted(x.name for x in ro.iterdir())})
    finally:
        subprocess.run(["umount", str(ro)], check=False)
    # a truncated history chunk and database chunk
    broken = work / "broken_run"
    shutil.copytree(work / "ref_run", broken)
    chunk = broken / "history.zarr" / "sites" / "h" / "c" / "1" / "0"
    chunk.write_bytes(chunk.read_bytes()[: max(1, chunk.stat().st_size // 2)])
    p = soak.run(["report", str(broken)], check=False)
    out.append({"check": "truncated history chunk", "exit": p.returncode,
                "message": p.stderr.strip().splitlines()[-1] if p.stderr.strip() else ""})
    db = work / "broken.zarr"
    shutil.copytree(work / "soak.zarr", db)
    chunk = next(f for f in sorted((db / "h_b" / "c").rglob("*")) if f.is_file())
    chunk.write_bytes(chunk.read_bytes()[:40])
    p = soak.run(["db", "query", str(db), "--sigma-x", "0", "--sigma-y", "-10", "--h", "0.2",
                  "--dt", "1"], check=False)
    out.append({"check": "truncated database chunk", "exit": p.returncode,
                "message": p.stderr.strip().splitlines()[-1] if p.stderr.strip() else ""})
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--kills", type=int, default=10, help="kills per command (default 10)")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--iterations", type=int, default=6, help="max_iterations of the run")
    ap.add_argument("--step", type=float, default=15.0, help="database step, MPa")
    ap.add_argument("--sweep-workers", type=int, default=2, help="dask workers of the sweep")
    ap.add_argument("--build-workers", type=int, default=2, help="dask workers of the build")
    ap.add_argument("--faults", action="store_true", help="disk full, read-only, truncation (root)")
    ap.add_argument("--remeshed-kills", type=int, default=0, metavar="N",
                    help="also kill a remeshed run N times (the first in its first second; 20: "
                    "the issue-35 soak)")
    ap.add_argument("--remeshed-iterations", type=int, default=8)
    ap.add_argument("--only-remeshed", action="store_true",
                    help="skip the build, run and sweep soaks")
    ap.add_argument("--disk-kb", type=int, default=700, help="size of the disk that fills up")
    ap.add_argument("--work", type=Path, help="work directory (default: a temporary one)")
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args(argv)
    work = args.work or Path(tempfile.mkdtemp(prefix="hipstab-soak-"))
    work.mkdir(parents=True, exist_ok=True)
    env = {**os.environ, "HIPSTAB_CACHE": str(work / "cache")}
    soak = Soak(work, args.seed, env)
    t0 = time.perf_counter()
    report = {"kills_per_command": args.kills, "seed": args.seed,
              "soak": [] if args.only_remeshed else kill_soak(
                  soak, args.kills, args.iterations, args.step, args.sweep_workers,
                  args.build_workers)}
    if args.remeshed_kills:
        report["soak"].append(remeshed_soak(soak, args.remeshed_kills, args.remeshed_iterations,
                                            args.step))
    if args.faults:
        report["faults"] = fault_checks(soak, args.disk_kb)
    report["seconds"] = round(time.perf_counter() - t0, 1)
    if args.json:
        print(json.dumps(report, indent=2))
    else:
        print(f"{'command':24s} {'kills':>5s} {'resumes':>7s} {'early':>5s} {'arrays':>6s} {'mismatches':>10s}")
        for r in report["soak"]:
            print(f"{r['command']:24s} {r['kills']:5d} {r['resumes']:7d} {r['finished_before_kill']:5d} "
                  f"{r['arrays_compared']:6d} {r['mismatches']:10d}  {' '.join(r['mismatched'])}")
            print(f"{'':24s} kill moments (s): {' '.join(f'{m:g}' for m in r['moments_s'])}")
        for f in report.get("faults", []):
            print(json.dumps(f))
        print(f"{report['seconds']} s in {work}")
    bad = sum(r["mismatches"] for r in report["soak"])
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
