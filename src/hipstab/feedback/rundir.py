"""A run directory read back: its case (from the history's attributes) and its history."""

from __future__ import annotations

import json
from pathlib import Path

from hipstab.config.case import Case, structure
from hipstab.feedback.history import History

HISTORY = "history.zarr"
"""The history store's name inside a run directory."""


def load_run_case(out: Path) -> tuple[Case, History]:
    history = History.open(Path(out) / HISTORY, mode="r+")
    history.verify()
    a = history.attrs
    return structure(json.loads(a["case_json"]), str(out / HISTORY)), history


def read_run_case(out: Path) -> tuple[Case, History]:
    """The case and history of the run in ``out``, opened read-only and without
    :meth:`History.verify` (which reads every chunk): for read-outs of a finished run."""
    history = History.open(Path(out) / HISTORY)
    return structure(json.loads(history.attrs["case_json"]), str(Path(out) / HISTORY)), history
