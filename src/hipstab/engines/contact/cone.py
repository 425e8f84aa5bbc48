"""3-D frictional node-to-node contact with an isotropic Coulomb cone, on the condensed interface.

The 3-D counterpart of :mod:`.solver` (same unknowns, laws, stages and failure reports), with
two tangential directions per pair. Unknowns: normal forces λ ≥ 0 (N, on the bone along +n),
friction forces z ∈ R² (N; the force on the bone is −z₁t₁ − z₂t₂, on the stem the opposite)
and the rigid-mode amplitudes α of unsupported bodies. With r = [λ; −z₁; −z₂]

    g = g0 + d_n,   s = d_t − s_ref ∈ R²,   d = B K⁺ f + W r + B R α

and the stems' equilibrium Rᵀ (f + Bᵀ r) = 0 (:class:`~.condensed.Condensation`, whose
factorisation is dimension-agnostic). Coulomb's law with the isotropic cone |z| ≤ μλ (a disc
in the tangent plane, not the pyramid of two 1-D laws) is Alart and Curnier's fixed point

    C_n = λ − max(0, λ − ρ_n g) = 0,
    C_t = z − P_{μλ̂}(z + ρ_t s) = 0,   λ̂ = max(0, λ − ρ_n g),

P_b the projection onto the disc of radius b, with one scalar ρ_t per pair (a scalar keeps the
projection isotropic, so a slipping pair's force opposes its slip exactly). With w = z + ρ_t s,
ŵ = w/|w| and Π = I − ŵŵᵀ the generalised Jacobian per pair is

    open  (λ̂ = 0):      ∂C_n = e_λ,     ∂C_t = e_z
    stick (|w| ≤ μλ̂):   ∂C_n = ρ_n ∂g,  ∂C_t = −ρ_t ∂s
    slip:                ∂C_n = ρ_n ∂g,  ∂C_t = e_z − μ ŵ (e_λ − ρ_n ∂g) − (μλ̂/|w|) Π (e_z + ρ_t ∂s)

Unlike the 2-D law the slip rows are not piecewise linear (the slip direction turns), so the
Newton converges quadratically near the solution rather than in one step once the sets are
right. Globalised as in 2-D (backtracking on ½|C|², stages of ρ).

Failure (never a silent state): "friction capacity exceeded" (the same message as 2-D) when the
stem slides beyond 10 × ``max_slip`` or no step can reduce the residual with every closed pair
slipping; non-converged otherwise; a converged state slipping more than ``max_slip`` fails.
A state the Newton does not solve goes to the augmented-Lagrangian fallback
(:func:`.cone_al.fallback`), unless ``fallback=False``.

Linear algebra: a step is solved by :mod:`.woodbury` (J = Coef J₀ + L with the all-stuck
Jacobian J₀'s inverse computed once per condensation; J is not formed), and where that
declines by an LU of the formed J (:func:`.mixed.mixed_step`); both to the same backward error.
"""

from __future__ import annotations

import time

from typing import ClassVar

import attrs
import numpy as np
import scipy.sparse as sp

from .condensed import Condensation
from .mixed import STATS_KEYS, mixed_step
from .cone_al import fallback as al_fallback
from .cone_problem import checked_problem, displacement_jacobian
from .newton import reduced_step, staged_newton
from .problem import ContactLaw, Options, Problem, Start
from .state import OPEN, SLIP, STICK, ConeState, coulomb_bound
from .woodbury import StickBase

__all__ = ["ConePairs", "ConeState", "solve_cone", "cone_law", "OPEN", "STICK", "SLIP"]

WOODBURY = True
"""Whether the mixed Newton steps try :class:`.woodbury.StickBase` (a low-rank update of the
all-stuck Jacobian's inverse, J never formed) before forming J for an LU; off: an LU every
step (:func:`~.mixed.mixed_step`, to compare)."""


def _arr(dtype):
    return lambda a: np.asarray(a, dtype=dtype)


