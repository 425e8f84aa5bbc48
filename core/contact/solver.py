"""Frictional node-to-node contact by a primal-dual active-set (semismooth Newton) method.

Unknowns: displacements u, normal contact forces λ ≥ 0 (N, on the bone along +n) and friction
forces z (N; the friction force on the bone is −z·t, on the stem +z·t). Equations:

    K u − Gᵀλ + Tᵀz = f                                 (equilibrium)
    C_n = λ − max(0, λ − c g) = 0                       (no penetration, no tension)
    C_t = max(μ λ̂, |z + c Δs|)·z − μ λ̂ (z + c Δs) = 0   (Coulomb, λ̂ = λ − c g)

with g = g0 + G u, Δs = T (u − u_ref). The Newton step of these NCP functions (Hüeber,
Stadler & Wohlmuth 2008) is an active-set step: open pairs get λ = z = 0, closed pairs g = 0;
sticking pairs Δs = 0, slipping pairs z = μ ψ λ with ψ = sign(z + c Δs). Each step is one
sparse LU solve of the saddle-point system. Iteration stops when every pair satisfies the
contact and friction laws within the tolerances (penetration ≤ ``tol_gap`` mm, tension and
friction excess ≤ ``tol_force`` × load scale), which at an active-set fixed point holds to
round-off.

No regularisation is added: the stem is supported only through contact, so if all pairs slip
or open, the saddle-point matrix is singular (stem rigid-body mode) and the solve is reported
as a failure ("friction capacity exceeded"), as are active-set cycling, non-convergence and
slip beyond ``max_slip``.
"""

from __future__ import annotations

import time

import attrs
import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from ..fem.solve import free_dofs
from .pairs import ContactPairs

OPEN, STICK, SLIP = 0, 1, 2
STATUS_NAMES = np.array(["open", "stick", "slip"])


@attrs.frozen(eq=False)
class ContactState:
    """A solved (or failed) contact state. Forces in N, lengths in mm, tractions in MPa."""

    u: np.ndarray = attrs.field(metadata={"unit": "mm", "doc": "(2N,) displacements"})
    force_n: np.ndarray = attrs.field(metadata={"unit": "N", "doc": "normal contact force ≥ 0"})
    force_t: np.ndarray = attrs.field(metadata={"unit": "N", "doc": "friction force on the bone along t"})
    gap: np.ndarray = attrs.field(metadata={"unit": "mm"})
    slip: np.ndarray = attrs.field(metadata={"unit": "mm", "doc": "tangential relative displacement since u_ref"})
    status_code: np.ndarray
    area: np.ndarray = attrs.field(metadata={"unit": "mm^2"})
    converged: bool
    reason: str
    iterations: int
    timings: dict

    @property
    def status(self) -> np.ndarray:
        """'open' | 'stick' | 'slip' per pair."""
        return STATUS_NAMES[self.status_code]

    @property
    def pressure(self) -> np.ndarray:
        """Contact pressure (MPa, ≥ 0)."""
        return self.force_n / self.area

    @property
    def shear(self) -> np.ndarray:
        """Friction traction on the bone along the pair tangent (MPa)."""
        return self.force_t / self.area


class ContactFailure(Exception):
    """Raised internally when no equilibrium can be found; carries the reason."""


def _factor(A: sp.csc_matrix):
    try:
        lu = spla.splu(A, permc_spec="COLAMD")
    except RuntimeError as exc:  # "Factor is exactly singular"
        raise ContactFailure(str(exc)) from None
    d = np.abs(lu.U.diagonal())
    if d.min() <= 1e-13 * d.max():
        raise ContactFailure("singular system")
    return lu


def _violation(idx, status, new, lam_hat, q, mu) -> np.ndarray:
    """How strongly each proposed status change is demanded (N), for the cautious mode."""
    normal = (new[idx] == OPEN) != (status[idx] == OPEN)
    fric = np.abs(np.abs(q[idx]) - mu[idx] * lam_hat[idx])
    return np.where(normal, np.abs(lam_hat[idx]), fric)


