"""Plot of a database: final ingrowth over the (σx, σy) grid for each start branch."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from hipstab.database.store import open_store, read_array


def plot_final_ingrowth(path: Path | str, out: Path | str) -> Path:
    """Write a PNG with one panel per start ingrowth: final h_b over (σx, σy).

    Points not built yet are left blank.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    root = open_store(path)
    sx, sy = read_array(root, "sigma_x", path), read_array(root, "sigma_y", path)
    h_init = read_array(root, "h_init", path)
    final = read_array(root, "h_b", path, (slice(None), slice(None), slice(None), -1))
    done = read_array(root, "done", path) == 1
    attributes = root.attrs.asdict()
    fig, axes = plt.subplots(1, h_init.size, figsize=(5.2 * h_init.size, 4.4),
                             constrained_layout=True)
    vmin, vmax = float(h_init.min()), float(h_init.max())
    for k, ax in enumerate(np.atleast_1d(axes)):
        data = np.where(done, final[..., k], np.nan)
        im = ax.pcolormesh(sx, sy, data.T, shading="nearest", vmin=vmin, vmax=vmax,
                           cmap="viridis")
        ax.set_xlabel("σx (MPa)")
        ax.set_ylabel("σy (MPa)")
        ax.set_aspect("equal")
        ax.set_title(f"start h = {h_init[k]:g} mm")
        fig.colorbar(im, ax=ax, label="final ingrowth h_b (mm)")
    fig.suptitle(f"{attributes.get('plugin')} ({attributes.get('wall')} wall): "
                 f"final ingrowth, {int(done.sum())}/{done.size} points built")
    out = Path(out)
    fig.savefig(out, dpi=110)
    plt.close(fig)
    return out
