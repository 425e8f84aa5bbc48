"""The run's history store ``history.zarr`` (docs/spec.md §6) and the run-directory lock.

Layout: ``sites/<field>`` (R, m), ``surfaces/<name>/<field>`` (R, k[, 2]),
``mesh_nodes`` (R, N, 2), ``scalars/<name>`` (R,), ``status`` (R,) int8 and ``committed``
(R,) bool, with R = max_iterations and row i = iteration i + 1. A 3-D run's store (attribute
``dim`` = 3; a store without it is 2-D) has ``mesh_nodes`` (R, N, 3), surface ``position`` and
``displacement`` (R, k, 3) in the order of the surface's ``points``, the sites' ``z`` beside
``x``, ``y``, the 3-D outcome series (:data:`SCALARS_3D`) and ``warm/<state>_<field>``, the
contact forces the next iteration's Newtons start from (:data:`WARM_FIELDS`; a resume reads
them, so it starts where the uninterrupted run did). Every array is chunked
:data:`ROWS_PER_CHUNK` rows per chunk (stores written before 2026-12-15: one row per chunk;
both are read and resumed). Rows are kept in memory until their chunk is complete or the
run ends (:meth:`History.flush`), then each array's block is written in one chunk write — a
row of ~50 small arrays cost ~50 ms as one file per array and row. A row counts as written
only once ``committed[i]`` is set, which is done last; chunk files are replaced atomically,
so a killed run loses at most the rows not yet flushed and resumes after its last committed
row (recomputing the rest bit for bit). Attributes hold the case (``case_json``), versions,
the site layout and the stop reasons.

An in-memory history (``History.create(..., in_memory=True)``, an ensemble member's) holds
its rows in a :class:`~hipstab.feedback.rowstore.MemoryGroup` and is written once, whole, by
:meth:`History.persist` when the run ends (its arrays chunked by up to all their rows); what
the run reads back (summary, plots) comes from memory.
"""

from __future__ import annotations

import asyncio
import json
import math
import os
import shutil
import socket
import time
from pathlib import Path
from typing import Any

import numpy as np
import zarr
import zarr.api.asynchronous
import zarr.storage
from zarr.core.sync import sync

from hipstab.config.units import SCALAR_UNITS, SITE_UNITS, SURFACE_UNITS, time_unit_note
from hipstab.support.errors import InputError
from hipstab.support.locking import LockFile, LockTimeout

from .rowstore import ArraySpec, MemoryGroup as _MemoryGroup
from .state import STATUSES, IterationRecord

SITE_FIELDS = {
    "h": "f8", "f_eff": "f8", "s_max": "f8", "pressure_rest": "f8", "pressure_peak": "f8",
    "shear_peak": "f8", "micromotion": "f8", "sigma_x": "f8", "sigma_y": "f8", "status": "i1",
    "detached": "i1", "gap": "f8", "x": "f8", "y": "f8", "dh": "f8",
}
SURFACE_FIELDS = {"position": 2, "stimulus": 0, "U": 0, "displacement": 2}
ALL_CHUNKS = {"write_empty_chunks": True}
SCALARS = ("time", "dt", "dt_scale", "clamped", "t_global_s", "t_local_s", "worst_jacobian",
           "contact_iterations", "newton_rest", "newton_peak", "calcar_resorption_mm2",
           "lateral_corner_resorption_mm2", "interface_resorbed_medial_mm",
           "interface_resorbed_lateral_mm", "interface_shear_capacity_N", "load_factor",
           "remeshed", "n_nodes", "n_elements", "remesh_quality",
           "interface_resorption_area_medial_mm2", "interface_resorption_area_lateral_mm2",
           "interface_detached_medial_mm", "interface_detached_lateral_mm")
