"""One analysis as a whole process (``hipstab analyze``): the uncompiled path gives the
compiled path's states and loads no compiled kernel, and the figure drawn in the forked
process is the one drawn in-process."""

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from hipstab.globalmodel import figure as analysis_figure
from hipstab.config.case import load_case
from hipstab.feedback.case_analysis import analyze_case
from hipstab.cli.main import main
from hipstab.engines.fem.element import EDGES
from hipstab.globalmodel.analysis import two_state_analysis
from hipstab.config.resolve import resolve

ROOT = Path(__file__).resolve().parents[3]
CASES = [ROOT / "cases" / "table6" / "case1.toml", ROOT / "cases" / "table7" / "case1.toml"]


def test_the_drawing_process_forks_before_the_solver_is_imported():
    """``hipstab analyze`` imports hipstab.globalmodel.figure and forks its drawing process
    before it loads the case: importing it (and so the package hipstab.globalmodel, whose
    names load on first use) loads no solver, scipy or numba, so the child's matplotlib
    import runs beside the parent's solver import."""
    code = """
import sys
import hipstab.globalmodel.figure
heavy = [m for m in ("hipstab.globalmodel.analysis", "hipstab.engines", "scipy", "numba",
                     "matplotlib") if m in sys.modules]
from hipstab.globalmodel import two_state_analysis, GlobalModel, interface_ends
print(heavy, two_state_analysis.__module__, GlobalModel.__module__, interface_ends.__name__)
"""
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.split() == ["[]", "hipstab.globalmodel.analysis", "hipstab.globalmodel.protocol",
                                  "hipstab.globalmodel.interface_ends"], out.stdout


def test_the_figure_module_edges_are_the_elements():
    assert np.array_equal(analysis_figure.EDGES, EDGES)


@pytest.mark.parametrize("path", CASES, ids=lambda p: f"{p.parent.name}-{p.stem}")
def test_uncompiled_states_are_the_compiled_ones(path):
    a = analyze_case(load_case(path), str(path))
    resolved = resolve(a.case, str(path))
    args = (a.geometry, a.result.f_eff, a.result.interference,
            resolved.global_model.loads(a.geometry, **resolved.loads))
    fast = two_state_analysis(*args, max_slip=a.case.interface.max_slip_mm, compiled=True)
    plain = a.result                                  # analyze_case's own, uncompiled
    assert fast.equilibrium and plain.equilibrium
    for name in ("rest", "peak"):
        f, p = getattr(fast, name), getattr(plain, name)
        assert np.array_equal(f.status, p.status)
        for field in ("pressure", "shear", "sigma_t", "sigma_n"):
            scale = np.abs(getattr(f, field)).max()
            assert np.abs(getattr(f, field) - getattr(p, field)).max() <= 1e-9 * scale, field
        assert np.abs(f.u - p.u).max() <= 1e-9 * np.abs(f.u).max()


def test_one_analysis_loads_no_compiled_kernel():
    code = f"""
import sys
from hipstab.config.case import load_case
from hipstab.feedback.case_analysis import analyze_case
analyze_case(load_case({str(CASES[0])!r}))
from numba.core.registry import CPUDispatcher
loaded = [f"{{m}}.{{k}}" for m, mod in list(sys.modules.items()) if m.startswith("hipstab.")
          for k, v in vars(mod).items() if isinstance(v, CPUDispatcher) and v.overloads]
print(loaded)
"""
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "[]", out.stdout


def test_the_cli_figure_and_vtu_are_the_in_process_ones(tmp_path):
    from PIL import Image

    path = CASES[0]
    assert main(["analyze", str(path), "--out", str(tmp_path / "cli")]) == 0
    a = analyze_case(load_case(path), str(path))
    a.write(tmp_path / "api")
    cli = np.asarray(Image.open(tmp_path / "cli" / "analysis.png"))
    api = np.asarray(Image.open(tmp_path / "api" / "analysis.png"))
    assert cli.shape == api.shape and np.array_equal(cli, api)
    # the VTU, written in the drawing process by the CLI, is the in-process one byte for byte
    assert (tmp_path / "cli" / "analysis.vtu").read_bytes() == (tmp_path / "api" / "analysis.vtu").read_bytes()


def test_headline_numbers_of_interface_columns():
    from hipstab.globalmodel.outputs import headline

    cols = {"side": np.array(["medial"] * 5 + ["lateral"] * 2), "s": np.r_[np.linspace(0, 1, 5), 0, 1],
            "x": np.r_[np.zeros(5), 1.0, 1.0], "y": np.r_[-np.arange(5.0), 0.0, -2.0],
            "status": np.array(["stick", "stick", "stick", "slip", "slip", "open", "slip"]),
            "pressure_peak": np.array([1.0, 7.5, 2.0, 0.0, 0.0, np.nan, 3.0]),
            "micromotion": np.array([0.0, 0.0, 0.0, 0.01, 0.02, 0.0, 0.005])}
    h = headline(cols)
    assert h["peak_pressure_MPa"] == 7.5 and h["peak_pressure_at"] == {"side": "medial", "s": 0.25}
    assert h["max_micromotion_mm"] == 0.02
    # medial: nodes 3 (half of two 1 mm spans) and 4 (half of one); lateral: half of 2 mm
    assert h["slip_length_mm"] == {"lateral": 1.0, "medial": 1.5}


def test_analyze_prints_equilibrium_pressure_micromotion_and_slip(tmp_path, capsys):
    from hipstab.globalmodel.outputs import headline

    path = CASES[0]
    assert main(["analyze", str(path), "--out", str(tmp_path)]) == 0
    out = capsys.readouterr().out.splitlines()
    h = headline(analyze_case(load_case(path), str(path)).interface)
    assert "equilibrium yes" in out
    assert any(x.startswith(f"pressure    peak {h['peak_pressure_MPa']:.3g} MPa") for x in out)
    assert f"micromotion max {1000 * h['max_micromotion_mm']:.3g} µm" in out
    assert "slipping    " + ", ".join(f"{k} {v:.3g} mm" for k, v in h["slip_length_mm"].items()) in out
    assert 0 < sum(h["slip_length_mm"].values()) < 200


def test_stress_axis_is_scaled_to_the_values_between_the_interface_ends():
    v = np.array([-141.0, -12.0, -8.0, 3.0, 40.0])  # singular values at both ends
    lines = {"y": np.arange(5.0), "rest": None,
             "peak": {"σ_tt": v, "σ_nn": 0.5 * v, "−pressure": np.array([-90.0, -5, -4, -3, -1])}}
    lo, hi = analysis_figure.stress_limits(lines)
    assert -141.0 < lo < -12.0 and 3.0 < hi < 40.0
    assert lo <= -12.0 - 0.5 and hi >= 3.0 + 0.5  # padded around the interior values
