"""Experiment (issue 18): 3-D frictional contact on the sparse system, a primal augmented-Lagrangian
semismooth Newton, against the condensed solver of the 3-D analysis.

Run ``python bench/sparse_contact_3d.py [--mesh coarse|default] [--around N --along N]
[--penalty P] [--f-eff F] [--no-dual]``:
solves the rest and peak states of the 3-D femur (M = 80 N·m, δ = 0.01 mm) with this solver,
then the two-state analysis with the condensed one, and prints times, Newton steps,
factorisations and the differences of the two solutions.

Why it is here and not in core: it was written as the route to the 5 s target (no dense m³
interface algebra) and measured slower than the condensed Newton it would replace (numbers in
docs/global3d.md, "Eleventh session"): every Newton step costs a sparse Cholesky (0.25 s at
17 436 unknowns, 1.1 s at 43 365 on 2 cores), the slipping pairs' unsymmetric coupling costs ≈ 10
GMRES iterations per step, and the multiplier updates move the contact set again (penalty 1:
13 updates). It is kept, runnable, as the measured record of that route.

The solver: the same isotropic Coulomb cone and the same solution as
:func:`hipstab.engines.contact.cone.solve_cone`, without condensing the bodies onto the interface. Unknowns are the
displacements u of the free DOFs. For fixed multipliers (λ̄, z̄) the pair forces are explicit
functions of u, the augmented forces of Alart and Curnier with a penalty ρ per pair:

    λ = max(0, λ̄ − ρ g),      g = g0 + G u,
    z = P_{μλ}(z̄ + ρ s),      s = T u − s_ref   (P_b: projection onto the disc of radius b),

and equilibrium R(u) = K u − f − Bᵀ r(u) = 0, r = [λ; −z₁; −z₂], is a semismooth system in u
whose generalised Jacobian K + Bᵀ D B is sparse (D a 3 × 3 block per pair in its (n, t₁, t₂)
frame: ρ on the normal of a closed pair; ρI tangentially when it sticks; (μλ/|w|) ρ Π and the
coupling −μρŵ from the normal when it slips, Π = I − ŵŵᵀ). When the Newton has converged,
(λ̄, z̄) ← (λ, z) (the method of multipliers). Its fixed point is Coulomb's law exactly:
|λ − λ̄|/ρ is the complementarity residual in mm and |z − z̄|/ρ the slip of a stuck pair, so
the stopping test is the condensed solver's (``tol_gap`` mm), with nodal equilibrium to
``tol_force`` × the force scale. With ρ = :data:`PENALTY` × the pair's nodal stiffness, one
multiplier update gains ≈ 2 digits.

Linear algebra: each Newton step is solved by right-preconditioned GMRES on the exact Jacobian
(sparse products), preconditioned by an MKL PARDISO Cholesky factor of K + Bᵀ D_s B (D_s: D
without the slip coupling, symmetric positive semidefinite). The pattern (K and each pair's
6 × 6 block) is analysed once per :class:`SparseContact`, shared by the rest state, the peak
state and λ* trials; a factor is reused across steps and refactorised (numerical phase only)
when GMRES needs more than :data:`REFACTOR_AFTER` iterations.

Failure: this solver gives no verdicts. A state it does not solve (Newton steps exhausted, a
factor that is not positive definite — the stem held by too few closed pairs —, slip beyond
10 × ``max_slip``) is returned with ``converged=False`` and the caller hands the problem to the
condensed solver, whose verdicts (friction capacity exceeded, non-convergence) stand.
"""

from __future__ import annotations

import argparse
import os
import sys
import time

import numpy as np
import scipy.sparse as sp

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), ".."))

from hipstab.engines.contact import pardiso
from hipstab.engines.contact.cone import ConePairs, ConeState
from hipstab.engines.contact.solver import OPEN, SLIP, STICK, coulomb_bound

