"""ParaView output of a run: ``vtu/iter_NNNN.vtu`` per iteration and ``vtu/run.pvd``."""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np

from hipstab.hookspecs import hookimpl
from hipstab.support.outdir import replacing

from hipstab.feedback import iteration3d as loop3d
from hipstab.feedback.iteration import surface_points


def iteration_mesh(rec):
    """A meshio mesh of one iteration: displacement, stress, stimulus, interface fields (3-D:
    ``tetra10`` cells, also the iteration's ``surface_move`` and the cells' ``scaled_jacobian``)."""
    from hipstab.globalmodel.outputs import analysis_mesh

    g = rec.geometry
    n = g.mesh.n_nodes
    data = {}
    stim = np.full(n, np.nan)
    vel = np.full(n, np.nan)
    three_d = loop3d.is_3d(g)
    move = np.full((n, 3), np.nan)
    for name, sf in g.surfaces.items():
        idx = surface_points(sf)
        stim[idx] = rec.surfaces[name]["stimulus"]
        vel[idx] = rec.surfaces[name]["U"]
        if three_d:
            move[idx] = rec.surfaces[name]["displacement"]
    data["stimulus"], data["U"] = stim, vel
    if three_d:  # this iteration's surface move (mm; the next mesh's points minus these)
        data["surface_move"] = move
    bone = g.interface.pairs.bone
    for key in ("h", "f_eff", "s_max", "pressure_rest", "micromotion"):
        arr = np.full(n, np.nan)
        arr[bone] = rec.sites[key]
        data[f"interface_{key}"] = arr
    mesh = analysis_mesh(rec.result, g, data)
    if three_d:  # per element: the tet10 scaled Jacobian the distortion stop decides by
        from hipstab.engines.fem.quality3d import scaled_jacobian3d

        mesh.cell_data["scaled_jacobian"] = [scaled_jacobian3d(g.mesh)]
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
