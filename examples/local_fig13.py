"""Dissertation Fig. 13: screw final ingrowth h_f/H against compressive σ (σx = 0, σy = −σ).

Run: ``python examples/local_fig13.py [OUT_DIR]``; writes ``fig13.csv`` and ``fig13.png``.
h_f is reported at the middle (h_m, the dissertation's "final depth in the middle") and at
the wall (h_b, the ingrowth used everywhere else).
"""

import sys
from pathlib import Path

import numpy as np

from hipstab.local import LocalSettings, simulate
from hipstab.plugins.screw.model import ScrewModel

SIGMAS = (0.0, 5.0, 10.0, 12.5, 15.0, 17.5, 20.0, 23.0, 25.0, 27.5, 30.0)


def compute(sigmas=SIGMAS, settings=LocalSettings(), h0=0.02):
    m = ScrewModel()
    rows = []
    for s in sigmas:
        r = simulate(m, 0.0, -s, h0, settings=settings)
        rows.append((s, r.h_m[-1] / m.tooth_height_mm, r.h_b[-1] / m.tooth_height_mm, r.status))
    return rows


def main(out="."):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    rows = compute()
    with open(out / "fig13.csv", "w") as fh:
        fh.write("sigma_MPa,hf_over_H_mid,hf_over_H_wall,status\n")
        for s, hm, hb, st in rows:
            fh.write(f"{s:g},{hm:.4f},{hb:.4f},{st}\n")
            print(f"sigma={s:5.1f}  h_m/H={hm:.3f}  h_b/H={hb:.3f}  {st}")
    a = np.array([r[:3] for r in rows], float)
    fig, ax = plt.subplots(figsize=(5, 3.6))
    ax.plot(a[:, 0], a[:, 1], "o-", label="h_f/H at the middle (h_m)")
    ax.plot(a[:, 0], a[:, 2], "s--", label="at the wall (h_b)")
    ax.axvspan(23, 30, color="0.9", label="dissertation: nearly complete")
    ax.set_xlabel("compressive stress σ (MPa)")
    ax.set_ylabel("h_f / H")
    ax.set_ylim(0, 1)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(out / "fig13.png", dpi=120)


if __name__ == "__main__":
    main(*sys.argv[1:])
