"""gruen.png: per-cent bone change per Gruen zone as clinical DEXA papers draw it — a bar
group per zone at chosen times, the groups laid out around a sketch of femur and stem
(lateral zones 1–3 on the right, medial 7–5 on the left, 4 below the tip; axisymmetric:
zones 1–4). Drawn from plain numbers (:func:`draw_gruen`), so a run's plots and
``examples/clinical.py`` share it; DEXA's precision (±4 %, ±9 % in zone 7) is shaded.
"""

from __future__ import annotations

import textwrap
from pathlib import Path

import numpy as np

from hipstab.feedback.gruen import ZONES
from hipstab.support.outdir import replacing

DEXA_PRECISION_PCT = {z: (9.0 if z == 7 else 4.0) for z in ZONES}
"""DEXA's precision per Gruen zone (coefficient of variation, %): 3–5 % (mid value 4), ≥ 9 %
at the medial neck (zone 7); a smaller difference is no difference."""

# (left, bottom) of each zone's bar panel in figure fractions; the sketch sits between
_PANEL = {1: (0.69, 0.63), 2: (0.69, 0.41), 3: (0.69, 0.19), 7: (0.06, 0.63), 6: (0.06, 0.41),
          5: (0.06, 0.19), 4: (0.375, 0.025)}
_SIZE = (0.25, 0.15)
HATCHES = ("", "//", "..", "xx", "\\\\", "++")
"""Hatching of the cohort bars, one per cohort (cycled)."""


def _sketch(fig, axisym: bool) -> None:
    """Femur (cortex outline) and a tapered stem in the middle of the figure."""
    ax = fig.add_axes((0.33, 0.185, 0.34, 0.66))
    ax.set_xlim(-1, 1)
    ax.set_ylim(-0.12, 1.0)
    ax.axis("off")
    stem = np.array([[-0.22, 0.95], [0.22, 0.95], [0.09, 0.12], [-0.09, 0.12]])
    ax.fill(stem[:, 0], stem[:, 1], color="0.8", ec="0.4", lw=1)
    for sx in ((1,) if axisym else (-1, 1)):
        ax.plot([sx * 0.3, sx * 0.55, sx * 0.55], [0.9, 0.75, -0.12], color="k", lw=1.2)
        ax.plot([sx * 0.25, sx * 0.35, sx * 0.35], [0.9, 0.7, -0.12], color="k", lw=0.6, ls=":")
    if axisym:
        ax.plot([0, 0], [-0.12, 1.0], color="0.5", lw=0.6, ls="-.")
    for y in (0.12 + k * (0.95 - 0.12) / 3 for k in range(4)):
        ax.plot([-0.7, 0.7], [y, y], color="0.6", lw=0.5, ls="--")
    for k in range(3):
        y = 0.95 - (k + 0.5) * (0.95 - 0.12) / 3
        ax.text(0.65, y, str(1 + k), ha="left", va="center", fontsize=12, weight="bold")
        if not axisym:
            ax.text(-0.65, y, str(7 - k), ha="right", va="center", fontsize=12, weight="bold")
    ax.text(0.0, 0.0, "4", ha="center", va="center", fontsize=12, weight="bold")
    ax.text(0.9, 0.98, "lateral", ha="right", fontsize=8, color="0.3")
    if not axisym:
        ax.text(-0.9, 0.98, "medial", ha="left", fontsize=8, color="0.3")


def _label(v: float) -> str:
    return "0" if abs(v) < 0.05 else f"{v:+.1f}" if abs(v) < 10 else f"{v:+.0f}"


def draw_gruen(path: Path, panels: list[tuple[str, dict]], *, title: str, axisym: bool = False,
               cohorts: list[tuple[str, dict]] = (), ylabel: str = "bone change [%]") -> None:
    """Write ``path``: per zone a bar per ``panels`` entry (label, zone (int or text) →
    per cent) and a hollow bar per ``cohorts`` entry (label, zone → per cent; zones it
    lacks are left empty)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig = plt.figure(figsize=(10, 8.5))
    _sketch(fig, axisym)
    zones = (1, 2, 3, 4) if axisym else ZONES
    get = lambda d, z: d.get(z, d.get(str(z)))
    values = [v for _, d in (*panels, *cohorts) for z in zones if (v := get(d, z)) is not None
              and np.isfinite(v)]
    lim = max([abs(v) for v in values] + [DEXA_PRECISION_PCT[7]]) * 1.2
    cmap = plt.get_cmap("viridis")
    colors = [cmap(0.15 + 0.7 * k / max(1, len(panels) - 1)) for k in range(len(panels))]
    handles = {}
    for z in zones:
        ax = fig.add_axes((*_PANEL[z], *_SIZE))
        p = DEXA_PRECISION_PCT[z]
        handles["precision"] = ax.axhspan(-p, p, color="0.92", zorder=0,
                                          label=f"DEXA precision (±{DEXA_PRECISION_PCT[1]:g} %, "
                                          f"zone 7 ±{DEXA_PRECISION_PCT[7]:g} %)")
        ax.axhline(0, color="0.3", lw=0.6)
        x = 0
        for (label, d), c in zip(panels, colors):
            v = get(d, z)
            if v is not None and np.isfinite(v):
                handles[label] = ax.bar(x, v, color=c, width=0.8, label=label)
                ax.text(x, v + (0.03 * lim if v >= 0 else -0.03 * lim), _label(v), ha="center",
                        va="bottom" if v >= 0 else "top", fontsize=6)
            x += 1
        for k, (label, d) in enumerate(cohorts):
            v = get(d, z)
            if v is not None and np.isfinite(v):
                handles[label] = ax.bar(x, v, facecolor="none", edgecolor="k", hatch=HATCHES[k % len(HATCHES)],
                                        lw=0.9, width=0.8, label=label)
                ax.text(x, v + (0.03 * lim if v >= 0 else -0.03 * lim), _label(v), ha="center",
                        va="bottom" if v >= 0 else "top", fontsize=6)
            x += 1
        ax.set_ylim(-lim, lim)
        ax.set_xlim(-0.6, max(x, 1) - 0.4)
        ax.set_xticks([])
        ax.tick_params(labelsize=7)
        ax.set_title(f"zone {z}", fontsize=9)
        if z in (7, 1) or (axisym and z == 1):
            ax.set_ylabel(ylabel, fontsize=8)
    fig.suptitle("\n".join(w for line in title.splitlines() for w in textwrap.wrap(line, 110)),
                 fontsize=10, y=0.995)
    fig.legend(handles=list(handles.values()), loc="upper center", ncol=min(4, len(handles)), fontsize=7,
               bbox_to_anchor=(0.5, 0.935), frameon=False)
    with replacing(path) as tmp:  # a kill never leaves half a PNG
        fig.savefig(tmp, dpi=120)
    plt.close(fig)
