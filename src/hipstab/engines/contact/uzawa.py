"""Reference solver (the one used until 2026-12): augmented Lagrangian (Uzawa) + inner Newton.

Kept to cross-check :func:`hipstab.engines.contact.solver.solve_contact` (tests and bench/):
where both converge their states agree within the tolerance. Refactorises the sparse
system whenever a Newton step's active or stick set differs from the last factorised one
(the Jacobian depends on nothing else) and takes the Coulomb bound as an under-relaxed
fixed point.

Frictional node-to-node contact: augmented Lagrangian + semismooth Newton.

Unknowns: displacements u, normal contact forces λ ≥ 0 (N, on the bone along +n) and friction
forces z (N; the friction force on the bone is −z·t, on the stem +z·t); g = g0 + G u is the
gap, Δs = T (u − u_ref) the slip since the reference state. Laws per pair: g ≥ 0, λ ≥ 0,
λ g = 0; |z| ≤ μ λ, Δs = 0 if |z| < μ λ, else z = μ λ sign(Δs).

Algorithm (outer/inner):

* outer: augmented-Lagrangian (Uzawa) updates λ̄ ← max(0, λ̄ − ρ g), z̄ ← proj_[−b, b](z̄ + ρ Δs)
  with the Coulomb bound b = μ λ̄ taken from the current normal multipliers (Tresca fixed
  point, so the converged state satisfies Coulomb's law with the converged pressure);
* inner: for fixed (λ̄, z̄, b) the equilibrium K u = f + Gᵀ λ(u) − Tᵀ z(u) is the stationarity
  condition of a convex piecewise-quadratic potential; it is solved by a semismooth
  (generalised) Newton method whose Jacobian K + ρ Gᵀ A G + ρ Tᵀ S T carries the active normal
  set A and the stick set S, with an Armijo line search on the potential (globally convergent).

Stopping: the multiplier change per outer step, divided by ρ (i.e. the constraint violation:
penetration on closed pairs, slip on sticking pairs, in mm), is ≤ ``tol_gap`` (default 1e-7 mm,
1e-5 of a 0.01 mm interference) and the inner force residual ≤ ``tol_force`` × load scale.

Failure (never a silent state): the stem is supported only through contact. When the load
exceeds the friction capacity, the potential is unbounded below along the stem's rigid-body
mode; the Newton iterates then slide beyond ``max_slip`` (default 1 mm) and the solve is
reported as failed ("friction capacity exceeded"). The Newton *step* uses a tiny
Levenberg–Marquardt shift (1e-10 × mean stiffness) only when its Jacobian is singular (every
pair slipping or open); the shift never enters the equations being solved, so it cannot hide
a failure. Non-convergence of either loop is also reported.
"""

from __future__ import annotations

import time
from abc import ABC, abstractmethod

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from ..fem.solve import free_dofs
from .pairs import ContactPairs

from .state import OPEN, SLIP, STICK, ContactState, newton_step, pair_arrays

STALL_TOL = 1e-5
"""Inner Newton may stop on a stalled line search once |residual| <= STALL_TOL x load scale."""


def _lu(H: sp.csc_matrix, shift: float):
    try:
        lu = spla.splu(H)
        d = np.abs(lu.U.diagonal())
        if d.min() > 1e-12 * d.max():
            return lu, False
    except RuntimeError:
        pass
    n = H.shape[0]
    return spla.splu((H + shift * sp.identity(n, format="csc")).tocsc()), True


SLIDE = ("no equilibrium: friction capacity exceeded — the stem slides beyond {:g} mm (all "
         "pairs slip or open, the stem's rigid-body motion is unrestrained)")
"""The verdict when an inner iteration's steps slide the stem beyond 10 × ``max_slip``."""