PENALTY = 100.0
"""ρ of a pair over its nodal stiffness (the smaller of the bone and stem points' mean diagonal
stiffness, N/mm)."""
REFACTOR_AFTER = 15
"""GMRES iterations of a Newton step after which the next step refactorises its preconditioner."""
GMRES_MAX = 40
"""GMRES iterations per Newton step (the step is taken as far as it got)."""
GMRES_RTOL = 1e-9
"""Relative residual a Newton step's GMRES solves to."""
_DEBUG = bool(os.environ.get("HIPSTAB_SPARSE_DEBUG"))
MAX_OUTER = 25
"""Multiplier updates per state."""


class Pattern(pardiso._Pardiso):
    """A PARDISO handle on a fixed SPD pattern (upper triangle, zero-based sorted CSR):
    :meth:`analyse` once, then :meth:`factor` with new values (numerical phase only)."""

    def __init__(self, indptr: np.ndarray, indices: np.ndarray):
        n = len(indptr) - 1
        super().__init__(sp.csr_matrix((np.ones(len(indices)), indices, indptr), shape=(n, n)))

    def analyse(self) -> Pattern:
        self._alive = True
        self._call(11, np.zeros(1), np.zeros(1))
        return self

    def factor(self, data: np.ndarray) -> Pattern:
        self._data[:] = data
        self._call(22, np.zeros(1), np.zeros(1))
        return self


