"""The run's history store ``history.zarr`` (SPEC §6) and the run-directory lock.

Layout: ``sites/<field>`` (R, m), ``surfaces/<name>/<field>`` (R, k[, 2]),
``mesh_nodes`` (R, N, 2), ``scalars/<name>`` (R,), ``status`` (R,) int8 and ``committed``
(R,) bool, with R = max_iterations and row i = iteration i + 1. Every array is chunked one
row per chunk. A row counts as written only once ``committed[i]`` is set, which is done
last; a killed run resumes after its last committed row. Attributes hold the case
(``case_json``), versions, the site layout and the stop reasons.
"""

from __future__ import annotations

import asyncio
import json
import os
from pathlib import Path
from typing import Any

import numpy as np
import zarr
from zarr.core.sync import sync

from hipstab.core.errors import InputError

from .state import STATUSES, IterationRecord

SITE_FIELDS = {
    "h": "f8", "f_eff": "f8", "s_max": "f8", "pressure_rest": "f8", "pressure_peak": "f8",
    "shear_peak": "f8", "micromotion": "f8", "sigma_x": "f8", "sigma_y": "f8", "status": "i1",
    "detached": "i1", "gap": "f8", "x": "f8", "y": "f8", "dh": "f8",
}
SURFACE_FIELDS = {"position": 2, "stimulus": 0, "U": 0, "displacement": 2}
SCALARS = ("time", "dt", "dt_scale", "clamped", "t_global_s", "t_local_s", "worst_jacobian",
           "contact_iterations", "newton_rest", "newton_peak", "calcar_resorption_mm2",
           "lateral_corner_resorption_mm2", "interface_resorbed_medial_mm",
           "interface_resorbed_lateral_mm", "interface_shear_capacity_N", "load_factor")
"""Per-iteration scalars; the last six are the outcome series (``metrics.SERIES``, λ*)."""


