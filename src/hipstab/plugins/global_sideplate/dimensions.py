"""Pseudo 3-D thicknesses from equal bending stiffness (dissertation §5.4, eqs. 9–20).

>>> d = sideplate_dimensions(15.0, 10.0, 5.0, 30.0)
>>> round(d["w_i"], 2), round(d["w_b"], 2), round(d["w_p"], 3)
(11.78, 14.18, 4.202)
"""

from __future__ import annotations

import math


def stem_thickness(r: float) -> float:
    """w_i from π r⁴/4 = w_i h_i³/12 with h_i = 2r (eqs. 11–12): w_i = 3πr/8."""
    return 3.0 * math.pi * r / 8.0


def sideplate_dimensions(R: float, r: float, h_b: float, h_p: float) -> dict[str, float]:
    """In-plane widths and thicknesses (mm) of stem, bone walls and side plates.

    w_b from dI/d(R−r) = dĪ/dh_b (eqs. 15, 16, 18 → 19); w_p from I = Ī (eqs. 13, 14, 17 → 20).
    """
    h_i = 2.0 * r
    dI = math.pi / 4.0 * (R + r) * (R**2 + r**2)                         # eq. 15
    w_b = dI / (2 * h_b**2 + 0.5 * h_i**2 + 2 * h_i * h_b)                # eq. 19
    I_b = math.pi * (R**4 - r**4) / 4.0                                   # eq. 13
    walls = 2 * w_b * h_b**3 / 12 + 2 * w_b * h_b * ((h_i + h_b) / 2) ** 2
    w_p = 12.0 * (I_b - walls) / h_p**3                                   # eq. 20
    if w_p <= 0:
        raise ValueError("bone walls alone exceed the ring's moment of inertia (w_p <= 0)")
    return {"R": R, "r": r, "h_i": h_i, "w_i": stem_thickness(r), "h_b": h_b, "w_b": w_b,
            "h_p": h_p, "w_p": w_p}
