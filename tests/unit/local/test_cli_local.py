"""``hipstab local run`` through its register() on a fresh parser, and run_local directly."""

import argparse
import json

import pytest

from hipstab.cli.cmd_local import register, run_local
from hipstab.support.errors import InputError


def _parser():
    ap = argparse.ArgumentParser()
    register(ap.add_subparsers(dest="command"))
    return ap


def test_run_writes_outputs(tmp_path, capsys):
    args = _parser().parse_args(["local", "run", "screw", "--sigma-x", "0", "--sigma-y", "-20",
                                 "--h0", "0.3", "--max-steps", "3", "--out", str(tmp_path)])
    assert args.func(args) == 0
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary["status"] == "step_limit" and summary["steps"] == 3
    assert {"h_b", "h_m", "status"} <= set(summary)
    assert (tmp_path / "trajectory.csv").read_text().startswith("t,h_b,h_m")
    assert (tmp_path / "shapes.png").stat().st_size > 1000
    assert float(capsys.readouterr().out) == pytest.approx(summary["h_b"], abs=5e-7)  # printed to 6 decimals


@pytest.mark.parametrize("plugin,h0", [("nosuch", 0.1), ("screw", 0.7), ("bead", 0.001)])
def test_bad_input_is_input_error(tmp_path, plugin, h0):
    with pytest.raises(InputError):
        run_local(plugin, 0.0, -10.0, h0, tmp_path)
