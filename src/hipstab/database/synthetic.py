"""A closed-form stand-in for the local simulation, for testing the database machinery.

Not physics of any cell: a one-dimensional front whose stimulus falls with ingrowth like
the screw calibration of docs/spec.md §2 (≈181 µε/MPa at h = 0.02 mm down to ≈44 at 0.48),
S(h) = λ·a·(A + B·exp(−(h − h_min)/w)), a = (|σy| + 0.5·|σx|)·1e-6 (×1.1 for a fixed
wall), moved by the rate law of docs/spec.md §2 with the micromotion factor on deposition. With
u = exp((h − h_min)/w) the rate law becomes linear in u, so every trajectory is exact:
deposition or resorption runs monotonically to a threshold (asymptotically), to h_max
(full), to h_min (resorbed), or stops when |dh/dt| falls below the tolerance.

It has the call signature and result fields of :func:`hipstab.local.simulate`, runs in
microseconds and can be pickled to dask workers, which is what the build, resume and
lookup tests need; the direct-vs-database error of the real cells is measured with
:func:`hipstab.local.simulate` itself (``bench/database.py``).

>>> from hipstab.database.synthetic import SyntheticSettings, simulate
>>> class Cell: name, version, h_min, h_max = "toy", "1", 0.02, 0.48
>>> r = simulate(Cell(), 0.0, -30.0, 0.02, settings=SyntheticSettings())
>>> r.status, bool(r.h_b[-1] > 0.48)
('full', True)
"""

from __future__ import annotations

import math
import time

import attrs
import numpy as np

from hipstab.config.materials import BONE, Material
from hipstab.science.remodeling import RemodelingLaw, micromotion_factor

A_UE, B_UE = 44.0, 137.0  # µε per MPa at large h, and the extra at h_min


@attrs.frozen
class SyntheticSettings:
    """The fields of ``hipstab.local.LocalSettings`` that the synthetic model reads."""

    law: RemodelingLaw = RemodelingLaw()
    material: Material = BONE
    plan: str = "default"
    sampling_depth_mm: float = 0.005
    max_step_mm: float = 0.01
    max_steps: int = 2000
    tolerance_mm_per_time: float = 1e-7
    stimulus: str = "volumetric"       # recorded like LocalSettings' (the synthetic law ignores it)
    delay_s: float = attrs.field(default=0.0, metadata={"doc": "sleep per call (kill tests)"})


@attrs.frozen(eq=False)
class SyntheticResult:
    t: np.ndarray
    h_b: np.ndarray
    h_m: np.ndarray
    status: str
    steps: int
    fronts: tuple = ()
    stimulus: tuple = ()


def _coefficients(model, sigma_x, sigma_y, wall, law):
    a = (abs(sigma_y) + 0.5 * abs(sigma_x)) * 1e-6 * (1.1 if wall == "fixed" else 1.0)
    a *= law.stimulus_factor
    w = 0.15 * (model.h_max - model.h_min)
    return a * A_UE, a * B_UE, w


def simulate(model, sigma_x, sigma_y, h0, wall="roller", settings=SyntheticSettings(), *,
             micromotion_mm=0.0, t_end=math.inf) -> SyntheticResult:
    """Exact trajectory of the synthetic front from ``h0`` (see the module docstring)."""
    if getattr(settings, "delay_s", 0.0):
        time.sleep(settings.delay_s)
    law = settings.law
    aA, aB, w = _coefficients(model, sigma_x, sigma_y, wall, law)
    h_ref = model.h_min
    u0 = math.exp((h0 - h_ref) / w)
    s0 = aA + aB / u0
    if s0 > law.s0_plus:
        c = law.rate_K * float(micromotion_factor(micromotion_mm, law.micromotion_critical_mm))
        alpha = aA - law.s0_plus
    elif s0 < law.s0_minus:
        c, alpha = law.rate_K, aA - law.s0_minus
    else:
        c, alpha = 0.0, 0.0
    beta = aB
    t_one = np.array([0.0])
    if c == 0.0 or abs(c * (alpha + beta / u0)) < settings.tolerance_mm_per_time:
        h = np.array([h0])
        return SyntheticResult(t_one, h, h_ref + 0.85 * (h - h_ref), "equilibrium", 0)

    def u_at(t):
        if alpha == 0.0:
            return u0 + c * beta * t / w
        return (u0 + beta / alpha) * np.exp(c * alpha * t / w) - beta / alpha

    def time_to(u_target):
        if alpha == 0.0:
            return (u_target - u0) * w / (c * beta)
        ratio = (u_target + beta / alpha) / (u0 + beta / alpha)
        return math.inf if ratio <= 0 else w / (c * alpha) * math.log(ratio)

    growing = alpha + beta / u0 > 0
    tol = settings.tolerance_mm_per_time / c
    events = {"time_limit": t_end}
    target = model.h_max if growing else model.h_min
    if (h0 >= target) if growing else (h0 <= target):  # already at the bound: one step out
        target = h0 + (settings.max_step_mm if growing else -settings.max_step_mm)
    t_bound = time_to(math.exp((target - h_ref) / w))
    if t_bound >= 0:
        events["full" if growing else "resorbed"] = t_bound
    u_tol_denominator = (tol - alpha) if growing else (-tol - alpha)
    if u_tol_denominator > 0:
        t_eq = time_to(beta / u_tol_denominator)
        if t_eq >= 0:
            events["equilibrium"] = t_eq
    status = min(events, key=events.get)
    t_stop = events[status]
    if status in ("full", "resorbed"):
        t_stop *= 1.0 + 1e-9  # just past the bound, as a stepping simulation stops
    n = max(2, min(settings.max_steps, 400))
    t = np.concatenate(([0.0], np.geomspace(max(t_stop * 1e-6, 1e-9), t_stop, n - 1)))
    h = h_ref + w * np.log(u_at(t))
    return SyntheticResult(t, h, h_ref + 0.85 * (h - h_ref), status, n - 1)