@attrs.frozen(eq=False)
class ConePairs:
    """Conforming 3-D node pairs (bone point, stem point) with an orthonormal frame (n, t₁, t₂)
    and a tributary area. Gap g = g0 + (u_bone − u_stem)·n, n from the stem into the bone;
    slips s_i = (u_bone − u_stem)·t_i. DOFs are interleaved, three per point."""

    law: ClassVar[str] = "cone"
    """The contact law of these pairs (:data:`~.driver.LAWS`)."""

    bone: np.ndarray = attrs.field(converter=_arr(np.int64), metadata={"doc": "(m,) bone point"})
    stem: np.ndarray = attrs.field(converter=_arr(np.int64), metadata={"doc": "(m,) stem point"})
    normal: np.ndarray = attrs.field(converter=_arr(float), metadata={"doc": "(m, 3) unit normal, stem → bone"})
    t1: np.ndarray = attrs.field(converter=_arr(float), metadata={"doc": "(m, 3) first unit tangent"})
    t2: np.ndarray = attrs.field(converter=_arr(float), metadata={"doc": "(m, 3) second unit tangent, n × t₁"})
    area: np.ndarray = attrs.field(converter=_arr(float), metadata={"unit": "mm^2", "doc": "(m,) tributary area"})

    def __len__(self) -> int:
        return len(self.bone)

    @classmethod
    def from_normals(cls, bone, stem, normal, area, axis=(0.0, 0.0, 1.0)) -> "ConePairs":
        """Pairs whose t₁ is ``axis`` projected onto the tangent plane (normalised) and t₂ = n × t₁;
        where the axis is (nearly) normal, t₁ is built from the x or y axis instead."""
        n = np.asarray(normal, float)
        n = n / np.linalg.norm(n, axis=1, keepdims=True)
        a = np.broadcast_to(np.asarray(axis, float), n.shape)
        t1 = a - np.einsum("ij,ij->i", a, n)[:, None] * n
        bad = np.linalg.norm(t1, axis=1) < 1e-6
        if bad.any():
            alt = np.where(np.abs(n[bad, 0:1]) < 0.9, [[1.0, 0.0, 0.0]], [[0.0, 1.0, 0.0]])
            t1[bad] = alt - np.einsum("ij,ij->i", alt, n[bad])[:, None] * n[bad]
        t1 /= np.linalg.norm(t1, axis=1, keepdims=True)
        return cls(bone=bone, stem=stem, normal=n, t1=t1, t2=np.cross(n, t1), area=area)

    def operators(self, n_dofs: int) -> tuple[sp.csr_matrix, sp.csr_matrix, sp.csr_matrix]:
        """Sparse maps u → (u_bone − u_stem)·n, ·t₁, ·t₂ (each m × n_dofs)."""
        m = len(self)
        rows = np.repeat(np.arange(m), 6)
        cols = np.column_stack([3 * self.bone + c for c in range(3)]
                               + [3 * self.stem + c for c in range(3)]).ravel()

        def op(v):
            return sp.csr_matrix((np.hstack([v, -v]).ravel(), (rows, cols)), shape=(m, n_dofs))

        return op(self.normal), op(self.t1), op(self.t2)


def _pair_mean(dt: np.ndarray, dn: np.ndarray) -> np.ndarray:
    """Per pair the mean tangential flexibility of its unlocked directions (the normal one if
    both are locked): 1/ρ_t, one scalar per pair so the projection stays isotropic."""
    ok = ~np.isnan(dt)
    cnt = ok.sum(axis=1)
    tot = np.where(ok, dt, 0.0).sum(axis=1)
    return np.where(cnt > 0, tot / np.maximum(cnt, 1), dn)


def cone_law(mu, locked, g, s, y, rho_n, rho_t, predictor=False):
    """Alart and Curnier's residual of the isotropic cone per pair (the module docstring).

    ``g`` (m,) gaps, ``s`` (m, 2) slips since the reference (mm), ``y`` = [λ; z₁; z₂] (3m,),
    ``locked`` (m, 2) tangential directions without flexibility (their rows are z_i = 0).
    ``predictor``: every closed pair sticks (the elastic predictor). Returns C_n (m,),
    C_t (m, 2) and aux = (s, closed, stick, slip, ŵ, |w|, b) for the Jacobian and the Newton
    driver.
    """
    m = len(g)
    s = np.where(locked, 0.0, s)
    lam, z = y[:m], np.column_stack([y[m:2 * m], y[2 * m:3 * m]])
    z = np.where(locked, 0.0, z)
    a = lam - rho_n * g
    closed = a > 0
    b = coulomb_bound(mu, a)
    w = z + rho_t[:, None] * s
    wn = np.linalg.norm(w, axis=1)
    stick = closed & ((wn <= b) | predictor)
    slip = closed & ~stick
    what = np.where(wn[:, None] > 0, w / np.where(wn > 0, wn, 1.0)[:, None], 0.0)
    Cn = np.where(closed, rho_n * g, lam)
    Ct = np.where(stick[:, None], -rho_t[:, None] * s,
                  z - np.multiply(b[:, None], what, out=np.zeros_like(what), where=slip[:, None]))
    Ct = np.where(locked, np.column_stack([y[m:2 * m], y[2 * m:3 * m]]), Ct)
    return Cn, Ct, (s, closed, stick, slip, what, wn, b)


