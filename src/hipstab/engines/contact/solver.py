"""Frictional node-to-node contact on the condensed interface: Alart–Curnier semismooth Newton.

Unknowns (all on the interface, :class:`~.condensed.Condensation`): normal forces λ ≥ 0 (N, on
the bone along +n), friction forces z (N; the force on the bone is −z·t, on the stem +z·t) and
the rigid-mode amplitudes α of unsupported bodies. With r = [λ; −z] the gaps and slips are

    g = g0 + d_n,   s = d_t − s_ref,   d = B K⁺ f + W r + B R α

and the stem's equilibrium is Rᵀ (f + Bᵀ r) = 0. Coulomb's law (no penetration, no tension,
|z| ≤ μλ, stick or slip opposite to the slip) is written as Alart and Curnier's (1991) fixed
point of the augmented Lagrangian, per pair with ρ_n = 1/W_nn, ρ_t = 1/W_tt:

    C_n = λ − max(0, λ − ρ_n g) = 0,
    C_t = z − proj_[−μλ̂, μλ̂](z + ρ_t s) = 0,   λ̂ = max(0, λ − ρ_n g),

normal and tangential laws together, with the true Coulomb bound μλ̂ (no fixed point on it).
The system is piecewise linear; its generalised (Clarke) Jacobian per pair is

    open  (λ̂ = 0):         ∂C_n = e_λ,             ∂C_t = e_z
    stick (|z + ρ_t s| ≤ μλ̂): ∂C_n = ρ_n ∂g,          ∂C_t = −ρ_t ∂s
    slip:                   ∂C_n = ρ_n ∂g,          ∂C_t = e_z − μ sgn(w) (e_λ − ρ_n ∂g)

so Newton ends in one step once the open/stick/slip sets are right. Globalised by a
backtracking line search on ½|C|², accepting a full step when the search stalls (the merit
is non-smooth at set changes); a (2m + k) dense system per step.

Stopping: penetration of closed pairs and slip of sticking pairs (|C|/ρ, mm) ≤ ``tol_gap``
(default 1e-7 mm, 1e-5 of a 0.01 mm interference) and the rigid-body equilibrium residual ≤
``tol_force`` × load scale.

Failure (never a silent state): when the load exceeds what the interface can carry no solution
exists: the stem's rigid-body equilibrium cannot be met with every force on its Coulomb bound.
The iteration is then reported as failed — "friction capacity exceeded" when the stem slides
beyond 10 × ``max_slip``, or when in every stage of ρ no step can reduce the equilibrium
residual with every closed pair slipping — and as non-converged otherwise. (A stage that
meets such a step hands over to the next ρ: on Table 7 case 1's load-capacity trials the
next stage found the equilibrium the reference solver found, in milliseconds instead of
seconds.) A converged state with slip above ``max_slip``
(default 1 mm) is a failure too.
"""

from __future__ import annotations

import time

import attrs
import numpy as np

from ..fem.solve import free_dofs
from .condensed import Condensation
from .newton import reduced_step, staged_newton
from .problem import ContactLaw, Options, Problem, Start
from .state import OPEN, SLIP, STICK, ContactState, coulomb_bound, pair_arrays
from .uzawa import solve_contact_uzawa, solve_contact_uzawa_condensed

INTERFACE_REFERENCE_FIRST = False
"""Whether the fallback tries the reference solver on the condensed interface before the full
system (see ``_fallback``). Off: on Table 7 case 4's first load-capacity bisection its inner
Newton stalled in 3 of 7 fallbacks and the bisection took 23–29 s against 14 s with the
full system alone (which reuses its factorisation while the active sets do not change)."""


