"""Database error of a 1 MPa and a 5 MPa grid on the sub-range −20…−10 MPa (the full 1 MPa
grid takes tens of minutes to build): lookup increment vs direct local simulation at 16
off-grid sites. Usage: python bench/database_subrange_error.py  (prints JSON lines)."""
import json, time, tempfile
from pathlib import Path
import numpy as np
from hipstab.database import StressGrid, build_database, DatabaseLookup, DirectLookup
from hipstab.local import LocalSettings
from hipstab.plugins.screw.model import ScrewModel
if __name__ == "__main__":
    m = ScrewModel(); out = {}
    tmp = Path(tempfile.gettempdir()) / 'hipstab-err1'; tmp.mkdir(exist_ok=True)
    r = np.random.default_rng(7)
    n = 16
    sx, sy = r.uniform(-19.5, -10.5, n), r.uniform(-19.5, -10.5, n)
    h = r.uniform(0.07, 0.43, n); dt = r.uniform(50, 500, n)
    want, _ = DirectLookup(m, "roller", LocalSettings()).increment(h, sx, sy, 0.0, dt)
    for step in (1.0, 5.0):
        p = tmp / f"screw_{step:g}.zarr"
        t0 = time.perf_counter()
        if not p.exists():
            build_database(m, p, grid=StressGrid(step=step, sigma_min=-20.0, sigma_max=-10.0), workers=2, progress=False)
        tb = time.perf_counter() - t0
        got, info = DatabaseLookup.open(p).increment(h, sx, sy, 0.0, dt)
        err = np.abs(got - want)
        print(json.dumps({"step_MPa": step, "range": [-20, -10], "sites": n, "build_s": round(tb, 1),
                          "max_abs_mm": round(float(err.max()), 4), "median_abs_mm": round(float(np.median(err)), 4),
                          "median_direct_increment_mm": round(float(np.median(np.abs(want - h))), 4)}), flush=True)