@attrs.frozen
class _LazyJacobian:
    """A Newton step's Jacobian, not yet formed: the driver's (aux, ρ_n, ρ_t)."""

    aux: tuple
    rho_n: np.ndarray
    rho_t: np.ndarray


def solve_cone(system: Condensation, f: np.ndarray, g0, mu, area, u_ref: np.ndarray | None = None,
               lam0: np.ndarray | None = None, z0: np.ndarray | None = None,
               alpha0: np.ndarray | None = None, max_slip: float = 1.0,
               tol_gap: float = 1e-7, tol_force: float = 1e-9, max_newton: int = 200,
               mixed: bool = True, fallback: bool = True, predictor: bool = True,
               _probe: dict | None = None) -> ConeState:
    """Solve the 3-D frictional contact problem for loads f (3P,) on a condensed geometry:
    ``ConeLaw(mixed)``'s solve of the :class:`~.problem.Problem` (system, f, g0, mu, area)
    from the :class:`~.problem.Start` (u_ref, lam0, z0 (m, 2), alpha0, predictor) with the
    :class:`~.problem.Options` (max_slip, tol_gap, tol_force, max_newton, fallback).

    ``mixed``: Newton steps by :mod:`.woodbury` (while :data:`WOODBURY`) or
    :func:`~.mixed.mixed_step` (a single-precision LU), each refined to a double solve's
    backward error; off: a double LU per step (:func:`~.newton.reduced_step`), the reference.
    ``timings`` count the steps of each kind (``steps_woodbury``, ``steps_single``,
    ``steps_double``). ``fallback``: a state the Newton does not solve goes to the augmented
    Lagrangian (:func:`.cone_al.fallback`), which decides it; off: the Newton's failed state
    is returned (seconds instead of up to minutes per state, where only a verdict is wanted).
    ``predictor``: a warm start's first step is the elastic predictor (every closed pair held);
    off for a start from the converged state of a nearby problem (the feedback loop's previous
    iteration), which the predictor would throw away (coarse femur: 3 peak steps instead of 22).
    """
    law = ConeLaw(mixed=mixed, probe=_probe)
    return law.solve(Problem(system, f, g0, mu, area), Start(u_ref, lam0, z0, alpha0, predictor),
                     Options(max_slip, tol_gap, tol_force, max_newton, fallback))


@attrs.frozen
class ConeLaw(ContactLaw):
    """3-D isotropic Coulomb cone (module docstring); the fallback is :func:`.cone_al.fallback`."""

    name = "cone"
    mixed: bool = True
    """Newton steps by :mod:`.woodbury` / single precision (off: a double LU per step)."""
    probe: dict | None = None
    """Filled with the equations themselves, for the finite-difference check (tests)."""

    def fallback(self, problem: Problem, start: Start, options: Options, failed: ConeState) -> ConeState:
        return al_fallback(problem.system, problem.f, problem.g0, problem.mu, problem.area, start.u_ref,
                           start.lam0, start.z0, start.alpha0, options.max_slip, options.tol_gap,
                           options.tol_force, failed)

    def newton(self, problem: Problem, start: Start, options: Options, on_failure) -> ConeState:
        return _newton(problem, start, options, on_failure, self.mixed, self.probe)