def _stick_predictor(x, residual, jacobian, rho, mu, m: int) -> tuple[np.ndarray, int]:
    """The warm start's closed pairs all sticking under the new load (one linear solve), its
    forces then returned onto the Coulomb cone (λ ≥ 0, |z| ≤ μλ): the elastic predictor and
    return map of plasticity. Kept where it lowers the merit ½|C|² of the warm start.

    From the rest state, every pair first slips under the peak load (the slip is measured
    from the rest state, the friction forces are the rest's), a singular Newton system until
    the slip zone has shrunk to its size; from the predictor the Newton starts near it. CalculiX
    reference mesh: 4 peak steps instead of 14 (bench/global_vs_calculix.py). Returns the start
    and the linear solves spent: 1, counted as a Newton step, whether its start is kept or not."""
    C, (s, closed, _, _, sg) = residual(x, *rho)
    stick = (s, closed, closed, np.zeros(m, bool), sg)
    Cs = C.copy()
    Cs[m:2 * m] = np.where(closed, -rho[1] * s, C[m:2 * m])
    dx, singular = reduced_step(jacobian(stick, *rho), Cs, closed, m, 2)
    if singular:
        return x, 1
    xt = x + dx
    lam = np.maximum(xt[:m], 0.0)
    bound = coulomb_bound(mu, lam)
    xt[:m], xt[m:2 * m] = lam, np.clip(xt[m:2 * m], -bound, bound)
    Ct = residual(xt, *rho)[0]
    return (xt if Ct @ Ct < C @ C else x), 1


def solve_contact(system: Condensation, f: np.ndarray, g0: np.ndarray, mu: np.ndarray,
                  area: np.ndarray, u_ref: np.ndarray | None = None,
                  lam0: np.ndarray | None = None, z0: np.ndarray | None = None,
                  alpha0: np.ndarray | None = None, max_slip: float = 1.0,
                  tol_gap: float = 1e-7, tol_force: float = 1e-9,
                  max_newton: int = 200, confirm: bool = True) -> ContactState:
    """Solve the 2-D frictional contact problem for loads f (2N,) on a condensed geometry:
    :data:`COULOMB`'s solve of the :class:`~.problem.Problem` (system, f, g0, mu, area) from
    the :class:`~.problem.Start` (u_ref, lam0, z0, alpha0) with the
    :class:`~.problem.Options` (max_slip, tol_gap, tol_force, max_newton; ``confirm`` is
    ``fallback``). The arguments' meanings and units are those classes'."""
    return COULOMB.solve(Problem(system, f, g0, mu, area), Start(u_ref, lam0, z0, alpha0),
                         Options(max_slip, tol_gap, tol_force, max_newton, fallback=confirm))


@attrs.frozen
class CoulombLaw(ContactLaw):
    """2-D Coulomb friction (module docstring); the fallback is :func:`_fallback`."""

    name = "coulomb"

    def fallback(self, problem: Problem, start: Start, options: Options, failed: ContactState):
        return _fallback(problem.system, problem.f, problem.g0, problem.mu, start.u_ref, start.lam0,
                         start.z0, options.max_slip, options.tol_gap, options.tol_force, failed)

    def newton(self, problem: Problem, start: Start, options: Options, on_failure) -> ContactState:
        return _newton(problem, start, options, on_failure)


