"""The globalised semismooth Newton shared by the contact laws (:mod:`.solver` 2-D Coulomb,
:mod:`.cone` 3-D isotropic cone): stages of the augmentation ρ, a backtracking line search on
½|C|², and the step with the open pairs eliminated."""

from __future__ import annotations

import numpy as np

from .state import CAPACITY, newton_step

RHO_STAGES = (1.0, 3.0, 0.3, 10.0, 0.1, 30.0, 0.03)
"""Augmentation factors tried in turn (× 1/W_ii per pair) when a Newton stage stops improving."""
STAGE_PATIENCE = 8
"""Newton steps without a new best merit after which a stage hands over to the next ρ."""

def reduced_step(J: np.ndarray, C: np.ndarray, closed: np.ndarray, m: int, blocks: int = 2):
    """Newton step with the open pairs eliminated: their rows are e_λ, e_z (the step sets
    λ = z = 0 there), so only closed pairs and the rigid modes form a coupled system.
    ``blocks``: pair unknowns per pair ahead of the rigid amplitudes (2-D: λ, z; 3-D: 3)."""
    o = np.flatnonzero(~closed)
    if o.size == 0:
        return newton_step(J, C)
    opened = np.concatenate([o + b * m for b in range(blocks)])
    act = np.setdiff1d(np.arange(len(C)), opened)
    dx = np.empty_like(C)
    dx[opened] = -C[opened]
    if act.size:
        rhs = C[act] + J[np.ix_(act, opened)] @ dx[opened]
        dx[act], singular = newton_step(J[np.ix_(act, act)], rhs)
        return dx, singular
    return dx, False


def staged_newton(x, it, residual, jacobian, converged, result, fail, rho_of, slip_size,
                  m: int, blocks: int, max_newton: int, max_slip: float, step=None):
    """The globalised semismooth Newton of the 2-D and 3-D solvers, by stages of ρ.

    The solution does not depend on ρ, the active-set path does: a stage that stops
    improving (a cycle of open/stick/slip sets, possible with Coulomb friction) hands its
    best iterate to the next factor of RHO_STAGES. ``residual(x, ρn, ρt)`` → (C, aux) with
    aux = (slip, closed, stick, slipping, …); ``jacobian(aux, ρn, ρt)``; ``converged(C, ρn,
    ρt)``; ``result(x, reason, ok, it, ρ)`` builds the state; ``fail(state)`` takes a failed
    one (the 2-D solver hands it to the reference solver); ``rho_of(factor)`` → (ρn, ρt);
    ``slip_size(slip)`` the largest slip (mm); ``it`` Newton steps already taken;
    ``step(J, C, aux, m, blocks)`` → (dx, singular) solves a step (default, and always in
    2-D: :func:`reduced_step`; the 3-D solver passes :func:`.mixed.mixed_step`).
    """
    capacity = False
    rho = rho_of(1.0)
    for factor in RHO_STAGES:
        rho = rho_of(factor)
        C, aux = residual(x, *rho)
        phi = best = 0.5 * C @ C
        x_best, idle = x, 0
        while it < max_newton:
            if converged(C, *rho):
                return result(x, "converged", True, it, rho)
            it += 1
            J = jacobian(aux, *rho)
            dx, singular = (reduced_step(J, C, aux[1], m, blocks) if step is None
                            else step(J, C, aux, m, blocks))
            del J
            t = 1.0
            while True:
                xt = x + t * dx
                Ct, auxt = residual(xt, *rho)
                phit = 0.5 * Ct @ Ct
                if phit <= (1.0 - 1e-4 * t) * phi or t < 1.0 / 64:
                    break
                t *= 0.5
            if phit > phi:  # the search stalled at a kink of the merit: take the full step
                xt = x + dx
                Ct, auxt = residual(xt, *rho)
                phit = 0.5 * Ct @ Ct
            closed, slip = aux[1], aux[3]
            capacity = singular and bool(slip[closed].all())
            if capacity and phit >= phi * (1 - 1e-12):
                break  # no step with every closed pair slipping: the next ρ, or the verdict
            x, C, aux, phi = xt, Ct, auxt, phit
            if slip_size(aux[0]) > 10 * max_slip:
                return fail(result(x, CAPACITY.format(10 * max_slip), False, it, rho))
            if phi < best * (1 - 1e-6):
                best, x_best, idle = phi, x, 0
            else:
                idle += 1
                if idle >= STAGE_PATIENCE:
                    break
        x = x_best
        if it >= max_newton:
            break
    if capacity:
        return fail(result(x, CAPACITY.format(10 * max_slip), False, it, rho))
    return fail(result(x, f"contact Newton iteration did not converge in {it} steps", False, it, rho))
