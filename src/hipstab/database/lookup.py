"""Ingrowth increments from a database (vectorised over sites) or from direct simulation.

Both implement :class:`IngrowthLookup`: ``increment(h, sigma_x, sigma_y, micromotion, dt)``
returns the new ingrowth h_b (mm) of every site and an :class:`IncrementInfo`.

The database lookup (docs/spec.md §4). At every one of the 4 grid points around (σx, σy):

* the branch from h_min (index 0) covers h if it grows and h is below its final value;
  the branch from h_max (index 1) covers h if it resorbs and h is above its final value;
  neither covers h between the two final values: remodeling equilibrium, no change.
  (Should both cover h — only possible because the real front is not one-dimensional —
  the midpoint of the two final values splits them.)
* the covering trajectory is inverted (its monotone envelope, bisection on the stored
  time grid, linear between samples) to the time τ at which it passes h, advanced to
  τ + Δt (Δt·max(0, 1 − M/Mc) on the growth branch: micromotion slows deposition only)
  and read there; past the trajectory's end it holds its final value.

The four increments are blended bilinearly. Stresses outside the grid are clamped to it
and counted; ingrowths outside [h_min, h_max] are looked up at the nearest bound and get
that bound's increment. No Python loop runs over sites.

>>> import numpy as np
>>> info = IncrementInfo.empty(3)
>>> info.clamped, info.equilibrium.tolist()
(0, [False, False, False])
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import Any, Protocol, runtime_checkable

import attrs
import numpy as np

from hipstab.database.identity import IDENTITY_KEYS
from hipstab.database.store import STATUS_CODES, check_identity, open_store, read_array
from hipstab.support.errors import InputError
from hipstab.science.remodeling import micromotion_factor


ROW_STRIDE = 8.0
"""Offset between consecutive trajectories in the keyed array (> any ingrowth range, mm):
all trajectories become one sorted array, so one ``searchsorted`` inverts them all."""


@attrs.frozen(eq=False)
class IncrementInfo:
    """What happened at each site during one increment.

    ``clamped`` counts sites whose stresses lay outside the database grid (clamped to
    it; ``clamped_mask`` marks them). ``equilibrium`` marks sites that did not move
    because every contributing grid point was in remodeling equilibrium. ``branch``
    (sites × 4 grid points) is 0 for the growth branch, 1 for the resorption branch and
    −1 for equilibrium; ``weights`` are the bilinear weights of the 4 grid points.
    ``status`` holds the local simulation's stop reason per site (direct mode only).
    """

    clamped: int
    clamped_mask: np.ndarray
    equilibrium: np.ndarray
    branch: np.ndarray
    weights: np.ndarray
    status: np.ndarray | None = None

    @classmethod
    def empty(cls, n: int) -> IncrementInfo:
        return cls(0, np.zeros(n, bool), np.zeros(n, bool), np.full((n, 1), -1, np.int8),
                   np.ones((n, 1)))


@runtime_checkable
class IngrowthLookup(Protocol):
    """Ingrowth increments for many interface sites at once."""

    def increment(self, h, sigma_x, sigma_y, micromotion, dt) -> tuple[np.ndarray, IncrementInfo]:
        """New h_b (mm) after remodeling time ``dt`` at stresses σx, σy (MPa) and
        micromotion (mm); arrays broadcast together, result has their shape."""


def _flat_inputs(h, sigma_x, sigma_y, micromotion, dt):
    arrays = np.broadcast_arrays(*(np.asarray(a, dtype=float)
                                   for a in (h, sigma_x, sigma_y, micromotion, dt)))
    shape = arrays[0].shape
    flat = [a.ravel() for a in arrays]
    if (flat[4] < 0).any() or not np.isfinite(flat[4]).all():
        raise ValueError("dt must be finite and >= 0")
    return shape, flat


@attrs.frozen(eq=False)
class DatabaseLookup:
    """Increments interpolated from a complete database held in memory."""

    path: str
    attrs: dict[str, Any]
    sigma_x: np.ndarray
    sigma_y: np.ndarray
    t: np.ndarray
    h_init: np.ndarray
    mono: np.ndarray     # (nx, ny, 2, nt): direction × monotone envelope of h_b
    direction: np.ndarray  # (nx, ny, 2): +1 grows, -1 resorbs, 0 stays
    final: np.ndarray    # (nx, ny, 2): final h_b
    critical_mm: float
    keyed: np.ndarray = attrs.field(init=False)  # mono + ROW_STRIDE · row: one sorted array

    def __attrs_post_init__(self):
        rows = np.arange(self.mono.size // self.t.size, dtype=float)[:, None]
        keyed = self.mono.reshape(-1, self.t.size) + ROW_STRIDE * rows
        object.__setattr__(self, "keyed", keyed.reshape(-1))

    @classmethod
    def open(cls, path: Path | str, expected: dict[str, Any] | None = None,
             keys: tuple[str, ...] = IDENTITY_KEYS) -> DatabaseLookup:
        """Load the database at ``path``; refuse it if incomplete, damaged, or if its
        attributes differ from ``expected`` (:class:`InputError` naming the attribute)."""
        root = open_store(path, mode="r")
        if expected is not None:
            check_identity(root, expected, path, keys)
        done = read_array(root, "done", path)
        if not (done == 1).all():
            raise InputError(f"incomplete database: {int((done == 1).sum())} of {done.size} "
                             "grid points built; run the same `hipstab db build` again to "
                             "finish it", file=str(path), field="done")
        h_b = read_array(root, "h_b", path)
        if not np.isfinite(h_b).all() or (read_array(root, "status", path) < 0).any():
            raise InputError("corrupt database: points marked done hold no data",
                             file=str(path), field="h_b")
        attributes = root.attrs.asdict()
        try:
            critical = float(attributes["settings"]["law"]["micromotion_critical_mm"])
        except (KeyError, TypeError):
            raise InputError("database attributes name no critical micromotion",
                             file=str(path), field="settings.law") from None
        return cls.from_arrays(str(path), attributes, read_array(root, "sigma_x", path),
                               read_array(root, "sigma_y", path), read_array(root, "t", path),
                               read_array(root, "h_init", path), h_b, critical)

    @classmethod
    def for_model(cls, model, wall: str = "roller", settings=None, step: float = 1.0, *,
                  build: bool = True, **build_options) -> DatabaseLookup:
        """The lookup a case run uses: the cached database for these arguments (built if
        missing, unless ``build=False``), checked against them attribute by attribute."""
        from hipstab.database.build import CHUNK_SIGMA_Y, default_settings
        from hipstab.database.cache import ensure_database
        from hipstab.database.grid import StressGrid, TimeGrid
        from hipstab.database.identity import identity

        settings = default_settings() if settings is None else settings
        path = ensure_database(model, wall, settings, step, build=build, **build_options)
        grid = StressGrid(step=step)
        expected = identity(model, wall, settings, grid, TimeGrid(), min(CHUNK_SIGMA_Y, grid.n))
        return cls.open(path, expected=expected)

    @classmethod
    def from_arrays(cls, path, attributes, sigma_x, sigma_y, t, h_init, h_b,
                    critical_mm) -> DatabaseLookup:
        start, final = h_b[..., 0], h_b[..., -1]
        direction = np.sign(final - start).astype(np.int8)
        flip = np.where(direction < 0, -1.0, 1.0)[..., None]
        # monotone envelope: a trajectory that wobbles is read as its running extreme
        mono = np.maximum.accumulate(flip * h_b, axis=-1)
        mono = np.where(direction[..., None] == 0, flip * start[..., None], mono)
        return cls(path, attributes, np.asarray(sigma_x, float), np.asarray(sigma_y, float),
                   np.asarray(t, float), np.asarray(h_init, float), np.ascontiguousarray(mono),
                   direction, flip[..., 0] * mono[..., -1], float(critical_mm))

    def _axis(self, grid: np.ndarray, values: np.ndarray):
        clipped = np.minimum(np.maximum(values, grid[0]), grid[-1])
        pos = (clipped - grid[0]) / (grid[1] - grid[0])
        i0 = np.minimum(pos.astype(np.intp), grid.size - 2)  # pos >= 0: truncation = floor
        return i0, pos - i0, clipped != values

    def increment(self, h, sigma_x, sigma_y, micromotion, dt):
        """New h_b after ``dt``; see the module docstring for the method."""
        shape, (h, sx, sy, m, dt) = _flat_inputs(h, sigma_x, sigma_y, micromotion, dt)
        ix, wx, cx = self._axis(self.sigma_x, sx)
        iy, wy, cy = self._axis(self.sigma_y, sy)
        ny, nt = self.sigma_y.size, self.t.size
        point = (ix * ny + iy)[:, None] + np.array([0, ny, 1, ny + 1])  # the 4 grid points
        ux, uy = (1 - wx)[:, None], (1 - wy)[:, None]
        W = np.concatenate((ux * uy, wx[:, None] * uy, ux * wy[:, None],
                            (wx * wy)[:, None]), axis=1)
        hq = np.minimum(np.maximum(h, self.h_init.min()), self.h_init.max())[:, None]
        final = self.final.reshape(-1, 2)[point]
        direction = self.direction.reshape(-1, 2)[point]
        end_lo, end_hi = final[..., 0], final[..., 1]
        use_lo = (direction[..., 0] > 0) & (hq < end_lo)
        use_hi = (direction[..., 1] < 0) & (hq > end_hi)
        both = use_lo & use_hi
        if both.any():
            upper_half = hq >= 0.5 * (end_lo + end_hi)
            use_lo &= ~(both & upper_half)
            use_hi &= ~(both & ~upper_half)
        active = use_lo | use_hi
        sign = 1.0 - 2.0 * use_hi
        q = sign * hq
        row = 2 * point + use_hi
        base = row * nt
        g = self.mono.reshape(-1)
        # last sample with g <= q, all trajectories at once through the keyed array
        k = np.searchsorted(self.keyed, q + ROW_STRIDE * row, side="right") - 1 - base
        k = np.minimum(np.maximum(k, 0), nt - 2)
        g0, g1 = g[base + k], g[base + k + 1]
        rising = g1 > g0
        frac = np.minimum(np.maximum((q - g0) / np.where(rising, g1 - g0, 1.0), 0.0), 1.0)
        frac = np.where(rising, frac, 1.0)
        t0 = self.t[k]
        tau = t0 + frac * (self.t[k + 1] - t0)
        factor = micromotion_factor(m, self.critical_mm)[:, None]
        tau_new = tau + dt[:, None] * np.where(use_lo, factor, 1.0)
        j = np.minimum(np.searchsorted(self.t, tau_new, side="right") - 1, nt - 2)
        s0 = self.t[j]
        f = np.minimum((tau_new - s0) / (self.t[j + 1] - s0), 1.0)
        a0 = g[base + j]
        h_corner = sign * (a0 + f * (g[base + j + 1] - a0))
        delta = np.where(active, h_corner - hq, 0.0)
        h_new = h + (W * delta).sum(axis=1)
        clamped = cx | cy
        info = IncrementInfo(
            clamped=int(clamped.sum()), clamped_mask=clamped.reshape(shape),
            equilibrium=(~(active & (W > 0))).all(axis=1).reshape(shape),
            branch=np.where(active, use_hi, -1).astype(np.int8).reshape(shape + (4,)),
            weights=W.reshape(shape + (4,)))
        return h_new.reshape(shape), info


@attrs.frozen(eq=False)
class DirectLookup:
    """Increments from the local simulation itself, one site at a time (for error checks).

    Each site runs ``simulate(model, σx, σy, h0=h, wall, settings, micromotion_mm=M,
    t_end=dt_max)`` from a fresh front at depth h, once per distinct (h, σx, σy, M): the
    feedback loop asks the same sites several times while it chooses Δt, and every shorter
    Δt is read off the stored trajectory h_b(t) (linear between accepted steps, each of which
    moves the front by at most the local movement limit). ``dt_max`` (default: the asked Δt)
    is the largest Δt the caller may still ask for.
    """

    model: Any
    wall: str = "roller"
    settings: Any = None
    simulate: Callable | None = None
    _memo: dict = attrs.field(factory=dict, init=False, repr=False)
    simulations: list = attrs.field(factory=lambda: [0], init=False, repr=False)
    """simulations[0]: number of local simulations run so far (for tests and benchmarks)."""

    def _trajectory(self, key, dt_need):
        """(t, h_b, status) of the site ``key`` = (h, σx, σy, M), simulated to ≥ dt_need."""
        from hipstab.database.build import default_settings, default_simulate

        hit = self._memo.get(key)
        if hit is not None and (hit[0][-1] >= dt_need or hit[2] != "time_limit"):
            return hit
        simulate = self.simulate or default_simulate()
        settings = self.settings if self.settings is not None else default_settings()
        h, sx, sy, m = key
        res = simulate(self.model, sx, sy, h, self.wall, settings, micromotion_mm=m, t_end=dt_need)
        self.simulations[0] += 1
        hit = (np.asarray(res.t, float), np.asarray(res.h_b, float), res.status)
        self._memo[key] = hit
        return hit

    def increment(self, h, sigma_x, sigma_y, micromotion, dt, dt_max=None):
        shape, (h, sx, sy, m, dt) = _flat_inputs(h, sigma_x, sigma_y, micromotion, dt)
        dt_max = dt if dt_max is None else np.maximum(np.broadcast_to(np.asarray(dt_max, float), h.shape), dt)
        keys = [(float(h[n]), float(sx[n]), float(sy[n]), float(m[n])) for n in range(h.size)]
        if set(keys) != set(self._memo):  # a new iteration's sites: forget the old ones
            for k in set(self._memo) - set(keys):
                del self._memo[k]
        h_new = h.copy()
        status = np.full(h.shape, "equilibrium", dtype=object)
        for n in range(h.size):  # one local simulation per site: the point of direct mode
            if dt[n] == 0.0:
                continue
            t_traj, hb, st = self._trajectory(keys[n], float(dt_max[n]))
            h_new[n] = float(np.interp(dt[n], t_traj, hb))
            status[n] = st if dt[n] >= t_traj[-1] else "time_limit"
        moved = np.sign(h_new - h)
        branch = np.where(moved > 0, 0, np.where(moved < 0, 1, -1)).astype(np.int8)
        info = IncrementInfo(0, np.zeros(shape, bool), (moved == 0).reshape(shape),
                             branch.reshape(shape + (1,)), np.ones(shape + (1,)),
                             status.reshape(shape))
        return h_new.reshape(shape), info


def status_name(code: int) -> str:
    """The stop reason stored as ``code`` in a database's ``status`` array."""
    return {v: k for k, v in STATUS_CODES.items()}.get(int(code), "not computed")


__all__ = ["DatabaseLookup", "DirectLookup", "IncrementInfo", "IngrowthLookup"]
