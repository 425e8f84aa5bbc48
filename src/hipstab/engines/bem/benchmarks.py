"""Reference problems for the BEM: analytic solutions (tests) and a thread-like cell (bench).

Not used by the engine itself; shared by ``tests/unit/bem`` and ``bench/bem.py``.
"""

from __future__ import annotations

import numpy as np

from .conditions import Fixed, Free, NormalStress, Roller
from .geometry import Arc, Line
from .mesh import Mesh, Segment

E, NU = 1000.0, 0.3


def rectangle(width, height, sx, sy, n=(2, 2, 2, 2)):
    """Rectangle [0, w] × [0, h], rollers on x = 0 and y = 0, normal stresses on the others."""
    c = [(0.0, 0.0), (width, 0.0), (width, height), (0.0, height)]
    bcs = [Roller(), NormalStress(sx), NormalStress(sy), Roller()]
    return Mesh([Segment(Line(c[k], c[(k + 1) % 4]), n[k], bcs[k]) for k in range(4)])


def uniform_displacement(points, sx, sy, E=E, nu=NU):
    """Plane-strain displacement of the uniform field (sx, sy) with u = 0 at the origin."""
    exx = ((1 - nu * nu) * sx - nu * (1 + nu) * sy) / E
    eyy = ((1 - nu * nu) * sy - nu * (1 + nu) * sx) / E
    return np.asarray(points) * np.array([exx, eyy])


def lame_quarter(n, a=1.0, b=2.0, p=10.0):
    """Quarter ring a ≤ r ≤ b, rollers on the axes, pressure p on the bore, free outside.

    ``n`` elements on each straight side and ``2n`` on each arc.
    """
    return Mesh([
        Segment(Line((a, 0.0), (b, 0.0)), n, Roller()),
        Segment(Arc((0.0, 0.0), b, 0.0, np.pi / 2), 2 * n, Free()),
        Segment(Line((0.0, b), (0.0, a)), n, Roller()),
        Segment(Arc((0.0, 0.0), a, np.pi / 2, 0.0), 2 * n, NormalStress(-p)),
    ])


def lame_exact(points, a=1.0, b=2.0, p=10.0, E=E, nu=NU):
    """Plane-strain Lamé solution: (radial displacement, stress (sxx, syy, sxy)) at points."""
    pts = np.asarray(points, float)
    r = np.linalg.norm(pts, axis=1)
    c, s = pts[:, 0] / r, pts[:, 1] / r
    A = p * a * a / (b * b - a * a)
    B = p * a * a * b * b / (b * b - a * a)
    srr, stt = A - B / r**2, A + B / r**2
    ur = (1 + nu) / E * ((1 - 2 * nu) * A * r + B / r)
    stress = np.stack([srr * c * c + stt * s * s, srr * s * s + stt * c * c, (srr - stt) * c * s], -1)
    return ur, stress


def lame_hoop_bore(a=1.0, b=2.0, p=10.0):
    return p * (a * a + b * b) / (b * b - a * a)


def kirsch_quarter(W=20.0, a=1.0, sigma=1.0, n_arc=12, n_near=8, n_far=6):
    """Quarter of a square plate [−W, W]² with a hole of radius ``a``, tension σ along x.

    Rollers on the symmetry lines, normal stress on x = W, free top and hole.  The straight
    sides are split at 3a to refine near the hole.
    """
    c = 3.0 * a
    return Mesh([
        Segment(Line((a, 0.0), (c, 0.0)), n_near, Roller()),
        Segment(Line((c, 0.0), (W, 0.0)), n_far, Roller()),
        Segment(Line((W, 0.0), (W, W)), n_far, NormalStress(sigma)),
        Segment(Line((W, W), (0.0, W)), n_far, Free()),
        Segment(Line((0.0, W), (0.0, c)), n_far, Roller()),
        Segment(Line((0.0, c), (0.0, a)), n_near, Roller()),
        Segment(Arc((0.0, 0.0), a, np.pi / 2, 0.0), n_arc, Free()),
    ])


def heywood_gross_scf(d_over_w):
    """Heywood's stress concentration (gross section) of a hole in a finite-width strip."""
    return (2.0 + (1.0 - d_over_w) ** 3) / (1.0 - d_over_w)


def thread_cell(n=(4, 2, 6, 2, 6), h=0.2, H=0.5, theta=np.pi / 6, sx=0.0, sy=-10.0, bonded=False):
    """Half cell of a screw thread (docs/spec.md §3.3) with a straight front at depth ``h`` below the tips.

    Segments AB front (free), BC flank (roller, or fixed if ``bonded``), CD cell side (σx),
    DE top (σy), EA symmetry (roller); element counts ``n``.  Lengths mm, stresses MPa.
    """
    tan = np.tan(theta)
    A, B = (0.0, -h), (tan * (H - h), -h)
    C, D, Ep = (tan * H, 0.0), (tan * H, 2 * H), (0.0, 2 * H)
    return Mesh([
        Segment(Line(A, B), n[0], Free()),
        Segment(Line(B, C), n[1], Fixed() if bonded else Roller()),
        Segment(Line(C, D), n[2], NormalStress(sx)),
        Segment(Line(D, Ep), n[3], NormalStress(sy)),
        Segment(Line(Ep, A), n[4], Roller()),
    ])
