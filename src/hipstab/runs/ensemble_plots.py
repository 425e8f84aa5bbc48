"""The figures of an ensemble, from ``ensemble.json``'s content alone.

- ``fan_charts.png``: each series metric against remodeling time, the median with the
  25–75 % and 5–95 % bands over members (design B dashed, with a comparison);
- ``p_failure.png``: P(mechanical failure by t) with its 95 % interval;
- ``sobol.png`` (Saltelli designs): first- and total-order indices with their intervals, for
  the failure indicator and the final metrics;
- ``compare.png`` (with ``[compare]``): P(B better than A) per metric with its interval.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

__all__ = ["draw_ensemble"]


def _plt():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _arr(x) -> np.ndarray:
    return np.array([np.nan if v is None else v for v in x], float)


def _fan(ax, t, q, color, label, dashed=False):
    v = np.array([[np.nan if x is None else x for x in row] for row in q["value"]], float)
    if v.size == 0:
        return
    ls = "--" if dashed else "-"
    ax.fill_between(t, v[:, 0], v[:, 4], color=color, alpha=0.15, lw=0)
    ax.fill_between(t, v[:, 1], v[:, 3], color=color, alpha=0.3, lw=0)
    ax.plot(t, v[:, 2], ls, color=color, lw=1.5, label=f"{label} median")


def _fan_charts(out: Path, result: dict, plt) -> None:
    series = result["quantiles"]["series"]
    if not series:
        return
    names = list(series)
    cols = min(3, len(names))
    rows = -(-len(names) // cols)
    fig, axes = plt.subplots(rows, cols, figsize=(4.2 * cols, 3.2 * rows), squeeze=False)
    t = np.asarray(result["times"], float)
    comp = result.get("compare")
    labels = comp["labels"] if comp else ["", ""]
    for ax, name in zip(axes.flat, names):
        _fan(ax, t, series[name], "tab:blue", labels[0] or "ensemble")
        if comp and name in comp["quantiles"]["series"]:
            _fan(ax, t, comp["quantiles"]["series"][name], "tab:orange", labels[1], dashed=True)
        ax.set_title(name, fontsize=9)
        ax.set_xlabel("remodeling time")
        ax.grid(alpha=0.3)
    for ax in list(axes.flat)[len(names):]:
        ax.axis("off")
    axes.flat[0].legend(fontsize=7)
    fig.suptitle(f"{result['title'] or 'ensemble'}: medians, 25–75 % and 5–95 % over "
                 f"{result['n_members']} members", fontsize=10)
    fig.tight_layout()
    fig.savefig(out / "fan_charts.png", dpi=110)
    plt.close(fig)


def _p_failure(out: Path, result: dict, plt) -> None:
    fig, ax = plt.subplots(figsize=(5.5, 3.6))
    designs = [("", result["p_failure"], "tab:red")]
    if result.get("compare"):
        la, lb = result["compare"]["labels"]
        designs = [(la, result["p_failure"], "tab:blue"),
                   (lb, result["compare"]["p_failure"], "tab:orange")]
    for label, p, color in designs:
        t = np.asarray(p["times"], float)
        ax.fill_between(t, _arr(p["ci_low"]), _arr(p["ci_high"]), color=color, alpha=0.2, lw=0)
        ax.step(t, _arr(p["p"]), where="post", color=color, label=f"{label} P(failure by t)".strip())
    ax.set_ylim(-0.02, 1.02)
    ax.set_xlabel("remodeling time")
    ax.set_ylabel("P(mechanical failure by t)")
    ax.set_title(f"{result['n_members']} members, 95 % Wilson intervals", fontsize=9)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(out / "p_failure.png", dpi=110)
    plt.close(fig)


def _sobol(out: Path, result: dict, plt) -> None:
    outputs = {k: v for k, v in result.get("sobol", {}).get("outputs", {}).items() if v}
    if not outputs:
        return
    names = list(outputs)[:6]
    fig, axes = plt.subplots(len(names), 1, figsize=(6.5, 1.9 * len(names) + 0.6), squeeze=False)
    for ax, name in zip(axes[:, 0], names):
        r = outputs[name]
        x = np.arange(len(r["names"]))
        ax.bar(x - 0.2, _arr(r["S1"]), 0.4, yerr=_arr(r["S1_conf"]), label="first order", capsize=2)
        ax.bar(x + 0.2, _arr(r["ST"]), 0.4, yerr=_arr(r["ST_conf"]), label="total order", capsize=2)
        ax.set_xticks(x, [n.split(".")[-1] for n in r["names"]], fontsize=7)
        ax.set_title(name, fontsize=8)
        ax.axhline(0, color="k", lw=0.5)
    axes[0, 0].legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(out / "sobol.png", dpi=110)
    plt.close(fig)


def _compare(out: Path, result: dict, plt) -> None:
    comp = result.get("compare")
    if not comp:
        return
    rows = [(k, v) for k, v in comp["paired"].items() if "p_b_better" in v]
    if not rows:
        return
    fig, ax = plt.subplots(figsize=(6.5, 0.32 * len(rows) + 1.2))
    y = np.arange(len(rows))
    p = np.array([v["p_b_better"] for _, v in rows])
    lo = np.array([v["p_b_better_ci"][0] for _, v in rows])
    hi = np.array([v["p_b_better_ci"][1] for _, v in rows])
    ax.barh(y, p, xerr=[p - lo, hi - p], color="tab:green", capsize=2)
    ax.set_yticks(y, [k for k, _ in rows], fontsize=7)
    ax.axvline(0.5, color="k", lw=0.5)
    ax.set_xlim(0, 1)
    ax.set_xlabel(f"P({comp['labels'][1]} better than {comp['labels'][0]}), paired members")
    fig.tight_layout()
    fig.savefig(out / "compare.png", dpi=110)
    plt.close(fig)


def draw_ensemble(out: str | Path, result: dict) -> None:
    """Write the ensemble's figures into ``out``."""
    plt = _plt()
    out = Path(out)
    for draw in (_fan_charts, _p_failure, _sobol, _compare):
        draw(out, result, plt)