def _newton(problem: Problem, start: Start, options: Options, on_failure) -> ContactState:
    """The semismooth Newton of :class:`CoulombLaw` (module docstring)."""
    system, f, g0, mu, area = problem.system, problem.f, problem.g0, problem.mu, problem.area
    u_ref, lam0, z0, alpha0 = start.u_ref, start.lam0, start.z0, start.alpha0
    max_slip, tol_gap, tol_force = options.max_slip, options.tol_gap, options.tol_force
    t0 = time.perf_counter()
    m, k = system.m, system.k
    g0, mu, f = pair_arrays(m, g0, mu, f)
    W, BR = system.W, system.BR
    diag = np.diag(W)
    u0 = system.particular(f) if f.any() else np.zeros(system.n)   # the rest state: no load
    d0 = system.B @ u0
    sref = np.zeros(m) if u_ref is None else (system.B @ np.asarray(u_ref, float))[m:]
    Rf = system.R.T @ f
    fscale = max(np.abs(f).max(initial=0.0), float(np.mean(1.0 / diag[:m])) * max(np.abs(g0).max(initial=0.0), 1e-6))
    # Jacobian blocks of d = d0 + W r + BR α with respect to x = [λ, z, α]
    Dd = np.hstack([W[:, :m], -W[:, m:], BR])
    Dg, Ds = Dd[:m], Dd[m:]
    E_rows = np.hstack([BR[:m].T, -BR[m:].T, np.zeros((k, k))])
    eye = np.arange(m)

    def residual(x, rho_n, rho_t):
        lam, z, al = x[:m], x[m:2 * m], x[2 * m:]
        d = d0 + W[:, :m] @ lam - W[:, m:] @ z + BR @ al
        g = g0 + d[:m]
        s = d[m:] - sref
        a = lam - rho_n * g
        closed = a > 0
        b = coulomb_bound(mu, a)
        w = z + rho_t * s
        stick = closed & (np.abs(w) <= b)
        slip = closed & ~stick
        sg = np.sign(w)
        Cn = np.where(closed, rho_n * g, lam)
        Ct = np.where(stick, -rho_t * s, z - np.multiply(b, sg, out=np.zeros(m), where=slip))
        E = Rf + E_rows[:, :2 * m] @ x[:2 * m]
        return np.concatenate([Cn, Ct, E]), (s, closed, stick, slip, sg)

    def jacobian(aux, rho_n, rho_t):
        s, closed, stick, slip, sg = aux
        J = np.zeros((2 * m + k, 2 * m + k))
        J[:m] = np.where(closed[:, None], rho_n[:, None] * Dg, 0.0)
        J[eye[~closed], eye[~closed]] = 1.0
        J[m:2 * m] = np.where(stick[:, None], -rho_t[:, None] * Ds, 0.0)
        ms = np.multiply(mu, sg, out=np.zeros(m), where=slip)   # μ sgn(w) on slipping pairs
        J[m:2 * m] += (ms * rho_n)[:, None] * Dg
        J[m + eye[~stick], m + eye[~stick]] += 1.0         # e_z for open and slipping pairs
        J[m + eye, eye] -= ms
        J[2 * m:] = E_rows
        return J

    def converged(C, rho_n, rho_t):
        return (np.abs(C[:m] / rho_n).max(initial=0.0) <= tol_gap
                and np.abs(C[m:2 * m] / rho_t).max(initial=0.0) <= tol_gap
                and np.abs(C[2 * m:]).max(initial=0.0) <= tol_force * fscale)

    x = np.concatenate([np.zeros(m) if lam0 is None else np.maximum(np.asarray(lam0, float), 0.0),
                        np.zeros(m) if z0 is None else np.asarray(z0, float),
                        np.zeros(k) if alpha0 is None else np.asarray(alpha0, float)])
    taken = 0
    if lam0 is not None and start.predictor:  # a warm start (the peak from the rest state, a load step)
        x, taken = _stick_predictor(x, residual, jacobian, (1.0 / diag[:m], 1.0 / diag[m:]), mu, m)

    def result(x, reason, ok, it, rho):
        lam, z, al = x[:m].copy(), x[m:2 * m].copy(), x[2 * m:].copy()
        if ok:  # exact on the converged sets: open pairs carry nothing, the rest lie in the cone
            closed = residual(x, *rho)[1][1]
            lam = np.where(closed, np.maximum(lam, 0.0), 0.0)
            bound = coulomb_bound(mu, lam)
            z = np.clip(np.where(closed, z, 0.0), -bound, bound)
        u = system.displacement(f, np.concatenate([lam, -z]), al)
        d = system.B @ u
        gap, slip = g0 + d[:m], d[m:] - sref
        code = np.where(lam <= 0.0, OPEN, np.where(np.abs(slip) <= 10 * tol_gap, STICK, SLIP))
        timings = {"factorisation_s": 0.0, "contact_s": time.perf_counter() - t0, "newton_steps": it}
        state = ContactState(u=u, force_n=lam, force_t=-z, gap=gap, slip=slip, status_code=code,
                             area=np.asarray(area, float), converged=ok, reason=reason,
                             iterations=it, timings=timings, rigid=al)
        return _finish(state, max_slip) if ok else state

    # the Newton's signs of a missing equilibrium (a stem sliding away, a singular step with
    # every closed pair slipping) are not proofs: on_failure's reference solver decides
    return staged_newton(x, taken, residual, jacobian, converged, result, on_failure,
                         lambda factor: (factor / diag[:m], factor / diag[m:]),
                         lambda s: np.abs(s).max(initial=0.0), m, 2, options.max_newton, max_slip)


