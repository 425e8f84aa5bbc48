"""The multifrontal Schur complement (src/hipstab/engines/contact/frontal.py) against dense linear algebra: S is
K_qq − K_qI K_II⁻¹ K_Iq, the solve inverts the matrix, the tree's order is the Python
dissection order's, and a singular body is refused."""

import numpy as np
import pytest
import scipy.sparse as sp
from hypothesis import given, settings
from hypothesis import strategies as st

from hipstab.engines.contact.condensed import _dissection_order
from hipstab.engines.contact.frontal import Fronts, dissection_tree


def _grid(nx, ny, rng, shift=0.0):
    """An SPD 2-D grid matrix (5-point pattern, random positive couplings) and its points."""
    idx = np.arange(nx * ny).reshape(ny, nx)
    rows, cols, vals = [], [], []
    for a, b in ((idx[:, :-1], idx[:, 1:]), (idx[:-1, :], idx[1:, :])):
        w = rng.uniform(0.5, 2.0, a.size)
        rows += [a.ravel(), b.ravel()]
        cols += [b.ravel(), a.ravel()]
        vals += [-w, -w]
    off = sp.coo_matrix((np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))),
                        shape=(nx * ny, nx * ny)).tocsr()
    diag = -np.asarray(off.sum(axis=1)).ravel() + shift + 1e-3
    A = (off + sp.diags(diag)).tocsr()
    xy = np.column_stack([np.tile(np.arange(nx), ny), np.repeat(np.arange(ny), nx)]).astype(float)
    return A, xy


def _dense_schur(A, interior, iface):
    D = A.toarray()
    return D[np.ix_(iface, iface)] - D[np.ix_(iface, interior)] @ np.linalg.solve(
        D[np.ix_(interior, interior)], D[np.ix_(interior, iface)])


@settings(max_examples=40, deadline=None)
@given(nx=st.integers(2, 14), ny=st.integers(2, 14), leaf=st.integers(1, 30),
       frac=st.floats(0.0, 0.5), seed=st.integers(0, 2**31 - 1))
def test_schur_and_solve_are_the_dense_ones(nx, ny, leaf, frac, seed):
    rng = np.random.default_rng(seed)
    A, xy = _grid(nx, ny, rng)
    n = A.shape[0]
    is_if = rng.random(n) < frac
    is_if[rng.integers(n)] = True                      # at least one interface DOF
    iface, interior = np.flatnonzero(is_if), np.flatnonzero(~is_if)
    rng.shuffle(iface)                                 # S comes in the given order
    fr = Fronts(A, interior, iface, xy, leaf)
    S = _dense_schur(A, interior, iface) if interior.size else A.toarray()[np.ix_(iface, iface)]
    assert np.allclose(fr.S, S, rtol=1e-10, atol=1e-10 * np.abs(S).max())
    b = rng.normal(size=n)
    x = fr.solve(b)
    assert np.abs(A @ x - b).max() <= 1e-9 * np.abs(b).max() * max(1.0, np.abs(x).max())
    assert np.array_equal(np.sort(fr.order), np.arange(n))
    assert np.array_equal(fr.order[len(interior):], iface)


@settings(max_examples=25, deadline=None)
@given(nx=st.integers(2, 20), ny=st.integers(2, 20), leaf=st.integers(1, 40), seed=st.integers(0, 1000))
def test_tree_order_is_the_dissection_order(nx, ny, leaf, seed):
    rng = np.random.default_rng(seed)
    A, xy = _grid(nx, ny, rng)
    xy += rng.normal(scale=0.2, size=xy.shape)
    interior = np.flatnonzero(rng.random(A.shape[0]) < 0.8)
    order = dissection_tree(A.indptr.astype(np.int64), A.indices.astype(np.int64), xy,
                            interior.astype(np.int64), leaf)[0]
    assert np.array_equal(order, _dissection_order(A, xy, interior, leaf=leaf))


def test_disconnected_parts_give_fronts_without_pivots():
    """Two grids side by side with no coupling: the first bisection's separator is empty."""
    rng = np.random.default_rng(3)
    A1, xy1 = _grid(6, 6, rng)
    A2, xy2 = _grid(6, 6, rng)
    A = sp.block_diag([A1, A2]).tocsr()
    xy = np.vstack([xy1, xy2 + [10.0, 0.0]])
    iface = np.array([0, 40, 71])
    interior = np.setdiff1d(np.arange(72), iface)
    fr = Fronts(A, interior, iface, xy, 8)
    assert np.allclose(fr.S, _dense_schur(A, interior, iface), rtol=1e-10)


def test_a_singular_body_is_refused():
    rng = np.random.default_rng(0)
    A, xy = _grid(5, 5, rng, shift=-1e-3)              # the pure graph Laplacian: singular
    with pytest.raises(ValueError, match="singular body stiffness"):
        Fronts(A, np.arange(1, 25), np.array([0]), xy, 4)
