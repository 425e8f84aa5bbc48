"""3-D frictional contact with the isotropic Coulomb cone by an augmented Lagrangian (Uzawa).

The 3-D port of :func:`.uzawa.solve_contact_uzawa_condensed`, the fallback of
:func:`.cone.solve_cone` for the states its Alart–Curnier Newton does not solve (high friction,
where the slip directions ŵ keep turning and the Newton cycles). Same unknowns and conventions
as :mod:`.cone`: normal forces λ ≥ 0 (N, on the bone along +n), friction forces z ∈ R² per pair
(N; the force on the bone is −z₁t₁ − z₂t₂, a state's ``force_t`` = −z), rigid amplitudes α of
the floating stem (mm); r = [λ; −z₁; −z₂], d = B K⁺ f + W r + B R α, g = g0 + d_n (mm),
s = d_t − s_ref ∈ R² (mm).

Algorithm (outer/inner), one scalar ρ (N/mm):

* inner: for fixed multipliers λ̄, z̄ and a fixed Coulomb bound b (the disc radius per pair)
  the 3m + k equations

      λ = max(0, λ̄ − ρ g),   z = P_b(z̄ + ρ s),   Rᵀ(f + Bᵀ r) = 0

  (P_b the projection onto the disc of radius b: the stationarity of a convex, penalised
  Tresca problem) are solved by semismooth Newton with backtracking on ½|F|²; the Jacobian
  of z − P_b(w), w = z̄ + ρ s, is e_z − ρ ∂s where |w| ≤ b and e_z − (b/|w|)(I − ŵŵᵀ) ρ ∂s
  where |w| > b (b fixed in the inner problem). Unlike the Alart–Curnier system the bound
  does not depend on the unknowns and the multipliers are fixed: a proximal problem, much
  better conditioned.
* outer: λ̄ ← λ, z̄ ← z, and b = μλ̄ as an under-relaxed fixed point (ω = 1 for 30 outer
  steps, then 0.5, 0.25, 0.1), as in 2-D.

ρ: the mean of the stiffness diagonal K_ii over the bone points' three DOFs (the 2-D choice,
``rho_factor`` × that). Tangential directions that are ``locked`` (no flexibility: both points
held along them) carry z = 0, as in :mod:`.cone`.

Stopping: the multiplier change per outer step, divided by ρ (the constraint violation in mm),
and the change of the bound b/ρ are ≤ ``tol_gap``, and the inner residual ≤ ``tol_force`` ×
load scale (N). The converged z̄ is projected onto the disc |z| ≤ μλ̄ (a change within the
stated tolerance).

Failure verdicts (never a silent state), as in 2-D:

* "friction capacity exceeded" when an inner iterate slides beyond 10 × ``max_slip``, or when
  an inner Newton stalls and :func:`_unrestrained_cone` proves the inner problem unbounded: a
  rigid motion Rβ of the stem that closes no pair and releases more work (Rᵀf)·β than the
  friction dissipates, Σ bᵢ |T_i R β| (T_i the pair's two tangential rows). The 2-norm is
  bounded from above by a circumscribed polygon of :data:`POLYGON` sides (the LP's
  dissipation is ≥ the true one, by at most 1/cos(π/POLYGON) − 1 = 2 %), so the verdict errs
  towards *not* declaring: a state it calls unbounded is unbounded; a load within 2 % of the
  capacity may stay "not converged";
* a converged state slipping more than ``max_slip`` (mm) fails ("slip … exceeds max_slip");
* non-convergence of either loop ("inner Newton iteration did not converge …", "contact
  iterations did not converge …").

:func:`fallback` is the hook :func:`.cone.solve_cone` calls with a state its Newton did not
solve (the semantics of :func:`.solver._fallback`).
"""

from __future__ import annotations

import time

import attrs
import numpy as np

from .condensed import Condensation
from .cone_problem import checked_problem, displacement_jacobian
from .mixed import STATS_KEYS, mixed_step
from .state import OPEN, SLIP, STICK, ConeState
from .uzawa import STALL_TOL

__all__ = ["solve_cone_al", "fallback", "POLYGON"]