def _fallback(system, f, g0, mu, u_ref, lam0, z0, max_slip, tol_gap, tol_force, failed):
    """The augmented-Lagrangian solver (:mod:`.uzawa`, the bound as a fixed point) on the full
    system, for the states the semismooth Newton does not solve: its stages all cycle (seen
    with large μ on the few pairs still in contact, Table 7 bead cases once most sites have
    detached, where Coulomb's law need not have one solution), or it sees signs of a missing
    equilibrium, which only the reference's verdict turns into a reported failure. The
    reference runs on the interface (:func:`.uzawa.solve_contact_uzawa_condensed`, the same
    iterations for a dense (2m + k) inner system) and, when its inner iteration stalls —
    as it does where no equilibrium exists, since the stem cannot slide away in the pair
    forces — on the full system. Its result is reported as it is; a
    state it cannot solve keeps the Newton iteration's reason."""

    t0 = time.perf_counter()
    kw = dict(u_ref=u_ref, lam0=lam0, z0=z0, max_slip=max_slip, tol_gap=tol_gap, tol_force=tol_force)
    if INTERFACE_REFERENCE_FIRST:
        # the same algorithm on the interface first; the full system only when its inner
        # iteration stalls (its verdicts — converged, capacity exceeded — are the full one's)
        state = solve_contact_uzawa_condensed(system, f, g0, mu, **kw)
        full = not state.converged and "converge" in state.reason
    else:
        full = True
    if full:
        state = solve_contact_uzawa(system.K, f, system.fixed, system.pairs, g0, mu, **kw)
    timings = {**failed.timings, "contact_s": failed.timings["contact_s"] + time.perf_counter() - t0,
               "fallback": 1, "fallback_full": int(full), "fallback_iterations": state.iterations}
    if not state.converged and "converge" in state.reason:
        return attrs.evolve(failed, timings=timings)
    rigid = state.rigid
    if full and system.k:
        r = np.concatenate([state.force_n, state.force_t])   # [λ; −z] with force_t = −z
        fr = free_dofs(system.n, system.fixed)
        rigid = np.linalg.lstsq(system.R[fr], (state.u - system.particular(f + system.B.T @ r))[fr],
                                rcond=None)[0]
    elif not system.k:
        rigid = np.zeros(0)
    return attrs.evolve(state, rigid=rigid, iterations=failed.iterations + state.iterations, timings=timings,
                        reason=state.reason if not state.converged else "converged (fallback: "
                        "augmented Lagrangian after the semismooth stages cycled)")


COULOMB = CoulombLaw()
"""The 2-D Coulomb law."""


def _finish(state: ContactState, max_slip: float) -> ContactState:
    slip = np.abs(state.slip).max(initial=0.0)
    if slip > max_slip:
        return attrs.evolve(state, converged=False, slipped=True,
                            reason=f"slip {slip:.3g} mm exceeds max_slip {max_slip} mm")
    return state
