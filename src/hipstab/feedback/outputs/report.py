"""``hipstab report``: summary and plots re-drawn from a run's history alone."""

from __future__ import annotations

import json
from pathlib import Path

from hipstab.feedback.case_analysis import build_geometry
from hipstab.config.resolve import resolve

from hipstab.feedback.rundir import load_run_case
from .summary import write_outputs


def report(out: str | Path) -> dict:
    out = Path(out)
    case, history = load_run_case(out)
    resolved = resolve(case, str(out))
    geometry0 = build_geometry(resolved)
    a = history.attrs
    old = json.loads((out / "summary.json").read_text()) if (out / "summary.json").exists() else {}
    return write_outputs(out, history, geometry0, status=a.get("final_status", "running"),
                         reason=a.get("final_reason", ""), timings=old.get("timings", {}))