class SparseContact:
    """The fixed part of a sparse 3-D contact problem: K on the free DOFs, the pair operators,
    the penalties and the PARDISO analysis of the Jacobian's pattern.

    ``K`` (3P × 3P) stiffness, ``fixed`` its held DOFs (displacement 0), ``pairs``
    (:class:`~.cone.ConePairs`). ``RuntimeError`` when MKL PARDISO is not available."""

    def __init__(self, K: sp.spmatrix, fixed: np.ndarray, pairs: ConePairs, penalty: float = PENALTY):
        if not pardiso.available():
            raise RuntimeError("the sparse contact solver needs MKL PARDISO (pip install pypardiso)")
        t0 = time.perf_counter()
        K = sp.csr_matrix(K)
        n = K.shape[0]
        self.n, self.m, self.pairs = n, len(pairs), pairs
        free = np.setdiff1d(np.arange(n), np.asarray(fixed, np.int64))
        self.free = free
        loc = np.full(n, -1, np.int64)
        loc[free] = np.arange(len(free))
        nf = len(free)
        G, T1, T2 = pairs.operators(n)
        self.B = sp.vstack([G, T1, T2]).tocsr()[:, free]
        self.BT = self.B.T.tocsr()
        self.K = K[free][:, free].tocsr()
        self.F = np.stack([pairs.normal, pairs.t1, pairs.t2], axis=1)       # (m, 3, 3) rows n, t₁, t₂
        dofs = np.concatenate([3 * pairs.bone[:, None] + np.arange(3),
                               3 * pairs.stem[:, None] + np.arange(3)], axis=1)
        pl = loc[dofs]                                                       # (m, 6), −1 held
        # penalty: the softer point's mean diagonal stiffness (its free DOFs)
        kd = np.where(pl >= 0, self.K.diagonal()[np.maximum(pl, 0)], np.nan)
        kb, ks = np.nanmean(kd[:, :3], axis=1), np.nanmean(kd[:, 3:], axis=1)
        k = np.fmin(kb, ks)
        if not np.all(np.isfinite(k)):
            raise ValueError("a contact pair has both points held")
        self.rho = penalty * k
        # the Jacobian's upper-triangle pattern: K's and each pair's 6 × 6 block
        Ku = sp.triu(self.K).tocoo()
        r6 = np.broadcast_to(pl[:, :, None], (self.m, 6, 6))
        c6 = np.broadcast_to(pl[:, None, :], (self.m, 6, 6))
        self._sel = (r6 >= 0) & (c6 >= 0) & (r6 <= c6)
        pkeys = r6[self._sel] * nf + c6[self._sel]
        kkeys = Ku.row.astype(np.int64) * nf + Ku.col
        keys = np.unique(np.concatenate([kkeys, pkeys]))
        self._pos = np.searchsorted(keys, pkeys)
        self._kdata = np.zeros(len(keys))
        np.add.at(self._kdata, np.searchsorted(keys, kkeys), Ku.data)
        rows = keys // nf
        indptr = np.zeros(nf + 1, np.int64)
        np.add.at(indptr, rows + 1, 1)
        self._solver = Pattern(np.cumsum(indptr), keys % nf)
        self._solver.analyse()
        self.timings = {"analysis_s": time.perf_counter() - t0, "factorisations": 0,
                        "factorisation_s": 0.0, "solves": 0}

    # -- per pair ------------------------------------------------------------------------
    def law(self, q, g0, mu, sref, lam_bar, z_bar, predictor=False):
        """The augmented forces at relative displacements ``q`` = B u (3m,): (λ, z (m, 2), aux)
        with aux = (g, s, closed, stick, slip, ŵ, |w|, b)."""
        m, rho = self.m, self.rho
        g = g0 + q[:m]
        s = np.column_stack([q[m:2 * m], q[2 * m:]]) - sref
        a = lam_bar - rho * g
        closed = a > 0
        lam = np.where(closed, a, 0.0)
        b = coulomb_bound(mu, a)
        w = z_bar + rho[:, None] * s
        wn = np.linalg.norm(w, axis=1)
        stick = closed & ((wn <= b) | predictor)
        slip = closed & ~stick
        what = np.zeros_like(w)
        np.divide(w, wn[:, None], out=what, where=wn[:, None] > 0)
        z = np.where(stick[:, None], w, 0.0)
        z[slip] = b[slip, None] * what[slip]
        return lam, z, (g, s, closed, stick, slip, what, wn, b)

    def blocks(self, aux, mu, symmetric: bool) -> np.ndarray:
        """D (m, 3, 3) per pair in its (n, t₁, t₂) frame; ``symmetric``: without the slip
        rows' coupling to the normal (the preconditioner's D_s)."""
        _, _, closed, stick, slip, what, wn, b = aux
        rho = self.rho
        D = np.zeros((self.m, 3, 3))
        D[:, 0, 0] = np.where(closed, rho, 0.0)
        D[stick, 1, 1] = rho[stick]
        D[stick, 2, 2] = rho[stick]
        if slip.any():
            wh = what[slip]
            c = (b[slip] / wn[slip] * rho[slip])[:, None, None]
            D[slip, 1:, 1:] = c * (np.eye(2)[None] - wh[:, :, None] * wh[:, None, :])
            if not symmetric:
                D[slip, 1:, 0] = -(mu[slip] * rho[slip])[:, None] * wh
        return D

    def apply(self, D: np.ndarray, v: np.ndarray) -> np.ndarray:
        """(K + Bᵀ D B) v."""
        m = self.m
        q = (self.B @ v).reshape(3, m).T
        y = np.einsum("mij,mj->mi", D, q)
        return self.K @ v + self.BT @ y.T.ravel()

    def factorise(self, D: np.ndarray) -> None:
        """PARDISO's Cholesky factor of K + Bᵀ D B (D symmetric) for :meth:`precondition`."""
        t0 = time.perf_counter()
        Q = np.einsum("mki,mkl,mlj->mij", self.F, D, self.F)               # global frame
        Q6 = np.block([[Q, -Q], [-Q, Q]])
        data = self._kdata + np.bincount(self._pos, Q6[self._sel], minlength=len(self._kdata))
        self._solver.factor(data)
        self.timings["factorisations"] += 1
        self.timings["factorisation_s"] += time.perf_counter() - t0

    def precondition(self, v: np.ndarray) -> np.ndarray:
        self.timings["solves"] += 1
        return self._solver.solve(v)

    def release(self) -> None:
        self._solver.release()


