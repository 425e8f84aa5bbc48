"""Sparse direct solves with homogeneous or prescribed Dirichlet DOFs."""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla


def free_dofs(n: int, fixed: np.ndarray) -> np.ndarray:
    """Complement of ``fixed`` in range(n)."""
    m = np.ones(n, bool)
    m[np.asarray(fixed, dtype=np.int64)] = False
    return np.flatnonzero(m)


def solve_linear(K: sp.spmatrix, f: np.ndarray, fixed: np.ndarray,
                 values: np.ndarray | float = 0.0) -> np.ndarray:
    """Solve K u = f with u[fixed] = values (direct sparse LU).

    >>> import scipy.sparse as sp
    >>> solve_linear(sp.csr_matrix([[2.0, -1.0], [-1.0, 2.0]]), np.array([0.0, 1.0]), [0]).tolist()
    [0.0, 0.5]
    """
    K = sp.csr_matrix(K)
    n = K.shape[0]
    fixed = np.asarray(fixed, dtype=np.int64)
    u = np.zeros(n)
    u[fixed] = values
    fr = free_dofs(n, fixed)
    rhs = np.asarray(f, float).ravel()[fr] - K[fr][:, fixed] @ u[fixed]
    u[fr] = spla.spsolve(K[fr][:, fr].tocsc(), rhs)
    return u