class History:
    """Append-only, row-committed zarr history of one run."""

    def __init__(self, group: zarr.Group, path: Path):
        self.group, self.path = group, path
        self._arrays: dict[str, zarr.Array] = {}
        self._writer = None  # background writer of write_behind(), created on first use
        self._pending = None

    def _array(self, name: str) -> zarr.Array:
        """The array ``name``, opened once (opening reads its metadata from disk)."""
        a = self._arrays.get(name)
        if a is None:
            a = self._arrays[name] = self.group[name]
        return a

    @classmethod
    def create(cls, path: Path, *, attrs: dict[str, Any], rows: int, n_sites: int,
               surfaces: dict[str, int], n_nodes: int) -> History:
        g = zarr.open_group(str(path), mode="w-")
        g.attrs.update({**attrs, "rows": rows, "surfaces": surfaces, "reasons": {}})
        for name, dt in SITE_FIELDS.items():
            fill = -1 if dt == "i1" else np.nan
            g.create_array(f"sites/{name}", shape=(rows, n_sites), chunks=(1, n_sites), dtype=dt,
                           fill_value=fill)
        for sname, k in surfaces.items():
            for field, width in SURFACE_FIELDS.items():
                shape = (rows, k, width) if width else (rows, k)
                g.create_array(f"surfaces/{sname}/{field}", shape=shape, chunks=(1,) + shape[1:],
                               dtype="f8", fill_value=np.nan)
        g.create_array("mesh_nodes", shape=(rows, n_nodes, 2), chunks=(1, n_nodes, 2), dtype="f8",
                       fill_value=np.nan)
        for name in SCALARS:
            g.create_array(f"scalars/{name}", shape=(rows,), chunks=(1,), dtype="f8", fill_value=np.nan)
        g.create_array("status", shape=(rows,), chunks=(1,), dtype="i1", fill_value=-1)
        g.create_array("committed", shape=(rows,), chunks=(1,), dtype="bool", fill_value=False)
        return cls(g, path)

    @classmethod
    def open(cls, path: Path, mode: str = "r") -> History:
        try:
            g = zarr.open_group(str(path), mode=mode)
            g["committed"]
        except Exception as exc:  # corrupt, truncated or not a history store
            raise InputError(f"not a readable history store ({type(exc).__name__}: {exc})",
                             file=str(path)) from None
        return cls(g, path)

    @property
    def attrs(self) -> dict[str, Any]:
        return dict(self.group.attrs)

    @property
    def n_committed(self) -> int:
        c = np.asarray(self.group["committed"][:])
        bad = np.flatnonzero(~c)
        n = int(bad[0]) if bad.size else len(c)
        if c[n:].any():
            raise InputError("committed rows are not contiguous (store damaged)", file=str(self.path))
        return n

    def write_behind(self, rec: IterationRecord) -> None:
        """Queue ``rec`` to be written (in order, by one background thread) while the caller
        goes on with the next iteration; :meth:`flush` waits for it. A failed write is raised
        by the next call or by ``flush``. Rows still count only once committed, so a killed
        run loses at most the rows in flight and resumes as before."""
        from concurrent.futures import ThreadPoolExecutor

        self.flush()
        if self._writer is None:
            self._writer = ThreadPoolExecutor(max_workers=1, thread_name_prefix="hipstab-history")
        self._pending = self._writer.submit(self.write, rec)

    def flush(self) -> None:
        """Wait for the queued row (if any); raise its error."""
        pending, self._pending = self._pending, None
        if pending is not None:
            pending.result()

    def close(self) -> None:
        """Flush and stop the background writer."""
        try:
            self.flush()
        finally:
            if self._writer is not None:
                self._writer.shutdown(wait=True)
                self._writer = None

    def write(self, rec: IterationRecord) -> None:
        """Write one iteration's row, then mark it committed."""
        i = rec.iteration - 1
        g = self.group
        row = [(f"sites/{name}", np.asarray(rec.state.last_dh if name == "dh" else rec.sites[name]))
               for name in SITE_FIELDS]
        row += [(f"surfaces/{sname}/{field}", np.asarray(val))
                for sname, fields in rec.surfaces.items() for field, val in fields.items()]
        row += [("mesh_nodes", rec.mesh_nodes), ("status", STATUSES.index(rec.status))]
        # a series the record does not carry (an iteration run outside run()) is stored as NaN
        row += [(f"scalars/{name}", rec.scalars.get(name, np.nan)) for name in SCALARS]
        self._write_row(i, row)
        if rec.reason:
            reasons = dict(g.attrs.get("reasons", {}))
            reasons[str(rec.iteration)] = rec.reason
            g.attrs["reasons"] = reasons
        self._array("committed")[i] = True

    def _write_row(self, i: int, row: list[tuple[str, Any]]) -> None:
        """Write row ``i`` of every named array; all writes have finished when this returns.

        The writes are issued together on zarr's event loop (one round trip instead of one per
        array: half the CPU time of a row)."""
        arrays = [(self._array(name), value) for name, value in row]

        async def write_all():
            await asyncio.gather(*(arr._async_array.setitem(i, value) for arr, value in arrays))

        sync(write_all())

    def site(self, name: str, n: int | None = None) -> np.ndarray:
        n = self.n_committed if n is None else n
        return np.asarray(self.group[f"sites/{name}"][:n])

    def surface(self, sname: str, field: str, n: int | None = None) -> np.ndarray:
        n = self.n_committed if n is None else n
        return np.asarray(self.group[f"surfaces/{sname}/{field}"][:n])

    def scalar(self, name: str, n: int | None = None) -> np.ndarray:
        n = self.n_committed if n is None else n
        return np.asarray(self.group[f"scalars/{name}"][:n])

    def statuses(self, n: int | None = None) -> list[str]:
        n = self.n_committed if n is None else n
        return [STATUSES[int(c)] for c in self.group["status"][:n]]

    def mesh_nodes(self, row: int) -> np.ndarray:
        return np.asarray(self.group["mesh_nodes"][row])


class RunLock:
    """An exclusive lock file in the run directory; a stale lock of a dead process is taken."""

    def __init__(self, directory: Path):
        self.path = Path(directory) / "run.lock"

    def __enter__(self) -> RunLock:
        self.path.parent.mkdir(parents=True, exist_ok=True)
        for _ in range(2):
            try:
                fd = os.open(self.path, os.O_CREAT | os.O_EXCL | os.O_WRONLY)
            except FileExistsError:
                if _alive(self.path):
                    raise InputError("another run is using this directory (run.lock held by a live "
                                     "process)", file=str(self.path.parent)) from None
                self.path.unlink(missing_ok=True)
                continue
            with os.fdopen(fd, "w") as fh:
                json.dump({"pid": os.getpid()}, fh)
            return self
        raise InputError("cannot take run.lock", file=str(self.path.parent))

    def __exit__(self, *exc) -> None:
        self.path.unlink(missing_ok=True)


def _alive(lock: Path) -> bool:
    try:
        pid = int(json.loads(lock.read_text())["pid"])
    except Exception:
        return False
    if pid == os.getpid():
        return True
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True
