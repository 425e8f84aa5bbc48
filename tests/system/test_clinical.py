"""Calendar time and the per-zone read-out of a short side-plate run, and ``hipstab calibrate``
end to end: the fit recovers a months_per_T from data made by the model's own run.

The runs take their ingrowth increments from a closed form (no database), 6 iterations on
the coarse mesh; the bone outline moves by the real remodeling law of the global model."""

import json

import numpy as np
import pytest

from hipstab.cli.main import main
from hipstab.clinical.calibrate import predict
from hipstab.clinical.workflow import calibrate, model_series
from hipstab.config.case import load_case, loads
from hipstab.feedback import run
from hipstab.feedback.history import History
from hipstab.support.errors import InputError

CASE = """title = "coarse short side plate"
[global]
model = "global_sideplate"
mesh = "coarse"
[loads]
moment_Nmm = 80000.0
axial_N = 0.0
[interface]
interference_mm = 0.01
[[interface.segments]]
side = "both"
model = "screw"
initial_ingrowth_mm = 0.48
{remodeling}
[run]
max_iterations = 6
capacity_every = -1
report_times = [40.0, 1e6]
{run}
"""
MONTHS_PER_T = 0.125


def grow_or_resorb(g, h, sx, sy, m, dt, dt_max=None):
    return np.clip(h + np.where(sy < 0, 2e-4, -2e-4) * dt, 0.02, 0.48), 0


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    base = tmp_path_factory.mktemp("clinical")
    plain = base / "plain.toml"
    plain.write_text(CASE.format(remodeling="", run=""))
    months = base / "months.toml"
    months.write_text(CASE.format(remodeling=f"[remodeling]\nmonths_per_T = {MONTHS_PER_T}",
                                  run="report_times_months = [3.0, 1e5]"))
    for path in (plain, months):
        run(load_case(path), base / path.stem, quiet=True, increment=grow_or_resorb)
    return base


def test_without_months_time_stays_in_T_and_says_so(runs):
    s = json.loads((runs / "plain" / "summary.json").read_text())
    assert "time_months" not in s and "at_months" not in s["metrics"]
    assert "no calendar time ([remodeling] months_per_T absent)" in s["time_unit"]
    assert "scalars/time_months" not in History.open(runs / "plain" / "history.zarr").group
    assert "time_months" not in s["metrics"]["at_times"]["40"]


def test_per_zone_percent_in_summary_at_times_and_series(runs):
    m = json.loads((runs / "plain" / "summary.json").read_text())["metrics"]
    pct, area = m["bone_change_pct_by_gruen_zone"], m["bone_area_change_mm2_by_gruen_zone"]
    assert set(pct) == set(area) == {str(z) for z in range(1, 8)}
    for z, v in pct.items():  # same sign as the area change, bounded below by −100 %
        assert v >= -100.0 and np.sign(v) == np.sign(area[z])
    assert min(pct.values()) < 0  # the calcar and the lateral corner resorb
    series = m["bone_change_pct_by_gruen_zone_series"]
    assert series["iteration"] == list(range(1, 7)) and len(series["time"]) == 6
    assert {z: series[z][-1] for z in pct} == pytest.approx(pct, rel=1e-12, abs=1e-15)
    row = m["at_times"]["40"]
    assert row["reached"] and set(row["bone_change_pct_by_gruen_zone"]) == set(pct)
    t = np.array(series["time"])
    assert row["bone_change_pct_by_gruen_zone"]["7"] == pytest.approx(np.interp(40.0, np.r_[0, t], np.r_[0, series["7"]]))
    assert m["at_times"]["1e+06"] == {"reached": False}
    from matplotlib.image import imread

    assert imread(runs / "plain" / "gruen.png")[..., :3].std() > 0.05


def test_with_months_every_output_has_calendar_time(runs):
    s = json.loads((runs / "months" / "summary.json").read_text())
    h = History.open(runs / "months" / "history.zarr")
    assert np.array_equal(h.scalar("time_months"), h.scalar("time") * MONTHS_PER_T)
    assert h.group["scalars/time_months"].attrs["unit"].startswith("months")
    assert s["time_months"] == pytest.approx(s["time"] * MONTHS_PER_T)
    assert "1 T = 0.125 months" in s["time_unit"]
    m = s["metrics"]
    assert m["at_times"]["40"]["time_months"] == pytest.approx(5.0)
    at = m["at_months"]["3"]
    assert at["time"] == pytest.approx(24.0) and at["reached"] and "bone_change_pct_by_gruen_zone" in at
    assert m["at_months"]["100000"] == {"time": 1e5 / MONTHS_PER_T, "reached": False, "time_months": 1e5}
    assert m["bone_change_pct_by_gruen_zone_series"]["time_months"] == pytest.approx(
        np.array(m["bone_change_pct_by_gruen_zone_series"]["time"]) * MONTHS_PER_T)
    from hipstab.feedback.outputs.describe import describe_summary

    text = describe_summary(s)
    assert f"= {s['time_months']:.4g} months" in text and "Gruen zones bone change [% of the zone's" in text
    # months_per_T changes no remodeling step
    plain = json.loads((runs / "plain" / "summary.json").read_text())["metrics"]
    assert m["bone_change_pct_by_gruen_zone"] == plain["bone_change_pct_by_gruen_zone"]


