"""``hipstab ensemble`` end to end on a smooth axisymmetric stem (no ingrowth database: a
member costs one to three global analyses): a known P(failure), a member re-run alone, the
report of an ensemble directory, kill -9 of the command and of a dask worker."""

import json
import os
import signal
import subprocess
import sys
import time

import numpy as np
import pytest

import hipstab
from hipstab.feedback import run
from hipstab.runs.ensemble import run_ensemble

BASE = """
title = "smooth axisymmetric stem under an axial load"
[global]
model = "global_axisym"
mesh = "coarse"
implant_material = "steel"
[loads]
axial_N = 3000.0
[interface]
interference_mm = 0.01
coulomb_f = 0.3
[[interface.segments]]
model = "smooth"
[run]
max_iterations = {iterations}
"""

LOW, HIGH = 0.001, 0.006

TOY = f"""
base = "toy.toml"
[sample]
method = "sobol"
n = 16
seed = 5
[distributions]
"interface.interference_mm" = {{ dist = "uniform", low = {LOW}, high = {HIGH} }}
[members]
capacity_every = -1
"""

REMODEL = """
base = "remodel.toml"
[sample]
method = "random"
n = 4
seed = 2
[distributions]
"interface.interference_mm" = { dist = "uniform", low = 0.008, high = 0.02 }
"materials.bone.E_MPa" = { dist = "normal", mean = 18000, sd = 2000 }
"""


@pytest.fixture(scope="module")
def files(tmp_path_factory):
    d = tmp_path_factory.mktemp("ensemble")
    (d / "toy.toml").write_text(BASE.format(iterations=1))
    (d / "remodel.toml").write_text(BASE.format(iterations=3))
    (d / "toy_ensemble.toml").write_text(TOY)
    (d / "remodel_ensemble.toml").write_text(REMODEL)
    return d


@pytest.fixture(scope="module")
def remodel(files):
    """The uninterrupted 4-member ensemble of 3-iteration runs (serial)."""
    out = files / "remodel_out"
    return out, run_ensemble(files / "remodel_ensemble.toml", out, workers=0, quiet=True)


def _holds(case, delta):
    return bool(hipstab.analyze(hipstab.override(case, {"interface.interference_mm": delta})).equilibrium)


def test_toy_ensemble_gives_the_known_failure_probability_within_its_interval(files):
    """The stem slips off (a mechanical failure) iff the interference is below δ*, found by
    bisection with single analyses; δ ~ U(LOW, HIGH) so P(failure) = (δ* − LOW)/(HIGH − LOW)."""
    case = hipstab.load_case(files / "toy.toml")
    lo, hi = LOW, HIGH
    assert not _holds(case, lo) and _holds(case, hi)
    for _ in range(12):
        mid = 0.5 * (lo + hi)
        lo, hi = (lo, mid) if _holds(case, mid) else (mid, hi)
    p_true = (0.5 * (lo + hi) - LOW) / (HIGH - LOW)
    result = run_ensemble(files / "toy_ensemble.toml", files / "toy_out", workers=0, quiet=True)
    p = result["p_failure"]
    assert result["n_members"] == 16 and result["outcomes"]["counts"]["numerical"] == 0
    assert p["ci_low"][-1] <= p_true <= p["ci_high"][-1]
    # 16 scrambled Sobol' points put one in each sixteenth of the range
    assert abs(p["p"][-1] - p_true) <= 1 / 16
    for m in result["members"]:
        failed = m["inputs"]["interface.interference_mm"] < lo
        assert (m["outcome"] == "failure") == failed or abs(m["inputs"]["interface.interference_mm"] - lo) < 1e-5