def _gmres(apply, prec, b, rtol, maxiter):
    """Right-preconditioned GMRES (modified Gram–Schmidt) from x = 0: (x, iterations,
    relative residual). The residual is the true one (right preconditioning)."""
    beta = float(np.linalg.norm(b))
    if beta == 0.0:
        return np.zeros_like(b), 0, 0.0
    V = [b / beta]
    Z = []
    H = np.zeros((maxiter + 1, maxiter))
    e = np.zeros(maxiter + 1)
    e[0] = beta
    k, res = 0, 1.0
    for k in range(1, maxiter + 1):
        z = prec(V[-1])
        Z.append(z)
        w = apply(z)
        for i, v in enumerate(V):
            H[i, k - 1] = w @ v
            w = w - H[i, k - 1] * v
        H[k, k - 1] = np.linalg.norm(w)
        y, *_ = np.linalg.lstsq(H[:k + 1, :k], e[:k + 1], rcond=None)
        res = float(np.linalg.norm(H[:k + 1, :k] @ y - e[:k + 1])) / beta
        if res <= rtol or H[k, k - 1] <= 1e-14 * beta:
            break
        V.append(w / H[k, k - 1])
    x = np.column_stack(Z) @ y
    return x, k, res


def solve_cone_sparse(system: SparseContact, f: np.ndarray, g0, mu, area,
                      u_ref: np.ndarray | None = None, lam0: np.ndarray | None = None,
                      z0: np.ndarray | None = None, u0: np.ndarray | None = None,
                      max_slip: float = 1.0, tol_gap: float = 1e-7, tol_force: float = 1e-9,
                      max_newton: int = 60, predictor: bool = True) -> ConeState:
    """Solve the 3-D frictional contact problem for loads f (3P,) on the sparse system.

    Arguments as :func:`.cone.solve_cone` (``z0`` the friction forces z, (m, 2), the negative
    of a state's ``force_t``), and ``u0`` (3P,) a start for the displacements (a nearby state's
    ``u``). ``predictor``: the first step holds every closed pair stuck (a load applied to a
    converged state). The state's ``rigid`` is empty (no condensation, no rigid modes);
    ``timings`` count Newton steps, multiplier updates, GMRES iterations and factorisations.
    A state not solved is returned with ``converged=False`` and a reason (the module docstring).
    """
    t0 = time.perf_counter()
    sysm, m = system, system.m
    free = sysm.free
    f = np.asarray(f, float).ravel()
    ff = f[free]
    g0 = np.broadcast_to(np.asarray(g0, float), (m,)).copy()
    mu = np.broadcast_to(np.asarray(mu, float), (m,)).copy()
    if np.any(mu < 0):
        raise ValueError("friction coefficients must be >= 0")
    sref = (np.zeros((m, 2)) if u_ref is None else
            (sysm.B @ np.asarray(u_ref, float)[free])[m:].reshape(2, m).T)
    lam_bar = np.zeros(m) if lam0 is None else np.maximum(np.asarray(lam0, float), 0.0).copy()
    z_bar = np.zeros((m, 2)) if z0 is None else np.asarray(z0, float).reshape(m, 2).copy()
    u = np.zeros(len(free)) if u0 is None else np.asarray(u0, float)[free].copy()
    counts = {"newton_steps": 0, "updates": 0, "gmres": 0, "factorisations": 0}
    f0 = sysm.timings["factorisations"]

    def evaluate(u, pred=False):
        lam, z, aux = sysm.law(sysm.B @ u, g0, mu, sref, lam_bar, z_bar, pred)
        Fc = sysm.BT @ np.concatenate([lam, -z[:, 0], -z[:, 1]])
        return sysm.K @ u - ff - Fc, lam, z, aux, Fc

    def state(u, lam, z, ok, reason):
        full = np.zeros(sysm.n)
        full[free] = u
        q = sysm.B @ u
        gap = g0 + q[:m]
        slip = np.column_stack([q[m:2 * m], q[2 * m:]]) - sref
        if ok:   # on the cone exactly
            zn = np.linalg.norm(z, axis=1)
            bound = coulomb_bound(mu, lam)
            over = zn > bound
            z = z.copy()
            z[over] *= (bound[over] / zn[over])[:, None]
        sm = np.linalg.norm(slip, axis=1)
        code = np.where(lam <= 0.0, OPEN, np.where(sm <= 10 * tol_gap, STICK, SLIP))
        counts["factorisations"] = sysm.timings["factorisations"] - f0
        timings = {"factorisation_s": 0.0, "contact_s": time.perf_counter() - t0,
                   "newton_steps": counts["newton_steps"], **{f"sparse_{k}": v for k, v in counts.items()}}
        st = ConeState(u=full, force_n=lam, force_t=-z, gap=gap, slip=slip, status_code=code,
                       area=np.broadcast_to(np.asarray(area, float), (m,)).copy(), converged=ok,
                       reason=reason, iterations=counts["newton_steps"], timings=timings,
                       rigid=np.zeros(0))
        if ok and sm.max(initial=0.0) > max_slip:
            import attrs
            return attrs.evolve(st, converged=False,
                                reason=f"slip {sm.max():.3g} mm exceeds max_slip {max_slip} mm")
        return st

    R, lam, z, aux, Fc = evaluate(u)
    refactor = True
    pred = predictor
    while True:
        fscale = max(np.abs(ff).max(initial=0.0), np.abs(Fc).max(initial=0.0), 1e-300)
        if np.abs(R).max(initial=0.0) <= tol_force * fscale:
            dl = np.abs(lam - lam_bar) / sysm.rho
            dz = np.linalg.norm(z - z_bar, axis=1) / sysm.rho
            if max(dl.max(initial=0.0), dz.max(initial=0.0)) <= tol_gap:
                return state(u, lam, z, True, "converged")
            if counts["updates"] >= MAX_OUTER:
                return state(u, lam, z, False, f"multipliers not converged in {MAX_OUTER} updates")
            lam_bar, z_bar = lam, z
            counts["updates"] += 1
            R, lam, z, aux, Fc = evaluate(u)
            continue
        if counts["newton_steps"] >= max_newton:
            return state(u, lam, z, False, f"sparse contact Newton did not converge in {max_newton} steps")
        counts["newton_steps"] += 1
        if pred:
            _, _, _, paux, _ = evaluate(u, pred=True)
        else:
            paux = aux
        D = sysm.blocks(paux, mu, symmetric=False)
        if refactor or pred:
            try:
                sysm.factorise(sysm.blocks(paux, mu, symmetric=True))
            except RuntimeError as exc:
                return state(u, lam, z, False, f"sparse contact: {exc}")
        du, its, res = _gmres(lambda v, D=D: sysm.apply(D, v), sysm.precondition, -R, GMRES_RTOL, GMRES_MAX)
        counts["gmres"] += its
        refactor = its > REFACTOR_AFTER
        pred = False
        phi = float(R @ R)
        t = 1.0
        while True:
            Rt, lamt, zt, auxt, Fct = evaluate(u + t * du)
            phit = float(Rt @ Rt)
            if phit <= (1.0 - 1e-4 * t) * phi or t < 1.0 / 64:
                break
            t *= 0.5
        if phit > phi:       # a kink of the merit: the full step
            t = 1.0
            Rt, lamt, zt, auxt, Fct = evaluate(u + du)
        u = u + t * du
        R, lam, z, aux, Fc = Rt, lamt, zt, auxt, Fct
        if _DEBUG:
            print(f"  step {counts['newton_steps']}: |R| {np.abs(R).max():.3e} t {t:.3g} gmres {its} res {res:.1e}"
                  f" closed {aux[2].sum()} stick {aux[3].sum()} slip {aux[4].sum()}")
        if np.linalg.norm(aux[1], axis=1).max(initial=0.0) > 10 * max_slip:
            return state(u, lam, z, False, f"sparse contact: slip beyond {10 * max_slip} mm")