POLYGON = 16
"""Sides of the circumscribed polygon that bounds |T_i R β| in :func:`_unrestrained_cone`."""
FALLBACK_RHO_FACTORS = (1.0, 0.1)
"""ρ of :func:`fallback`'s stages, as multiples of the mean bone-point stiffness diagonal (1.0:
the 2-D choice, ≈ 4/W_nn on the plug): the next stage when one neither converges nor gives a
verdict (the smaller ρ regularises the inner problem more, whose Newton stalls less, and needs
more outer steps)."""
FALLBACK_RESTART = False
"""Whether :func:`fallback` restarts the multipliers from the predictor (``restart``)."""
FALLBACK_MAX_OUTER = 300
"""Outer steps :func:`fallback` allows (the 2-D reference: 600). On the plug scan every state
the fallback solved took ≤ 190; an undecided state costs ≈ 25 s per 600 outer steps there
(m = 222) and ≈ (m / 222)³ times that on a larger interface."""

CAPACITY_CONE = ("no equilibrium: friction capacity exceeded — a rigid-body motion of the stem "
                 "that closes no pair releases more work of the load than the friction "
                 "discs dissipate (it would slide beyond {:g} mm)")
CAPACITY_SLIDE = ("no equilibrium: friction capacity exceeded — the stem slides beyond {:g} mm "
                  "(all pairs slip or open, the stem's rigid-body motion is unrestrained)")


def solve_cone_al(system: Condensation, f: np.ndarray, g0, mu, area, u_ref: np.ndarray | None = None,
                  lam0: np.ndarray | None = None, z0: np.ndarray | None = None,
                  alpha0: np.ndarray | None = None, max_slip: float = 1.0,
                  tol_gap: float = 1e-7, tol_force: float = 1e-9, rho_factor: float = 1.0,
                  max_outer: int = 600, max_newton: int = 50, restart: bool = False,
                  _probe: dict | None = None) -> ConeState:
    """Solve the 3-D frictional contact problem (isotropic cone) by the augmented Lagrangian.

    Parameters as :func:`.cone.solve_cone`: ``g0`` initial gap per pair (mm; an interference δ
    is −δ), ``mu`` Coulomb coefficients (≥ 0), ``area`` tributary areas (mm²), ``u_ref`` the
    state slip is measured from, ``lam0`` (m,) and ``z0`` (m, 2) starting multipliers (N;
    z0 = −force_t), ``alpha0`` starting rigid amplitudes. Returns a :class:`.cone.ConeState`
    (``iterations``: outer steps; ``timings["newton_steps"]``: inner steps).
    """
    al = _ConeAL(system, f, g0, mu, area, u_ref, lam0, z0, alpha0, tol_gap, tol_force, rho_factor)
    if _probe is not None:  # the inner equations themselves, for the finite-difference check
        _probe.update(inner=al.inner, jacobian=al.jacobian, x=al.x, rho=al.rho)
    return al.run(max_slip, max_outer, max_newton, predictor=lam0 is not None, restart=restart)


def _slip_size(s: np.ndarray) -> float:
    return np.linalg.norm(s, axis=1).max(initial=0.0)


