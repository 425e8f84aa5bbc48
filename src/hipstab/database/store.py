"""The zarr 3 layout of an ingrowth database (docs/spec.md §4) and its integrity checks.

Group attributes: the identity of :mod:`hipstab.database.identity` plus ``created``,
``status_codes`` and ``layout_complete``. Arrays (axes σx × σy × h_init × t):

=========  ==========================  =======  ==================================
name       shape                       dtype    meaning
=========  ==========================  =======  ==================================
sigma_x    (nx,)                       f8       σx grid, MPa (normal stress on the cell side)
sigma_y    (ny,)                       f8       σy grid, MPa (normal stress on the top)
h_init     (2,)                        f8       start ingrowths (h_min side, h_max side), mm
t          (nt,)                       f8       remodeling time samples
h_b        (nx, ny, 2, nt)             f8       ingrowth at the wall (B), mm
h_m        (nx, ny, 2, nt)             f8       ingrowth in the middle, mm
t_end      (nx, ny, 2)                 f8       time the trajectory stopped
status     (nx, ny, 2)                 i1       stop reason (codes in attrs), −1 = not computed
steps      (nx, ny, 2)                 i4       local simulation steps taken
done       (nx, ny)                    u1       1 once every array of that point is written
=========  ==========================  =======  ==================================

Data arrays are chunked one σx row × ``chunk_sigma_y`` σy values × both starts × all
times, so one build task owns exactly one chunk of every array and writes ``done``
last. Chunk files are written atomically by zarr's local store; a chunk that cannot be
decoded, or a point marked done whose data are missing, is reported as corruption.
"""

from __future__ import annotations

import datetime as _dt
from pathlib import Path
from typing import Any

import numpy as np
import zarr

from hipstab.database.grid import StressGrid, TimeGrid
from hipstab.database.identity import FORMAT, check_matches
from hipstab.support.errors import InputError

STATUS_CODES = {"equilibrium": 0, "full": 1, "resorbed": 2, "step_limit": 3, "time_limit": 4,
                "unmeshable": 5}
"""Stop reasons of the local simulation as stored in ``status``; −1 means not computed."""
STATUS_NAMES = {v: k for k, v in STATUS_CODES.items()}

DATA_ARRAYS = ("h_b", "h_m", "t_end", "status", "steps")


def create_store(path: Path, ident: dict[str, Any], grid: StressGrid, times: TimeGrid,
                 h_init: tuple[float, float], chunk_y: int) -> zarr.Group:
    """Create (overwrite) the store at ``path`` with empty arrays and the attributes."""
    root = zarr.open_group(str(path), mode="w")
    root.attrs.update({**ident, "created": _dt.datetime.now(_dt.timezone.utc).isoformat(),
                       "status_codes": STATUS_CODES, "layout_complete": False})
    n, t = grid.n, times.values
    coords = {"sigma_x": grid.values, "sigma_y": grid.values,
              "h_init": np.asarray(h_init, float), "t": t}
    for name, values in coords.items():
        arr = root.create_array(name, shape=values.shape, chunks=values.shape, dtype="f8")
        arr[:] = values
    cy = min(chunk_y, n)
    spec = {
        "h_b": ((n, n, 2, t.size), (1, cy, 2, t.size), "f8", np.nan),
        "h_m": ((n, n, 2, t.size), (1, cy, 2, t.size), "f8", np.nan),
        "t_end": ((n, n, 2), (1, cy, 2), "f8", np.nan),
        "status": ((n, n, 2), (1, cy, 2), "i1", -1),
        "steps": ((n, n, 2), (1, cy, 2), "i4", -1),
        "done": ((n, n), (1, cy), "u1", 0),
    }
    for name, (shape, chunks, dtype, fill) in spec.items():
        root.create_array(name, shape=shape, chunks=chunks, dtype=dtype, fill_value=fill)
    from hipstab.config.units import DATABASE_UNITS

    for name, unit in DATABASE_UNITS.items():
        root[name].attrs["unit"] = unit
    root.attrs["layout_complete"] = True
    return root


