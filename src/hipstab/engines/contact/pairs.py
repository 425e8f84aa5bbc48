"""Node-to-node contact pairs along a conforming interface."""

from __future__ import annotations

from typing import ClassVar

import attrs
import numpy as np
import scipy.sparse as sp


def _arr(dtype):
    return lambda a: np.asarray(a, dtype=dtype)


@attrs.frozen(eq=False)
class ContactPairs:
    """Conforming node pairs (bone node, stem node) with their frame and tributary area.

    The gap of pair i is g = g0 + (u_bone − u_stem)·n, n the unit normal pointing from the stem
    into the bone; the tangential relative displacement is s = (u_bone − u_stem)·t.
    """

    law: ClassVar[str] = "coulomb"
    """The contact law of these pairs (:data:`~.driver.LAWS`)."""

    bone: np.ndarray = attrs.field(converter=_arr(np.int64), metadata={"doc": "(m,) bone node"})
    stem: np.ndarray = attrs.field(converter=_arr(np.int64), metadata={"doc": "(m,) stem node"})
    normal: np.ndarray = attrs.field(converter=_arr(float), metadata={"doc": "(m, 2) unit normal, stem → bone"})
    tangent: np.ndarray = attrs.field(converter=_arr(float), metadata={"doc": "(m, 2) unit tangent"})
    area: np.ndarray = attrs.field(converter=_arr(float), metadata={"unit": "mm^2", "doc": "(m,) tributary area"})

    def __len__(self) -> int:
        return len(self.bone)

    def operators(self, n_dofs: int) -> tuple[sp.csr_matrix, sp.csr_matrix]:
        """Sparse G (normal) and T (tangential) maps u → (u_bone − u_stem)·n, ·t (CSR built
        directly: four entries per row, columns sorted)."""
        m = len(self)
        cols = np.column_stack([2 * self.bone, 2 * self.bone + 1, 2 * self.stem, 2 * self.stem + 1])
        first = (self.bone < self.stem)[:, None]          # sorted: the smaller node's DOFs first
        cols = np.where(first, cols, cols[:, [2, 3, 0, 1]]).ravel()
        indptr = np.arange(0, 4 * m + 1, 4)

        def op(v):
            vals = np.column_stack([v[:, 0], v[:, 1], -v[:, 0], -v[:, 1]])
            vals = np.where(first, vals, vals[:, [2, 3, 0, 1]]).ravel()
            return sp.csr_matrix((vals, cols, indptr), shape=(m, n_dofs))

        return op(self.normal), op(self.tangent)
