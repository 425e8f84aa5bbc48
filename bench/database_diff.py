"""Compare two ingrowth databases of the same grid: stop reasons and final ingrowths.

    python bench/database_diff.py OLD.zarr NEW.zarr

Used for issue 12 (old vs new local code on a 5 MPa grid): prints how many trajectories
changed stop reason (with the transitions) and final h_b / h_m by more than 1e-6, 0.002 and
0.01 mm, over the points complete in both stores; and the largest change anywhere on the
time grid, and how many step counts changed (``bench/database.py full --reference``).
"""

import collections
import sys

import numpy as np
import zarr


def diff(old_path: str, new_path: str) -> dict:
    a, b = (zarr.open_group(p, mode="r") for p in (old_path, new_path))
    names = {int(v): k for k, v in dict(a.attrs["status_codes"]).items()}
    done = np.broadcast_to(((a["done"][:] == 1) & (b["done"][:] == 1))[..., None], a["status"].shape)
    sa, sb = a["status"][:][done], b["status"][:][done]
    dh = np.abs(a["h_b"][..., -1] - b["h_b"][..., -1])[done]
    dm = np.abs(a["h_m"][..., -1] - b["h_m"][..., -1])[done]
    series = max(float(np.abs(a[k][:] - b[k][:])[done].max()) for k in ("h_b", "h_m"))
    changed = sa != sb
    return {
        "trajectories": int(done.sum()),
        "stop_reason_changed": int(changed.sum()),
        "transitions": dict(collections.Counter(f"{names[int(x)]}->{names[int(y)]}"
                                                for x, y in zip(sa[changed], sb[changed]))),
        **{f"h_b_changed_gt_{t}": int((dh > t).sum()) for t in (1e-6, 0.002, 0.01)},
        **{f"h_m_changed_gt_{t}": int((dm > t).sum()) for t in (1e-6, 0.002, 0.01)},
        "h_b_max_change_mm": float(dh.max()), "h_m_max_change_mm": float(dm.max()),
        "h_max_change_on_time_grid_mm": series,
        "steps_changed": int((a["steps"][:][done] != b["steps"][:][done]).sum()),
        "steps_old_new": (int(a["steps"][:][done].sum()), int(b["steps"][:][done].sum())),
    }


if __name__ == "__main__":
    for k, v in diff(*sys.argv[1:3]).items():
        print(f"{k}: {v}")
