"""The in-memory stand-in of a history group: rows read back as zarr would give them."""

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

from hipstab.feedback.rowstore import ArraySpec, MemoryGroup


@settings(max_examples=40, deadline=None)
@given(st.lists(st.integers(0, 6), min_size=0, max_size=8), st.integers(0, 9), st.integers(0, 9))
def test_rows_shorter_than_the_capacity_read_padded_with_the_fill_value(lengths, a, b):
    spec = ArraySpec("mesh_nodes", (8, 6, 2), (4, 6, 2), "f8", np.nan, "mm")
    g = MemoryGroup([spec, ArraySpec("committed", (8,), (4,), "bool", False, "bool")], {})
    rows = [np.arange(2 * n, dtype=float).reshape(n, 2) + 100 * i for i, n in enumerate(lengths)]
    for r in rows:
        g["mesh_nodes"].append(r)
        g["committed"].append(True)
    expect = np.full((8, 6, 2), np.nan)
    for i, r in enumerate(rows):
        expect[i, :len(r)] = r
    lo, hi = min(a, b), max(a, b)
    assert np.array_equal(g["mesh_nodes"][lo:hi], expect[lo:hi], equal_nan=True)
    assert np.array_equal(g["committed"][:], np.arange(8) < len(rows))
    for i in range(8):
        assert np.array_equal(g["mesh_nodes"][i], expect[i], equal_nan=True)
    assert g.n_rows == len(rows)


def test_groups_list_their_arrays_and_refuse_what_does_not_fit():
    specs = [ArraySpec(f"scalars/{k}", (3,), (3,), "f8", np.nan, "1") for k in ("time", "dt")]
    specs.append(ArraySpec("committed", (3,), (3,), "bool", False, "bool"))
    g = MemoryGroup(specs, {"dim": 2})
    assert "scalars" in g and "scalars/time" in g and "scalars/x" not in g and "warm" not in g
    assert sorted(g["scalars"].array_keys()) == ["dt", "time"]
    assert g.attrs.asdict() == {"dim": 2}
    for _ in range(3):
        g["scalars/time"].append(1.0)
    with pytest.raises(ValueError, match="more than 3 rows"):
        g["scalars/time"].append(1.0)
    with pytest.raises(ValueError, match="does not fit"):
        g["scalars/dt"].append([1.0, 2.0])
    with pytest.raises(IndexError):
        g["scalars/dt"][3]
