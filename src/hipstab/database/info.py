"""``hipstab db info``: what a database holds, how complete it is, its size on disk."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from hipstab.database.store import (STATUS_NAMES, disk_size, open_store, read_array, read_done, verify_done_data)


def database_info(path: Path | str) -> dict[str, Any]:
    """JSON-able description: identity attributes, grid, completeness, stop reasons, size."""
    root = open_store(path)
    attributes = root.attrs.asdict()
    done, problems = read_done(root, path)
    bad = verify_done_data(root, path, done)
    problems += [f"chunk (row {i}, columns {j0}…) marked done but its data are missing or "
                 "corrupt" for i, j0 in bad]
    status = read_array(root, "status", path)
    t = read_array(root, "t", path)
    codes, counts = np.unique(status[done], return_counts=True)
    cy = root["done"].chunks[1]
    n_x, n_y = done.shape
    chunks_done = sum(bool(done[i, j0:j0 + cy].all()) for i in range(n_x)
                      for j0 in range(0, n_y, cy))
    n_chunks = n_x * -(-n_y // cy)
    return {
        "path": str(path),
        "plugin": attributes.get("plugin"),
        "plugin_version": attributes.get("plugin_version"),
        "wall": attributes.get("wall"),
        "parameters": attributes.get("parameters"),
        "settings": attributes.get("settings"),
        "code_version": attributes.get("code_version"),
        "code_fingerprint": attributes.get("code_fingerprint"),
        "created": attributes.get("created"),
        "grid": {**attributes.get("grid", {}),
                 "sigma_x_MPa": [float(v) for v in read_array(root, "sigma_x", path)[[0, -1]]],
                 "sigma_y_MPa": [float(v) for v in read_array(root, "sigma_y", path)[[0, -1]]],
                 "h_init_mm": read_array(root, "h_init", path).tolist(),
                 "n_t": int(t.size), "t_range": [float(t[1]), float(t[-1])]},
        "completeness": {"points_done": int(done.sum()), "points_total": int(done.size),
                         "fraction": float(done.mean()), "chunks_done": chunks_done,
                         "chunks_total": n_chunks, "complete": bool(done.all()) and not problems},
        "status_counts": {STATUS_NAMES.get(int(c), str(int(c))): int(n)
                          for c, n in zip(codes, counts)},
        "problems": problems,
        "size_bytes": disk_size(path),
    }