def open_store(path: Path | str, mode: str = "r") -> zarr.Group:
    """Open an existing database; :class:`InputError` if it is not one or is damaged."""
    path = Path(path)
    if not (path / "zarr.json").is_file():
        raise InputError("no ingrowth database here (zarr.json missing)", file=str(path))
    try:
        root = zarr.open_group(str(path), mode=mode)
        attrs = root.attrs.asdict()
    except Exception as exc:  # any decode failure of the metadata is corruption
        raise InputError(f"corrupt database metadata ({type(exc).__name__}: {exc})",
                         file=str(path)) from None
    if attrs.get("format") != FORMAT:
        raise InputError(f"not an ingrowth database (format = {attrs.get('format')!r})",
                         file=str(path), field="format")
    if not attrs.get("layout_complete"):
        raise InputError("truncated database: its arrays were never all created "
                         "(rebuild with the same command)", file=str(path), field="layout_complete")
    missing = [n for n in ("sigma_x", "sigma_y", "h_init", "t", "done", *DATA_ARRAYS)
               if n not in root]
    if missing:
        raise InputError(f"truncated database: arrays {', '.join(missing)} missing",
                         file=str(path))
    return root


def read_array(root: zarr.Group, name: str, path: Path | str,
               selection: Any = slice(None)) -> np.ndarray:
    """Read ``root[name][selection]``; a chunk that does not decode is reported."""
    try:
        return np.asarray(root[name][selection])
    except Exception as exc:
        raise InputError(f"corrupt chunk in array {name!r} ({type(exc).__name__}: {exc})",
                         file=str(path), field=name) from None


def read_done(root: zarr.Group, path: Path | str) -> tuple[np.ndarray, list[str]]:
    """The done mask, reading chunk by chunk: corrupt chunks count as not done.

    Returns the mask and one message per corrupt chunk (so a resuming build recomputes
    and reports them instead of trusting or crashing on them).
    """
    arr = root["done"]
    n_x, n_y = arr.shape
    cy = arr.chunks[1]
    mask = np.zeros((n_x, n_y), dtype=bool)
    problems = []
    for i in range(n_x):
        for j0 in range(0, n_y, cy):
            try:
                mask[i, j0:j0 + cy] = np.asarray(arr[i, j0:j0 + cy]) == 1
            except Exception as exc:
                problems.append(f"done chunk (row {i}, columns {j0}…) corrupt: "
                                f"{type(exc).__name__}")
    return mask, problems


def verify_done_data(root: zarr.Group, path: Path | str, done: np.ndarray) -> list[tuple[int, int]]:
    """Grid points marked done whose data are missing or undecodable (to recompute)."""
    n_x, n_y = done.shape
    cy = root["done"].chunks[1]
    bad = []
    for i in range(n_x):
        for j0 in range(0, n_y, cy):
            sel = done[i, j0:j0 + cy]
            if not sel.any():
                continue
            try:
                hb = np.asarray(root["h_b"][i, j0:j0 + cy])[sel]
                hm = np.asarray(root["h_m"][i, j0:j0 + cy])[sel]
                st = np.asarray(root["status"][i, j0:j0 + cy])[sel]
                te = np.asarray(root["t_end"][i, j0:j0 + cy])[sel]
                ok = (np.isfinite(hb).all() and np.isfinite(hm).all() and (st >= 0).all()
                      and np.isfinite(te).all())
            except Exception:
                ok = False
            if not ok:
                bad.append((i, j0))
    return bad


def check_identity(root: zarr.Group, expected: dict[str, Any], path: Path | str,
                   keys: tuple[str, ...] | None = None) -> None:
    """Refuse a store whose identity attributes differ from ``expected``."""
    kwargs = {} if keys is None else {"keys": keys}
    check_matches(root.attrs.asdict(), expected, str(path), **kwargs)


def disk_size(path: Path | str) -> int:
    """Bytes of every file under ``path``."""
    return sum(p.stat().st_size for p in Path(path).rglob("*") if p.is_file())
