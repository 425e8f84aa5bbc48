"""Dissertation Table 1 and Figs. 9–11: slot X_m and X_b at σx = σy = −20 MPa.

Rows: fixed wall from X_i = 0.01, 0.05, 0.1; roller ("free") wall from 0.1; the corner
cavity (sharp and rounded) with the fixed wall from 0.05 and 0.1. Writes ``table1.csv`` and
one ``shapes_*.png`` per row (Fig. 9: fixed rows, Fig. 10: fixed vs free at 0.1, Fig. 11:
corner rows). Run: ``python examples/local_table1.py [OUT_DIR]``.
"""

import sys
from pathlib import Path

from hipstab.local import LocalSettings, simulate
from hipstab.local.plot import plot_shapes
from hipstab.plugins.slot.model import SlotModel

ROWS = (  # X_i, wall, corner, dissertation X_m, X_b
    (0.01, "fixed", "none", -0.0249, 0.0247),
    (0.05, "fixed", "none", -0.0148, 0.0548),
    (0.05, "fixed", "sharp", -0.0080, 0.0571),
    (0.05, "fixed", "rounded", -0.0074, 0.0576),
    (0.10, "fixed", "none", -0.0003, 0.1000),
    (0.10, "roller", "none", 0.0553, 0.0000),
    (0.10, "fixed", "sharp", -0.0071, 0.1000),
    (0.10, "fixed", "rounded", -0.0090, 0.1000),
)
SETTINGS = LocalSettings(max_step_mm=0.002)


def compute(rows=ROWS, settings=SETTINGS, **params):
    out = []
    for xi, wall, corner, dm, db in rows:
        m = SlotModel(corner=corner, **params)
        r = simulate(m, -20.0, -20.0, xi, wall, settings)
        out.append((xi, wall, corner, r.h_m[-1], r.h_b[-1], dm, db, r.status, m, r))
    return out


def main(out="."):
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    with open(out / "table1.csv", "w") as fh:
        fh.write("X_i,wall,corner,X_m,X_b,X_m_dissertation,X_b_dissertation,status\n")
        for xi, wall, corner, xm, xb, dm, db, st, m, r in compute():
            fh.write(f"{xi},{wall},{corner},{xm:.4f},{xb:.4f},{dm},{db},{st}\n")
            print(f"X_i={xi:<5} {wall:6} {corner:7}  X_m={xm:+.4f} ({dm:+.4f})  "
                  f"X_b={xb:+.4f} ({db:+.4f})  {st}")
            plot_shapes(m, r, out / f"shapes_{xi}_{wall}_{corner}.png")


if __name__ == "__main__":
    main(*sys.argv[1:])
