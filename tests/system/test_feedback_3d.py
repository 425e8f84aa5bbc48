"""The feedback loop on the 3-D femur (coarse mesh), with the analytic stand-in increments of
``test_feedback_mechanics.py``: the run's 3-D history layout and outputs, and a run killed after
its first committed row and resumed equals the uninterrupted one bit for bit (killed as
iteration 2's global analysis starts: fewer 3-D analyses than a kill in its increments); the shipped case cases/global_3d/coarse.toml
runs two iterations with its database (slow: ≈ 10 s per 3-D two-state analysis here). λ* is
off in both (``capacity_every = -1``): its 3-D bisection is tested in
tests/unit/globalmodel/test_capacity.py. Only the uninterrupted run draws its figures
(``figures=False`` elsewhere: the history is the same)."""

import json

import meshio
import numpy as np
import pytest

from hipstab.config.case import loads
from hipstab.feedback import resume, run
from hipstab.feedback.history import History

CASE = """
title = "3-D femur, stand-in increments"
[global]
model = "global_3d"
implant_material = "titanium"
mesh = "coarse"
[loads]
moment_Nmm = 80000.0
[interface]
interference_mm = 0.01
tau_cap_MPa = 3.0
[[interface.segments]]
side = "both"
from = 0.0
to = 0.5
model = "screw"
initial_ingrowth_mm = 0.25
[[interface.segments]]
side = "both"
from = 0.5
to = 1.0
model = "smooth"
[run]
max_iterations = {n}
capacity_every = -1
"""


def grow_or_resorb(g, h, sx, sy, m, dt, dt_max=None):
    rate = np.where(sy < 0, 2e-4, -2e-4)
    return np.clip(h + rate * dt, 0.02, 0.48), 0


class Killed(Exception):
    pass


@pytest.mark.slow
def test_3d_run_layout_outputs_and_exact_resume(tmp_path, monkeypatch):
    import hipstab.feedback.history as history_module

    monkeypatch.setattr(history_module, "ROWS_PER_CHUNK", 1)
    case = loads(CASE.format(n=2))
    s = run(case, tmp_path / "full", increment=grow_or_resorb, quiet=True)
    assert s["status"] == "max_iterations" and s["iterations"] == 2, s["reason"]
    a = History.open(tmp_path / "full" / "history.zarr")
    g = a.group
    n_points = g["mesh_nodes"].shape[1]
    assert a.dim == 3 and g["mesh_nodes"].shape == (2, n_points, 3)
    for name, k in a.attrs["surfaces"].items():
        assert g[f"surfaces/{name}/position"].shape == (2, k, 3)
        assert g[f"surfaces/{name}/displacement"].shape == (2, k, 3)
    z = a.site("z")
    assert np.isfinite(z).all() and z.min() >= 0 and "calcar_resorption_mm3" in g["scalars"]
    # the stored moves are the next row's mesh: mesh_nodes[i + 1] at the surface points
    pos, disp = a.surface("calcar", "position"), a.surface("calcar", "displacement")
    assert np.array_equal(pos[1], pos[0] + disp[0])
    summary = json.loads((tmp_path / "full" / "summary.json").read_text())
    met = summary["metrics"]
    assert set(met["resorbed_volume_mm3"]) == set(a.attrs["surfaces"])
    total = sum(met["resorbed_volume_mm3"].values()) - sum(met["deposited_volume_mm3"].values())
    change = sum(met["bone_volume_change_mm3_by_gruen_zone"].values())
    assert total > 0 and change == pytest.approx(-total, rel=0.05)   # the moves lose bone
    vtu = meshio.read(tmp_path / "full" / "vtu" / "iter_0002.vtu")
    assert vtu.cells[0].type == "tetra10" and vtu.points.shape == (n_points, 3)
    assert {"surface_move", "stimulus", "interface_h", "u_peak"} <= set(vtu.point_data)
    assert "scaled_jacobian" in vtu.cell_data
    assert (tmp_path / "full" / "outline.png").stat().st_size > 10_000

    # killed after the first row, as iteration 2's global analysis starts; resumed: the same
    # history bit for bit
    import hipstab.feedback.iteration as iteration

    real, analyses = iteration.two_state_analysis, []

    def killed_second(*args, **kw):
        analyses.append(1)
        if len(analyses) > 1:
            raise Killed()
        return real(*args, **kw)

    monkeypatch.setattr(iteration, "two_state_analysis", killed_second)
    with pytest.raises(Killed):
        run(case, tmp_path / "killed", increment=grow_or_resorb, quiet=True, figures=False)
    monkeypatch.setattr(iteration, "two_state_analysis", real)
    part = History.open(tmp_path / "killed" / "history.zarr")
    assert part.n_committed == 1
    resume(tmp_path / "killed", increment=grow_or_resorb, quiet=True, figures=False)
    b = History.open(tmp_path / "killed" / "history.zarr")
    assert b.n_committed == 2
    for name in a.array_names():
        if name in ("scalars/t_global_s", "scalars/t_local_s"):
            continue
        assert np.asarray(g[name][:]).tobytes() == np.asarray(b.group[name][:]).tobytes(), name


@pytest.mark.slow
def test_shipped_3d_case_runs_with_its_database(tmp_path):
    """cases/global_3d/coarse.toml, two iterations, increments from the screw database (built
    into the cache on first use): the interface and the surfaces really move."""
    from pathlib import Path

    import attrs

    from hipstab.config.case import load_case

    path = Path(__file__).resolve().parents[2] / "cases" / "global_3d" / "coarse.toml"
    case = load_case(path)
    # λ* off: its bisection (≈ 13 two-state peaks) is tested in test_capacity.py
    case = attrs.evolve(case, run=attrs.evolve(case.run, max_iterations=2, capacity_every=-1))
    s = run(case, tmp_path / "r", quiet=True, figures=False, file=str(path))
    assert s["status"] == "max_iterations" and s["iterations"] == 2, s["reason"]
    assert [d["plugin"] for d in s["databases"]] == ["screw"]
    h = History.open(tmp_path / "r" / "history.zarr")
    coated = np.asarray(h.attrs["site_group"]) >= 0
    dh = h.site("h")[-1] - h.site("h")[0]
    assert np.abs(dh[coated]).max() > 1e-4 and not np.any(dh[~coated])
    f = h.site("f_eff")[-1]
    assert np.all(np.isfinite(f)) and f[coated].max() <= 3.0 + 1e-12      # tau_cap 3 MPa / 1 MPa
    met = s["metrics"]
    assert met["calcar_resorption_mm3"] > 0 and met["resorbed_volume_mm3"]["periosteal"] > 0
    assert s["clamped_lookups"] == 0