def solve_contact(K: sp.spmatrix, f: np.ndarray, fixed: np.ndarray, pairs: ContactPairs,
                  g0: np.ndarray, mu: np.ndarray, u_ref: np.ndarray | None = None,
                  status0: np.ndarray | None = None, max_slip: float = 1.0,
                  tol_gap: float = 1e-9, tol_force: float = 1e-9, max_iter: int = 400,
                  psi0: np.ndarray | None = None, c_t_factor: float = 1e-6) -> ContactState:
    """Solve the frictional contact problem for loads f (2N,) with u[fixed] = 0.

    Parameters
    ----------
    g0
        Initial gap per pair (mm); an interference δ is g0 = −δ.
    mu
        Coulomb coefficient per pair (≥ 0).
    u_ref
        State from which slip is measured (the rest state for the peak solve); default 0.
    status0
        Initial guess of the pair status codes (default: all stick).
    """
    t0 = time.perf_counter()
    n = K.shape[0]
    m = len(pairs)
    g0 = np.broadcast_to(np.asarray(g0, float), (m,)).copy()
    mu = np.broadcast_to(np.asarray(mu, float), (m,)).copy()
    u_ref = np.zeros(n) if u_ref is None else np.asarray(u_ref, float)
    f = np.asarray(f, float).ravel()
    fr = free_dofs(n, fixed)
    G, T = pairs.operators(n)
    Gf, Tf = G[:, fr].tocsr(), T[:, fr].tocsr()
    Kff = sp.csr_matrix(K)[fr][:, fr]
    c = float(np.mean(np.abs(sp.csr_matrix(K).diagonal()[np.concatenate([2 * pairs.bone, 2 * pairs.bone + 1])])))
    c_t = c_t_factor * c
    fscale = max(np.abs(f).max(), c * max(np.abs(g0).max(), 1e-6))
    sref = T @ u_ref
    status = np.full(m, STICK) if status0 is None else np.asarray(status0).copy()
    psi = np.ones(m) if psi0 is None else np.where(np.asarray(psi0) < 0, -1.0, 1.0)
    seen: set[bytes] = set()
    prev_status, prev_psi = status.copy(), psi.copy()
    recent: list[int] = []  # tabu list of the cautious mode
    t_factor = 0.0
    eye = sp.identity(m, format="csr")
    zero = sp.csr_matrix((m, m))
    u = np.zeros(n)
    lam = np.zeros(m)
    z = np.zeros(m)

    def state(reason: str, ok: bool, it: int) -> ContactState:
        g = g0 + G @ u
        return ContactState(u=u.copy(), force_n=lam.copy(), force_t=-z.copy(), gap=g, slip=T @ u - sref,
                            status_code=status.copy(), area=pairs.area, converged=ok, reason=reason,
                            iterations=it, timings={"factorisation_s": t_factor,
                                                    "contact_s": time.perf_counter() - t0})

    cautious = False  # after a cycle: change one pair per step (the most violated one)
    for it in range(1, max_iter + 1):
        key = status.tobytes() + (psi * (status == SLIP)).tobytes()
        if key in seen:
            if cautious:
                return state("active-set iteration cycles (no converged contact state)", False, it)
            cautious = True
            seen.clear()
            status, psi = prev_status, prev_psi
            key = status.tobytes() + (psi * (status == SLIP)).tobytes()
        seen.add(key)
        act = status != OPEN
        stk = status == STICK
        slp = status == SLIP
        Da = sp.diags(act.astype(float))
        Di = sp.diags((~act).astype(float))
        Ds = sp.diags(stk.astype(float))
        Dl = sp.diags(slp.astype(float))
        Dz = sp.diags((~(stk | slp)).astype(float))  # open: z = 0
        # constraint rows scaled by c so that all blocks are in N/mm-compatible units
        A = sp.bmat([
            [Kff, -Gf.T, Tf.T],
            [c * (Da @ Gf), Di, zero],
            [c * (Ds @ Tf), -(Dl @ sp.diags(mu * psi)), Dl + Dz],
        ], format="csc")
        rhs = np.concatenate([f[fr], -c * act * g0, c * stk * sref])
        t1 = time.perf_counter()
        try:
            lu = _factor(A)
        except ContactFailure:
            t_factor += time.perf_counter() - t1
            if not cautious and it > 1:
                # the full active-set step overshot into a set without support: retry from
                # the previous set changing one pair per step
                cautious = True
                seen.clear()
                status, psi = prev_status, prev_psi
                continue
            lam[:] = 0.0
            return state("no equilibrium: friction capacity exceeded — every interface pair slips "
                         "or opens, so the stem's rigid-body motion is unrestrained", False, it)
        x = lu.solve(rhs)
        t_factor += time.perf_counter() - t1
        u = np.zeros(n)
        u[fr] = x[: len(fr)]
        lam = x[len(fr): len(fr) + m]
        z = x[len(fr) + m:]
        g = g0 + G @ u
        ds = T @ u - sref
        if not np.all(np.isfinite(x)) or np.abs(ds).max(initial=0.0) > 1e3 * max_slip:
            return state("no equilibrium: friction capacity exceeded (unbounded slip)", False, it)
        # KKT check of every pair
        tf = tol_force * fscale
        ok_open = np.all(g[~act] >= -tol_gap)
        ok_closed = np.all(lam[act] >= -tf)
        ok_stick = np.all(np.abs(z[stk]) <= mu[stk] * lam[stk] + tf)
        ok_slip = np.all(psi[slp] * ds[slp] >= -tol_gap)
        if ok_open and ok_closed and ok_stick and ok_slip:
            res = np.abs(Kff @ u[fr] - Gf.T @ lam + Tf.T @ z - f[fr]).max() / fscale
            if res > 1e-6:
                return state(f"equilibrium residual {res:.2e} too large (ill-conditioned system)", False, it)
            if np.abs(ds).max(initial=0.0) > max_slip:
                return state(f"slip {np.abs(ds).max():.3g} mm exceeds max_slip {max_slip} mm", False, it)
            return state("converged", True, it)
        # active-set (semismooth Newton) update
        lam_hat = lam - c * g
        new = np.full(m, OPEN)
        closed = lam_hat > 0
        q = z + c_t * ds
        slipping = closed & (np.abs(q) > mu * lam_hat)
        new[closed] = STICK
        new[slipping] = SLIP
        new_psi = np.where(slipping, np.sign(q), psi)
        if cautious:
            changed = np.flatnonzero((new != status) | ((new == SLIP) & (new_psi != psi)))
            if len(changed):
                margin = _violation(changed, status, new, lam_hat, q, mu)
                fresh = [k for k in range(len(changed)) if changed[k] not in recent]
                pool = fresh if fresh else list(range(len(changed)))
                keep = changed[pool[int(np.argmax(margin[pool]))]]
                recent.append(int(keep))
                del recent[:-3]
                new2 = status.copy()
                new2[keep] = new[keep]
                psi2 = psi.copy()
                psi2[keep] = new_psi[keep]
                new, new_psi = new2, psi2
        prev_status, prev_psi = status, psi
        psi = new_psi
        status = new
    return state(f"contact iterations did not converge in {max_iter} steps", False, max_iter)
