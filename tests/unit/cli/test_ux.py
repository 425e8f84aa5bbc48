"""What a researcher sees: progress lines, the end-of-run summary, db list / db path."""

import io
import json
import re
import types

import numpy as np

from hipstab.cli.main import main
from hipstab.feedback.clamping import CLAMPED_WARN_SHARE, clamped_detail
from hipstab.feedback.outputs.describe import describe_summary
from hipstab.feedback.live import FeedbackProgress
from hipstab.support.progress import LineProgress, format_duration, is_terminal


def _rec(k, status="running", moving=(0.01, 0.0, 0.0)):
    return types.SimpleNamespace(iteration=k, time=10.0 * k, dt=10.0, status=status,
                                 state=types.SimpleNamespace(last_dh=np.array(moving)))


def test_plain_progress_prints_first_last_and_every_interval():
    buf = io.StringIO()
    assert not is_terminal(buf)
    obs = FeedbackProgress(total=50, stream=buf, interval=3600.0)
    for k in range(1, 6):
        obs.hipstab_iteration(state=_rec(k))
    obs.hipstab_iteration(state=_rec(6, "equilibrium", (0.0, 0.0, 0.0)))
    lines = buf.getvalue().splitlines()
    assert len(lines) == 2  # the first iteration and the stop, nothing in between
    assert lines[0].startswith("iteration 1/50  t = 10 T  Δt = 10 T  running  moving 1/3 sites")
    assert "s/iteration" in lines[0]
    assert "left" not in lines[0]  # no bound from the first iteration alone (see below)
    assert lines[1].startswith("iteration 6/50  t = 60 T") and "equilibrium" in lines[1]
    assert "left" not in lines[1]


class _Clock:
    def __init__(self):
        self.t = 1000.0

    def __call__(self):
        return self.t


def test_the_bound_of_the_time_left_leaves_out_the_first_iteration(monkeypatch):
    """The first iteration carries compilation and database builds (58 s against ≈ 1 s, on
    a fresh machine): no bound after it; from the second on, the mean of the iterations after
    the first times those left."""
    import hipstab.feedback.live as live

    clock = _Clock()
    monkeypatch.setattr(live.time, "monotonic", clock)
    buf = io.StringIO()
    obs = FeedbackProgress(total=60, stream=buf, interval=0.0)
    clock.t += 58.0
    obs.hipstab_iteration(state=_rec(1))
    clock.t += 1.0
    obs.hipstab_iteration(state=_rec(2))
    clock.t += 3.0
    obs.hipstab_iteration(state=_rec(3))
    first, second, third = buf.getvalue().splitlines()
    assert "left" not in first and "58 s/iteration" in first
    assert second.endswith("≤ 58s left")                   # 1 s × 58 iterations, not 29.5 s × 58
    assert third.endswith("≤ 1m54s left")                  # (1 + 3) / 2 s × 57
    resumed = FeedbackProgress(total=60, start=10, stream=io.StringIO(), interval=0.0)
    clock.t += 40.0
    resumed.hipstab_iteration(state=_rec(11))              # a resume's first iteration, too
    assert resumed.fields(_rec(11))["left_s"] != resumed.fields(_rec(11))["left_s"]  # NaN


def test_quiet_progress_prints_nothing_and_resume_counts_from_the_start():
    buf = io.StringIO()
    obs = FeedbackProgress(total=10, stream=buf, quiet=True)
    obs.hipstab_iteration(state=_rec(1))
    assert buf.getvalue() == ""
    buf = io.StringIO()
    obs = FeedbackProgress(total=10, start=4, stream=buf, interval=0.0)
    obs.hipstab_iteration(state=_rec(5))
    assert obs.fields(_rec(5))["s_per_iteration"] > 0
    assert buf.getvalue().startswith("iteration 5/10")


def test_line_progress_and_durations():
    buf = io.StringIO()
    with LineProgress(stream=buf, interval=3600.0) as p:
        t = p.add_task("screw database", total=4)
        for _ in range(4):
            p.advance(t)
    lines = buf.getvalue().splitlines()
    # no estimate from the first item alone (it carries compilation and start-up)
    assert lines[0] == "screw database: 1/4 (25%)" and lines[-1] == "screw database: 4/4 (100%)"
    assert len(lines) == 2
    buf = io.StringIO()
    clock = iter([0.0, 100.0, 110.0])   # start, a slow first item, then 10 s for the next
    p = LineProgress(stream=buf, interval=0.0)
    import hipstab.support.progress as progress
    real = progress.time.monotonic
    progress.time.monotonic = lambda: next(clock)
    try:
        t = p.add_task("screw database", total=4)
        p.advance(t)
        p.advance(t)
    finally:
        progress.time.monotonic = real
    first, second = buf.getvalue().splitlines()
    assert first == "screw database: 1/4 (25%)"
    assert second == "screw database: 2/4 (50%), ETA 20s"    # 2 items left at the later pace
    assert format_duration(75) == "1m15s" and format_duration(3.21) == "3.2s"
    assert format_duration(float("nan")) == "?"


