"""Newton steps of the 3-D cone Newton by a low-rank update of one inverse.

Every row of the cone Newton's Jacobian J (:func:`.cone.solve_cone`) is a combination of the
rows of its own pair in one fixed matrix J₀ — the Jacobian of the all-stuck interface,
[∂g; −∂s₁; −∂s₂; E] (locked directions as identity rows) — plus entries in its pair's own
unknowns: per pair, with 3 × 3 blocks in the order (normal, t₁, t₂),

    J = Coef J₀ + L,

Coef = diag(ρ_n, ρ_t, ρ_t) and L = 0 for a stuck pair, Coef = 0 and L = I for an open one,
and for a slipping one the tangential rows Coef = [μρ_n ŵ, (b/|w|) ρ_t Π],
L = [−μŵ, I − (b/|w|) Π] (the module docstring of :mod:`.cone`). With H = J₀⁻¹,

    J⁻¹ = H M⁻¹,   M = Coef + L H,

and M is diagonal except in the r rows where L ≠ 0 (open pairs, slipping pairs' tangential
rows), whose entries are combinations of H's rows. So by the Sherman–Morrison–Woodbury
formula with M's diagonal as the base a step costs two N² products and an r × r LU, the
capacitance matrix gathered from H (no N³ and no r²N work), once H is known.
:class:`StickBase` computes H once per condensation (A = sgn W sgn is SPD: its Cholesky
inverse and the rigid modes' k × k Schur complement; shared by the rest and the peak state
and λ* trials), and :meth:`StickBase.step` refines the solution against J (applied as
Coef J₀ x + L x, without forming J) in double precision to the backward error of
:func:`.mixed.mixed_step` (:data:`~.mixed.BACKWARD_ERROR`), so the step is the LU's to
round-off. It declines (returns None: the caller forms J and factorises it) where r exceeds
:data:`WOODBURY_MAX` × N or the refinement does not reach the bound in
:data:`~.mixed.MAX_REFINE` iterations.
"""

from __future__ import annotations

import numpy as np
import scipy.linalg as sla

from .mixed import BACKWARD_ERROR, MAX_REFINE
from .schur import _mirror_lower

WOODBURY_MAX = 0.7
"""Largest share of rows that may differ from J₀ for a Woodbury step: its r × r LU in double
costs (r/N)³ ≈ 0.34 of the formed J's LU at 0.7, ≈ 0.6 of the single-precision one the LU
path takes (the coarse femur at f = 0.3 has r ≈ 0.4–0.6 N: 98–111 open, 328–553 slipping of
852 pairs)."""