"""Per-iteration scalars; ``calcar_resorption_mm2`` … ``load_factor`` are the outcome
series (``metrics.SERIES``, λ*); the last four the remeshing record (a row's mesh size,
``LoopState.remesh_quality`` after the row)."""
SCALARS_3D = tuple(n for n in SCALARS if n not in (
    "calcar_resorption_mm2", "lateral_corner_resorption_mm2", "interface_resorbed_medial_mm",
    "interface_resorbed_lateral_mm", "interface_resorption_area_medial_mm2",
    "interface_resorption_area_lateral_mm2", "interface_detached_medial_mm",
    "interface_detached_lateral_mm")) + (
    "calcar_resorption_mm3", "lateral_corner_resorption_mm3", "interface_resorbed_medial_mm2",
    "interface_resorbed_lateral_mm2", "interface_resorbed_anterior_mm2",
    "interface_resorbed_posterior_mm2") + tuple(
    f"interface_{kind}_{q}_{unit}" for kind, unit in (("resorption_volume", "mm3"), ("detached", "mm2"))
    for q in ("medial", "lateral", "anterior", "posterior"))
"""Per-iteration scalars of a 3-D store: resorbed volumes (mm³) instead of areas and
resorbed interface areas (mm², per quadrant) instead of lengths (``metrics3d.SERIES_3D``)."""


WARM_FIELDS = {"force_n": (), "force_t": (2,), "rigid": None}
"""3-D stores: per row and state (rest, peak) the :class:`~hipstab.globalmodel.analysis3d.WarmStart`
arrays, per site (R, m[, 2]) or, ``rigid``, (R, :data:`WARM_RIGID`) NaN-padded; NaN after a
failed analysis."""
WARM_RIGID = 12
"""Room for the rigid amplitudes of two floating 3-D bodies."""
WARM_STATES = ("rest", "peak")


def warm_arrays(warm, m: int) -> dict[str, np.ndarray]:
    """A :class:`~hipstab.globalmodel.analysis3d.WarmStart` (or None) as the rows of the
    ``warm/`` arrays."""
    out = {}
    for st in WARM_STATES:
        for field, width in WARM_FIELDS.items():
            shape = (WARM_RIGID,) if width is None else (m, *width)
            row = np.full(shape, np.nan)
            if warm is not None:
                v = np.asarray(getattr(warm, f"{st}_{field}"), float)
                if width is None and len(v) > WARM_RIGID:
                    raise ValueError(f"{len(v)} rigid amplitudes exceed the history's {WARM_RIGID}")
                row[:len(v)] = v
            out[f"warm/{st}_{field}"] = row
    return out


def warm_start(rows: dict[str, np.ndarray]):
    """The WarmStart of one row of the ``warm/`` arrays (None where the row is NaN)."""
    from hipstab.globalmodel.analysis3d import WarmStart

    if np.isnan(rows["warm/rest_force_n"]).any():
        return None
    kw = {}
    for st in WARM_STATES:
        for field in WARM_FIELDS:
            v = rows[f"warm/{st}_{field}"]
            kw[f"{st}_{field}"] = v[~np.isnan(v)] if field == "rigid" else v
    return WarmStart(**kw)


def site_fields(dim: int = 2) -> dict[str, str]:
    """The per-site arrays of a store of dimension ``dim`` (3-D: ``z`` too)."""
    return {**SITE_FIELDS, "z": "f8"} if dim == 3 else SITE_FIELDS


def scalar_names(dim: int = 2) -> tuple[str, ...]:
    """The per-iteration scalars of a store of dimension ``dim``."""
    return SCALARS_3D if dim == 3 else SCALARS


def months_per_T(attrs: dict[str, Any]) -> float | None:
    """The case's ``[remodeling] months_per_T`` from a store's attributes (None: absent)."""
    try:
        v = json.loads(attrs.get("case_json", "{}")).get("remodeling", {}).get("months_per_T")
    except (ValueError, AttributeError):
        return None
    return None if v is None else float(v)


ROWS_PER_CHUNK = 10
"""Rows per chunk of a new store: also how many iterations a kill can cost at most."""