class _FakeHistory:
    def __init__(self, sx, clamped, group=(0, 0, -1)):
        self.sx = np.asarray(sx, float)
        self.n_committed = len(self.sx)
        self.attrs = {"site_group": list(group)}
        self._clamped = np.asarray(clamped, float)

    def scalar(self, name):
        return self._clamped

    def statuses(self):
        return ["running"] * self.n_committed

    def site(self, name):
        if name == "sigma_x":
            return self.sx
        return np.zeros_like(self.sx)


def test_clamped_detail_counts_share_sites_and_distance_and_warns_above_the_share():
    # 2 iterations × 2 coated sites = 4 lookups; one site 5 MPa beyond the grid (the smooth
    # third site is far outside but never looked up)
    h = _FakeHistory([[35.0, 0.0, 99.0], [10.0, 0.0, 99.0]], clamped=[1, 0])
    d = clamped_detail(h)
    assert (d["count"], d["lookups"], d["sites"]) == (1, 4, 1)
    assert d["share"] == 0.25 > CLAMPED_WARN_SHARE and d["max_outside_MPa"] == 5.0
    assert "outside the database grid" in d["warning"]
    quiet = clamped_detail(_FakeHistory([[1.0, 0.0, 0.0]] * 40, clamped=[0] * 40))
    assert quiet["warning"] == "" and quiet["share"] == 0.0


def test_clamped_detail_judges_the_stresses_the_lookups_were_given():
    # site 0 is an interface end: its nodal 35 MPa is singular and its lookups take site 1's
    # 10 MPa (the end-zone map), so nothing was clamped and no site is reported outside
    h = _FakeHistory([[35.0, 10.0, 0.0], [33.0, 12.0, 0.0]], clamped=[0, 0])
    end_map = (np.array([0]), np.array([1]), np.array([1]), np.array([0.0]))
    d = clamped_detail(h, end_map=end_map)
    assert (d["count"], d["sites"], d["max_outside_MPa"]) == (0, 0, 0.0)
    assert clamped_detail(h)["sites"] == 1  # the nodal values: the contradiction of before
    text = describe_summary({"status": "equilibrium", "reason": "", "iterations": 2, "time": 1.0,
                             "clamped_lookups_detail": d})
    line = next(x for x in text.splitlines() if x.startswith("clamped"))
    assert "none of the 4 ingrowth lookups" in line and "site" not in line


def test_summary_text_names_status_metrics_clamping_outputs_and_databases(tmp_path):
    (tmp_path / "summary.json").write_text("{}")
    summary = {"status": "equilibrium", "reason": "every site in the lazy zone or stopped",
               "iterations": 12, "time": 345.6, "time_unit": "T = …",
               "metrics": {"calcar_resorption_mm2": 1.5, "lateral_corner_resorption_mm2": 0.2,
                           "interface_resorbed_length_mm": {"medial": 3.0, "lateral": 0.0},
                           "periosteal_hump_mm": {"medial": 0.01, "lateral": 0.0},
                           "load_capacity_N": {"initial": 1000.0, "last": 800.0}},
               "clamped_lookups_detail": {"count": 30, "lookups": 300, "share": 0.1, "sites": 2,
                                          "max_outside_MPa": 4.0, "grid_MPa": [-30, 30],
                                          "warning": "too many"},
               "timings": {"total": 12.0},
               "databases": [{"plugin": "screw", "wall": "roller", "step_MPa": 1.0,
                              "segments": [0], "path": "/cache/screw.zarr"}]}
    text = describe_summary(summary, tmp_path)
    assert text.splitlines()[0] == "status      equilibrium: every site in the lazy zone or stopped"
    assert "remodeling time 345.6 T" in text and "calcar 1.5 mm²" in text
    assert "30 of 300 ingrowth lookups (10.0%) at 2 sites" in text and "warning     too many" in text
    assert "summary.json" in text and "/cache/screw.zarr" in text and "1000 N initial → 800 N" in text