class _ConeEquations:
    """The cone law's equations on one problem: the residual C(x) of x = [λ, z₁, z₂, α], its
    generalised Jacobian (as :mod:`.woodbury` blocks or formed), the stopping test, the
    state of an iterate and a Newton step (module docstring)."""

    def __init__(self, problem: Problem, start: Start, options: Options, mixed: bool):
        self.t0 = time.perf_counter()
        system = self.system = problem.system
        m, k = self.m, self.k = system.m, system.k
        f, g0, mu = checked_problem(system, problem.f, problem.g0, problem.mu, "solve_cone")
        self.f, self.g0, self.mu = f, g0, mu
        self.area, self.options, self.mixed = problem.area, options, mixed
        diag = self.diag = np.diag(system.W)
        self.d0 = system.B @ system.particular(f)
        u_ref = start.u_ref
        self.sref = np.zeros(2 * m) if u_ref is None else (system.B @ np.asarray(u_ref, float))[m:]
        self.Rf = system.R.T @ f
        self.fscale = max(np.abs(f).max(initial=0.0),
                          float(np.mean(1.0 / diag[:m])) * max(np.abs(g0).max(initial=0.0), 1e-6))
        _, self.Dd, self.E_rows, self.locked = displacement_jacobian(system)   # locked: z = 0 there
        self.eye = np.arange(m)
        self.N = 3 * m + k
        dt = np.where(self.locked, np.nan, np.column_stack([diag[m:2 * m], diag[2 * m:]]))
        self.dt_pair = _pair_mean(dt, diag[:m])
        self.stats = {key: 0 for key in STATS_KEYS}
        self.stats["woodbury"] = 0

    def start(self, start: Start) -> np.ndarray:
        """The first iterate x from ``start``'s forces and rigid amplitudes."""
        m, k = self.m, self.k
        z_init = np.zeros((m, 2)) if start.z0 is None else np.asarray(start.z0, float).reshape(m, 2)
        lam0, alpha0 = start.lam0, start.alpha0
        return np.concatenate([np.zeros(m) if lam0 is None else np.maximum(np.asarray(lam0, float), 0.0),
                               z_init[:, 0], z_init[:, 1],
                               np.zeros(k) if alpha0 is None else np.asarray(alpha0, float)])

    def rho_of(self, factor: float):
        return factor / self.diag[:self.m], factor / self.dt_pair

    def residual(self, x, rho_n, rho_t, predictor=False):
        m = self.m
        d = self.d0 + self.Dd @ x
        s = np.column_stack([d[m:2 * m], d[2 * m:]]) - self.sref.reshape(2, m).T
        Cn, Ct, aux = cone_law(self.mu, self.locked, self.g0 + d[:m], s, x[:3 * m], rho_n, rho_t, predictor)
        E = self.Rf + self.E_rows[:, :3 * m] @ x[:3 * m]
        C = np.concatenate([Cn, Ct[:, 0], Ct[:, 1], E])
        return C, aux

    def blocks(self, aux, rho_n, rho_t):
        """J = Coef J₀ + L per pair (:mod:`.woodbury`): (coef, loc), (m, 3, 3) each."""
        m, mu, locked = self.m, self.mu, self.locked
        _, closed, stick, slip, what, wn, b = aux
        coef, loc = np.zeros((m, 3, 3)), np.zeros((m, 3, 3))
        loc[~closed] = np.eye(3)
        coef[closed, 0, 0] = rho_n[closed]
        coef[stick, 1, 1] = coef[stick, 2, 2] = rho_t[stick]
        if slip.any():
            wh, mus = what[slip], mu[slip]
            ratio = b[slip] / np.where(wn[slip] > 0, wn[slip], 1.0)
            Pi = np.eye(2)[None] - wh[:, :, None] * wh[:, None, :]
            coef[slip, 1:, 0] = (mus * rho_n[slip])[:, None] * wh
            coef[slip, 1:, 1:] = (ratio * rho_t[slip])[:, None, None] * Pi
            loc[slip, 1:, 0] = -mus[:, None] * wh
            loc[slip, 1:, 1:] = np.eye(2)[None] - ratio[:, None, None] * Pi
        for i in range(2):
            lk = locked[:, i]
            coef[lk, 1 + i] = 0.0
            coef[lk, 1 + i, 1 + i] = 1.0
            loc[lk, 1 + i] = 0.0
        return coef, loc

    def jacobian(self, aux, rho_n, rho_t):
        if self.mixed and WOODBURY:   # formed only when the Woodbury step declines
            return _LazyJacobian(aux, rho_n, rho_t)
        return self.dense_jacobian(aux, rho_n, rho_t)

    def dense_jacobian(self, aux, rho_n, rho_t):
        """J = Coef J₀ + L formed (N × N; the LU path and the probe), J₀'s rows being those of
        Dd with the tangential ones negated; locked rows and the rigid rows as J₀'s."""
        m, eye, Dd = self.m, self.eye, self.Dd
        coef, loc = self.blocks(aux, rho_n, rho_t)
        J = np.zeros((self.N, self.N))
        for c in range(3):
            for j in range(3):
                w = coef[:, c, j] * (1.0 if j == 0 else -1.0)
                nz = np.flatnonzero(w)
                if nz.size:
                    J[c * m + nz] += w[nz, None] * Dd[j * m + nz]
                J[c * m + eye, j * m + eye] += loc[:, c, j]
        for i in range(2):
            rows = (i + 1) * m + eye[self.locked[:, i]]
            J[rows] = 0.0
            J[rows, rows] = 1.0
        J[3 * m:] = self.E_rows
        return J

    def converged(self, C, rho_n, rho_t):
        m, tol_gap = self.m, self.options.tol_gap
        return (np.abs(C[:m] / rho_n).max(initial=0.0) <= tol_gap
                and np.abs(C[m:3 * m] / np.tile(rho_t, 2)).max(initial=0.0) <= tol_gap
                and np.abs(C[3 * m:]).max(initial=0.0) <= self.options.tol_force * self.fscale)

    def result(self, x, reason, ok, it, rho):
        m, mu, tol_gap, max_slip = self.m, self.mu, self.options.tol_gap, self.options.max_slip
        lam = x[:m].copy()
        z = np.column_stack([x[m:2 * m], x[2 * m:3 * m]])
        al = x[3 * m:].copy()
        if ok:  # exact on the converged sets: open pairs carry nothing, the rest lie in the cone
            closed = self.residual(x, *rho)[1][1]
            lam = np.where(closed, np.maximum(lam, 0.0), 0.0)
            z = np.where(closed[:, None], z, 0.0)
            zn = np.linalg.norm(z, axis=1)
            bound = coulomb_bound(mu, lam)
            over = zn > bound
            z[over] *= bound[over, None] / zn[over, None]
        z = np.where(self.locked, 0.0, z)
        u = self.system.displacement(self.f, np.concatenate([lam, -z[:, 0], -z[:, 1]]), al)
        d = self.system.B @ u
        gap = self.g0 + d[:m]
        slip = np.column_stack([d[m:2 * m], d[2 * m:]]) - self.sref.reshape(2, m).T
        sm = np.linalg.norm(slip, axis=1)
        code = np.where(lam <= 0.0, OPEN, np.where(sm <= 10 * tol_gap, STICK, SLIP))
        timings = {"factorisation_s": 0.0, "contact_s": time.perf_counter() - self.t0, "newton_steps": it,
                   **({f"steps_{key}": v for key, v in self.stats.items()} if self.mixed else {})}
        state = ConeState(u=u, force_n=lam, force_t=-z, gap=gap, slip=slip, status_code=code,
                          area=np.broadcast_to(np.asarray(self.area, float), (m,)).copy(), converged=ok,
                          reason=reason, iterations=it, timings=timings, rigid=al)
        if ok and sm.max(initial=0.0) > max_slip:
            return attrs.evolve(state, converged=False,
                                reason=f"slip {sm.max():.3g} mm exceeds max_slip {max_slip} mm")
        return state

    def step(self, J, C, aux, m=None, nb=3):
        m = self.m if m is None else m
        if not self.mixed:
            return reduced_step(J, C, aux[1], m, nb)
        if isinstance(J, _LazyJacobian):
            closed, slipping = aux[1], aux[3]
            if not (closed.any() and slipping[closed].all()):   # (that verdict: the double LU's)
                base = StickBase.of(self.system, self.Dd, self.E_rows, self.locked)  # once per condensation
                dx = base.step(*self.blocks(J.aux, J.rho_n, J.rho_t), C, self.Dd, self.E_rows, self.stats)
                if dx is not None:
                    self.stats["woodbury"] += 1
                    return dx, False
            J = self.dense_jacobian(J.aux, J.rho_n, J.rho_t)
        return mixed_step(J, C, aux, m, nb, self.stats)


