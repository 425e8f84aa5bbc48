"""Dissertation Fig. 14: screw h_b, h_m (and h_a = their mean) against time, σx = −10,
σy = −5 MPa, from h_i = 0.02 (a) and 0.48 mm (b).

Run: ``python examples/local_fig14.py [OUT_DIR]``; writes ``fig14.png`` and prints the ends.
"""

import sys
from pathlib import Path

from hipstab.local import simulate
from hipstab.plugins.screw.model import ScrewModel


def compute():
    m = ScrewModel()
    return {h0: simulate(m, -10.0, -5.0, h0) for h0 in m.initial_ingrowths}


def main(out="."):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    res = compute()
    fig, axes = plt.subplots(1, 2, figsize=(9, 3.6))
    for ax, (h0, r) in zip(axes, res.items()):
        ax.plot(r.t, r.h_b, label="h_b")
        ax.plot(r.t, r.h_m, label="h_m")
        ax.plot(r.t, 0.5 * (r.h_b + r.h_m), ":", label="h_a")
        ax.set_title(f"h_i = {h0} mm → {r.status}")
        ax.set_xlabel("remodeling time (K = 1)")
        ax.set_ylabel("ingrowth (mm)")
        ax.legend(fontsize=8)
        print(f"h_i={h0}: {r.status} after {r.steps} steps, t={r.t[-1]:.1f}, "
              f"h_b={r.h_b[-1]:.4f}, h_m={r.h_m[-1]:.4f}")
    fig.tight_layout()
    fig.savefig(out / "fig14.png", dpi=120)


if __name__ == "__main__":
    main(*sys.argv[1:])