class _ConeAL:
    """The augmented Lagrangian's state on one problem: the multipliers λ̄, z̄ of the outer
    iteration, the inner (Tresca disc, penalised) equations in x = [λ, z₁, z₂, α] and their
    Jacobian, and the reported state."""

    def __init__(self, system, f, g0, mu, area, u_ref, lam0, z0, alpha0, tol_gap, tol_force, rho_factor):
        self.t0 = time.perf_counter()
        m, k = self.m, self.k = system.m, system.k
        f, g0, mu = checked_problem(system, f, g0, mu, "solve_cone_al")
        self.system, self.f, self.g0, self.mu, self.area = system, f, g0, mu, area
        self.tol_gap, self.tol_force = tol_gap, tol_force
        pairs = system.pairs
        self.BR = system.BR
        Kd = system.K.diagonal()
        c = float(np.mean(np.abs(Kd[np.concatenate([3 * pairs.bone + j for j in range(3)])])))
        self.rho = rho_factor * c
        self.fscale = max(np.abs(np.delete(f, system.fixed)).max(initial=0.0),
                          c * max(np.abs(g0).max(initial=0.0), 1e-6))
        self.d0 = system.B @ system.particular(f)
        self.sref = (np.zeros((m, 2)) if u_ref is None
                     else (system.B @ np.asarray(u_ref, float))[m:].reshape(2, m).T)
        self.Rf = system.R.T @ f
        _, self.Dd, self.E_rows, self.locked = displacement_jacobian(system)   # ∂d/∂x, x = [λ, z₁, z₂, α]
        self.Dg, self.D1, self.D2 = self.Dd[:m], self.Dd[m:2 * m], self.Dd[2 * m:]
        self.eye = np.arange(m)
        self.N = 3 * m + k
        self.lam_bar = np.zeros(m) if lam0 is None else np.maximum(np.asarray(lam0, float), 0.0)
        z_bar = np.zeros((m, 2)) if z0 is None else np.asarray(z0, float).reshape(m, 2).copy()
        self.z_bar = np.where(self.locked, 0.0, z_bar)
        self.x = np.concatenate([self.lam_bar, self.z_bar[:, 0], self.z_bar[:, 1],
                                 np.zeros(k) if alpha0 is None else np.asarray(alpha0, float)])
        self.timings = {"factorisation_s": 0.0, "newton_steps": 0}
        self.stats = {key: 0 for key in STATS_KEYS}

    def inner(self, x, b, tied=None):
        m, locked, rho = self.m, self.locked, self.rho
        d = self.d0 + self.Dd @ x
        g = self.g0 + d[:m]
        s = np.where(locked, 0.0, np.column_stack([d[m:2 * m], d[2 * m:]]) - self.sref)
        a = self.lam_bar - rho * g
        w = np.where(locked, 0.0, self.z_bar + rho * s)
        wn = np.linalg.norm(w, axis=1)
        S = wn <= b                                           # inside the disc (b fixed)
        if tied is not None:
            S = S | tied                                      # the predictor: z = w there
        scale = np.where(S, 1.0, b / np.where(wn > 0, wn, 1.0))
        z = np.column_stack([x[m:2 * m], x[2 * m:3 * m]])
        Ft = z - scale[:, None] * w
        F = np.concatenate([x[:m] - np.maximum(a, 0.0), Ft[:, 0], Ft[:, 1],
                            self.Rf + self.E_rows[:, :3 * m] @ x[:3 * m]])
        return F, (g, s, a > 0, S, w, wn)

    def jacobian(self, aux, b):
        m, N, eye, rho = self.m, self.N, self.eye, self.rho
        g, s, A, S, w, wn = aux
        J = np.zeros((N, N))
        J[:m] = np.where(A[:, None], rho * self.Dg, 0.0)
        J[eye, eye] += 1.0
        Ds = (self.D1, self.D2)
        st, sl = eye[S], eye[~S]
        what = w[sl] / np.where(wn[sl] > 0, wn[sl], 1.0)[:, None]
        ratio = b[sl] / np.where(wn[sl] > 0, wn[sl], 1.0)
        for i in range(2):
            rows = (i + 1) * m
            J[rows + st] = -rho * Ds[i][st]
            if sl.size:
                blk = np.zeros((sl.size, N))
                for j in range(2):
                    cij = ratio * ((1.0 if i == j else 0.0) - what[:, i] * what[:, j])
                    blk -= (cij * rho)[:, None] * Ds[j][sl]
                J[rows + sl] = blk
            J[rows + eye, rows + eye] += 1.0
            lk = rows + eye[self.locked[:, i]]
            J[lk] = 0.0
            J[lk, lk] = 1.0
        J[3 * m:] = self.E_rows
        return J

    def result(self, reason, ok, it, x):
        m = self.m
        lam, z, al = self.lam_bar.copy(), np.where(self.locked, 0.0, self.z_bar), x[3 * m:].copy()
        u = self.system.displacement(self.f, np.concatenate([lam, -z[:, 0], -z[:, 1]]), al)   # the forces reported
        d = self.system.B @ u
        gap = self.g0 + d[:m]
        slip = np.column_stack([d[m:2 * m], d[2 * m:]]) - self.sref
        sm = np.linalg.norm(slip, axis=1)
        code = np.where(lam <= 0.0, OPEN, np.where(sm <= 10 * self.tol_gap, STICK, SLIP))
        self.timings["contact_s"] = time.perf_counter() - self.t0
        self.timings.update({f"steps_{key}": v for key, v in self.stats.items()})
        return ConeState(u=u, force_n=lam, force_t=-z, gap=gap, slip=slip, status_code=code,
                         area=np.broadcast_to(np.asarray(self.area, float), (m,)).copy(), converged=ok,
                         reason=reason, iterations=it, timings=dict(self.timings), rigid=al)

    def _returned_multipliers(self, x, closed=None):
        """λ̄, z̄ from the iterate x (only the ``closed`` pairs' where given), returned onto the
        cone |z̄| ≤ μλ̄ (λ̄ ≥ 0; the return map of plasticity)."""
        m = self.m
        lam = np.maximum(x[:m], 0.0) if closed is None else np.where(closed, np.maximum(x[:m], 0.0), 0.0)
        z = np.column_stack([x[m:2 * m], x[2 * m:3 * m]])
        z = np.where(self.locked, 0.0, z) if closed is None else np.where(closed[:, None], z, 0.0)
        bound = self.mu * lam
        zn = np.linalg.norm(z, axis=1)
        over = zn > bound
        z[over] *= (bound[over] / zn[over])[:, None]
        return lam, z, bound

    def _inner_solve(self, x, b, limit, slide, outer, max_newton, predictor, restart_now):
        """The inner Newton iteration at the outer step's bound ``b``: (x, aux, b) when it
        converged, or the reported state when it failed (a proven capacity verdict or a stall)."""
        m, fscale, step_aux = self.m, self.fscale, (None, np.ones(self.m, bool), None, np.zeros(self.m, bool))
        F, aux = self.inner(x, b)
        phi = 0.5 * F @ F
        for _ in range(max_newton):
            if np.abs(F).max(initial=0.0) <= self.tol_force * fscale:   # forces, N
                return x, aux, b
            if predictor:
                # elastic predictor (as in .cone): a load applied to a warm start puts every
                # pair outside its disc (the pinned solve of an unbalanced load), where the
                # disc rows barely restrain the stem; the first step holds every pair with a
                # disc (b > 0) inside it
                Fj, aux_j = self.inner(x, b, tied=b > 0)
                predictor = False
            else:
                Fj, aux_j = F, aux
            # the step: a single-precision LU refined to a double solve's backward error
            # (.mixed), no pairs eliminated (the inner rows of open pairs are not identities:
            # λ = max(0, λ̄ − ρg))
            dx, _ = mixed_step(self.jacobian(aux_j, b), Fj, step_aux, m, 3, self.stats)
            self.timings["newton_steps"] += 1
            step = 1.0
            while True:
                xt = x + step * dx
                Ft, auxt = self.inner(xt, b)
                phit = 0.5 * Ft @ Ft
                slid = _slip_size(auxt[1]) > limit
                if not slid and (phit <= (1.0 - 1e-4 * step) * phi or step < 1.0 / 64):
                    break
                if slid and step < 1e-6:
                    break
                step *= 0.5
            if slid:
                # the step slides the stem away at every length: a proof only if the inner
                # problem is unbounded (the LP); otherwise a failed inner iteration
                if _unrestrained_cone(self.BR, self.Rf, np.where(self.locked, 0.0, b[:, None]), m):
                    self.lam_bar, self.z_bar = xt[:m].copy(), np.column_stack([xt[m:2 * m], xt[2 * m:3 * m]])
                    return self.result(CAPACITY_SLIDE.format(slide), False, outer, xt)
                return self.result(f"inner Newton iteration stalled (its steps slide beyond {slide:g} mm)",
                                   False, outer, x)
            if phit >= phi:
                if np.abs(F).max(initial=0.0) <= STALL_TOL * fscale:
                    return x, aux, b   # round-off floor, as in the 2-D reference
                xt = x + dx        # stalled at a kink of the merit: the full step
                Ft, auxt = self.inner(xt, b)
                phit = 0.5 * Ft @ Ft
                if _slip_size(auxt[1]) > limit:
                    xt = x + step * dx  # the full step slides: keep the searched one
                    Ft, auxt = self.inner(xt, b)
                    phit = 0.5 * Ft @ Ft
            x, F, aux, phi = xt, Ft, auxt, phit
            if restart_now:
                # the multipliers and bound from the tied solution, returned onto the cone
                # (the elastic predictor's return map): the rest state's bound μλ̄ cannot
                # carry a peak load that redistributes the pressure, and that first Tresca
                # problem's solution would slide far although the Coulomb one does not
                restart_now = False
                self.lam_bar, self.z_bar, b = self._returned_multipliers(x)
                x = np.concatenate([self.lam_bar, self.z_bar[:, 0], self.z_bar[:, 1], x[3 * m:]])
                F, aux = self.inner(x, b)
                phi = 0.5 * F @ F
            limit = max(slide, _slip_size(aux[1]))
        if _unrestrained_cone(self.BR, self.Rf, np.where(self.locked, 0.0, b[:, None]), m):
            self.lam_bar, self.z_bar = x[:m].copy(), np.column_stack([x[m:2 * m], x[2 * m:3 * m]])
            return self.result(CAPACITY_CONE.format(slide), False, outer, x)
        return self.result(f"inner Newton iteration did not converge in {max_newton} steps",
                           False, outer, x)

    def run(self, max_slip, max_outer, max_newton, predictor: bool, restart: bool) -> ConeState:
        """The outer iteration: the bound b relaxed toward μλ̄ (under-relaxed after 30 steps),
        the inner problem solved, the multipliers updated, until they and the bound settle."""
        m, mu, rho, x = self.m, self.mu, self.rho, self.x
        b = mu * self.lam_bar
        slide = 10 * max_slip
        for outer in range(1, max_outer + 1):
            omega = 1.0 if outer <= 30 else (0.5 if outer <= 100 else (0.25 if outer <= 200 else 0.1))
            b = (1.0 - omega) * b + omega * mu * self.lam_bar
            # a step may not slide the stem beyond 10 max_slip (or further, if the warm start
            # already does: the pinned solve of an unbalanced load)
            limit = max(slide, _slip_size(self.inner(x, b)[1][1]))
            first = outer == 1 and predictor
            done = self._inner_solve(x, b, limit, slide, outer, max_newton, first, first and restart)
            if isinstance(done, ConeState):
                return done
            x, aux, b = done
            lam, z = x[:m].copy(), np.column_stack([x[m:2 * m], x[2 * m:3 * m]])
            change = max(np.abs(lam - self.lam_bar).max(initial=0.0), np.abs(z - self.z_bar).max(initial=0.0))
            bound_change = np.abs(mu * lam - b).max(initial=0.0)
            self.lam_bar, self.z_bar = lam, z
            if change <= rho * self.tol_gap and bound_change <= rho * self.tol_gap:
                slip = _slip_size(aux[1])
                if slip > max_slip:
                    return self.result(f"slip {slip:.3g} mm exceeds max_slip {max_slip} mm", False, outer, x)
                # exact on the converged sets: open pairs carry nothing, the rest lie in the cone
                self.lam_bar, self.z_bar, _ = self._returned_multipliers(
                    np.concatenate([self.lam_bar, self.z_bar[:, 0], self.z_bar[:, 1]]), closed=aux[2])
                return self.result("converged", True, outer, x)
        return self.result(f"contact iterations did not converge in {max_outer} steps", False, max_outer, x)