def _newton(problem: Problem, start: Start, options: Options, on_failure, mixed: bool,
            _probe: dict | None) -> ConeState:
    """The semismooth Newton of :class:`ConeLaw` on :class:`_ConeEquations`: the elastic
    predictor for a warm start, then :func:`~.newton.staged_newton`; a state it does not solve
    goes to ``on_failure`` (the augmented Lagrangian decides)."""
    eq = _ConeEquations(problem, start, options, mixed)
    if _probe is not None:  # the equations themselves, for the finite-difference check
        _probe.update(residual=eq.residual, jacobian=eq.dense_jacobian, blocks=eq.blocks,
                      rho=eq.rho_of(1.0))
    x, it = eq.start(start), 0
    rho = eq.rho_of(1.0)
    # elastic predictor: a load applied to a warm start makes every pair slip at first (the
    # pinned solve of an unbalanced load); a Newton step on the slip rows' curved cone then
    # overshoots, so the first step holds every closed pair stuck (the tied solution)
    C, aux = eq.residual(x, *rho)
    if start.predictor and aux[3].any() and not eq.converged(C, *rho):
        Cp, auxp = eq.residual(x, *rho, predictor=True)
        dx, _ = eq.step(eq.jacobian(auxp, *rho), Cp, auxp)
        x = x + dx
        it += 1
    return staged_newton(x, it, eq.residual, eq.jacobian, eq.converged, eq.result, on_failure,
                         eq.rho_of, lambda s: np.linalg.norm(s, axis=1).max(initial=0.0), eq.m, 3,
                         options.max_newton, options.max_slip, step=eq.step)


CONE = ConeLaw()
"""The 3-D isotropic cone law (mixed-precision steps)."""