class _Uzawa(ABC):
    """The outer iteration both reference solvers share: the multipliers λ̄, z̄ updated from
    each inner solution, the Coulomb bound b = μλ̄ as a fixed point — under-relaxed once it has
    not converged quickly (with large μ, interlocked sites, the plain update can cycle) —
    until the multipliers' change and the bound's, divided by ρ, are within ``tol_gap``.
    A subclass solves the inner problem (:meth:`inner_solve`) and reports (:meth:`result`)."""

    def __init__(self, m, g0, mu, lam0, z0, rho, tol_gap, tol_force, fscale, max_slip):
        self.m, self.g0, self.mu, self.rho = m, g0, mu, rho
        self.tol_gap, self.tol_force, self.fscale, self.max_slip = tol_gap, tol_force, fscale, max_slip
        self.lam_bar = np.zeros(m) if lam0 is None else np.maximum(np.asarray(lam0, float), 0.0)
        self.z_bar = np.zeros(m) if z0 is None else np.asarray(z0, float).copy()
        self.t0 = time.perf_counter()
        self.timings = {"factorisation_s": 0.0, "newton_steps": 0}

    @abstractmethod
    def inner_solve(self, b, outer: int, max_newton: int) -> ContactState | None:
        """Solve the inner problem at bound ``b``; a failed one's reported state, else None."""

    @abstractmethod
    def updated(self, b) -> tuple[np.ndarray, np.ndarray]:
        """The multipliers (λ, z) of the inner solution."""

    @abstractmethod
    def slip(self) -> float:
        """The largest slip (mm) of the inner solution."""

    @abstractmethod
    def result(self, reason: str, ok: bool, it: int) -> ContactState:
        """The reported state of the current iterate."""

    def run(self, max_outer: int, max_newton: int) -> ContactState:
        mu, rho, tol_gap = self.mu, self.rho, self.tol_gap
        b = mu * self.lam_bar
        for outer in range(1, max_outer + 1):
            omega = 1.0 if outer <= 30 else (0.5 if outer <= 100 else (0.25 if outer <= 200 else 0.1))
            b = (1.0 - omega) * b + omega * mu * self.lam_bar
            failed = self.inner_solve(b, outer, max_newton)
            if failed is not None:
                return failed
            lam, z = self.updated(b)
            change = max(np.abs(lam - self.lam_bar).max(initial=0.0), np.abs(z - self.z_bar).max(initial=0.0))
            bound_change = np.abs(mu * lam - b).max(initial=0.0)
            self.lam_bar, self.z_bar = lam, z
            if change <= rho * tol_gap and bound_change <= rho * tol_gap:
                slip = self.slip()
                if slip > self.max_slip:
                    return self.result(f"slip {slip:.3g} mm exceeds max_slip {self.max_slip} mm", False, outer)
                # project onto the final Coulomb cone (a change within the stated tolerance)
                self.z_bar = np.clip(self.z_bar, -mu * self.lam_bar, mu * self.lam_bar)
                return self.result("converged", True, outer)
        return self.result(f"contact iterations did not converge in {max_outer} steps", False, max_outer)


def solve_contact_uzawa(K: sp.spmatrix, f: np.ndarray, fixed: np.ndarray, pairs: ContactPairs,
                  g0: np.ndarray, mu: np.ndarray, u_ref: np.ndarray | None = None,
                  lam0: np.ndarray | None = None, z0: np.ndarray | None = None,
                  max_slip: float = 1.0, tol_gap: float = 1e-7, tol_force: float = 1e-9,
                  rho_factor: float = 1.0, max_outer: int = 600, max_newton: int = 50) -> ContactState:
    """Solve the frictional contact problem for loads f (2N,) with u[fixed] = 0.

    Parameters
    ----------
    g0
        Initial gap per pair (mm); an interference δ is g0 = −δ.
    mu
        Coulomb coefficient per pair (≥ 0).
    u_ref
        State from which slip is measured and the iteration starts (the rest state for the
        peak solve); default 0.
    lam0, z0
        Starting multipliers (N), e.g. the rest state's forces for the peak solve.
    """
    return _FullUzawa(K, f, fixed, pairs, g0, mu, u_ref, lam0, z0, max_slip, tol_gap, tol_force,
                      rho_factor).run(max_outer, max_newton)


