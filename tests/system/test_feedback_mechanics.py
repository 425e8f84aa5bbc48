"""The feedback scheduler's mechanics on the coarse axisymmetric model.

The interface increments come from a simple analytic stand-in (growth under interface
compression, resorption under tension) so these tests exercise the scheduler — history,
resume, lock, stop statuses — fast; the real local models are used in
``test_feedback_real.py``. The runs draw no figures (``figures=False``: the history and the
summary are the same) except the one test that checks them.
"""

import json

import attrs
import numpy as np
import pytest

from hipstab.config.case import loads
from hipstab.support.errors import InputError
from hipstab.feedback import resume, run
from hipstab.feedback.history import History

BASE = """
[global]
model = "global_axisym"
mesh = "coarse"
implant_material = "steel"
[loads]
axial_N = {axial}
[interface]
interference_mm = {delta}
coulomb_f = {f}
initial_f_eff = {f0}
[[interface.segments]]
model = "screw"
initial_ingrowth_mm = 0.25
[remodeling]
s0_minus = {s0m}
s0_plus = {s0p}
[run]
max_iterations = {n}
min_scaled_jacobian = {jac}
"""


def make_case(axial=10000.0, delta=0.01, f=0.3, f0=1.0, s0m=0.00044, s0p=0.00132, n=4, jac=0.2):
    return loads(BASE.format(axial=axial, delta=delta, f=f, f0=f0, s0m=s0m, s0p=s0p, n=n, jac=jac))


def grow_or_resorb(g, h, sx, sy, m, dt, dt_max=None):
    rate = np.where(sy < 0, 2e-4, -2e-4) * np.clip(1 - m / 0.1, 0, 1) ** (sy < 0)
    return np.clip(h + rate * dt, 0.02, 0.48), 0


class Killed(Exception):
    pass


def killing_after(n_calls):
    calls = {"n": 0}

    def inc(*args):
        calls["n"] += 1
        if calls["n"] > n_calls:
            raise Killed()
        return grow_or_resorb(*args)

    return inc


def test_small_case_runs_to_a_stop(tmp_path):
    s = run(make_case(n=3), tmp_path / "r", increment=grow_or_resorb, quiet=True)
    assert s["status"] == "max_iterations" and s["iterations"] == 3
    for name in ("summary.json", "outline.png", "smax.png", "ingrowth.png", "history.png"):
        assert (tmp_path / "r" / name).exists(), name
    assert json.loads((tmp_path / "r" / "summary.json").read_text())["metrics"]["load_capacity_N"]["initial"] > 0