def test_db_list_and_db_path(tmp_path, monkeypatch, capsys):
    monkeypatch.setenv("HIPSTAB_CACHE", str(tmp_path / "cache"))
    assert main(["db", "list"]) == 0
    assert capsys.readouterr().out.startswith("no databases in ")
    (tmp_path / "cache" / "junk.zarr").mkdir(parents=True)
    assert main(["db", "list", "--json"]) == 0
    entries = json.loads(capsys.readouterr().out)
    assert entries[0]["complete"] is False and entries[0]["problem"]
    from pathlib import Path

    case = Path(__file__).resolve().parents[3] / "cases" / "examples" / "mixed_coating.toml"
    assert main(["db", "path", str(case), "--json"]) == 0
    paths = json.loads(capsys.readouterr().out)
    assert [(p["plugin"], p["segments"], p["state"]) for p in paths] == \
        [("screw", [0], "missing"), ("bead", [1], "missing")]
    assert all(p["path"].startswith(str(tmp_path / "cache")) for p in paths)
    assert paths[0]["build"].startswith("hipstab db build screw --step 1 --wall roller --out ")
    assert main(["db", "path", str(case), "--local", "direct"]) == 0
    assert "uses no database" in capsys.readouterr().out
    assert main(["db", "path", str(tmp_path / "nope.toml")]) == 2


def test_database_arrays_carry_units(tmp_path):
    import zarr

    from hipstab.database.grid import StressGrid, TimeGrid
    from hipstab.database.store import create_store
    from hipstab.config.units import DATABASE_UNITS

    create_store(tmp_path / "db.zarr", {"plugin": "x"}, StressGrid(step=30.0), TimeGrid(),
                 (0.02, 0.48), 8)
    g = zarr.open_group(str(tmp_path / "db.zarr"), mode="r")
    assert {name: g[name].attrs["unit"] for name in DATABASE_UNITS} == DATABASE_UNITS
    assert g["t"].attrs["unit"] == "T" and g["sigma_x"].attrs["unit"] == "MPa"


def test_db_list_shows_what_differs_from_the_defaults():
    from hipstab.database.listing import _changed_parameters, _changed_settings

    a = {"law": {"s0_minus": 0.0005, "rate_K": 1.0}, "material": {"E_MPa": 18000.0},
         "settings": {"plan": "fine", "max_steps": 400, "law": {}}}
    assert _changed_settings(a) == {"s0_minus": 0.0005, "plan": "fine"}
    assert _changed_parameters("screw", {"tooth_height_mm": 0.5, "block_height_mm": 2.0}) == \
        {"block_height_mm": 2.0}


def test_summary_text_keeps_each_gruen_zone_with_its_value_and_lists_the_time_parts():
    zones = {str(z): v for z, v in zip(range(1, 8), (-4.1, -0.0018, -0.0011, -2.6e-05, -3.5e-08,
                                                      -0.00044, -3.6))}
    summary = {"status": "max_iterations", "reason": "", "iterations": 60, "time": 1903.0,
               "metrics": {"bone_area_change_mm2_by_gruen_zone": zones},
               "timings": {"setup": 1.0, "database": 30.0, "compilation": 20.0, "global": 5.0,
                           "local": 0.1, "capacity": 2.0, "outputs": 1.0, "plots": 2.0,
                           "other": 0.0, "total": 61.1}}
    lines = describe_summary(summary).splitlines()
    gruen = [x for x in lines if x.startswith("Gruen zones")]
    assert gruen and not any(re.search(r"\b[1-7]:$", x.rstrip()) for x in lines)
    text = " ".join(x.strip() for x in lines)
    assert all(f"{z}: {v:+.2g}" in text for z, v in zones.items())
    assert "\u00a0" not in text
    assert "database 30 s, compilation 20 s" in text and "total 61.1 s" in text
    assert "other" not in text  # a part under 1 ms is left out


class _Tty(io.StringIO):
    def isatty(self):
        return True


def test_terminal_progress_bar_fits_80_columns_uncut(monkeypatch):
    monkeypatch.setenv("COLUMNS", "80")
    monkeypatch.setenv("TERM", "xterm")
    buf = _Tty()
    import hipstab.feedback.live as live

    clock = _Clock()
    monkeypatch.setattr(live.time, "monotonic", clock)
    obs = FeedbackProgress(total=200, stream=buf)
    for k in (1, 2):   # 73 s per iteration: "≤ 4h01m" left after the second
        rec = _rec(k, moving=np.full(142, 0.01))
        rec.time, rec.dt = 21.57, 21.57
        clock.t += 73.0
        obs.hipstab_iteration(state=rec)
    obs.close()
    shown = re.sub(r"\x1b\[[0-9;?]*[A-Za-z]", "", buf.getvalue()).splitlines()
    line = [x for x in shown if x.strip()][-1].rstrip()
    assert len(line) <= 80 and "…" not in line
    assert line.startswith("iteration   2/200")
    assert re.search(r"t 21.57 T, Δt 21.6 T, 142/142 moving, 73 s/it, ≤ 4h0\dm$", line)