class _FullUzawa(_Uzawa):
    """The inner problem on the full system: semismooth Newton on the convex penalised
    potential, a sparse factorisation per change of the active and stick sets."""

    def __init__(self, K, f, fixed, pairs, g0, mu, u_ref, lam0, z0, max_slip, tol_gap, tol_force, rho_factor):
        n = self.n = K.shape[0]
        m = len(pairs)
        g0, mu, f = pair_arrays(m, g0, mu, f)
        self.pairs = pairs
        self.u_ref = np.zeros(n) if u_ref is None else np.asarray(u_ref, float)
        self.fr = fr = free_dofs(n, fixed)
        self.G, self.T = G, T = pairs.operators(n)
        self.Gf, self.Tf = G[:, fr].tocsr(), T[:, fr].tocsr()
        Kc = sp.csr_matrix(K)
        self.Kff = Kc[fr][:, fr].tocsr()
        c = float(np.mean(np.abs(Kc.diagonal()[np.concatenate([2 * pairs.bone, 2 * pairs.bone + 1])])))
        self.shift = 1e-10 * float(np.mean(np.abs(self.Kff.diagonal())))
        self.ff = f[fr]
        fscale = max(np.abs(self.ff).max(initial=0.0), c * max(np.abs(g0).max(initial=0.0), 1e-6))
        super().__init__(m, g0, mu, lam0, z0, rho_factor * c, tol_gap, tol_force, fscale, max_slip)
        self.sref = T @ self.u_ref
        self.x = self.u_ref[fr].copy()
        self.lu, self.lu_key = None, None

    def forces(self, x, lam_bar, z_bar, b):
        g = self.g0 + self.Gf @ x
        ds = self.Tf @ x - self.sref
        lam = np.maximum(0.0, lam_bar - self.rho * g)
        w = z_bar + self.rho * ds
        z = np.clip(w, -b, b)
        return g, ds, lam, w, z

    def potential(self, x, lam_bar, z_bar, b):
        _, _, lam, w, _ = self.forces(x, lam_bar, z_bar, b)
        aw = np.abs(w)
        h = np.where(aw <= b, 0.5 * w**2, b * aw - 0.5 * b**2)
        return 0.5 * x @ (self.Kff @ x) - self.ff @ x + (0.5 * lam @ lam + h.sum()) / self.rho

    def result(self, reason, ok, it):
        u = np.zeros(self.n)
        u[self.fr] = self.x
        lam_bar, z_bar = self.lam_bar, self.z_bar
        g, ds, lam, w, z = self.forces(self.x, lam_bar, z_bar, self.mu * lam_bar)
        # closed pairs stick when their slip is within the constraint tolerance
        code = np.where(lam_bar <= 0.0, OPEN, np.where(np.abs(ds) <= 10 * self.tol_gap, STICK, SLIP))
        self.timings["contact_s"] = time.perf_counter() - self.t0
        return ContactState(u=u, force_n=lam_bar.copy(), force_t=-z_bar.copy(), gap=self.g0 + self.G @ u,
                            slip=self.T @ u - self.sref, status_code=code, area=self.pairs.area, converged=ok,
                            reason=reason, iterations=it, timings=dict(self.timings))

    def inner_solve(self, b, outer, max_newton):
        timings, rho, fscale = self.timings, self.rho, self.fscale
        Kff, Gf, Tf, ff = self.Kff, self.Gf, self.Tf, self.ff
        lam_bar, z_bar, x = self.lam_bar, self.z_bar, self.x
        for _ in range(max_newton):  # semismooth Newton on the convex penalised problem
            g, ds, lam, w, z = self.forces(x, lam_bar, z_bar, b)
            F = Kff @ x - ff - Gf.T @ lam + Tf.T @ z
            if np.abs(F).max() <= self.tol_force * fscale:
                break
            a_set, s_set = (lam_bar - rho * g) > 0, np.abs(w) <= b
            key = (a_set.tobytes(), s_set.tobytes())
            t1 = time.perf_counter()
            if key != self.lu_key:  # the Jacobian depends on the active and stick sets only
                A = sp.diags(a_set.astype(float))
                S = sp.diags(s_set.astype(float))
                H = (Kff + rho * (Gf.T @ A @ Gf) + rho * (Tf.T @ S @ Tf)).tocsc()
                (self.lu, _), self.lu_key = _lu(H, self.shift), key
                timings["factorisations"] = timings.get("factorisations", 0) + 1
            d = -self.lu.solve(F)
            timings["factorisation_s"] += time.perf_counter() - t1
            timings["newton_steps"] += 1
            p0 = self.potential(x, lam_bar, z_bar, b)
            slope = F @ d
            step = 1.0
            while step > 1e-8 and self.potential(x + step * d, lam_bar, z_bar, b) > p0 + 1e-4 * step * slope + 1e-14 * abs(p0):
                step *= 0.5
            if step <= 1e-8 and np.abs(F).max() <= STALL_TOL * fscale:
                # the potential's decrease has fallen below its round-off: the line search
                # cannot tell better from worse. Equilibrium holds to STALL_TOL of the load
                # scale; the outer loop still enforces the constraint tolerance tol_gap.
                break
            x = self.x = x + step * d
            if np.abs(Tf @ x - self.sref).max(initial=0.0) > 10 * self.max_slip:
                self.lam_bar, self.z_bar = lam, z
                return self.result(SLIDE.format(10 * self.max_slip), False, outer)
        else:
            return self.result(f"Newton iteration did not converge in {max_newton} steps", False, outer)
        return None

    def updated(self, b):
        _, _, lam, _, z = self.forces(self.x, self.lam_bar, self.z_bar, b)
        return lam, z

    def slip(self):
        return np.abs(self.Tf @ self.x - self.sref).max(initial=0.0)