class History:
    """Append-only, row-committed zarr history of one run."""

    def __init__(self, group: zarr.Group, path: Path):
        self.group, self.path = group, path
        self._arrays: dict[str, zarr.Array] = {}
        self._pending: list[tuple[int, list[tuple[str, Any]], str]] = []
        self._persisted = False

    @property
    def dim(self) -> int:
        """2, or 3 for a 3-D run (attribute ``dim``)."""
        return int(self.group.attrs.get("dim", 2))

    @property
    def rows_per_chunk(self) -> int:
        return int(self.group["committed"].chunks[0])

    def _array(self, name: str) -> zarr.Array:
        """The array ``name``, opened once (opening reads its metadata from disk)."""
        a = self._arrays.get(name)
        if a is None:  # every chunk stored, also one equal to the fill value (see create)
            a = self._arrays[name] = self.group[name].with_config({"write_empty_chunks": True})
        return a

    @classmethod
    def create(cls, path: Path, *, attrs: dict[str, Any], rows: int, n_sites: int,
               surfaces: dict[str, int], n_nodes: int, mesh_capacity: int | None = None,
               dim: int = 2, in_memory: bool = False) -> History:
        """Create the store; every chunk of a written row is stored, even one equal to the
        fill value, so a missing chunk file always means damage (:meth:`verify`).

        ``mesh_capacity`` (remeshing runs): rows hold meshes of up to this many nodes and
        elements; ``mesh_nodes`` rows are padded with NaN and ``mesh_elements`` (R, C, 8),
        ``mesh_region`` (R, C) with -1, the row's sizes in ``scalars/n_nodes``, ``n_elements``.
        ``dim`` = 3: the 3-D layout (module docstring); 2 writes exactly the 2-D store.
        ``in_memory``: nothing is written until :meth:`persist` writes the whole store at
        ``path`` (the same layout) at once; the rows are held in memory meanwhile (a run whose
        unit of resumption is the whole run: an ensemble member).
        """
        specs, g_attrs = _layout(attrs, rows, n_sites, surfaces, n_nodes, mesh_capacity, dim)
        if in_memory:
            return cls(_MemoryGroup(specs, g_attrs), path)
        _materialise(path, specs, g_attrs)
        return cls(zarr.open_group(str(path), mode="r+"), path)

    @property
    def in_memory(self) -> bool:
        """Whether the rows are held in memory until :meth:`persist`."""
        return isinstance(self.group, _MemoryGroup)

    def persist(self) -> None:
        """Write an in-memory history (:meth:`create` ``in_memory``) to its path at once:
        the store built under a temporary name, every committed row and the attributes
        written, then renamed into place. The history still reads from memory (what it wrote)
        and takes no more rows."""
        if not self.in_memory:
            return
        self.flush()
        mem = self.group
        n = mem.n_rows
        data = {name: arr.block(0, n) for name, arr in mem.arrays_by_name.items()} if n else None
        _materialise(self.path, _persist_chunks(mem.specs, n), dict(mem.attrs), data)
        self._persisted = True

    @classmethod
    def open(cls, path: Path, mode: str = "r") -> History:
        try:
            g = zarr.open_group(str(path), mode=mode)
            g["committed"]
        except Exception as exc:  # corrupt, truncated or not a history store
            raise InputError(f"not a readable history store ({type(exc).__name__}: {exc})",
                             file=str(path)) from None
        return cls(g, path)

    def array_names(self) -> list[str]:
        """Every array of the store, by its path inside the group (``sites/h``, ...)."""
        names = []
        for name, node in self.group.members(max_depth=None):
            if isinstance(node, zarr.Array):
                names.append(name)
        return sorted(names)

    def verify(self) -> int:
        """Decode every committed row of every array; the number of committed rows.

        Raises
        ------
        InputError
            Naming the array and the row of a chunk that is missing (stores written with
            every chunk stored, see ``all_chunks_written``) or cannot be decoded: a damaged
            history is reported, never read as numbers.
        """
        n = self.n_committed
        attrs = self.group.attrs
        stored = set()  # the arrays this module creates with every chunk stored
        if attrs.get("all_chunks_written"):
            stored = {f"sites/{k}" for k in site_fields(self.dim)}
            stored |= {f"scalars/{k}" for k in scalar_names(self.dim)}
            stored |= {"scalars/time_months"} & set(self.array_names())
            stored |= {"mesh_nodes", "status", "committed"}
            stored |= {n for n in self.array_names() if n.startswith("warm/")}
            if "mesh_capacity" in attrs:
                stored |= {"mesh_elements", "mesh_region"}
            stored |= {f"surfaces/{s}/{f}" for s in attrs.get("surfaces", {}) for f in SURFACE_FIELDS}
        for name in self.array_names():
            arr = self.group[name]
            for i in range(min(n, arr.shape[0])):
                key = "/".join(["c", str(i // arr.chunks[0])] + ["0"] * (arr.ndim - 1))
                if name in stored and not (self.path / name / key).is_file():
                    raise InputError(f"truncated history: the chunk of row {i} (iteration "
                                     f"{i + 1}) is missing", file=str(self.path / name), field=name)
                try:
                    arr[i]
                except Exception as exc:
                    raise InputError(f"corrupt history chunk: row {i} (iteration {i + 1}) does "
                                     f"not decode ({type(exc).__name__})",
                                     file=str(self.path / name), field=name) from None
        return n

    @property
    def attrs(self) -> dict[str, Any]:
        return dict(self.group.attrs)

    @property
    def n_committed(self) -> int:
        if self.in_memory:  # rows are appended committed, in order
            return self.group.n_rows
        try:
            c = np.asarray(self.group["committed"][:])
        except Exception as exc:
            raise InputError(f"corrupt history chunk: the commit markers do not decode "
                             f"({type(exc).__name__})", file=str(self.path / "committed"),
                             field="committed") from None
        bad = np.flatnonzero(~c)
        n = int(bad[0]) if bad.size else len(c)
        if c[n:].any():
            raise InputError("committed rows are not contiguous (store damaged)", file=str(self.path))
        return n

    def write(self, rec: IterationRecord) -> None:
        """Take one iteration's row; it is written and committed with its chunk's last row
        (or by :meth:`flush`)."""
        if self._persisted:
            raise ValueError(f"{self.path}: the history was persisted; it takes no more rows")
        i = rec.iteration - 1
        row = [(f"sites/{name}", np.asarray(rec.state.last_dh if name == "dh" else rec.sites[name]))
               for name in site_fields(self.dim)]
        row += [(f"surfaces/{sname}/{field}", np.asarray(val))
                for sname, fields in rec.surfaces.items() for field, val in fields.items()]
        if self.dim == 3 and "warm/rest_force_n" in self.group:   # stores before 2026-12-22 lack them
            row += list(warm_arrays(rec.state.warm, len(rec.sites["h"])).items())
        row += [("mesh_nodes", self._padded(rec.mesh_nodes, np.nan)),
                ("status", STATUSES.index(rec.status))]
        if "mesh_capacity" in self.group.attrs:
            mesh = rec.geometry.mesh
            row += [("mesh_elements", self._padded(mesh.elements.astype(np.int32), -1)),
                    ("mesh_region", self._padded(mesh.region.astype(np.int8), -1))]
        # a series the record does not carry (an iteration run outside run()) is stored as NaN
        row += [(f"scalars/{name}", rec.scalars.get(name, np.nan)) for name in scalar_names(self.dim)]
        if "scalars/time_months" in self.group:  # a case with [remodeling] months_per_T
            row.append(("scalars/time_months", rec.scalars["time"] * months_per_T(self.group.attrs)))
        if self._pending and self._pending[-1][0] != i - 1:
            raise ValueError(f"history rows must be written in order: row {i} after "
                             f"{self._pending[-1][0]}")
        self._pending.append((i, [(name, np.array(value, copy=True)) for name, value in row],
                              rec.reason))
        if (i + 1) % self.rows_per_chunk == 0 or i + 1 == self.group["committed"].shape[0]:
            self.flush()

    def _padded(self, a: np.ndarray, fill) -> np.ndarray:
        """A mesh array filled up to the store's row capacity (remeshing runs; an in-memory
        history pads when it reads or persists)."""
        cap = self.group.attrs.get("mesh_capacity")
        if cap is None or len(a) == cap or (self.in_memory and len(a) < cap):
            return a
        if len(a) > cap:
            raise ValueError(f"a mesh of {len(a)} nodes or elements exceeds the history's "
                             f"row capacity {cap}")
        out = np.full((cap,) + a.shape[1:], fill, dtype=a.dtype)
        out[:len(a)] = a
        return out

    def flush(self) -> None:
        """Write the rows taken so far, then mark them committed (a no-op with none).

        Each array's rows go in one write (a chunk, or the rest of one), all arrays' writes
        issued together on zarr's event loop; the commit markers are written after them."""
        if not self._pending:
            return
        if self.in_memory:
            for _, row, _ in self._pending:
                for name, value in row:
                    self.group[name].append(value)
                self.group["committed"].append(True)
        else:
            self._write_pending()
        new = {str(i + 1): reason for i, _, reason in self._pending if reason}
        if new:
            self.group.attrs["reasons"] = {**dict(self.group.attrs.get("reasons", {})), **new}
        if not self.in_memory:
            self._array("committed")[self._pending[0][0]:self._pending[-1][0] + 1] = True
        self._pending.clear()

    def _write_pending(self) -> None:
        i0, i1 = self._pending[0][0], self._pending[-1][0] + 1
        names = [name for name, _ in self._pending[0][1]]
        blocks = [(self._array(name), np.stack([row[k][1] for _, row, _ in self._pending]))
                  for k, name in enumerate(names)]

        async def write_all():
            await asyncio.gather(*(arr._async_array.setitem(slice(i0, i1), value)
                                   for arr, value in blocks))

        sync(write_all())

    def site(self, name: str, n: int | None = None) -> np.ndarray:
        n = self.n_committed if n is None else n
        return np.asarray(self.group[f"sites/{name}"][:n])

    def surface(self, sname: str, field: str, n: int | None = None) -> np.ndarray:
        n = self.n_committed if n is None else n
        return np.asarray(self.group[f"surfaces/{sname}/{field}"][:n])

    def surface_row(self, sname: str, field: str, row: int) -> np.ndarray:
        """Row ``row`` of a surface array (one chunk read, not the whole array)."""
        return np.asarray(self.group[f"surfaces/{sname}/{field}"][row])

    def status(self, row: int) -> str:
        """The status of row ``row``."""
        return STATUSES[int(self.group["status"][row])]

    def scalar(self, name: str, n: int | None = None) -> np.ndarray:
        n = self.n_committed if n is None else n
        return np.asarray(self.group[f"scalars/{name}"][:n])

    def time_months(self, n: int | None = None) -> np.ndarray | None:
        """Calendar time (months) of the first ``n`` committed rows: the stored
        ``scalars/time_months``, else time × the case's months_per_T; None without one."""
        if "scalars/time_months" in self.group:
            return self.scalar("time_months", n)
        m = months_per_T(self.group.attrs)
        return None if m is None else self.scalar("time", n) * m

    def statuses(self, n: int | None = None) -> list[str]:
        n = self.n_committed if n is None else n
        return [STATUSES[int(c)] for c in self.group["status"][:n]]

    def mesh_nodes(self, row: int) -> np.ndarray:
        """The nodes (N, 2) of the mesh analysed in row ``row`` (its own size; 3-D: (N, 3))."""
        nodes = np.asarray(self.group["mesh_nodes"][row])
        if "mesh_capacity" in self.group.attrs:
            nodes = nodes[:int(self.group["scalars/n_nodes"][row])]
        return nodes

    @property
    def remeshing(self) -> bool:
        """Whether this run stores a mesh per row (its bone may be remeshed)."""
        return "mesh_capacity" in self.group.attrs

    def mesh(self, row: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(nodes, elements, region index) of the mesh analysed in row ``row`` of a
        remeshing run (:attr:`remeshing`)."""
        n_el = int(self.group["scalars/n_elements"][row])
        return (self.mesh_nodes(row), np.asarray(self.group["mesh_elements"][row][:n_el], np.int64),
                np.asarray(self.group["mesh_region"][row][:n_el], np.int64))

    def remeshed_rows(self, n: int | None = None) -> np.ndarray:
        """Flags (n,) of the rows after whose move the bone was remeshed."""
        n = self.n_committed if n is None else n
        if "scalars/remeshed" not in self.group:
            return np.zeros(n, bool)
        return np.asarray(self.group["scalars/remeshed"][:n]) == 1.0


def _layout(attrs: dict[str, Any], rows: int, n_sites: int, surfaces: dict[str, int],
            n_nodes: int, mesh_capacity: int | None, dim: int) -> tuple[list[ArraySpec], dict]:
    """The arrays (with their ``unit``, :mod:`hipstab.config.units`) and the group attributes
    of a new store (:meth:`History.create`)."""
    g_attrs = {**attrs, "rows": rows, "surfaces": surfaces, "reasons": {},
               "all_chunks_written": True}
    if dim == 3:
        g_attrs["dim"] = 3
    c = max(1, min(ROWS_PER_CHUNK, rows))
    specs = []

    def add(name, shape, dtype, fill, unit):
        specs.append(ArraySpec(name, tuple(shape), (c,) + tuple(shape[1:]), dtype, fill, unit))

    for name, dt in site_fields(dim).items():
        add(f"sites/{name}", (rows, n_sites), dt, -1 if dt == "i1" else np.nan, SITE_UNITS[name])
    for sname, k in surfaces.items():
        for field, width in SURFACE_FIELDS.items():
            width = dim if width else 0
            add(f"surfaces/{sname}/{field}", (rows, k, width) if width else (rows, k), "f8",
                np.nan, SURFACE_UNITS[field])
    if dim == 3:
        for name, row in warm_arrays(None, n_sites).items():
            add(name, (rows, *row.shape), "f8", np.nan,
                "mm (rigid-mode amplitudes)" if name.endswith("rigid") else "N")
    width = n_nodes if mesh_capacity is None else int(mesh_capacity)
    add("mesh_nodes", (rows, width, dim), "f8", np.nan, "mm")
    if mesh_capacity is not None:
        g_attrs["mesh_capacity"] = width
        add("mesh_elements", (rows, width, 8), "i4", -1, "node index (-1: padding)")
        add("mesh_region", (rows, width), "i1", -1, "index into region_names (-1: padding)")
    months = months_per_T(attrs)
    for name in scalar_names(dim) + (("time_months",) if months is not None else ()):
        add(f"scalars/{name}", (rows,), "f8", np.nan, SCALAR_UNITS[name])
    add("status", (rows,), "i1", -1, "code: index into " + ", ".join(STATUSES))
    add("committed", (rows,), "bool", False, "bool")
    rate_K = json.loads(attrs.get("case_json", "{}")).get("remodeling", {}).get("rate_K", 1.0)
    g_attrs["time_unit"] = time_unit_note(rate_K, months)
    return specs, g_attrs


def _materialise(path: Path, specs: list[ArraySpec], attrs: dict[str, Any],
                 data: dict[str, np.ndarray] | None = None) -> None:
    """Create the store of ``specs`` at ``path``, with ``data`` (name → its first rows; every
    array has its rows, ``committed`` too): encoded in a zarr memory store (arrays side by
    side on zarr's event loop, each with its ``unit``), its files written under
    ``<path>.partial``, renamed into place — a kill meanwhile leaves no half-made history
    (the caller holds the run lock). Writing files directly costs ~0.2 ms each against zarr's
    1–2 ms per file on a busy machine."""
    tmp = path.with_name(path.name + ".partial")
    if tmp.exists():
        shutil.rmtree(tmp)
    files: dict[str, Any] = {}
    store = zarr.storage.MemoryStore(store_dict=files)

    async def make():
        root = await zarr.api.asynchronous.open_group(store, mode="w-", attributes=attrs)
        arrays = await asyncio.gather(*(root.create_array(
            s.name, shape=s.shape, chunks=s.chunks, dtype=s.dtype, fill_value=s.fill,
            attributes={"unit": s.unit}, config=ALL_CHUNKS) for s in specs))
        if data:
            await asyncio.gather(*(a.setitem(slice(0, len(data[s.name])), data[s.name])
                                   for s, a in zip(specs, arrays)))

    sync(make())
    for key in sorted(files):
        f = tmp / key
        f.parent.mkdir(parents=True, exist_ok=True)
        f.write_bytes(files[key].to_bytes())
    os.rename(tmp, path)


PERSIST_CHUNK_BYTES = 16 * 2 ** 20
"""An in-memory history is written with chunks of all its rows, up to this size each."""


def _persist_chunks(specs: list[ArraySpec], n: int) -> list[ArraySpec]:
    """``specs`` with chunks of up to ``n`` rows (at least the usual :data:`ROWS_PER_CHUNK`,
    at most :data:`PERSIST_CHUNK_BYTES`): a store written once needs no chunk per few rows."""
    out = []
    for s in specs:
        row = int(np.prod(s.shape[1:], dtype=np.int64)) * np.dtype(s.dtype).itemsize
        rows = max(s.chunks[0], min(n, PERSIST_CHUNK_BYTES // max(row, 1), s.shape[0]))
        out.append(s._replace(chunks=(rows,) + s.chunks[1:]))
    return out


LOCK_FILE = "run.lock"
"""The owner record of a run directory (JSON: host, pid, process start, heartbeat)."""
OS_LOCK_FILE = ".run.lock.flock"
"""The file the operating-system lock (:class:`~hipstab.support.locking.LockFile`) is taken on;
removed on release."""


class RunLock:
    """The exclusive lock of a run directory, and the rule that takes over a stale one.

    Two layers. The operating-system lock (:class:`~hipstab.support.locking.LockFile` on
    :data:`OS_LOCK_FILE`) is held for the run's lifetime and released by the kernel when
    the process dies, however it dies. Neither file is left behind by a run that ends or
    stops (a killed one leaves them; the next run takes them over). The owner record :data:`LOCK_FILE` names the
    holder (host name, pid, the process's start time and boot id) and carries a
    heartbeat, rewritten every :attr:`HEARTBEAT_S` seconds, for file systems shared by
    several hosts where the OS lock of one host may not be seen by another.

    Taking the lock: if the OS lock is held, refuse (naming the holder). Otherwise an
    owner record left behind is stale, and taken over, when

    * it was written on this host and its process is gone: no such pid, a pid reused by
      a later process (other start time), or another boot;
    * it was written on another host and its heartbeat is older than :attr:`STALE_S`;
    * it cannot be read (a kill while it was being written).

    A record of a live process on this host, or of another host with a fresh heartbeat,
    is refused: the message names host, pid and heartbeat age, and says when the lock
    counts as stale. The lock is re-entrant for nobody: a second run in the same process
    is refused too.
    """

    HEARTBEAT_S = 10.0
    STALE_S = 60.0

    def __init__(self, directory: Path):
        self.dir = Path(directory)
        self.path = self.dir / LOCK_FILE
        self._os_lock = None
        self._stop = None
        self._thread = None
        self._record: dict[str, Any] = {}

    def __enter__(self) -> RunLock:
        self.dir.mkdir(parents=True, exist_ok=True)
        self._os_lock = LockFile(self.dir / OS_LOCK_FILE, timeout=0)
        try:
            self._os_lock.acquire()
        except LockTimeout:
            raise InputError(f"another run is using this directory ({_describe(_read(self.path))})",
                             file=str(self.dir)) from None
        try:
            owner = _read(self.path)
            if owner is not None:
                stale, why = stale_owner(owner, self.STALE_S)
                if not stale:
                    raise InputError(f"another run is using this directory ({why}; {LOCK_FILE} "
                                     f"counts as stale once its heartbeat is older than "
                                     f"{self.STALE_S:g} s)", file=str(self.dir))
            self._record = {**process_identity(), "started": time.time()}
            self._beat()
            self._start_heartbeat()
        except BaseException:
            self._os_lock.release()
            raise
        return self

    def _beat(self) -> None:
        self._record["heartbeat"] = time.time()
        tmp = self.path.with_name(f"{LOCK_FILE}.{os.getpid()}.tmp")
        tmp.write_text(json.dumps(self._record))
        os.replace(tmp, self.path)

    def _start_heartbeat(self) -> None:
        import threading

        self._stop = threading.Event()

        def beat():
            while not self._stop.wait(self.HEARTBEAT_S):
                try:
                    self._beat()
                except OSError:  # a full disk: the run itself reports it
                    pass

        self._thread = threading.Thread(target=beat, name="hipstab-run-lock", daemon=True)
        self._thread.start()

    def __exit__(self, *exc) -> None:
        if self._stop is not None:
            self._stop.set()
            self._thread.join()
        try:
            self.path.unlink(missing_ok=True)
            for tmp in self.dir.glob(f"{LOCK_FILE}.*.tmp"):  # a heartbeat cut short by a kill
                tmp.unlink(missing_ok=True)
        finally:
            self._os_lock.release()  # removes OS_LOCK_FILE too


def _proc_start(pid: int) -> str | None:
    """Start time of process ``pid`` in clock ticks since boot (Linux), else None."""
    try:
        stat = Path(f"/proc/{pid}/stat").read_text()
    except OSError:
        return None
    return stat.rsplit(")", 1)[1].split()[19]


def _boot_id() -> str | None:
    try:
        return Path("/proc/sys/kernel/random/boot_id").read_text().strip()
    except OSError:
        return None


def process_identity(pid: int | None = None) -> dict[str, Any]:
    """Host name, pid, process start time and boot id of ``pid`` (default: this process)."""
    pid = os.getpid() if pid is None else pid
    return {"host": socket.gethostname(), "pid": pid, "pid_start": _proc_start(pid),
            "boot_id": _boot_id()}


def stale_owner(owner: dict[str, Any], stale_s: float) -> tuple[bool, str]:
    """(stale?, description) of an owner record, by the rule of :class:`RunLock`."""
    try:
        host, pid = str(owner["host"]), int(owner["pid"])
        age = time.time() - float(owner["heartbeat"])
    except (KeyError, TypeError, ValueError):
        return True, "unreadable owner record"
    who = f"pid {pid} on host {host}, heartbeat {age:.0f} s ago"
    if host != socket.gethostname():
        return age > stale_s, who
    if owner.get("boot_id") and _boot_id() and owner["boot_id"] != _boot_id():
        return True, who + ", before a reboot"
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return True, who + ", process gone"
    except PermissionError:
        pass
    start = _proc_start(pid)
    if owner.get("pid_start") and start and owner["pid_start"] != start:
        return True, who + ", pid reused by another process"
    return False, who + ", process alive"


def _read(path: Path) -> dict[str, Any] | None:
    """The owner record at ``path``: None if there is none, {} if it cannot be read."""
    try:
        data = json.loads(path.read_text())
    except FileNotFoundError:
        return None
    except (OSError, ValueError):
        return {}
    return data if isinstance(data, dict) else {}


def _describe(owner: dict[str, Any] | None) -> str:
    if not owner:
        return f"its OS lock is held; {LOCK_FILE} not written yet"
    return f"{LOCK_FILE} held by {stale_owner(owner, math.inf)[1]}"