class StickBase:
    """H = J₀⁻¹ of a condensed 3-D interface (the module docstring), from
    ``Dd`` (3m × N, ∂d/∂x), ``E_rows`` (k × N) and ``locked`` (m, 2) of
    :func:`.cone.displacement_jacobian`; ``H`` is None where J₀ is singular."""

    def __init__(self, Dd: np.ndarray, E_rows: np.ndarray, locked: np.ndarray):
        m = len(locked)
        n, N = 3 * m, Dd.shape[1]
        # J₀ = [[A, B], [Bᵀ, 0]], A = sgn W sgn (SPD), B = sgn BR, sgn = (1, −1, −1) per block
        A = np.empty((n, n), order="F")
        A[:m] = Dd[:m, :n]
        A[m:] = -Dd[m:, :n]
        B = Dd[:, n:] * np.concatenate([np.ones(m), -np.ones(2 * m)])[:, None]
        lk = np.concatenate([m + np.flatnonzero(locked[:, 0]), 2 * m + np.flatnonzero(locked[:, 1])])
        A[lk] = 0.0
        A[:, lk] = 0.0          # W's rows and columns of locked directions vanish (to 1e-12)
        A[lk, lk] = 1.0
        B[lk] = 0.0
        self.m, self.N, self.locked_rows = m, N, lk
        self.row_norms = np.concatenate(
            [np.abs(A[a:a + 512]).sum(axis=1) + np.abs(B[a:a + 512]).sum(axis=1) for a in range(0, n, 512)]
            + [np.abs(B).sum(axis=0)])
        self.H = self._saddle_inverse(A, B)

    @staticmethod
    def _saddle_inverse(A: np.ndarray, B: np.ndarray) -> np.ndarray | None:
        """The inverse of [[A, B], [Bᵀ, 0]] (A: n × n SPD, overwritten; B: n × k) by A's
        Cholesky inverse and the k × k Schur complement S = Bᵀ A⁻¹ B:
        [[A⁻¹ − A⁻¹B S⁻¹ BᵀA⁻¹, A⁻¹B S⁻¹], [S⁻¹ BᵀA⁻¹, −S⁻¹]]. None where A is not SPD or S
        is singular."""
        n, k = B.shape
        potrf, potri = sla.get_lapack_funcs(("potrf", "potri"), (A,))
        c, info = potrf(A, lower=1, overwrite_a=True, clean=0)
        if info != 0:
            return None
        Ai, info = potri(c, lower=1, overwrite_c=True)
        del c
        if info != 0:
            return None
        H = np.empty((n + k, n + k))
        H[:n, :n] = _mirror_lower(Ai)
        del Ai
        if k:
            AiB = H[:n, :n] @ B
            try:
                Si = np.linalg.inv(B.T @ AiB)
            except np.linalg.LinAlgError:
                return None
            H[:n, :n] -= AiB @ Si @ AiB.T
            H[:n, n:] = AiB @ Si
            H[n:, :n] = H[:n, n:].T
            H[n:, n:] = -Si
        return H if np.all(np.isfinite(H)) else None

    @classmethod
    def of(cls, system, Dd: np.ndarray, E_rows: np.ndarray, locked: np.ndarray) -> StickBase:
        """The base of ``system`` (a :class:`~.condensed.Condensation`), computed on first
        use and kept on it."""
        base = getattr(system, "_stick_base", None)
        if base is None:
            base = cls(Dd, E_rows, locked)
            system._stick_base = base
        return base

    def step(self, coef: np.ndarray, loc: np.ndarray, C: np.ndarray, Dd: np.ndarray,
             E_rows: np.ndarray, stats: dict) -> np.ndarray | None:
        """dx solving J dx = −C, J = Coef J₀ + L given per pair by ``coef`` and ``loc``
        (m, 3, 3), rows and columns (normal, t₁, t₂) (the rigid rows: J₀'s), by the Woodbury
        formula and refinement (module docstring); None where it declines."""
        if self.H is None:
            return None
        m, N, H = self.m, self.N, self.H
        n = 3 * m
        lrow = np.abs(loc).sum(axis=2) > 0                     # (m, 3): rows with L ≠ 0
        diagc = coef[:, [0, 1, 2], [0, 1, 2]]
        off = np.abs(coef).sum(axis=2) - np.abs(diagc)
        if np.any(off[~lrow] > 0):
            return None                                        # J is not of this form
        pi, pc = np.nonzero(lrow)                              # the r rows P (pair, component)
        P = pc * m + pi
        r = len(P)
        if r > WOODBURY_MAX * N:
            return None
        m0 = np.ones(N)
        m0[:n] = np.where(lrow, 1.0, diagc).T.ravel()
        if np.any(m0 == 0.0):
            return None
        cols = np.arange(3)[None, :] * m + pi[:, None]          # (r, 3) the pair's own columns
        Lp, Cp = loc[pi, pc], coef[pi, pc]                     # (r, 3)
        LH = Lp[:, 0, None] * H[cols[:, 0]]
        LH += Lp[:, 1, None] * H[cols[:, 1]]
        LH += Lp[:, 2, None] * H[cols[:, 2]]
        where = np.full(N, -1)
        where[P] = np.arange(r)
        cap = LH[:, P]                                         # I + Δ_M[:, P] = M[P][:, P]
        wc = where[cols]
        for j in range(3):
            k = wc[:, j] >= 0
            cap[np.flatnonzero(k), wc[k, j]] += Cp[k, j]
        lu = sla.lu_factor(cap, check_finite=False) if r else None

        def solve(b):
            u = b / m0
            if r:
                t = LH @ u + np.einsum("rj,rj->r", Cp, u[cols]) - u[P]
                u[P] -= sla.lu_solve(lu, t, check_finite=False)
            return H @ u

        lk = self.locked_rows

        def apply(x):                                          # J x = Coef (J₀ x) + L x
            j0 = Dd @ x
            j0[m:] *= -1.0
            j0[lk] = x[lk]
            a = j0[:n].reshape(3, m).T
            xb = x[:n].reshape(3, m).T
            y = np.einsum("mij,mj->mi", coef, a) + np.einsum("mij,mj->mi", loc, xb)
            return np.concatenate([y.T.ravel(), E_rows @ x])

        rn = self.row_norms
        rows = np.einsum("mij,jm->mi", np.abs(coef), rn[:n].reshape(3, m)) + np.abs(loc).sum(axis=2)
        scale = max(float(rows.max(initial=0.0)), float(rn[n:].max(initial=0.0)))   # ≥ |J|∞
        rhs = -C
        bnorm = float(np.abs(rhs).max(initial=0.0))
        x = np.zeros(N)
        res = rhs
        for _ in range(MAX_REFINE + 1):
            dx = solve(res)
            if not np.all(np.isfinite(dx)):
                return None
            x = x + dx
            res = rhs - apply(x)
            stats["refinements"] += 1
            if np.abs(res).max(initial=0.0) <= BACKWARD_ERROR * (scale * np.abs(x).max(initial=0.0) + bnorm):
                return x
        return None
