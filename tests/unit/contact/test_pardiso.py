"""MKL PARDISO's Schur complement and solves (:mod:`hipstab.engines.contact.pardiso`) against
dense linear algebra."""

import numpy as np
import pytest
import scipy.sparse as sp
from hypothesis import given, settings
from hypothesis import strategies as st

from hipstab.engines.contact import pardiso

pytestmark = pytest.mark.skipif(not pardiso.available(), reason="MKL PARDISO is not installed here")


def _spd(n, seed, density=0.05):
    """A sparse SPD matrix: a random sparse pattern made diagonally dominant."""
    rng = np.random.default_rng(seed)
    A = sp.random(n, n, density=density, random_state=rng)
    A = A + A.T
    return sp.csr_matrix(A + sp.diags(np.abs(A).sum(axis=1).A1 + rng.uniform(0.1, 1.0, n)))


@settings(max_examples=15, deadline=None)
@given(n=st.integers(5, 60), k=st.integers(1, 5), seed=st.integers(0, 10_000))
def test_schur_complement_is_the_dense_formula(n, k, seed):
    k = min(k, n - 1)
    A = _spd(n, seed)
    rows = np.sort(np.random.default_rng(seed + 1).choice(n, k, replace=False))
    rest = np.setdiff1d(np.arange(n), rows)
    D = A.toarray()
    ref = D[np.ix_(rows, rows)] - D[np.ix_(rows, rest)] @ np.linalg.solve(D[np.ix_(rest, rest)],
                                                                          D[np.ix_(rest, rows)])
    S = pardiso.schur_complement(A, rows)
    assert np.allclose(S, ref, rtol=0, atol=1e-11 * np.abs(ref).max())


def test_factor_solves_one_and_several_right_hand_sides():
    A = _spd(200, 3)
    b = np.random.default_rng(4).standard_normal((200, 3))
    h = pardiso._Pardiso(A).factor()
    assert np.allclose(A @ h.solve(b[:, 0]), b[:, 0], atol=1e-12 * np.abs(b).max())
    assert np.allclose(A @ h.solve(b), b, atol=1e-12 * np.abs(b).max())


def test_an_indefinite_body_is_refused_with_a_clear_error():
    A = _spd(30, 5) - 100.0 * sp.eye(30)
    with pytest.raises(ValueError, match="singular body stiffness"):
        pardiso.PardisoBody._factorise(sp.csr_matrix(A))