def main(argv=None):
    import time as _t

    from hipstab.engines.fem import solid3d as S
    from hipstab.globalmodel.analysis3d import two_state_analysis_3d
    from hipstab.config.materials import BUILTIN_MATERIALS as M
    from hipstab.plugins.global_3d.model import Global3DModel

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--mesh", default="coarse", choices=("coarse", "default"))
    ap.add_argument("--around", type=int, help="interface elements around the canal (16 with --along 24: "
                    "54 702 unknowns, bench/global_3d.py's)")
    ap.add_argument("--along", type=int, help="elements along the embedded stem")
    ap.add_argument("--penalty", type=float, default=1.0, help="ρ over the nodal stiffness")
    ap.add_argument("--f-eff", type=float, default=1.0, help="friction coefficient of every pair")
    ap.add_argument("--no-dual", action="store_true", help="skip the condensed solver")
    a = ap.parse_args(argv)
    mdl = Global3DModel()
    g = mdl.build(a.mesh, M["titanium"], {k: v for k, v in (("around", a.around), ("along", a.along))
                                          if v is not None})
    loads = np.asarray(mdl.loads(g, moment_Nmm=80000.0, axial_N=0.0), float)
    pairs, delta = g.interface.pairs, 0.01
    print(f"3-D femur, mesh {a.mesh}: {g.mesh.n_dofs} unknowns, {len(pairs)} pairs, "
          f"f = {a.f_eff}, penalty {a.penalty}")
    t = _t.perf_counter()
    E, nu = g.element_materials()
    K = S.stiffness(g.mesh, E, nu)
    ta = _t.perf_counter() - t
    t = _t.perf_counter()
    sysm = SparseContact(K, g.fixed_dofs, pairs, penalty=a.penalty)
    print(f"  sparse: assembly {ta:.2f} s, pattern analysis {_t.perf_counter() - t:.2f} s")
    t = _t.perf_counter()
    rest = solve_cone_sparse(sysm, np.zeros(g.mesh.n_dofs), -delta, a.f_eff, pairs.area)
    tr = _t.perf_counter() - t
    t = _t.perf_counter()
    peak = solve_cone_sparse(sysm, loads.ravel(), -delta, a.f_eff, pairs.area, u_ref=rest.u,
                             lam0=rest.force_n, z0=-rest.force_t, u0=rest.u)
    tp = _t.perf_counter() - t
    for name, st, sec in (("rest", rest, tr), ("peak", peak, tp)):
        c = st.timings
        print(f"  sparse {name}: {st.reason}, {sec:.2f} s, {c['sparse_newton_steps']} Newton steps, "
              f"{c['sparse_updates']} multiplier updates, {c['sparse_gmres']} GMRES iterations, "
              f"{c['sparse_factorisations']} factorisations")
    print(f"  sparse factorisations {sysm.timings['factorisations']} in "
          f"{sysm.timings['factorisation_s']:.2f} s, {sysm.timings['solves']} solves")
    sysm.release()
    if a.no_dual:
        return
    t = _t.perf_counter()
    r = two_state_analysis_3d(g, a.f_eff, delta, loads)
    tt = r.timings
    print(f"  condensed: {r.reason}, {_t.perf_counter() - t:.2f} s (condensation "
          f"{tt['factorisation_s']:.2f} s, contact {tt['contact_s']:.2f} s, "
          f"{tt['newton_rest']} + {tt['newton_peak']} Newton steps)")
    if not r.equilibrium:
        return
    for name, st, ref in (("rest", rest, r.rest.contact), ("peak", peak, r.peak.contact)):
        sc = np.abs(ref.force_n).max()
        print(f"  {name}: |Δλ|/max λ {np.abs(st.force_n - ref.force_n).max() / sc:.1e}, "
              f"|Δz|/max λ {np.abs(st.force_t - ref.force_t).max() / sc:.1e}, "
              f"|Δu|/max|u| {np.abs(st.u - ref.u).max() / np.abs(ref.u).max():.1e}, "
              f"same status {100 * (st.status_code == ref.status_code).mean():.1f} %")


if __name__ == "__main__":
    main()
