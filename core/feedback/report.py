"""``hipstab report``: summary and plots re-drawn from a run's history alone."""

from __future__ import annotations

import json
from pathlib import Path

from core.resolve import resolve

from .run import load_run_case
from .summary import compute_summary
from .plots import draw_all


def report(out: str | Path) -> dict:
    out = Path(out)
    case, history = load_run_case(out)
    resolved = resolve(case, str(out))
    geometry0 = resolved.global_model.build(case.global_.mesh, resolved.implant)
    a = history.attrs
    old = {}
    if (out / "summary.json").exists():
        old = json.loads((out / "summary.json").read_text())
    status = a.get("final_status", "running")
    summary = compute_summary(history, geometry0, status, a.get("final_reason", ""),
                              old.get("timings", {}))
    (out / "summary.json").write_text(json.dumps(summary, indent=2))
    draw_all(out, history, geometry0)
    return summary
