"""``[run] remesh_*`` keys set while ``remesh = false`` are ignored with one warning line."""

from pathlib import Path

import pytest

from hipstab.config.case import loads
from hipstab.config.resolve import resolve

QUICKSTART = (Path(__file__).parents[3] / "cases" / "examples" / "quickstart.toml").read_text()


@pytest.mark.parametrize("extra, keys", [
    ("remesh_size_mm = 2.0\n", "remesh_size_mm"),
    ("remesh_every = 3\nremesh_below_scaled_jacobian = 0.5\n",
     "remesh_below_scaled_jacobian, remesh_every"),
    ("remesh_surface_size_mm = 1.0\n", "remesh_surface_size_mm"),
])
def test_remesh_keys_without_remesh_warn_once_naming_file_and_keys(capsys, extra, keys):
    name = f"no_remesh_{abs(hash(extra))}.toml"  # a file name of its own: warned once per process
    case = loads(QUICKSTART + extra)
    resolve(case, name)
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1
    assert err[0].startswith(f"hipstab: warning: {name}: run.{keys.split(', ')[0]}: ")
    assert f"{keys} set but remesh = false: ignored" in err[0]
    resolve(case, name)  # an ensemble resolves every member: still one line
    assert capsys.readouterr().err == ""


def test_no_warning_with_remesh_on_or_the_defaults(capsys):
    resolve(loads(QUICKSTART), "defaults.toml")
    resolve(loads(QUICKSTART + "remesh = true\nremesh_size_mm = 2.0\n"), "remeshing.toml")
    assert capsys.readouterr().err == ""
