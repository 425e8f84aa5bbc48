"""``run.json``: what a run directory is a run of, written (atomically) before any work.

A run writes it first, under its lock, before databases are built or ``history.zarr`` is
made, so ``hipstab resume DIR`` can start or continue the run from any moment: with a
history it continues from the last committed row, without one it starts the recorded case
afresh (the result is that of an uninterrupted run either way). Fields: ``case_json`` (the
case, :func:`hipstab.config.case.unstructure`), ``local_mode``, ``case_file`` (for messages)
and ``hipstab_version``.
"""

from __future__ import annotations

import json
import os
from pathlib import Path
from typing import Any

from hipstab.version import __version__
from hipstab.config.case import Case, structure, unstructure
from hipstab.support.errors import InputError

RECORD = "run.json"


def case_json(case: Case) -> str:
    """The canonical JSON of ``case`` (as stored in ``run.json`` and the history)."""
    return json.dumps(unstructure(case))


def write_record(out: Path, case: Case, mode: str, file: str) -> None:
    """Write ``out/run.json`` atomically (a temporary file renamed into place)."""
    data = {"case_json": case_json(case), "local_mode": mode, "case_file": file,
            "hipstab_version": __version__}
    tmp = out / f".{RECORD}.{os.getpid()}.tmp"
    tmp.write_text(json.dumps(data, indent=1))
    os.replace(tmp, out / RECORD)


def read_record(out: Path) -> dict[str, Any] | None:
    """The record of ``out`` (None if there is none); InputError if it is damaged."""
    path = Path(out) / RECORD
    try:
        data = json.loads(path.read_text())
        if not isinstance(data, dict) or not isinstance(data.get("case_json"), str):
            raise ValueError("not a run record")
        json.loads(data["case_json"])
    except FileNotFoundError:
        return None
    except IsADirectoryError:
        raise InputError("is a directory, expected the run record (a file)", file=str(path)) from None
    except (OSError, ValueError) as exc:
        raise InputError(f"damaged run record ({type(exc).__name__}: {exc})", file=str(path)) from None
    return data


def record_case(record: dict[str, Any], out: Path) -> Case:
    """The case of a run record."""
    return structure(json.loads(record["case_json"]), str(Path(out) / RECORD))


def remove_record(out: Path) -> None:
    (Path(out) / RECORD).unlink(missing_ok=True)
