"""Resources of a long remeshed run (issue 35): memory per 100 iterations, history size per
iteration, and which arrays the history's bytes are in.

    nice -n 10 python bench/long_run_resources.py cases/table7/case1.toml --out DIR \
        [--max-time 10000] [--db-step 5] [--offset-corners] [--keep-mesh-counts]

Runs the case in this process with ``[run] remesh = true`` (size 4 mm, threshold 0.3,
λ* first and last only) and an observer that reads the resident set size (VmRSS) after
every iteration and the bytes of ``history.zarr`` on disk at every 10th (the rows of a
chunk are written together, every 10; the bytes per iteration count the written rows). The shipped ``[global.mesh_counts]`` is dropped
unless ``--keep-mesh-counts`` (a remeshing run refused it when this was written). Prints
and writes ``DIR/resources.json``: per 100 iterations the peak RSS (MiB) and the history's
bytes per iteration so far, then the bytes per array group.
"""

from __future__ import annotations

import argparse
import json
import re
import time
from pathlib import Path

from hipstab.hookspecs import hookimpl


def rss_mib() -> float:
    text = Path("/proc/self/status").read_text()
    return int(re.search(r"VmRSS:\s+(\d+) kB", text).group(1)) / 1024


def du(path: Path) -> int:
    return sum(p.stat().st_size for p in path.rglob("*") if p.is_file())


class Meter:
    """Per iteration: RSS; every 10th: the history's bytes on disk."""

    def __init__(self, history: Path, log: Path):
        self.history, self.log = history, log
        self.rows: list[dict] = []
        self.t0 = time.perf_counter()

    @hookimpl
    def hipstab_iteration(self, state):
        row = {"iteration": state.iteration, "time": float(state.time), "rss_mib": rss_mib(),
               "remeshed": bool(state.scalars.get("remeshed", 0) == 1.0),
               "wall_s": round(time.perf_counter() - self.t0, 1)}
        if state.iteration % 10 == 0 and self.history.exists():
            row["history_bytes"] = du(self.history)  # rows up to iteration - 10 written
        self.rows.append(row)
        with self.log.open("a") as f:  # kept when the run is stopped (Ctrl-C) before its end
            f.write(json.dumps(row) + "\n")


def windows(rows: list[dict], width: int = 100) -> list[dict]:
    out = []
    for start in range(0, rows[-1]["iteration"], width):
        part = [r for r in rows if start < r["iteration"] <= start + width]
        if not part:
            continue
        sized = [r for r in part if "history_bytes" in r]
        w = {"iterations": f"{start + 1}-{part[-1]['iteration']}",
             "t_end": round(part[-1]["time"], 1), "peak_rss_mib": round(max(r["rss_mib"] for r in part), 1),
             "remeshes": sum(r["remeshed"] for r in part)}
        if sized:
            last = sized[-1]
            written = max(1, last["iteration"] - 10)
            w["history_mib"] = round(last["history_bytes"] / 2**20, 2)
            w["history_kib_per_iteration"] = round(last["history_bytes"] / written / 1024, 1)
        out.append(w)
    return out


def groups(history: Path) -> dict[str, float]:
    """MiB on disk per top-level array or group of ``history.zarr``."""
    out = {}
    for child in sorted(history.iterdir()):
        if child.is_dir():
            out[child.name] = round(du(child) / 2**20, 3)
    return out


def main(argv=None) -> int:
    """Run and report (a SIGINT or SIGTERM stops the run after its iteration under way and
    reports the iterations done; ``DIR/resources.jsonl`` has every row as it comes)."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("case")
    ap.add_argument("--out", required=True, type=Path)
    ap.add_argument("--max-time", type=float, default=10000.0)
    ap.add_argument("--max-iterations", type=int, default=5000)
    ap.add_argument("--db-step", type=float, default=5.0)
    ap.add_argument("--offset-corners", action="store_true")
    ap.add_argument("--keep-mesh-counts", action="store_true")
    a = ap.parse_args(argv)
    import hipstab
    from hipstab.config.case import loads
    from hipstab.feedback import run

    text = Path(a.case).read_text()
    if not a.keep_mesh_counts:
        text = re.sub(r"\[global\.mesh_counts\]\n(?:[a-z_]+\s*=.*\n)*", "", text)
    changes = {"run.max_iterations": a.max_iterations, "run.database_step_MPa": a.db_step,
               "run.capacity_every": 0, "run.remesh": True, "run.remesh_size_mm": 4.0,
               "run.max_time": a.max_time}
    if a.offset_corners:
        changes["remodeling.offset_corners"] = True
    case = hipstab.override(loads(text, a.case), changes)
    a.out.mkdir(parents=True, exist_ok=True)
    meter = Meter(a.out / "history.zarr", a.out / "resources.jsonl")
    t0 = time.perf_counter()
    try:
        summary = run(case, a.out, quiet=True, observers=[meter])
    except KeyboardInterrupt as exc:  # stopped by a signal: report the iterations done
        summary = {"status": "stopped", "reason": str(getattr(exc, "signame", "interrupt")),
                   "iterations": len(meter.rows), "time": meter.rows[-1]["time"] if meter.rows else 0,
                   "metrics": {}}
    rows = meter.rows
    report = {"case": a.case, "overrides": changes, "mesh_counts_dropped": not a.keep_mesh_counts,
              "status": summary["status"], "reason": summary["reason"],
              "iterations": summary["iterations"], "time": summary["time"],
              "remeshes": int(sum(r["remeshed"] for r in rows)),
              "wall_s": round(time.perf_counter() - t0, 1),
              "history_mib": round(du(a.out / "history.zarr") / 2**20, 2),
              "history_kib_per_iteration": round(du(a.out / "history.zarr") / max(1, len(rows)) / 1024, 1),
              "per_100_iterations": windows(rows), "history_groups_mib": groups(a.out / "history.zarr"),
              "vtu_mib": round(du(a.out / "vtu") / 2**20, 2)}
    (a.out / "resources.json").write_text(json.dumps({**report, "rows": rows}, indent=1))
    print(json.dumps(report, indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
