"""Loop outcomes that hold at equal remodeling time, and across discretisations.

Runs use the coarse mesh and 10 MPa databases built into the test session's temporary cache
(``shared_db_cache``, tests/conftest.py; the bead and screw databases over the full ±30 MPa
grid, 7 × 7 points each), so the test measures what
those settings show; docs/convergence.md has the study at the shipped settings. The runs draw
no figures (``figures=False``: the history and the summary are the same).
"""

from pathlib import Path

import attrs
import numpy as np
import pytest

from hipstab.config.case import load_case
from hipstab.feedback import run
from hipstab.feedback.outputs.summary import Outcomes, metrics_at, outcomes_at

ROOT = Path(__file__).resolve().parents[2]
pytestmark = pytest.mark.slow
T_EQUAL = 600.0
"""Common remodeling time of the stiffness comparison (time units of docs/spec.md §2)."""


@pytest.fixture(scope="module")
def cache(shared_db_cache):
    with pytest.MonkeyPatch.context() as mp:
        mp.setenv("HIPSTAB_CACHE", str(shared_db_cache))
        yield shared_db_cache


def _coarse(path, **run):
    case = load_case(ROOT / path)
    run = {"capacity_every": 0, **run}
    return attrs.evolve(case, global_=attrs.evolve(case.global_, mesh="coarse", mesh_counts={}),
                        run=attrs.evolve(case.run, database_step_MPa=10.0, **run))


@pytest.fixture(scope="module")
def stiffness_runs(cache, tmp_path_factory):
    """Table 7 cases 5/6/7 (beads; steel, titanium, bone stem) up to T_EQUAL and a bit."""
    out = tmp_path_factory.mktemp("stiffness")
    res = {}
    for k, material in ((5, "steel"), (6, "titanium"), (7, "bone")):
        case = _coarse(f"cases/table7/case{k}.toml", max_time=1.2 * T_EQUAL, max_iterations=200,
                       report_times=(T_EQUAL, 1e6))
        assert case.global_.implant_material == material
        summary = run(case, out / material, quiet=True, figures=False)
        res[material] = (summary, metrics_at(out / material, [T_EQUAL])[0], out / material)
    return res


def test_stiffer_stem_resorbs_more_at_equal_time(stiffness_runs):
    """Dissertation §6.2 d: the stiffer the stem, the more calcar and lateral-corner
    resorption — compared at equal remodeling time, not at equal iteration count."""
    at = {k: v[1] for k, v in stiffness_runs.items()}
    for k, (summary, a, _) in stiffness_runs.items():
        print(k, summary["status"], summary["iterations"], round(summary["time"]), a)
    assert all(a["reached"] for a in at.values()), {k: v[0]["status"] for k, v in stiffness_runs.items()}
    for name in ("calcar_resorption_mm2", "lateral_corner_resorption_mm2"):
        steel, ti, bone = (at[m][name] for m in ("steel", "titanium", "bone"))
        assert steel > ti > bone, (name, steel, ti, bone)
    # the runs took different numbers of iterations to get there
    assert len({a["iteration"] for a in at.values()}) > 1


def test_summary_reports_equal_time_metrics_and_capacity(stiffness_runs):
    for summary, at, _ in stiffness_runs.values():
        m = summary["metrics"]
        rep = m["at_times"][f"{T_EQUAL:g}"]
        assert rep["reached"] and rep["iteration"] == at["iteration"]
        assert rep["calcar_resorption_mm2"] == pytest.approx(at["calcar_resorption_mm2"])
        assert m["at_times"]["1e+06"] == {"reached": False}
        lam = m["load_capacity_factor"]
        assert lam["initial"] > 1.0 and lam["last"] > 1.0  # these runs stop at max_time, not failing
        assert set(lam["by_iteration"]) == {"1", str(summary["iterations"])}  # capacity_every = 0
        assert m["interface_shear_capacity_N"] == m["load_capacity_N"]


def test_outcomes_at_adds_humps_and_friction_to_the_series(stiffness_runs):
    """outcomes_at: the series of metrics_at, plus humps that meet the summary's at the
    stop and a developed friction within the sites' range."""
    from hipstab.feedback.history import History

    for summary, at, out in stiffness_runs.values():
        stop = summary["time"]
        mid, end = outcomes_at(out, [T_EQUAL, stop])
        assert {k: v for k, v in mid.items() if k in at} == at
        assert end["periosteal_hump_mm"] == pytest.approx(summary["metrics"]["periosteal_hump_mm"], abs=1e-12)
        h = History.open(out / "history.zarr")
        f = h.site("f_eff")[mid["iteration"] - 1]
        for value in mid["f_eff_mean"].values():
            assert np.nanmin(f) - 1e-12 <= value <= np.nanmax(f) + 1e-12
        assert outcomes_at(out, [2 * stop])[0] == {"time": 2 * stop, "reached": False}
        run = Outcomes(out)                           # loaded once: the same rows, one time at a time
        assert [run.at([t])[0] for t in (T_EQUAL, stop)] == [mid, end]