def _unrestrained_cone(BR: np.ndarray, Rf: np.ndarray, b: np.ndarray, m: int,
                       sides: int = POLYGON) -> bool:
    """Whether the inner (Tresca disc, penalised) problem with bounds ``b`` is unbounded.

    As :func:`.uzawa._unrestrained` with the disc's dissipation: is there a rigid motion Rβ
    (β in the unit box) with G R β ≥ 0 (closes no pair) and (Rᵀf)·β > Σ bᵢ |Tᵢ R β|, Tᵢ the
    pair's two tangential rows? The 2-norm |v| is replaced by tᵢ ≥ (v·e_j)/cos(π/sides) for
    ``sides`` directions e_j: a circumscribed polygon, so tᵢ ≥ |v| always and the LP's
    dissipation is an upper bound (by at most 1/cos(π/sides)). "Unbounded" here is therefore
    a proof; a load within that margin of the capacity is not declared. ``b``: (m, 2) bound
    per pair and direction (0 for locked directions, whose friction goes into the supports —
    the disc is then a segment: the pair's bound applies to its free direction alone).
    """
    from scipy.optimize import linprog

    k = BR.shape[1]
    if k == 0:
        return False
    b = np.asarray(b, float).reshape(m, 2)
    GR, T1, T2 = BR[:m], BR[m:2 * m], BR[2 * m:]
    # locked directions carry no friction (z = 0): they do not dissipate
    T1 = np.where(b[:, :1] > 0, T1, 0.0)
    T2 = np.where(b[:, 1:] > 0, T2, 0.0)
    bb = b.max(axis=1)
    th = 2 * np.pi * np.arange(sides) / sides
    sec = 1.0 / np.cos(np.pi / sides)
    rows = [np.hstack([sec * (np.cos(t) * T1 + np.sin(t) * T2), -np.eye(m)]) for t in th]
    A_ub = np.vstack(rows + [np.hstack([-GR, np.zeros((m, m))])])
    b_ub = np.zeros(A_ub.shape[0])
    c = np.concatenate([-Rf, bb])
    bounds = [(-1.0, 1.0)] * k + [(0.0, None)] * m
    res = linprog(c, A_ub=A_ub, b_ub=b_ub, bounds=bounds, method="highs")
    if res.status != 0:
        return False
    scale = np.abs(Rf).sum() + np.abs(bb).sum() * max(np.abs(BR).max(initial=0.0), 1e-30)
    return bool(-res.fun > 1e-9 * max(scale, 1e-30))


