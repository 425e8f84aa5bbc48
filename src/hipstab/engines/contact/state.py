"""What the contact solvers share: status codes, the solved states (2-D :class:`ContactState`,
3-D :class:`ConeState`), the Coulomb bound and the Newton step of the semismooth drivers.

Forces in N, lengths in mm, tractions in MPa.
"""

from __future__ import annotations

import attrs
import numpy as np
import scipy.linalg as sla

OPEN, STICK, SLIP = 0, 1, 2
STATUS_NAMES = np.array(["open", "stick", "slip"])
CAPACITY = ("no equilibrium: friction capacity exceeded — the stem slides beyond {:g} mm "
            "(all pairs slip or open, the stem's rigid-body motion is unrestrained)")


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
    rigid: np.ndarray = attrs.field(factory=lambda: np.zeros(0),
                                    metadata={"unit": "mm", "doc": "amplitudes of the unsupported bodies' rigid modes"})
    slipped: bool = attrs.field(default=False, metadata={
        "doc": "an equilibrium was found, but its slip exceeds max_slip (so converged is False)"})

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


def coulomb_bound(mu: np.ndarray, p: np.ndarray) -> np.ndarray:
    """μ·p where p > 0, else 0: the Coulomb bound, without ∞·0 where μ = ∞ (seen with
    ``tau_cap_MPa = "none"``, the uncapped interlock): such a pair sticks while closed."""
    return np.multiply(mu, p, out=np.zeros(np.shape(p)), where=np.asarray(p) > 0)


def pair_arrays(m: int, g0, mu, f):
    """Initial gaps and Coulomb coefficients as (m,) arrays (scalars broadcast), loads flat."""
    g0 = np.broadcast_to(np.asarray(g0, float), (m,)).copy()
    mu = np.broadcast_to(np.asarray(mu, float), (m,)).copy()
    if np.any(mu < 0):
        raise ValueError("friction coefficients must be >= 0")
    return g0, mu, np.asarray(f, float).ravel()


def newton_step(J: np.ndarray, C: np.ndarray) -> tuple[np.ndarray, bool]:
    """Solve J d = −C; least squares where J is singular (returns d, singular?).

    LAPACK's getrf/getrs directly (what ``lu_factor``/``lu_solve`` call): a zero pivot is
    read from the factors, not caught as a warning — ``warnings.catch_warnings`` is not
    thread-safe, and two runs in one process's threads saw its filter leak."""
    getrf, getrs = sla.get_lapack_funcs(("getrf", "getrs"), (J,))
    lu, piv, info = getrf(J)
    if info < 0:
        raise ValueError(f"getrf: illegal argument {-info}")
    d = np.abs(np.diag(lu))
    if d.min(initial=1.0) > 1e-12 * d.max(initial=1.0):
        x, info = getrs(lu, piv, -C)
        if info == 0:
            return x, False
    return sla.lstsq(J, -C, cond=1e-12, check_finite=False, lapack_driver="gelsy")[0], True


@attrs.frozen(eq=False)
class ConeState(ContactState):
    """A solved (or failed) 3-D contact state: :class:`ContactState` with (3P,) displacements
    ``u`` and (m, 2) friction forces ``force_t`` and slips ``slip`` along the pair's two
    tangents t₁, t₂. Forces in N, lengths in mm, tractions in MPa."""

    @property
    def shear(self) -> np.ndarray:
        """(m, 2) friction traction on the bone along t₁, t₂ (MPa)."""
        return self.force_t / self.area[:, None]

    @property
    def slip_magnitude(self) -> np.ndarray:
        return np.linalg.norm(self.slip, axis=1)
