"""ParaView output of a run: ``vtu/iter_NNNN.vtu`` per iteration and ``vtu/run.pvd``."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from hipstab.core.hookspecs import hookimpl


def iteration_mesh(rec):
    """A meshio mesh of one iteration: displacement, stress, stimulus, interface fields."""
    from hipstab.core.globalmodel.report import analysis_mesh

    g = rec.geometry
    n = g.mesh.n_nodes
    data = {}
    stim = np.full(n, np.nan)
    vel = np.full(n, np.nan)
    for name, sf in g.surfaces.items():
        stim[sf.nodes] = rec.surfaces[name]["stimulus"]
        vel[sf.nodes] = rec.surfaces[name]["U"]
    data["stimulus"], data["U"] = stim, vel
    bone = g.interface.pairs.bone
    for key in ("h", "f_eff", "s_max", "pressure_rest", "micromotion"):
        arr = np.full(n, np.nan)
        arr[bone] = rec.sites[key]
        data[f"interface_{key}"] = arr
    return analysis_mesh(rec.result, g, data)


class VtuObserver:
    """Writes a VTU every ``every`` iterations (and at the last) and keeps a .pvd time series."""

    def __init__(self, out: Path, every: int = 1):
        self.dir = Path(out) / "vtu"
        self.dir.mkdir(parents=True, exist_ok=True)
        self.every = every

    @hookimpl
    def hipstab_iteration(self, state):
        if state.result is None or state.geometry is None:
            return
        if state.iteration % self.every and state.status == "running":
            return
        iteration_mesh(state).write(self.dir / f"iter_{state.iteration:04d}.vtu")
        self._write_pvd()

    def _write_pvd(self):
        files = sorted(self.dir.glob("iter_*.vtu"))
        rows = "\n".join(f'    <DataSet timestep="{int(p.stem.split("_")[1])}" file="{p.name}"/>'
                         for p in files)
        (self.dir / "run.pvd").write_text(
            '<?xml version="1.0"?>\n<VTKFile type="Collection" version="0.1">\n  <Collection>\n'
            f"{rows}\n  </Collection>\n</VTKFile>\n")
