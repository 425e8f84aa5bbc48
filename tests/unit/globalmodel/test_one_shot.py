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


def test_the_cli_figure_is_the_in_process_figure(tmp_path):
    from PIL import Image

    path = CASES[0]
    assert main(["analyze", str(path), "--out", str(tmp_path / "cli")]) == 0
    a = analyze_case(load_case(path), str(path))
    a.write(tmp_path / "api")
    cli = np.asarray(Image.open(tmp_path / "cli" / "analysis.png"))
    api = np.asarray(Image.open(tmp_path / "api" / "analysis.png"))
    assert cli.shape == api.shape and np.array_equal(cli, api)