def solve_contact_uzawa_condensed(system, f: np.ndarray, g0: np.ndarray, mu: np.ndarray,
                                  u_ref: np.ndarray | None = None, lam0: np.ndarray | None = None,
                                  z0: np.ndarray | None = None, max_slip: float = 1.0,
                                  tol_gap: float = 1e-7, tol_force: float = 1e-9,
                                  rho_factor: float = 1.0, max_outer: int = 600,
                                  max_newton: int = 50) -> ContactState:
    """:func:`solve_contact_uzawa`'s algorithm on a :class:`~.condensed.Condensation`.

    The same outer iteration (multiplier updates, the under-relaxed fixed point on the
    Coulomb bound, the same ρ, tolerances, failure rules and result); only the inner
    problem is solved on the interface. For fixed (λ̄, z̄, b) the inner equilibrium
    K u = f + Gᵀλ(u) − Tᵀz(u) with u = K⁺(f + Bᵀr) + Rα is the system of 2m + k equations

        λ = max(0, λ̄ − ρ g),   z = proj_[−b, b](z̄ + ρ s),   Rᵀ(f + Bᵀ r) = 0

    in the pair forces r = [λ; −z] and rigid amplitudes α (its solution is the full inner
    problem's, which is unique when the stem is restrained), solved by semismooth Newton with
    backtracking on ½|F|² — a dense (2m + k) system per step instead of a sparse
    refactorisation of the whole model.

    Where the full solver's inner Newton slides away (the inner potential is unbounded
    below), this one stalls: the stem's motion is not an unknown here. A stalled inner
    iteration is therefore tested for that case directly (:func:`_unrestrained`) and then
    reported as "friction capacity exceeded", as the full solver would; any other stall is
    reported as not converged (reason "... inner ..."), for the caller to hand to the full
    solver.
    """
    return _CondensedUzawa(system, f, g0, mu, u_ref, lam0, z0, max_slip, tol_gap, tol_force,
                           rho_factor).run(max_outer, max_newton)