def test_report_times_months_need_months_per_T():
    with pytest.raises(InputError, match="run.report_times_months: needs \\[remodeling\\] months_per_T"):
        loads(CASE.format(remodeling="", run="report_times_months = [3.0]"))


def _synthetic_cohort(path, run_dir, c_true):
    time, pct, _ = model_series(run_dir)
    months = np.array([0.3, 0.6, 0.95]) * time[-1] * c_true
    zones = np.repeat([1, 7], len(months))
    m = np.tile(months, 2)
    y = predict(time, pct, c_true, zones, m)
    rows = [f"{z},{float(mo)!r},{float(v)!r},0.05,1,the model itself" for z, mo, v in zip(zones, m, y)]
    path.write_text("# made by the model's own run\nzone,months,pct,sd,n,source\n" + "\n".join(rows) + "\n")


def test_calibrate_cli_recovers_a_known_months_per_T(runs, tmp_path, capsys):
    c_true = 0.37
    _synthetic_cohort(tmp_path / "cohort.csv", runs / "plain", c_true)
    out = tmp_path / "cal"
    assert main(["calibrate", str(runs / "plain.toml"), "--data", str(tmp_path / "cohort.csv"),
                 "--out", str(out), "--run", str(runs / "plain")]) == 0
    text = capsys.readouterr().out
    assert text.startswith("months_per_T = 0.37 months/T") and "zone 7 at" in text
    cal = json.loads((out / "calibration.json").read_text())
    f = cal["months_per_T"]
    assert f["value"] == pytest.approx(c_true, rel=1e-6)
    assert f["ci_low"] < c_true < f["ci_high"]
    assert all(abs(r["residual_pct"]) < 1e-6 for r in cal["residuals"])
    assert load_case(out / "case.toml").remodeling.months_per_T == pytest.approx(c_true, rel=1e-6)
    # zone 7 alone: the same value, the zone-1 points listed as not fitted
    assert main(["calibrate", str(runs / "plain.toml"), "--data", str(tmp_path / "cohort.csv"),
                 "--out", str(out), "--run", str(runs / "plain"), "--zone", "7", "--json"]) == 0
    cal = json.loads(capsys.readouterr().out)
    assert cal["fitted_zones"] == [7] and cal["months_per_T"]["value"] == pytest.approx(c_true, rel=1e-6)
    assert {r["zone"]: r["fitted"] for r in cal["residuals"]} == {1: False, 7: True}


def test_calibrate_runs_the_case_once_and_refuses_another_run(runs, tmp_path, capsys):
    _synthetic_cohort(tmp_path / "cohort.csv", runs / "plain", 0.2)
    res = calibrate(runs / "plain.toml", tmp_path / "cohort.csv", tmp_path / "cal", increment=grow_or_resorb,
                    quiet=True)
    assert res["run"] == str(tmp_path / "cal" / "run") and (tmp_path / "cal" / "run" / "summary.json").exists()
    assert res["months_per_T"]["value"] == pytest.approx(0.2, rel=1e-6)  # the same model, run again
    other = tmp_path / "other.toml"
    other.write_text(CASE.format(remodeling="", run="").replace("interference_mm = 0.01", "interference_mm = 0.02"))
    assert main(["calibrate", str(other), "--data", str(tmp_path / "cohort.csv"), "--out",
                 str(tmp_path / "x"), "--run", str(runs / "plain")]) == 2
    err = capsys.readouterr().err
    assert "made from another case (differs in interface.interference_mm)" in err
    assert not (tmp_path / "x").exists()
    bad = tmp_path / "bad.csv"
    bad.write_text("zone,months,pct,sd,n,source\n9,3,-1,,,x\n")
    assert main(["calibrate", str(runs / "plain.toml"), "--data", str(bad), "--out", str(tmp_path / "y"),
                 "--run", str(runs / "plain")]) == 2
    assert capsys.readouterr().err.strip().endswith(f"{bad}: row 2: zone: must lie in [1, 7], got 9")


