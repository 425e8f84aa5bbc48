"""Nodal strain and stress recovery, averaged over the elements of one region only.

Each element's strain is evaluated at its own 8 nodes and averaged per node over the selected
elements (bone only), so stress never smears across the bone–stem or bone–plate boundaries.
Voigt order [xx, yy, γxy, zz] (plane strain: ε_zz = 0, σ_zz = ν(σ_xx+σ_yy)) or
[rr, zz, γrz, θθ] (axisymmetric, x = r, y = z).
"""

from __future__ import annotations

import attrs
import numpy as np

from .assembly import element_dofs, kinematics, strain_operator
from .element import REF_NODES, shape
from .material import elasticity
from .protocol import Quad8Mesh



@attrs.frozen(eq=False)
class NodalFields:
    """Averaged nodal strain (N, 4) and stress (N, 4, MPa); NaN where no element contributes."""

    strain: np.ndarray
    stress: np.ndarray

    @property
    def volumetric_strain(self) -> np.ndarray:
        """tr ε = ε_xx + ε_yy + ε_zz (plane strain ε_zz = 0; axisym: ε_rr + ε_zz + ε_θθ)."""
        return self.strain[:, 0] + self.strain[:, 1] + self.strain[:, 3]


class NodalRecovery:
    """Nodal strain/stress recovery of one mesh and material over the elements in ``mask``,
    its strain operator built once for any number of displacements (the rest and peak
    states of one geometry): ``NodalRecovery(...)(u)`` → :class:`NodalFields`."""

    def __init__(self, mesh: Quad8Mesh, E: np.ndarray, nu: np.ndarray, axisym: bool, mask: np.ndarray):
        mask = np.asarray(mask, bool)
        geom = mesh.geom[mask]
        N, dN = shape(REF_NODES)
        _, grad = kinematics(geom, dN)
        B = strain_operator(geom, N, grad, axisym)
        if axisym:  # on the axis u_r/r → ∂u_r/∂r
            on_axis = np.abs(geom[..., 0]) < 1e-12
            B[on_axis, 3, :] = B[on_axis, 0, :]
        self.B = B
        self.dofs = element_dofs(mesh.elements[mask])
        self.D = elasticity(E[mask], nu[mask])
        self.nodes = mesh.elements[mask].ravel()
        self.n_nodes = mesh.n_nodes
        self.count = np.bincount(self.nodes, minlength=mesh.n_nodes).astype(float)

    def __call__(self, u: np.ndarray) -> NodalFields:
        """Nodal fields of the displacement u (2N,)."""
        ue = np.asarray(u, float)[self.dofs]
        eps = np.einsum("epij,ej->epi", self.B, ue)
        sig = np.einsum("eij,epj->epi", self.D, eps)
        strain = np.zeros((self.n_nodes, 4))
        stress = np.zeros((self.n_nodes, 4))
        for k in range(4):
            strain[:, k] = np.bincount(self.nodes, eps[..., k].ravel(), minlength=self.n_nodes)
            stress[:, k] = np.bincount(self.nodes, sig[..., k].ravel(), minlength=self.n_nodes)
        with np.errstate(invalid="ignore", divide="ignore"):
            strain /= self.count[:, None]
            stress /= self.count[:, None]
        return NodalFields(strain=strain, stress=stress)


def nodal_fields(mesh: Quad8Mesh, u: np.ndarray, E: np.ndarray, nu: np.ndarray, axisym: bool,
                 mask: np.ndarray) -> NodalFields:
    """Recover nodal strain/stress from the displacement u (2N,) over elements in ``mask``."""
    return NodalRecovery(mesh, E, nu, axisym, mask)(u)


def rotate(stress: np.ndarray, t: np.ndarray, n: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """In-plane normal stresses σ_tt and σ_nn (MPa) along unit vectors t and n (k, 2)."""
    sxx, syy, sxy = stress[:, 0], stress[:, 1], stress[:, 2]

    def nn(v):
        return sxx * v[:, 0] ** 2 + syy * v[:, 1] ** 2 + 2 * sxy * v[:, 0] * v[:, 1]

    return nn(t), nn(n)
