"""ParaView output of a run: ``vtu/iter_NNNN.vtu`` per iteration and ``vtu/run.pvd``."""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np

from hipstab.hookspecs import hookimpl
from hipstab.support.outdir import replacing



def iteration_mesh(rec):
    """A meshio mesh of one iteration in the geometry's own cells (quad8 or tetra10):
    displacement, stress, stimulus, U, the iteration's ``surface_move``, interface fields, and
    the cells' ``scaled_jacobian``."""
    from hipstab.globalmodel.outputs import analysis_mesh

    g = rec.geometry
    n = g.mesh.n_nodes
    data = {}
    stim = np.full(n, np.nan)
    vel = np.full(n, np.nan)
    move = np.full((n, 3), np.nan)
    for name, sf in g.surfaces.items():
        idx = sf.points
        stim[idx] = rec.surfaces[name]["stimulus"]
        vel[idx] = rec.surfaces[name]["U"]
        d = np.asarray(rec.surfaces[name]["displacement"], float).reshape(len(idx), -1)
        move[idx, :d.shape[1]] = d
    data["stimulus"], data["U"] = stim, vel
    data["surface_move"] = move   # this iteration's surface move (mm; next mesh minus this)
    bone = g.interface.pairs.bone
    for key in ("h", "f_eff", "s_max", "pressure_rest", "micromotion"):
        arr = np.full(n, np.nan)
        arr[bone] = rec.sites[key]
        data[f"interface_{key}"] = arr
    mesh = analysis_mesh(rec.result, g, data)
    # per element: the scaled Jacobian the distortion stop decides by
    mesh.cell_data["scaled_jacobian"] = [g.mesh.scaled_jacobian()]
    return mesh


class VtuObserver:
    """Writes a VTU every ``every`` iterations (and at the last) and keeps a ParaView .pvd
    time series index whose timestep is the remodeling time (unit T, :mod:`hipstab.config.units`)."""

    def __init__(self, out: Path, every: int = 1):
        self.dir = Path(out) / "vtu"
        self.dir.mkdir(parents=True, exist_ok=True)
        self.every = every
        self.times = _pvd_times(self.dir / "run.pvd")  # a resumed run keeps its earlier rows

    @hookimpl
    def hipstab_iteration(self, state):
        if state.result is None or state.geometry is None:
            return
        if state.iteration % self.every and state.status == "running":
            return
        name = f"iter_{state.iteration:04d}.vtu"
        with replacing(self.dir / name) as tmp:  # a kill never leaves half a file
            iteration_mesh(state).write(tmp)
        self.times[name] = float(state.time)
        self._write_pvd()

    def _write_pvd(self):
        files = sorted(p.name for p in self.dir.glob("iter_*.vtu") if p.name in self.times)
        rows = "\n".join(f'    <DataSet timestep="{self.times[p]:.10g}" file="{p}"/>'
                         for p in files)
        with replacing(self.dir / "run.pvd") as tmp:
            tmp.write_text('<?xml version="1.0"?>\n<VTKFile type="Collection" version="0.1">\n'
                           f"  <Collection>\n{rows}\n  </Collection>\n</VTKFile>\n")


def _pvd_times(pvd: Path) -> dict[str, float]:
    """{file: timestep} of an existing run.pvd (empty if there is none)."""
    if not pvd.exists():
        return {}
    rows = re.findall(r'timestep="([^"]+)" file="([^"]+)"', pvd.read_text())
    return {f: float(t) for t, f in rows}