def _half_resorbed_time(out):
    """The remodeling time at which half of the coated sites have resorbed to h_min (no
    interlock left: S_max = f·P; with ``detachment = "gap"`` they would detach there)."""
    from hipstab.feedback.history import History

    h = History.open(out / "history.zarr")
    coated = np.asarray(h.attrs["site_group"]) >= 0
    h_min = np.asarray(h.attrs["h_min"])[coated]
    frac = (h.site("h")[:, coated] <= h_min + 1e-6).mean(axis=1)
    assert (frac >= 0.5).any(), "the interface never half resorbed to h_min"
    return float(h.scalar("time")[np.argmax(frac >= 0.5)])


def test_bead_interface_resorbs_at_the_same_time_on_two_meshes(cache, tmp_path):
    """Table 7 case 6 (titanium, beads): the interface resorbs to h_min under the moderate
    mid-interface stresses and half of it has lost its interlock at t ≈ 870 — the same
    remodeling time on the coarse (10 interface rows per side) and the fine (20 rows) mesh.
    Measured at 5 MPa with the detachment rule: 866 (coarse) / 863 (default) / 864 (fine,
    before the end-zone fix); the nodal end stresses, by contrast, differ by 2× between
    these meshes."""
    times = {}
    for mesh in ("coarse", "fine"):
        case = _coarse("cases/table7/case6.toml", max_time=1000.0, max_iterations=200,
                       capacity_every=-1)                    # λ*: not what this test is about
        case = attrs.evolve(case, global_=attrs.evolve(case.global_, mesh=mesh, mesh_counts={}))
        run(case, tmp_path / mesh, quiet=True, figures=False)
        times[mesh] = _half_resorbed_time(tmp_path / mesh)
    print("half resorbed to h_min at", times)
    assert 700.0 < times["coarse"] < 1000.0
    assert abs(times["fine"] / times["coarse"] - 1.0) < 0.03


def _bone_top(counts, out):
    case = _coarse("cases/table7/case1.toml", max_time=260.0, max_iterations=40,
                   capacity_every=-1)                        # λ*: not what this test is about
    case = attrs.evolve(case, global_=attrs.evolve(case.global_, mesh="default", mesh_counts=counts))
    run(case, out, quiet=True, figures=False)
    return metrics_at(out, [250.0])[0]


def test_bone_top_resorption_converges_once_the_top_is_resolved(cache, tmp_path):
    """Table 7 case 1 (model A): calcar and lateral-corner resorption at t = 250 on the
    shipped mesh (8 wall columns, 8-row top band: 0.625 mm squares under the bone top) and
    on its refinement (16 × 16) agree within 6 %; the dissertation's default mesh (one
    column, 3.1 mm rows) under-resorbs the calcar ≥ 2× — the singular interface end smears
    its strain over the whole 5 mm calcar. Measured with 1 MPa databases: calcar 0.381 /
    0.393, corner 0.351 / 0.359 (8 / 16), default mesh 0.131 / 0.270 (docs/convergence.md)."""
    shipped = _bone_top({"wall": 8, "band": 8}, tmp_path / "8")
    finer = _bone_top({"wall": 16, "band": 16}, tmp_path / "16")
    coarse = _bone_top({}, tmp_path / "1")
    print("t 250:", {k: (a["calcar_resorption_mm2"], a["lateral_corner_resorption_mm2"])
                     for k, a in (("8", shipped), ("16", finer), ("dissertation", coarse))})
    assert shipped["reached"] and finer["reached"] and coarse["reached"]
    for name in ("calcar_resorption_mm2", "lateral_corner_resorption_mm2"):
        assert abs(shipped[name] / finer[name] - 1.0) < 0.06, (name, shipped[name], finer[name])
    assert shipped["calcar_resorption_mm2"] > 2.0 * coarse["calcar_resorption_mm2"]


def test_long_run_reaches_t3000_with_the_same_verdict_on_two_discretisations(cache, tmp_path):
    """Table 7 case 1 on the coarse mesh to remodeling time 3000 (no stall of the step
    control: tens of iterations, not a 2000-iteration cap), with the shipped movement limits
    and with both halved: the same verdict (no failure) and the interface resorption (the
    ingrowth lost, mm²) and the calcar resorption within 10 % (or 0.2 mm²) at t 1000 and 3000."""
    res = {}
    for name, scale in (("limits", 1.0), ("half", 0.5)):
        case = _coarse("cases/table7/case1.toml", max_time=3000.0, max_iterations=600, capacity_every=-1,
                       report_times=(1000.0, 3000.0))
        r = case.remodeling
        case = attrs.evolve(case, remodeling=attrs.evolve(
            r, max_step_interface_mm=scale * r.max_step_interface_mm, max_step_free_mm=scale * r.max_step_free_mm))
        summary = run(case, tmp_path / name, quiet=True, figures=False)
        res[name] = (summary, metrics_at(tmp_path / name, [1000.0, 3000.0]))
        print(name, summary["status"], summary["iterations"], round(summary["time"]), res[name][1])
    for name, (summary, rows) in res.items():
        assert summary["status"] == "max_iterations" and summary["time"] == pytest.approx(3000.0), name
        assert summary["iterations"] < (150 if name == "limits" else 300), name
    for a, b in zip(res["limits"][1], res["half"][1]):
        for key in ("interface_resorption_area_medial_mm2", "interface_resorption_area_lateral_mm2",
                    "calcar_resorption_mm2"):
            assert abs(a[key] - b[key]) <= max(0.1 * max(a[key], b[key]), 0.2), (key, a["time"], a[key], b[key])