def fallback(system, f, g0, mu, area, u_ref, lam0, z0, alpha0, max_slip, tol_gap, tol_force,
             failed: ConeState) -> ConeState:
    """The augmented Lagrangian for a state the cone Newton did not solve (the semantics of
    :func:`.solver._fallback`): its state when it converged or gave a verdict (capacity
    exceeded, slip beyond ``max_slip``), else the Newton's ``failed`` state with its reason.
    Timings carry ``"fallback": 1``, the fallback's outer and inner steps and its time."""
    t0 = time.perf_counter()
    outer = inner = 0
    for factor in FALLBACK_RHO_FACTORS:
        state = solve_cone_al(system, f, g0, mu, area, u_ref=u_ref, lam0=lam0, z0=z0, alpha0=alpha0,
                              max_slip=max_slip, tol_gap=tol_gap, tol_force=tol_force,
                              rho_factor=factor, max_outer=FALLBACK_MAX_OUTER,
                              restart=FALLBACK_RESTART)
        outer, inner = outer + state.iterations, inner + state.timings["newton_steps"]
        verdict = (state.converged or "friction capacity exceeded" in state.reason
                   or "max_slip" in state.reason)
        if verdict:
            break
    dt = time.perf_counter() - t0
    timings = {**failed.timings, "contact_s": failed.timings.get("contact_s", 0.0) + dt,
               "fallback": 1, "fallback_s": dt, "fallback_iterations": outer,
               "fallback_newton_steps": inner, "fallback_rho_factor": factor}
    if not verdict:
        return attrs.evolve(failed, timings=timings)
    reason = (f"{state.reason} (fallback: augmented Lagrangian)" if not state.converged else
              "converged (fallback: augmented Lagrangian after the semismooth stages cycled)")
    return attrs.evolve(state, iterations=failed.iterations + outer, timings=timings, reason=reason)
