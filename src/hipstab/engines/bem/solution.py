"""Solving the BIE for a mesh and evaluating stresses on and inside the boundary."""

from __future__ import annotations

import functools

import attrs
import numpy as np
from numba import njit

from .assembly import assemble_discretisation
from .discretisation import Discretisation, discretise
from .integration import interior_stress
from .mesh import Mesh

__all__ = ["solve", "Solution"]


def _check_material(E, nu):
    if not (np.isfinite(E) and E > 0.0):
        raise ValueError(f"Young's modulus E must be positive (MPa), got {E!r}")
    if not (-1.0 < nu < 0.5):
        raise ValueError(f"Poisson ratio nu must be in (-1, 0.5), got {nu!r}")


@attrs.frozen(eq=False)
class Solution:
    """Boundary solution of a plane-strain BEM problem.

    Row layout: the rows of ``nodes``, ``normals``, ``displacement``, ``traction`` and
    ``boundary_stress`` are the nodes of each segment in travel order, segment after segment
    in mesh order (``2·n_elements + 1`` rows per segment).  A corner — where a segment ends
    and the next begins — has two rows, the last of one segment and the first of the next:
    same coordinates, but each copy carries its own segment's normal, traction and stress.
    The displacement of the two copies is identical where the corner could be solved with
    one shared displacement (see :mod:`hipstab.engines.bem.discretisation`), otherwise it agrees to
    discretisation accuracy.
    ``segment_slices[k]`` selects the rows of segment ``k``; its first and last rows are the
    segment's end nodes.

    Attributes
    ----------
    nodes : (n, 2) node coordinates, mm
    normals : (n, 2) outward unit normals
    tangents : (n, 2) unit tangents in the direction of travel
    displacement : (n, 2) x/y displacement, mm
    traction : (n, 2) x/y traction on the boundary (σ·n), MPa
    boundary_stress : (n, 3) stress (σxx, σyy, σxy) at the nodes, MPa
    segment_slices : tuple of slices, one per segment
    E, nu : material (MPa, –)
    """

    nodes: np.ndarray
    normals: np.ndarray
    tangents: np.ndarray
    displacement: np.ndarray
    traction: np.ndarray
    boundary_stress: np.ndarray
    segment_slices: tuple[slice, ...]
    E: float
    nu: float
    disc: Discretisation = attrs.field(repr=False)

    def stress_at(self, points) -> np.ndarray:
        """Stress (σxx, σyy, σxy, MPa) at interior points by the Somigliana identity.

        Parameters
        ----------
        points : (m, 2) array_like
            Points strictly inside the domain (mm).  Points on or outside the boundary give
            meaningless values.

        Returns
        -------
        (m, 3) array, MPa

        Notes
        -----
        Elements closer than 0.3 element lengths to a point are integrated on a graded
        subdivision.  In addition the uniform stress state fitted at the nearest boundary
        point (its boundary stress, displacement and displacement gradient) is subtracted
        from the boundary data and added back analytically; this leaves the identity
        unchanged but removes the near-singularity, so points at 1 % of an element length
        from the boundary are as accurate as the boundary solution itself.
        """
        p = np.atleast_2d(np.asarray(points, float))
        return interior_stress(self.disc, p, self.displacement, self.traction, self.E, self.nu)


_D5 = np.array([
    [-25, 48, -36, 16, -3], [-3, -10, 18, -6, 1], [1, -8, 0, 8, -1], [-1, 6, -18, 10, 3], [3, -16, 36, -48, 25],
]) / 12.0
_D3 = np.array([[-3, 4, -1], [-1, 0, 1], [1, -4, 3]]) / 2.0


