"""An in-memory stand-in for a history's zarr group: the rows of a run held until it ends.

:class:`MemoryGroup` answers what the history's readers ask of a zarr group — ``name in
group``, ``group[name][i]`` and ``[i:j]``, ``group[prefix].array_keys()`` / ``.arrays()``,
``.attrs``, an array's ``shape``, ``chunks``, ``dtype`` — from rows appended in order, without
zarr's per-call cost (an event-loop round trip per read or write, ~1–5 ms on a busy machine).
A row of a mesh array may be shorter than the store's capacity: it is kept as it is and padded
with the fill value only when read or written (a remeshed run's padded meshes would cost
~0.4 MB a row). Holds no zarr objects; :meth:`~hipstab.feedback.history.History.persist`
writes it as a zarr store.
"""

from __future__ import annotations

from typing import Any, Iterator, NamedTuple

import numpy as np


class ArraySpec(NamedTuple):
    """One array of a history store: path, shape (rows first), chunks, dtype, fill, unit."""

    name: str
    shape: tuple[int, ...]
    chunks: tuple[int, ...]
    dtype: str
    fill: Any
    unit: str


class MemoryAttrs(dict):
    """A group's attributes (a dict with zarr's ``asdict``)."""

    def asdict(self) -> dict[str, Any]:
        return dict(self)


class MemoryArray:
    """Rows 0 … len-1 of one array, appended in order; rows beyond read as the fill value."""

    def __init__(self, spec: ArraySpec):
        self.spec = spec
        self.shape, self.chunks = spec.shape, spec.chunks
        self.dtype = np.dtype(spec.dtype)
        self.ndim = len(spec.shape)
        self.attrs = MemoryAttrs(unit=spec.unit)
        self.rows: list[np.ndarray] = []

    def append(self, row) -> None:
        """Append the next row (kept, not copied: the caller hands it over)."""
        row = np.asarray(row, dtype=self.dtype)
        if row.ndim != self.ndim - 1 or any(a > b for a, b in zip(row.shape, self.shape[1:])):
            raise ValueError(f"{self.spec.name}: a row of shape {row.shape} does not fit "
                             f"{self.shape[1:]}")
        if len(self.rows) >= self.shape[0]:
            raise ValueError(f"{self.spec.name}: more than {self.shape[0]} rows")
        self.rows.append(row)

    def block(self, start: int, stop: int) -> np.ndarray:
        """Rows [start, stop) padded to the array's row shape (fill value beyond)."""
        stop = min(stop, self.shape[0])
        out = np.full((max(0, stop - start),) + self.shape[1:], self.spec.fill, dtype=self.dtype)
        for j, i in enumerate(range(start, min(stop, len(self.rows)))):
            row = self.rows[i]
            out[(j,) + tuple(slice(0, s) for s in row.shape)] = row
        return out

    def __getitem__(self, key):
        if isinstance(key, (int, np.integer)):
            i = int(key) + (self.shape[0] if key < 0 else 0)
            if not 0 <= i < self.shape[0]:
                raise IndexError(f"{self.spec.name}: row {key} out of {self.shape[0]}")
            return self.block(i, i + 1)[0]
        if isinstance(key, slice) and key.step in (None, 1):
            start, stop, _ = key.indices(self.shape[0])
            return self.block(start, stop)
        raise TypeError(f"{self.spec.name}: only a row or a range of rows can be read")


class MemoryGroup:
    """The arrays of a history (:class:`ArraySpec` each) and its attributes, in memory."""

    def __init__(self, specs: list[ArraySpec], attrs: dict[str, Any]):
        self.specs = list(specs)
        self.attrs = MemoryAttrs(attrs)
        self.arrays_by_name = {s.name: MemoryArray(s) for s in self.specs}

    @property
    def n_rows(self) -> int:
        """Rows appended (those of ``committed``)."""
        return len(self.arrays_by_name["committed"].rows)

    def _children(self, prefix: str) -> Iterator[tuple[str, str]]:
        for name in self.arrays_by_name:
            if name.startswith(prefix + "/") and "/" not in name[len(prefix) + 1:]:
                yield name[len(prefix) + 1:], name

    def __contains__(self, name: str) -> bool:
        return name in self.arrays_by_name or any(self._children(name))

    def __getitem__(self, name: str):
        if name in self.arrays_by_name:
            return self.arrays_by_name[name]
        if any(k.startswith(name + "/") for k in self.arrays_by_name):
            return _SubGroup(self, name)
        raise KeyError(name)


class _SubGroup:
    def __init__(self, group: MemoryGroup, prefix: str):
        self.group, self.prefix = group, prefix

    def array_keys(self) -> Iterator[str]:
        return (k for k, _ in self.group._children(self.prefix))

    def arrays(self) -> Iterator[tuple[str, MemoryArray]]:
        return ((k, self.group.arrays_by_name[n]) for k, n in self.group._children(self.prefix))