def test_a_member_rerun_alone_gives_its_ensemble_result(files, remodel):
    out, result = remodel
    assert [m["name"] for m in result["members"]] == ["000", "001", "002", "003"]
    # `hipstab run members/003/case.toml` in a process of its own …
    r = subprocess.run([sys.executable, "-m", "hipstab.cli.main", "run",
                        str(out / "members" / "003" / "case.toml"), "--out", str(files / "alone3"),
                        "--quiet", "--json"], capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    alone = {"003": json.loads(r.stdout)}
    # … and member 000 through the Python run
    alone["000"] = run(hipstab.load_case(out / "members" / "000" / "case.toml"), files / "alone0",
                       quiet=True)
    for name, summary in alone.items():
        member = next(m for m in result["members"] if m["name"] == name)
        assert summary["metrics"] == member["metrics"] and summary["status"] == member["status"]
        assert summary["iterations"] == member["iterations"] == 3
    # the ensemble's own outputs: per-member series on the grid, no member figures
    import zarr

    z = zarr.open_group(str(out / "ensemble.zarr"), mode="r")
    calcar = np.asarray(z["series/calcar_resorption_mm2"])
    assert calcar.shape == (4, len(result["times"]))
    assert np.allclose(np.asarray(z["inputs/interface.interference_mm"]),
                       [m["inputs"]["interface.interference_mm"] for m in result["members"]])
    assert not list((out / "members" / "000").glob("*.png")) and not (out / "members" / "000" / "vtu").exists()
    assert (out / "fan_charts.png").is_file() and (out / "p_failure.png").is_file()


def test_report_of_an_ensemble_directory_rewrites_the_same_ensemble_json(remodel):
    out, result = remodel
    before = (out / "ensemble.json").read_text()
    (out / "ensemble.json").unlink()
    (out / "p_failure.png").unlink()
    r = subprocess.run([sys.executable, "-m", "hipstab.cli.main", "report", str(out)],
                       capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    assert "4 members" in r.stdout
    assert (out / "ensemble.json").read_text() == before and (out / "p_failure.png").is_file()
    assert json.loads(before) == result


def _cli(*args):
    return [sys.executable, "-m", "hipstab.cli.main", "ensemble", *map(str, args), "--quiet"]


def _wait_for(predicate, proc, timeout=240.0):
    t0 = time.monotonic()
    while not predicate():
        assert proc.poll() is None, "the ensemble finished before the kill"
        assert time.monotonic() - t0 < timeout
        time.sleep(0.05)


def test_kill_9_of_the_command_then_rerun_equals_an_uninterrupted_ensemble(files, remodel):
    _, result = remodel
    out = files / "killed"
    proc = subprocess.Popen(_cli(files / "remodel_ensemble.toml", "--out", out, "--workers", 0),
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    # killed while member 001 runs: 000 finished, 001 has a history, 002 and 003 not started
    _wait_for(lambda: (out / "members" / "001" / "history.zarr").exists(), proc)
    os.kill(proc.pid, signal.SIGKILL)
    proc.wait()
    assert (out / "members" / "000" / "summary.json").is_file()
    assert not (out / "ensemble.json").exists()
    r = subprocess.run(_cli(files / "remodel_ensemble.toml", "--out", out, "--workers", 0),
                       capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stderr
    assert json.loads((out / "ensemble.json").read_text()) == result


@pytest.mark.slow
def test_kill_9_of_a_dask_worker_the_ensemble_finishes_the_same(files, remodel):
    import psutil

    _, result = remodel
    out = files / "worker_killed"
    proc = subprocess.Popen(_cli(files / "remodel_ensemble.toml", "--out", out, "--workers", 2),
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    _wait_for(lambda: any((out / "members" / n / "history.zarr").exists() for n in ("000", "001")),
              proc)
    # the workers are the command's children that multiprocessing spawned (their nannies
    # live in the command's own process)
    workers = [c for c in psutil.Process(proc.pid).children()
               if "spawn_main" in " ".join(c.cmdline())]
    assert workers
    workers[0].kill()
    _, err = proc.communicate(timeout=600)
    assert proc.returncode == 0, err
    assert json.loads((out / "ensemble.json").read_text()) == result


def test_paired_comparison_a_doubled_load_never_beats_the_base(files):
    """B = the base under twice the axial load, on the same interferences: a pair where A
    slips off has B slip off too, so B is never better on failure."""
    (files / "paired.toml").write_text(TOY.replace("n = 16", "n = 8") + (
        '[compare]\nlabels = ["3000 N", "6000 N"]\noverrides = { "loads.axial_N" = 6000.0 }\n'))
    out = files / "paired_out"
    result = run_ensemble(files / "paired.toml", out, workers=0, quiet=True)
    comp = result["compare"]
    a = [m["outcome"] == "failure" for m in result["members"]]
    b = [m["outcome"] == "failure" for m in comp["members"]]
    assert all(fb for fa, fb in zip(a, b) if fa) and sum(b) > sum(a)
    assert comp["paired"]["failed"]["p_b_better"] == 0.0
    assert comp["paired"]["failed"]["p_b_higher"] == (sum(b) - sum(a)) / 8
    assert [m["inputs"] for m in comp["members"]] == [m["inputs"] for m in result["members"]]
    assert (out / "compare" / "000" / "case.toml").is_file() and (out / "compare.png").is_file()


def test_saltelli_ensemble_gives_sobol_indices(files):
    text = TOY.replace('method = "sobol"\nn = 16', 'method = "saltelli"\nn = 4').replace(
        "[members]", '"interface.coulomb_f" = { dist = "uniform", low = 0.2, high = 0.4 }\n[members]')
    (files / "saltelli.toml").write_text(text)
    result = run_ensemble(files / "saltelli.toml", files / "saltelli_out", workers=0, quiet=True)
    assert result["n_members"] == 4 * (2 + 2)
    failed = result["sobol"]["outputs"]["failed"]
    assert failed["names"] == ["interface.interference_mm", "interface.coulomb_f"]
    assert all(len(failed[k]) == 2 for k in ("S1", "S1_conf", "ST", "ST_conf"))
    assert (files / "saltelli_out" / "sobol.png").is_file()
