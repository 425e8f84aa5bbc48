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
    t0 = time.perf_counter()
    n = K.shape[0]
    m = len(pairs)
    g0, mu, f = pair_arrays(m, g0, mu, f)
    u_ref = np.zeros(n) if u_ref is None else np.asarray(u_ref, float)
    fr = free_dofs(n, fixed)
    G, T = pairs.operators(n)
    Gf, Tf = G[:, fr].tocsr(), T[:, fr].tocsr()
    Kc = sp.csr_matrix(K)
    Kff = Kc[fr][:, fr].tocsr()
    c = float(np.mean(np.abs(Kc.diagonal()[np.concatenate([2 * pairs.bone, 2 * pairs.bone + 1])])))
    rho = rho_factor * c
    shift = 1e-10 * float(np.mean(np.abs(Kff.diagonal())))
    ff = f[fr]
    fscale = max(np.abs(ff).max(initial=0.0), c * max(np.abs(g0).max(initial=0.0), 1e-6))
    sref = T @ u_ref
    x = u_ref[fr].copy()
    lam_bar = np.zeros(m) if lam0 is None else np.maximum(np.asarray(lam0, float), 0.0)
    z_bar = np.zeros(m) if z0 is None else np.asarray(z0, float).copy()
    timings = {"factorisation_s": 0.0, "newton_steps": 0}

    def forces(x, lam_bar, z_bar, b):
        g = g0 + Gf @ x
        ds = Tf @ x - sref
        lam = np.maximum(0.0, lam_bar - rho * g)
        w = z_bar + rho * ds
        z = np.clip(w, -b, b)
        return g, ds, lam, w, z

    def potential(x, lam_bar, z_bar, b):
        _, _, lam, w, _ = forces(x, lam_bar, z_bar, b)
        aw = np.abs(w)
        h = np.where(aw <= b, 0.5 * w**2, b * aw - 0.5 * b**2)
        return 0.5 * x @ (Kff @ x) - ff @ x + (0.5 * lam @ lam + h.sum()) / rho

    def result(reason, ok, it):
        u = np.zeros(n)
        u[fr] = x
        g, ds, lam, w, z = forces(x, lam_bar, z_bar, mu * lam_bar)
        # closed pairs stick when their slip is within the constraint tolerance
        code = np.where(lam_bar <= 0.0, OPEN, np.where(np.abs(ds) <= 10 * tol_gap, STICK, SLIP))
        timings["contact_s"] = time.perf_counter() - t0
        return ContactState(u=u, force_n=lam_bar.copy(), force_t=-z_bar.copy(), gap=g0 + G @ u,
                            slip=T @ u - sref, status_code=code, area=pairs.area, converged=ok,
                            reason=reason, iterations=it, timings=dict(timings))

    b = mu * lam_bar
    lu, lu_key = None, None
    for outer in range(1, max_outer + 1):
        # fixed point on the Coulomb bound b = μ·λ; with large μ (interlocked sites) the
        # plain update can cycle, so it is under-relaxed once it has not converged quickly
        omega = 1.0 if outer <= 30 else (0.5 if outer <= 100 else (0.25 if outer <= 200 else 0.1))
        b = (1.0 - omega) * b + omega * mu * lam_bar
        for _ in range(max_newton):  # semismooth Newton on the convex penalised problem
            g, ds, lam, w, z = forces(x, lam_bar, z_bar, b)
            F = Kff @ x - ff - Gf.T @ lam + Tf.T @ z
            if np.abs(F).max() <= tol_force * fscale:
                break
            a_set, s_set = (lam_bar - rho * g) > 0, np.abs(w) <= b
            key = (a_set.tobytes(), s_set.tobytes())
            t1 = time.perf_counter()
            if key != lu_key:  # the Jacobian depends on the active and stick sets only
                A = sp.diags(a_set.astype(float))
                S = sp.diags(s_set.astype(float))
                H = (Kff + rho * (Gf.T @ A @ Gf) + rho * (Tf.T @ S @ Tf)).tocsc()
                (lu, _), lu_key = _lu(H, shift), key
                timings["factorisations"] = timings.get("factorisations", 0) + 1
            d = -lu.solve(F)
            timings["factorisation_s"] += time.perf_counter() - t1
            timings["newton_steps"] += 1
            p0 = potential(x, lam_bar, z_bar, b)
            slope = F @ d
            step = 1.0
            while step > 1e-8 and potential(x + step * d, lam_bar, z_bar, b) > p0 + 1e-4 * step * slope + 1e-14 * abs(p0):
                step *= 0.5
            if step <= 1e-8 and np.abs(F).max() <= STALL_TOL * fscale:
                # the potential's decrease has fallen below its round-off: the line search
                # cannot tell better from worse. Equilibrium holds to STALL_TOL of the load
                # scale; the outer loop still enforces the constraint tolerance tol_gap.
                break
            x = x + step * d
            if np.abs(Tf @ x - sref).max(initial=0.0) > 10 * max_slip:
                lam_bar, z_bar = lam, z
                return result("no equilibrium: friction capacity exceeded — the stem slides "
                              f"beyond {10 * max_slip:g} mm (all pairs slip or open, the stem's "
                              "rigid-body motion is unrestrained)", False, outer)
        else:
            return result(f"Newton iteration did not converge in {max_newton} steps", False, outer)
        g, ds, lam, w, z = forces(x, lam_bar, z_bar, b)
        change = max(np.abs(lam - lam_bar).max(initial=0.0), np.abs(z - z_bar).max(initial=0.0))
        bound_change = np.abs(mu * lam - b).max(initial=0.0)
        lam_bar, z_bar = lam, z
        if change <= rho * tol_gap and bound_change <= rho * tol_gap:
            slip = np.abs(Tf @ x - sref).max(initial=0.0)
            if slip > max_slip:
                return result(f"slip {slip:.3g} mm exceeds max_slip {max_slip} mm", False, outer)
            # project onto the final Coulomb cone (a change within the stated tolerance)
            z_bar = np.clip(z_bar, -mu * lam_bar, mu * lam_bar)
            return result("converged", True, outer)
    return result(f"contact iterations did not converge in {max_outer} steps", False, max_outer)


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
    t0 = time.perf_counter()
    m, k = system.m, system.k
    g0, mu, f = pair_arrays(m, g0, mu, f)
    pairs = system.pairs
    W, BR = system.W, system.BR
    Kd = system.K.diagonal()
    c = float(np.mean(np.abs(Kd[np.concatenate([2 * pairs.bone, 2 * pairs.bone + 1])])))
    rho = rho_factor * c
    fscale = max(np.abs(np.delete(f, system.fixed)).max(initial=0.0),
                 c * max(np.abs(g0).max(initial=0.0), 1e-6))
    d0 = system.B @ system.particular(f)
    sref = np.zeros(m) if u_ref is None else (system.B @ np.asarray(u_ref, float))[m:]
    Rf = system.R.T @ f
    Dd = np.hstack([W[:, :m], -W[:, m:], BR])       # d = d0 + Dd x, x = [λ, z, α]
    Dg, Ds = Dd[:m], Dd[m:]
    E_rows = np.hstack([BR[:m].T, -BR[m:].T, np.zeros((k, k))])
    eye = np.arange(m)
    lam_bar = np.zeros(m) if lam0 is None else np.maximum(np.asarray(lam0, float), 0.0)
    z_bar = np.zeros(m) if z0 is None else np.asarray(z0, float).copy()
    x = np.concatenate([lam_bar, z_bar, np.zeros(k)])
    timings = {"factorisation_s": 0.0, "newton_steps": 0}

    def inner(x, b):
        d = d0 + Dd @ x
        g, s = g0 + d[:m], d[m:] - sref
        a, w = lam_bar - rho * g, z_bar + rho * s
        A, S = a > 0, np.abs(w) <= b
        F = np.concatenate([x[:m] - np.maximum(a, 0.0), x[m:2 * m] - np.clip(w, -b, b),
                            Rf + E_rows[:, :2 * m] @ x[:2 * m]])
        return F, (g, s, A, S)

    def jacobian(A, S):
        J = np.zeros((2 * m + k, 2 * m + k))
        J[:m] = np.where(A[:, None], rho * Dg, 0.0)
        J[eye, eye] += 1.0
        J[m:2 * m] = np.where(S[:, None], -rho * Ds, 0.0)
        J[m + eye, m + eye] += 1.0
        J[2 * m:] = E_rows
        return J

    def result(reason, ok, it, x):
        lam, z, al = lam_bar.copy(), z_bar.copy(), x[2 * m:].copy()
        u = system.displacement(f, np.concatenate([lam, -z]), al)   # the forces reported
        d = system.B @ u
        gap, slip = g0 + d[:m], d[m:] - sref
        code = np.where(lam <= 0.0, OPEN, np.where(np.abs(slip) <= 10 * tol_gap, STICK, SLIP))
        timings["contact_s"] = time.perf_counter() - t0
        return ContactState(u=u, force_n=lam, force_t=-z, gap=gap, slip=slip, status_code=code,
                            area=pairs.area, converged=ok, reason=reason, iterations=it,
                            timings=dict(timings), rigid=al)

    b = mu * lam_bar
    for outer in range(1, max_outer + 1):
        omega = 1.0 if outer <= 30 else (0.5 if outer <= 100 else (0.25 if outer <= 200 else 0.1))
        b = (1.0 - omega) * b + omega * mu * lam_bar
        F, aux = inner(x, b)
        phi = 0.5 * F @ F
        for _ in range(max_newton):
            if np.abs(F).max(initial=0.0) <= tol_force * fscale:  # forces, N
                break
            dx, _ = newton_step(jacobian(aux[2], aux[3]), F)
            timings["newton_steps"] += 1
            step = 1.0
            while True:
                xt = x + step * dx
                Ft, auxt = inner(xt, b)
                phit = 0.5 * Ft @ Ft
                if phit <= (1.0 - 1e-4 * step) * phi or step < 1.0 / 64:
                    break
                step *= 0.5
            if phit >= phi:
                if np.abs(F).max(initial=0.0) <= STALL_TOL * fscale:
                    break          # round-off floor, as in the full solver's inner loop
                xt = x + dx        # stalled at a kink of the merit: the full step
                Ft, auxt = inner(xt, b)
                phit = 0.5 * Ft @ Ft
            x, F, aux, phi = xt, Ft, auxt, phit
            if np.abs(aux[1]).max(initial=0.0) > 10 * max_slip:
                lam_bar, z_bar = x[:m].copy(), x[m:2 * m].copy()
                return result("no equilibrium: friction capacity exceeded — the stem slides "
                              f"beyond {10 * max_slip:g} mm (all pairs slip or open, the stem's "
                              "rigid-body motion is unrestrained)", False, outer, x)
        else:
            if _unrestrained(BR, Rf, b, m):
                lam_bar, z_bar = x[:m].copy(), x[m:2 * m].copy()
                return result(CAPACITY_TRESCA.format(10 * max_slip), False, outer, x)
            return result(f"inner Newton iteration did not converge in {max_newton} steps",
                          False, outer, x)
        lam, z = x[:m], x[m:2 * m]
        change = max(np.abs(lam - lam_bar).max(initial=0.0), np.abs(z - z_bar).max(initial=0.0))
        bound_change = np.abs(mu * lam - b).max(initial=0.0)
        lam_bar, z_bar = lam.copy(), z.copy()
        if change <= rho * tol_gap and bound_change <= rho * tol_gap:
            slip = np.abs(aux[1]).max(initial=0.0)
            if slip > max_slip:
                return result(f"slip {slip:.3g} mm exceeds max_slip {max_slip} mm", False, outer, x)
            z_bar = np.clip(z_bar, -mu * lam_bar, mu * lam_bar)
            return result("converged", True, outer, x)
    return result(f"contact iterations did not converge in {max_outer} steps", False, max_outer, x)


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

