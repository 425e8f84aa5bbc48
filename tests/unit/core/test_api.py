"""The public API of ``hipstab``: the same numbers as the CLI, dotted overrides, run data
with units, and the docs/api.md example runs."""

import csv
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import hipstab
from hipstab.cli.main import main
from hipstab.support.errors import InputError
from hipstab.globalmodel.outputs import COLUMNS

ROOT = Path(__file__).resolve().parents[3]
MIXED = ROOT / "cases" / "examples" / "mixed_coating.toml"


def _csv(path):
    with open(path, newline="") as fh:
        return list(csv.DictReader(fh))


def test_api_analyze_equals_the_cli_on_the_mixed_coating_case(tmp_path):
    assert main(["analyze", str(MIXED), "--out", str(tmp_path / "cli")]) == 0
    rows = _csv(tmp_path / "cli" / "interface.csv")
    case = hipstab.load_case(MIXED)
    analysis = hipstab.analyze(case, out=tmp_path / "api")
    cols = analysis.interface
    assert list(cols) == list(COLUMNS) and len(rows) == len(cols["s"])
    for name in COLUMNS:
        for row, value in zip(rows, cols[name]):
            text = value if isinstance(value, str) else f"{float(value):.10g}"
            assert row[name] == text, name
    # the files the API writes are the CLI's, byte for byte
    assert (tmp_path / "api" / "interface.csv").read_bytes() == \
        (tmp_path / "cli" / "interface.csv").read_bytes()
    # smooth (polished) sites carry their plain Coulomb f, coated ones initial_f_eff
    smooth = cols["s"] > 0.38 + 1e-9
    assert np.allclose(cols["f_eff"][smooth], case.interface.coulomb_f)
    assert np.allclose(cols["f_eff"][cols["s"] < 0.38 - 1e-9], case.interface.initial_f_eff)
    assert analysis.units["sigma_t"] == "MPa" and analysis.units["slip"] == "mm"


def test_override_uses_dotted_case_keys_and_names_a_bad_one():
    case = hipstab.load_case(MIXED, {"global.implant_material": "steel",
                                     "interface.segments.1.model": "screw",
                                     "interface.segments.0.coulomb_f": 0.1})
    assert case.global_.implant_material == "steel"
    assert case.interface.segments[1].model == "screw"
    assert case.interface.segments[0].coulomb_f == 0.1
    assert hipstab.override(case, {"run.max_iterations": 7}).run.max_iterations == 7
    with pytest.raises(InputError, match=r"interface\.segments\.5.*index out of range"):
        hipstab.override(case, {"interface.segments.5.model": "bead"})
    with pytest.raises(InputError, match=r"run.*maxiter|unknown key"):
        hipstab.override(case, {"run.maxiter": 3})
    with pytest.raises(InputError, match="expected float"):
        hipstab.override(case, {"interface.coulomb_f": "0.2"})


def test_open_run_gives_read_only_arrays_with_units(tmp_path):
    from hipstab.feedback import run
    from hipstab.config.case import loads

    case = loads('[global]\nmodel = "global_axisym"\nmesh = "coarse"\n'
                 '[[interface.segments]]\nmodel = "screw"\ninitial_ingrowth_mm = 0.25\n'
                 '[run]\nmax_iterations = 2\n')

    def grow(g, h, sx, sy, m, dt, dt_max=None):
        return np.clip(h + 1e-4 * dt, 0.02, 0.48), 0

    run(case, tmp_path / "r", quiet=True, increment=grow)
    data = hipstab.open_run(tmp_path / "r")
    assert data.iterations == 2 and data.sites["h"].shape == (2, len(data.s))
    assert data.unit("sites.h") == "mm" and data.unit("time") == "T"
    assert data.unit("surfaces.U") == "mm/T" and "K = 1 mm/T" in data.time_unit
    assert np.all(np.diff(data.time) > 0) and data.summary["iterations"] == 2
    with pytest.raises(ValueError):
        data.sites["h"][0, 0] = 1.0
    import zarr

    g = zarr.open_group(str(tmp_path / "r" / "history.zarr"), mode="r")
    assert g["sites/sigma_x"].attrs["unit"] == "MPa" and g["scalars/dt"].attrs["unit"] == "T"
    pvd = (tmp_path / "r" / "vtu" / "run.pvd").read_text()
    steps = [float(t) for t in re.findall(r'timestep="([^"]+)"', pvd)]
    assert np.allclose(steps, data.time, rtol=1e-9)  # the PVD's time axis is remodeling time
    with pytest.raises(InputError, match="not a run directory"):
        hipstab.open_run(tmp_path)


def _example(name):
    text = (ROOT / "docs" / "api.md").read_text(encoding="utf-8")
    blocks = dict(re.findall(r"<!-- (\w+) -->\s*```\w*\n(.+?)\n```", text, re.S))
    return blocks[name]


def test_the_docs_api_example_runs_and_prints_what_the_docs_show(tmp_path):
    env = {"HIPSTAB_CACHE": str(tmp_path / "cache"), "PATH": "/usr/bin:/bin",
           "OMP_NUM_THREADS": "1"}
    done = subprocess.run([sys.executable, "-c", _example("example")], cwd=ROOT, env=env,
                          capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, done.stderr
    shown = _example("output").splitlines()
    got = done.stdout.splitlines()
    assert len(got) == len(shown), done.stdout
    assert "f_eff on the polished sites: 0.3" in got
    for want, line in zip(shown, got):
        # numbers may differ in their last digits between machines; words and units may not
        assert re.sub(r"[-+0-9.e]+", "#", line) == re.sub(r"[-+0-9.e]+", "#", want), line