class _CondensedUzawa(_Uzawa):
    """The inner problem on the interface: the 2m + k equations in x = [λ, z, α] by
    semismooth Newton with backtracking on ½|F|² (:func:`solve_contact_uzawa_condensed`)."""

    def __init__(self, system, f, g0, mu, u_ref, lam0, z0, max_slip, tol_gap, tol_force, rho_factor):
        m, k = system.m, system.k
        g0, mu, f = pair_arrays(m, g0, mu, f)
        self.system, self.f, self.k = system, f, k
        pairs = system.pairs
        W, BR = system.W, system.BR
        self.BR = BR
        Kd = system.K.diagonal()
        c = float(np.mean(np.abs(Kd[np.concatenate([2 * pairs.bone, 2 * pairs.bone + 1])])))
        fscale = max(np.abs(np.delete(f, system.fixed)).max(initial=0.0),
                     c * max(np.abs(g0).max(initial=0.0), 1e-6))
        super().__init__(m, g0, mu, lam0, z0, rho_factor * c, tol_gap, tol_force, fscale, max_slip)
        self.d0 = system.B @ system.particular(f)
        self.sref = np.zeros(m) if u_ref is None else (system.B @ np.asarray(u_ref, float))[m:]
        self.Rf = system.R.T @ f
        self.Dd = Dd = np.hstack([W[:, :m], -W[:, m:], BR])       # d = d0 + Dd x, x = [λ, z, α]
        self.Dg, self.Ds = Dd[:m], Dd[m:]
        self.E_rows = np.hstack([BR[:m].T, -BR[m:].T, np.zeros((k, k))])
        self.eye = np.arange(m)
        self.x = np.concatenate([self.lam_bar, self.z_bar, np.zeros(k)])
        self.aux = None

    def inner(self, x, b):
        m, rho = self.m, self.rho
        d = self.d0 + self.Dd @ x
        g, s = self.g0 + d[:m], d[m:] - self.sref
        a, w = self.lam_bar - rho * g, self.z_bar + rho * s
        A, S = a > 0, np.abs(w) <= b
        F = np.concatenate([x[:m] - np.maximum(a, 0.0), x[m:2 * m] - np.clip(w, -b, b),
                            self.Rf + self.E_rows[:, :2 * m] @ x[:2 * m]])
        return F, (g, s, A, S)

    def jacobian(self, A, S):
        m, k, eye, rho = self.m, self.k, self.eye, self.rho
        J = np.zeros((2 * m + k, 2 * m + k))
        J[:m] = np.where(A[:, None], rho * self.Dg, 0.0)
        J[eye, eye] += 1.0
        J[m:2 * m] = np.where(S[:, None], -rho * self.Ds, 0.0)
        J[m + eye, m + eye] += 1.0
        J[2 * m:] = self.E_rows
        return J

    def result(self, reason, ok, it):
        m, x = self.m, self.x
        lam, z, al = self.lam_bar.copy(), self.z_bar.copy(), x[2 * m:].copy()
        u = self.system.displacement(self.f, np.concatenate([lam, -z]), al)   # the forces reported
        d = self.system.B @ u
        gap, slip = self.g0 + d[:m], d[m:] - self.sref
        code = np.where(lam <= 0.0, OPEN, np.where(np.abs(slip) <= 10 * self.tol_gap, STICK, SLIP))
        self.timings["contact_s"] = time.perf_counter() - self.t0
        return ContactState(u=u, force_n=lam, force_t=-z, gap=gap, slip=slip, status_code=code,
                            area=self.system.pairs.area, converged=ok, reason=reason, iterations=it,
                            timings=dict(self.timings), rigid=al)

    def inner_solve(self, b, outer, max_newton):
        m, fscale, x = self.m, self.fscale, self.x
        F, aux = self.inner(x, b)
        phi = 0.5 * F @ F
        for _ in range(max_newton):
            if np.abs(F).max(initial=0.0) <= self.tol_force * fscale:  # forces, N
                break
            dx, _ = newton_step(self.jacobian(aux[2], aux[3]), F)
            self.timings["newton_steps"] += 1
            step = 1.0
            while True:
                xt = x + step * dx
                Ft, auxt = self.inner(xt, b)
                phit = 0.5 * Ft @ Ft
                if phit <= (1.0 - 1e-4 * step) * phi or step < 1.0 / 64:
                    break
                step *= 0.5
            if phit >= phi:
                if np.abs(F).max(initial=0.0) <= STALL_TOL * fscale:
                    break          # round-off floor, as in the full solver's inner loop
                xt = x + dx        # stalled at a kink of the merit: the full step
                Ft, auxt = self.inner(xt, b)
                phit = 0.5 * Ft @ Ft
            x, F, aux, phi = xt, Ft, auxt, phit
            self.x = x
            if np.abs(aux[1]).max(initial=0.0) > 10 * self.max_slip:
                self.lam_bar, self.z_bar = x[:m].copy(), x[m:2 * m].copy()
                return self.result(SLIDE.format(10 * self.max_slip), False, outer)
        else:
            if _unrestrained(self.BR, self.Rf, b, m):
                self.lam_bar, self.z_bar = x[:m].copy(), x[m:2 * m].copy()
                return self.result(CAPACITY_TRESCA.format(10 * self.max_slip), False, outer)
            return self.result(f"inner Newton iteration did not converge in {max_newton} steps",
                               False, outer)
        self.aux = aux
        return None

    def updated(self, b):
        m = self.m
        return self.x[:m].copy(), self.x[m:2 * m].copy()

    def slip(self):
        return np.abs(self.aux[1]).max(initial=0.0)