@pytest.mark.parametrize("rows_per_chunk", [1, 3, 10])
def test_resume_after_kill_equals_uninterrupted(tmp_path, monkeypatch, rows_per_chunk):
    """Also when the kill leaves a chunk half written (3 rows a chunk: the resumed run
    completes that chunk's file, replacing it with the committed rows kept)."""
    import hipstab.feedback.history as history_module

    monkeypatch.setattr(history_module, "ROWS_PER_CHUNK", rows_per_chunk)
    case = make_case(n=4)
    # λ* at every row: each bisection's bracket starts at the previous λ*, which a resumed
    # run reads back from the stored rows
    case = attrs.evolve(case, run=attrs.evolve(case.run, capacity_every=1))
    counter = killing_after(10**9)
    run(case, tmp_path / "full", increment=counter, quiet=True, figures=False)
    total = counter.__closure__[0].cell_contents["n"]
    with pytest.raises(Killed):
        run(case, tmp_path / "killed", increment=killing_after(total // 2), quiet=True, figures=False)
    part = History.open(tmp_path / "killed" / "history.zarr")
    assert 0 < part.n_committed < 4
    assert not (tmp_path / "killed" / "run.lock").exists()
    resume(tmp_path / "killed", increment=grow_or_resorb, quiet=True, figures=False)
    a = History.open(tmp_path / "full" / "history.zarr")
    b = History.open(tmp_path / "killed" / "history.zarr")
    assert a.n_committed == b.n_committed == 4
    for name in ("h", "f_eff", "s_max", "pressure_rest", "sigma_x"):
        assert a.site(name).tobytes() == b.site(name).tobytes(), name
    assert a.group["mesh_nodes"][:].tobytes() == b.group["mesh_nodes"][:].tobytes()
    lf = a.scalar("load_factor")
    assert np.isfinite(lf).all() and lf.tobytes() == b.scalar("load_factor").tobytes(), lf


def test_second_run_into_same_directory_is_refused(tmp_path):
    from hipstab.feedback.history import RunLock

    out = tmp_path / "r"
    with RunLock(out):  # a live run holds the directory
        with pytest.raises(InputError, match="another run"):
            run(make_case(n=1), out, increment=grow_or_resorb, quiet=True)
    assert not (out / "history.zarr").exists()


def test_existing_history_is_not_overwritten(tmp_path):
    """The same case again resumes (a finished run: its outputs written again, the history
    untouched); another case is refused, naming resume."""
    first = run(make_case(n=1), tmp_path / "r", increment=grow_or_resorb, quiet=True, figures=False)
    committed = (tmp_path / "r" / "history.zarr" / "committed" / "c" / "0").read_bytes()
    again = run(make_case(n=1), tmp_path / "r", increment=grow_or_resorb, quiet=True, figures=False)
    assert {k: v for k, v in again.items() if k != "timings"} == {
        k: v for k, v in first.items() if k != "timings"}
    assert (tmp_path / "r" / "history.zarr" / "committed" / "c" / "0").read_bytes() == committed
    with pytest.raises(InputError, match="resume"):
        run(make_case(n=2), tmp_path / "r", increment=grow_or_resorb, quiet=True)


def test_no_interference_no_friction_fails_mechanically(tmp_path):
    s = run(make_case(delta=0.0, f=0.0, f0=0.0), tmp_path / "r", increment=grow_or_resorb,
            quiet=True, figures=False)
    assert s["status"] == "failure" and s["iterations"] == 1
    assert s["reason"]


def test_everything_in_the_lazy_zone_stops_at_once(tmp_path):
    def still(g, h, sx, sy, m, dt, dt_max=None):
        return h.copy(), 0

    s = run(make_case(s0m=0.0, s0p=1.0), tmp_path / "r", increment=still, quiet=True, figures=False)
    assert s["status"] == "equilibrium" and s["iterations"] == 1


def test_distortion_stop(tmp_path):
    s = run(make_case(jac=1.0), tmp_path / "r", increment=grow_or_resorb, quiet=True, figures=False)
    assert s["status"] == "distortion" and s["iterations"] == 1


def test_mixed_segments_screw_bead_smooth(tmp_path):
    """A per-side segment table: each site gets its segment's model; smooth sites keep f."""
    from pathlib import Path

    from hipstab.config.case import load_case

    case = load_case(Path(__file__).resolve().parents[2] / "cases" / "examples" / "mixed_coating.toml")
    import attrs

    case = attrs.evolve(case, run=attrs.evolve(case.run, max_iterations=2))
    seen = set()

    def inc(g, h, sx, sy, m, dt, dt_max=None):
        seen.add(g)
        return grow_or_resorb(g, h, sx, sy, m, dt)

    s = run(case, tmp_path / "r", increment=inc, quiet=True, figures=False)
    assert s["iterations"] >= 1
    h = History.open(tmp_path / "r" / "history.zarr")
    group = np.asarray(h.attrs["site_group"])
    side = np.asarray(h.attrs["site_side"])
    sfrac = np.asarray(h.attrs["site_s"])
    assert seen == {0, 1}
    # proximal 38 %: screw medially, bead laterally; distal: smooth (-1)
    assert set(group[(side == "medial") & (sfrac < 0.37)]) == {group[(side == "medial") & (sfrac < 0.37)][0]}
    assert group[(side == "medial") & (sfrac < 0.37)][0] != group[(side == "lateral") & (sfrac < 0.37)][0]
    assert (group[sfrac > 0.39] == -1).all()
    f = h.site("f_eff")[-1]
    assert np.allclose(f[group == -1], 0.3)


def test_a_plugin_observer_sees_every_iteration(tmp_path):
    from hipstab.hookspecs import hookimpl
    from hipstab.registry import get_registry

    seen = []

    class Observer:
        @hookimpl
        def hipstab_iteration(self, state):
            seen.append((state.iteration, float(np.mean(state.sites["h"]))))

    pm = get_registry().pm
    obs = Observer()
    pm.register(obs)
    try:
        s = run(make_case(n=3), tmp_path / "r", increment=grow_or_resorb, quiet=True, figures=False)
    finally:
        pm.unregister(obs)
    assert [i for i, _ in seen] == [1, 2, 3] == list(range(1, s["iterations"] + 1))


def test_history_rows_in_order_and_a_failed_write_stops_the_run(tmp_path, monkeypatch):
    """Every row is committed by the end of a run, in order; a failed write stops the run with
    that error, the rows before it committed."""
    s = run(make_case(n=4), tmp_path / "ok", increment=grow_or_resorb, quiet=True, figures=False)
    h = History.open(tmp_path / "ok" / "history.zarr")
    assert h.n_committed == s["iterations"] == 4
    assert np.all(np.diff(h.scalar("time")) > 0)

    original, calls = History.write, {"n": 0}

    def failing(self, rec):
        calls["n"] += 1
        if calls["n"] == 3:
            raise OSError(28, "No space left on device")
        return original(self, rec)

    monkeypatch.setattr(History, "write", failing)
    with pytest.raises(OSError, match="No space"):
        run(make_case(n=6), tmp_path / "full", increment=grow_or_resorb, quiet=True, figures=False)
    assert History.open(tmp_path / "full" / "history.zarr").n_committed == 2