def test_metrics_at_and_sweep_csv_have_the_per_cent_change_per_zone(runs):
    """metrics_at gives the per-zone per-cent change at any time, equal to summary.json's
    at_times rows; sweep.csv has one column per zone at each report time and no list cells."""
    import csv
    import io

    from hipstab.feedback.outputs.summary import metrics_at, outcomes_at
    from hipstab.runs.sweep import SweepCase, sweep_table

    s = json.loads((runs / "plain" / "summary.json").read_text())
    m = s["metrics"]
    row40, end = metrics_at(runs / "plain", [40.0, s["time"]])
    assert row40["bone_change_pct_by_gruen_zone"] == pytest.approx(m["at_times"]["40"]["bone_change_pct_by_gruen_zone"])
    assert end["bone_change_pct_by_gruen_zone"] == pytest.approx(m["bone_change_pct_by_gruen_zone"])
    assert metrics_at(runs / "plain", [2 * s["time"]]) == [{"time": 2 * s["time"], "reached": False}]
    assert outcomes_at(runs / "plain", [40.0])[0]["bone_change_pct_by_gruen_zone"] == row40["bone_change_pct_by_gruen_zone"]
    text = sweep_table({}, [SweepCase("case000", (("interface.interference_mm", 0.01),), None, None)], [s])
    (row,) = list(csv.DictReader(io.StringIO(text)))
    for z, v in m["at_times"]["40"]["bone_change_pct_by_gruen_zone"].items():
        assert float(row[f"at_times.40.bone_change_pct_by_gruen_zone.{z}"]) == pytest.approx(v)
    assert set(m["at_times"]["40"]["bone_change_pct_by_gruen_zone"]) == set("1234567")
    assert not any(k.startswith("bone_change_pct_by_gruen_zone_series") for k in row)
    assert not any(v.startswith("[") for v in row.values())



def test_calibrate_fits_K_with_months_per_T_from_the_models_own_data(tmp_path, capsys):
    """--fit months_per_T,K: runs at K = 0.6, 1 and 2 recover the K = 1.4 and months_per_T of
    data made by the model's own run at K = 1.4, each inside its interval. The closed-form
    interface increments do not scale with K (they set the step), so here K changes how much
    the outline moves per T and not only when: both are determined."""
    k_true, c_true = 1.4, 0.3
    text = CASE.format(remodeling="", run="").replace("max_iterations = 6", "max_iterations = 4")
    case_path = tmp_path / "case.toml"
    case_path.write_text(text)
    truth = tmp_path / "truth"
    run(loads(text + f"\n[remodeling]\nrate_K = {k_true}\n"), truth, quiet=True, increment=grow_or_resorb)
    _synthetic_cohort(tmp_path / "cohort.csv", truth, c_true)
    out = tmp_path / "cal"
    res = calibrate(case_path, tmp_path / "cohort.csv", out, fit="months_per_T,K", grid=[0.6, 1.0, 2.0],
                    increment=grow_or_resorb, quiet=True)
    k, c = res["rate_K"], res["months_per_T"]
    assert [p["value"] for p in k["profile"]] == [0.6, 1.0, 2.0] and len(res["grid_runs"]) == 3
    assert k["ci_low"] < k_true < k["ci_high"] and k["value"] == pytest.approx(k_true, rel=0.1)
    assert k["identifiable"] and c["value"] == pytest.approx(c_true, rel=0.1)
    assert c["ci_low"] < c_true < c["ci_high"]
    calibrated = load_case(out / "case.toml").remodeling
    assert calibrated.rate_K == k["value"] and calibrated.months_per_T == c["value"]
    # the command reads the same grid runs back (nothing re-run) and prints the profile
    assert main(["calibrate", str(case_path), "--data", str(tmp_path / "cohort.csv"), "--out", str(out),
                 "--fit", "months_per_T,K", "--grid", "0.6,1,2"]) == 0
    printed = capsys.readouterr().out
    assert f"rate_K = {k['value']:.4g}, 95 % interval" in printed and "profile (value: months_per_T, chi2)" in printed
    assert json.loads((out / "calibration.json").read_text())["rate_K"] == k
    assert main(["calibrate", str(case_path), "--data", str(tmp_path / "cohort.csv"), "--out", str(out),
                 "--fit", "months_per_T,E"]) == 2
    assert "--fit: cannot fit 'E'" in capsys.readouterr().err