CAPACITY_TRESCA = ("no equilibrium: friction capacity exceeded — a rigid-body motion of the stem "
                   "that closes no pair releases more work of the load than the friction "
                   "bounds dissipate (it would slide beyond {:g} mm)")


def _unrestrained(BR: np.ndarray, Rf: np.ndarray, b: np.ndarray, m: int) -> bool:
    """Whether the inner (Tresca, penalised) problem with friction bounds ``b`` is unbounded.

    Its potential is convex; the only directions in which it can decrease without bound are
    rigid motions Rβ of the unsupported bodies (the bone is supported). Along one that
    penetrates no pair (G Rβ ≥ 0: a closing pair's penalty grows quadratically) the load
    does work t·(Rᵀf)·β and friction dissipates t·Σ bᵢ|TᵢRβ|, so the problem has no solution
    iff some such β has (Rᵀf)·β > Σ bᵢ|TᵢRβ| — a linear programme in β (k ≤ 3) and
    tᵢ ≥ |TᵢRβ|, solved here with β in the unit box. ``BR`` = B R (2m × k), ``Rf`` = Rᵀ f.
    """
    from scipy.optimize import linprog

    k = BR.shape[1]
    if k == 0:
        return False
    GR, TR = BR[:m], BR[m:]
    # variables [β (k), t (m)]: minimise −(Rᵀf)·β + b·t
    c = np.concatenate([-Rf, b])
    eye = np.eye(m)
    A_ub = np.vstack([np.hstack([TR, -eye]), np.hstack([-TR, -eye]), np.hstack([-GR, np.zeros((m, m))])])
    b_ub = np.zeros(3 * m)
    bounds = [(-1.0, 1.0)] * k + [(0.0, None)] * m
    res = linprog(c, A_ub=A_ub, b_ub=b_ub, bounds=bounds, method="highs")
    if res.status != 0:
        return False
    scale = np.abs(Rf).sum() + np.abs(b).sum() * max(np.abs(BR).max(initial=0.0), 1e-30)
    return bool(-res.fun > 1e-9 * max(scale, 1e-30))