@functools.lru_cache(maxsize=64)
def _stencils(plan: tuple[int, ...]):
    """Node indices (N, 5) and weights (N, 5) of the du/dξ stencils for element counts ``plan``."""
    idx, wts = [], []
    start = 0
    for n_el in plan:
        m = 2 * n_el + 1
        stencil, width = (_D5, 5) if m >= 5 else (_D3, 3)
        j = np.arange(m)
        k = np.clip(j - width // 2, 0, m - width)
        ix = start + k[:, None] + np.arange(width)[None, :]
        wt = stencil[j - k]
        if width < 5:
            ix = np.pad(ix, ((0, 0), (0, 5 - width)), mode="edge")
            wt = np.pad(wt, ((0, 0), (0, 5 - width)))
        idx.append(ix)
        wts.append(wt)
        start += m
    return np.concatenate(idx), np.concatenate(wts)


def _boundary_stress(disc, u, t, E, nu):
    """Boundary stress (N, 3: σxx, σyy, σxy, MPa) at the nodes from traction and du/ds.

    The nodes of a segment are equally spaced in arc length (equal elements, exact
    geometry), so du/ds is the derivative of the quartic through five consecutive nodes
    (centred where possible, one-sided at the segment ends): nodal values are O(h³)
    accurate and the quartic does not add the O(h²) error of differentiating one
    quadratic element.  Segments of one element use their quadratic.  σ_tt follows from
    the tangential strain by plane-strain Hooke.
    """
    plan = tuple((sl.stop - sl.start - 1) // 2 for sl in disc.segment_slices)
    idx, wts = _stencils(plan)
    h = disc.jac[disc.colloc_elem]  # node spacing in arc length, per node
    return _stress_from_boundary(t, u, idx, wts, h, disc.normals, disc.tangents, float(E), float(nu))


@njit(cache=True)
def _stress_from_boundary(t, u, idx, wts, h, nrm, tan, E, nu):
    """Stress (N, 3) from traction t and du/ds = Σ_w wts·u[idx] / h (plane strain)."""
    out = np.empty((t.shape[0], 3))
    for k in range(t.shape[0]):
        d0, d1 = 0.0, 0.0
        for w in range(idx.shape[1]):
            d0 += wts[k, w] * u[idx[k, w], 0]
            d1 += wts[k, w] * u[idx[k, w], 1]
        d0, d1 = d0 / h[k], d1 / h[k]
        n0, n1, s0, s1 = nrm[k, 0], nrm[k, 1], tan[k, 0], tan[k, 1]
        s_nn = t[k, 0] * n0 + t[k, 1] * n1
        s_nt = t[k, 0] * s0 + t[k, 1] * s1
        s_tt = E / (1.0 - nu * nu) * (d0 * s0 + d1 * s1) + nu / (1.0 - nu) * s_nn
        out[k, 0] = s_nn * (n0 * n0) + s_tt * (s0 * s0) + 2.0 * s_nt * n0 * s0
        out[k, 1] = s_nn * (n1 * n1) + s_tt * (s1 * s1) + 2.0 * s_nt * n1 * s1
        out[k, 2] = s_nn * n0 * n1 + s_tt * s0 * s1 + s_nt * (n0 * s1 + n1 * s0)
    return out


@njit(cache=True)
def _to_local(M, normals, tangents):
    """Columns of ``M`` (·, 2N) from global x/y to each node's local (n, t) components."""
    out = np.empty_like(M)
    for r in range(M.shape[0]):
        for k in range(normals.shape[0]):
            a, b = M[r, 2 * k], M[r, 2 * k + 1]
            out[r, 2 * k] = a * normals[k, 0] + b * normals[k, 1]
            out[r, 2 * k + 1] = a * tangents[k, 0] + b * tangents[k, 1]
    return out


@njit(cache=True)
def _columns(M, idx):
    """``M[:, idx]`` in Fortran order, the layout numpy's fancy indexing gives (BLAS sums
    a matrix-vector product in an order that depends on it)."""
    out = np.empty((idx.size, M.shape[0])).T
    for r in range(M.shape[0]):
        for c in range(idx.size):
            out[r, c] = M[r, idx[c]]
    return out


@njit(cache=True)
def _linear_system(H, G, normals, tangents, known, vals, corners, up, null):
    """The square system ``S z = r`` of the unknowns and the columns ``cols`` they fill.

    ``known`` (2N,) flags the local (n, t) components with prescribed displacement, ``vals``
    (2N,) their prescribed local values (mm or MPa). The unknowns are u where it is not
    prescribed, else t; a shared corner (node rows ``corners[c]`` = a, b) replaces the
    unknown-u columns of both copies by the columns of ``w`` in ``u = up + null @ w`` and
    drops the equations of b. The right-hand side is summed by BLAS over column blocks in
    Fortran order, the layout of the numpy code this replaced: the same sums, bit for bit.
    """
    Hl, Gl = _to_local(H, normals, tangents), _to_local(G, normals, tangents)
    kn, unk = np.nonzero(known)[0], np.nonzero(~known)[0]
    rhs = _columns(Gl, unk) @ vals[unk] - _columns(Hl, kn) @ vals[kn]
    keep_cols = np.ones(known.size, np.bool_)
    keep_rows = np.ones(known.size, np.bool_)
    extra = np.zeros((known.size, null.shape[1]))
    K = corners.shape[0]
    if K:
        corner_cols = np.empty(4 * K, np.int64)
        for c in range(K):
            for m in range(4):  # x/y columns of a, then of b
                corner_cols[4 * c + m] = 2 * corners[c, m // 2] + m % 2
        ck = corner_cols[known[corner_cols]]
        rhs += _columns(Hl, ck) @ vals[ck]  # their u enters through up
        keep_cols[corner_cols[~known[corner_cols]]] = False
        Hab = np.empty((known.size, 2 * K))
        for c in range(K):
            for i in range(2):
                Hab[:, 2 * c + i] = H[:, 2 * corners[c, 0] + i] + H[:, 2 * corners[c, 1] + i]
                keep_rows[2 * corners[c, 1] + i] = False
        rhs -= Hab @ up.ravel()
        if null.shape[1]:
            extra = Hab @ null
    cols, rows = np.nonzero(keep_cols)[0], np.nonzero(keep_rows)[0]
    S = np.empty((rows.size, cols.size + extra.shape[1]))
    for r in range(rows.size):
        i = rows[r]
        for c in range(cols.size):
            j = cols[c]
            S[r, c] = -Gl[i, j] if known[j] else Hl[i, j]
        for c in range(extra.shape[1]):
            S[r, cols.size + c] = extra[i, c]
    return S, rhs[rows], cols


@njit(cache=True)
def _nodal_fields(z, cols, normals, tangents, known, vals, corners, up, null):
    """Global x/y displacement and traction (N, 2 each) from the solved unknowns ``z``."""
    n = normals.shape[0]
    x = np.zeros(2 * n)
    x[cols] = z[:cols.size]
    u = np.empty((n, 2))
    t = np.empty((n, 2))
    for k in range(n):
        j, m = 2 * k, 2 * k + 1  # local normal, tangential component
        un, tn = (vals[j], x[j]) if known[j] else (x[j], vals[j])
        ut, tt = (vals[m], x[m]) if known[m] else (x[m], vals[m])
        for i in range(2):
            u[k, i] = normals[k, i] * un + tangents[k, i] * ut
            t[k, i] = normals[k, i] * tn + tangents[k, i] * tt
    if corners.shape[0]:
        shared = up.copy()
        if null.shape[1]:
            shared += (null @ np.ascontiguousarray(z[cols.size:])).reshape(-1, 2)
        for c in range(corners.shape[0]):
            u[corners[c, 0]] = shared[c]
            u[corners[c, 1]] = shared[c]
    return u, t


CLEARLY_SUPPORTED = 1e-3
"""A margin σ/√K above this is settled by a Cholesky test of the Gram matrix (no SVD)."""


@njit(cache=True)
def _positive_definite_3(g, shift):
    """Is the symmetric 3×3 ``g − shift·I`` positive definite (Cholesky pivots > 0)?"""
    l00 = g[0, 0] - shift
    if not l00 > 0.0:
        return False
    l10, l20 = g[1, 0] / l00, g[2, 0] / l00
    l11 = g[1, 1] - shift - l10 * g[1, 0]
    if not l11 > 0.0:
        return False
    l21 = (g[2, 1] - l20 * g[1, 0]) / l11
    return g[2, 2] - shift - l20 * g[2, 0] - l21 * l21 * l11 > 0.0


@njit(cache=True)
def _rigid_body_supported(u_known, normals, tangents, nodes, tol):
    """Is the smallest singular value (/√K) of the K prescribed components' response to the
    rigid motions (a_x, a_y, ω) at least ``tol`` (zero when some rigid motion is free)?"""
    K = 0
    for i in range(u_known.shape[0]):
        K += u_known[i, 0] + u_known[i, 1]
    if K < 3:
        return False
    size = max(nodes[:, 0].max() - nodes[:, 0].min(), nodes[:, 1].max() - nodes[:, 1].min())
    M = np.empty((K, 3))
    r = 0
    for i in range(u_known.shape[0]):
        for c in range(2):
            if u_known[i, c]:
                dx, dy = (normals[i, 0], normals[i, 1]) if c == 0 else (tangents[i, 0], tangents[i, 1])
                # component d·(a + ω e_z × x) of the rigid motion
                M[r, 0], M[r, 1] = dx, dy
                M[r, 2] = (dy * nodes[i, 0] - dx * nodes[i, 1]) / size
                r += 1
    # λ_min(MᵀM / K) = (σ_min/√K)²: a clear margin needs no SVD
    if tol <= CLEARLY_SUPPORTED and _positive_definite_3(M.T @ M / K, CLEARLY_SUPPORTED ** 2):
        return True
    return np.linalg.svd(M, full_matrices=False)[1][-1] / np.sqrt(K) >= tol


def _check_supported(disc):
    """Raise unless the prescribed displacement components exclude all rigid-body motions."""
    if not _rigid_body_supported(disc.u_known, disc.normals, disc.tangents, disc.nodes, 1e-8):
        raise ValueError(
            "BEM problem is not supported against rigid-body motion: prescribe displacement "
            "components (Roller, Fixed, Displacement) that block both translations and the rotation"
        )


def solve(mesh: Mesh, E: float, nu: float) -> Solution:
    """Solve the plane-strain elastostatic problem on ``mesh``.

    Parameters
    ----------
    mesh : Mesh
        Closed counter-clockwise chain of segments with their boundary conditions.
    E : float
        Young's modulus, MPa.
    nu : float
        Poisson ratio.

    Returns
    -------
    Solution
        Nodal displacements (mm), tractions and stresses (MPa); see :class:`Solution` for
        the row layout (corner nodes appear once per adjoining segment).

    Raises
    ------
    ValueError
        For an invalid material or a problem without enough supports (singular system).

    Examples
    --------
    Uniaxial stress in a unit square held by rollers on the left and bottom sides:

    >>> from hipstab.engines.bem import Line, Segment, Mesh, solve, Roller, NormalStress, Free
    >>> sq = [(0, 0), (1, 0), (1, 1), (0, 1)]
    >>> bcs = [Roller(), NormalStress(10.0), Free(), Roller()]
    >>> mesh = Mesh([Segment(Line(sq[k], sq[(k + 1) % 4]), 2, bcs[k]) for k in range(4)])
    >>> sol = solve(mesh, E=1000.0, nu=0.3)
    >>> print(sol.stress_at([(0.5, 0.5)]).round(6) + 0.0)  # sxx, syy, sxy in MPa
    [[10.  0.  0.]]
    >>> rows = sol.segment_slices[1]  # the loaded side x = 1, its nodes in travel order
    >>> print(sol.nodes[rows][[0, -1]], sol.normals[rows][0])
    [[1. 0.]
     [1. 1.]] [ 1. -0.]
    """
    _check_material(E, nu)
    disc = discretise(mesh)
    H, G = assemble_discretisation(disc, E, nu)
    _check_supported(disc)
    known, vals = disc.u_known.ravel(), disc.bc_values.ravel()
    S, rhs, cols = _linear_system(H, G, disc.normals, disc.tangents, known, vals, disc.corner_rows,
                                  disc.corner_up, disc.corner_null)
    z = np.linalg.solve(S, rhs)  # numpy's LAPACK: scipy's (numba's) differs in the last bits
    u, t = _nodal_fields(z, cols, disc.normals, disc.tangents, known, vals, disc.corner_rows,
                         disc.corner_up, disc.corner_null)

    stress = _boundary_stress(disc, u, t, E, nu)
    for arr in (disc.nodes, disc.normals, disc.tangents, u, t, stress):
        arr.setflags(write=False)
    return Solution(
        nodes=disc.nodes, normals=disc.normals, tangents=disc.tangents, displacement=u,
        traction=t, boundary_stress=stress, segment_slices=disc.segment_slices, E=float(E),
        nu=float(nu), disc=disc,
    )
