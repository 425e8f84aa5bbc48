"""``hipstab sweep``: the parameter grid, its checks, serial and dask runs, re-running.

The cases are two iterations of the coarse axisymmetric model with a 10 MPa screw
database (built once into the test session's temporary cache), so a whole sweep takes seconds.
"""

import csv
import json
import os

import pytest

from hipstab.support.errors import InputError
from hipstab.runs.sweep import load_sweep, run_sweep

BASE = """
title = "sweep test base"
[global]
model = "global_axisym"
mesh = "coarse"
implant_material = "steel"
[loads]
axial_N = 10000.0
[interface]
interference_mm = 0.01
[[interface.segments]]
model = "screw"
initial_ingrowth_mm = 0.25
[run]
max_iterations = 2
database_step_MPa = 10.0
"""

SWEEP = """
title = "material x start"
base = "base.toml"
[parameters]
"global.implant_material" = ["steel", "titanium"]
"interface.segments.0.initial_ingrowth_mm" = [0.1, 0.4]
"""


@pytest.fixture(scope="module")
def cache(shared_db_cache):
    """The test session's database cache (tests/conftest.py): the 10 MPa screw database is
    built once."""
    with pytest.MonkeyPatch.context() as mp:
        mp.setenv("HIPSTAB_CACHE", str(shared_db_cache))
        yield


@pytest.fixture
def files(tmp_path, cache):
    (tmp_path / "base.toml").write_text(BASE)
    (tmp_path / "sweep.toml").write_text(SWEEP)
    return tmp_path


def _rows(path):
    with open(path, newline="") as fh:
        return list(csv.DictReader(fh))


def test_grid_is_the_product_in_file_order(files):
    settings, cases = load_sweep(files / "sweep.toml")
    assert [c.name for c in cases] == ["case000", "case001", "case002", "case003"]
    assert [dict(c.values) for c in cases] == [
        {"global.implant_material": m, "interface.segments.0.initial_ingrowth_mm": h}
        for m in ("steel", "titanium") for h in (0.1, 0.4)]
    assert cases[3].case.global_.implant_material == "titanium"
    assert cases[3].case.interface.segments[0].initial_ingrowth_mm == 0.4
    assert settings["keys"] == ["global.implant_material", "interface.segments.0.initial_ingrowth_mm"]


@pytest.mark.parametrize("text, field, words", [
    ('base = "base.toml"\nbogus = 1\n[parameters]\n"run.max_iterations" = [1]', "bogus", "unknown key"),
    ('[parameters]\n"run.max_iterations" = [1]', "base", "required"),
    ('base = "nowhere.toml"\n[parameters]\n"run.max_iterations" = [1]', "base", "not found"),
    ('base = "."\n[parameters]\n"run.max_iterations" = [1]', "base", "is a directory"),
    ('base = "../../nowhere/case.toml"\n[parameters]\n"run.max_iterations" = [1]', "base", "not found"),
    ('base = 3\n[parameters]\n"run.max_iterations" = [1]', "base", "string path"),
    ('base = "base.toml"\n[parameters]\n"run.max_iterations" = 3', "parameters.run.max_iterations", "list"),
    ('base = "base.toml"\n[parameters]\n"run.max_iterations" = []', "parameters.run.max_iterations", "list"),
    ('base = "base.toml"\n[parameters]\n"interface.segments.2.model" = ["bead"]',
     "parameters.interface.segments.2.model", "out of range"),
    ('base = "base.toml"\n[parameters]\n"nothere.x" = [1]', "parameters.nothere.x", "not a table"),
    ('base = "base.toml"\n[parameters]\n"global.implant_material" = ["unobtainium"]',
     "global.implant_material", "unknown material"),
    ('base = "base.toml"\n[parameters]\n"run.max_iterations" = ["two"]', "run.max_iterations", ""),
    ('base = "base.toml"\nlocal = "sometimes"\n[parameters]\n"run.max_iterations" = [1]', "local", "database"),
])
def test_bad_sweep_files_are_refused_naming_the_field(files, text, field, words):
    (files / "bad.toml").write_text(text)
    with pytest.raises(InputError) as err:
        run_sweep(files / "bad.toml", files / "out", workers=0, quiet=True)
    assert err.value.field == field and words in str(err.value)
    assert not (files / "out").exists()  # nothing written before every case is checked


def test_serial_sweep_then_rerun_skips_finished_cases(files):
    out = files / "out"
    summaries = run_sweep(files / "sweep.toml", out, workers=0, quiet=True)
    assert [s["iterations"] for s in summaries] == [2, 2, 2, 2]
    rows = _rows(out / "sweep.csv")
    assert [r["case"] for r in rows] == ["case000", "case001", "case002", "case003"]
    assert rows[2]["global.implant_material"] == "titanium"
    assert rows[1]["interface.segments.0.initial_ingrowth_mm"] == "0.4"
    for r, s in zip(rows, summaries):
        assert r["status"] == s["status"] == "max_iterations"
        assert float(r["load_capacity_N.initial"]) == s["metrics"]["load_capacity_N"]["initial"]
    # each case is an ordinary run directory with the case's own parameters
    case3 = json.loads((out / "case003" / "summary.json").read_text())
    assert case3 == summaries[3]
    stamp = os.stat(out / "case000" / "summary.json").st_mtime_ns
    again = run_sweep(files / "sweep.toml", out, workers=0, quiet=True)
    assert again == summaries and os.stat(out / "case000" / "summary.json").st_mtime_ns == stamp
    # another grid in the same directory is refused
    (files / "other.toml").write_text(SWEEP.replace("0.4]", "0.3]"))
    with pytest.raises(InputError, match="another sweep"):
        run_sweep(files / "other.toml", out, workers=0, quiet=True)


@pytest.mark.slow
def test_dask_sweep_equals_serial(files):
    serial = run_sweep(files / "sweep.toml", files / "serial", workers=0, quiet=True)
    parallel = run_sweep(files / "sweep.toml", files / "dask", workers=2, quiet=True)
    strip = [{k: v for k, v in s.items() if k not in ("timings", "time")} for s in serial]
    assert [{k: v for k, v in s.items() if k not in ("timings", "time")} for s in parallel] == strip
