"""``hipstab plugins`` and ``hipstab validate``: output and exit codes."""

import json
import subprocess
import sys
from pathlib import Path

import pytest

from hipstab.cli.main import main

ROOT = Path(__file__).resolve().parents[3]
GOOD = ROOT / "cases" / "examples" / "mixed_coating.toml"


def test_plugins_lists_five(capsys):
    assert main(["plugins", "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert set(data["local"]) >= {"screw", "bead", "slot"}
    assert set(data["global"]) >= {"global_axisym", "global_sideplate"}
    assert any(p["name"] == "tooth_height_mm" and p["unit"] == "mm"
               for p in data["local"]["screw"]["parameters"])
    axisym = {p["name"]: p for p in data["global"]["global_axisym"]["parameters"]}
    assert all(p["range"] for p in axisym.values()), axisym
    assert axisym["bone_length"]["unit"] == "mm"


def test_validate_good(capsys):
    assert main(["validate", str(GOOD)]) == 0
    assert "ok" in capsys.readouterr().out


BAD = {
    "unknown_plugin": ('model = "screw"', 'model = "scerw"', "interface.segments[0].model"),
    "unknown_global": ('model = "global_sideplate"', 'model = "global_sideplates"', "global.model"),
    "wrong_type": ("coulomb_f = 0.3", 'coulomb_f = "0.3"', "interface.coulomb_f"),
    "unknown_key": ("coulomb_f = 0.3", "coulomb_f = 0.3\nfrictoin = 1.0", "interface"),
    "overlap": ("from = 0.38\nto = 1.0", "from = 0.30\nto = 1.0", "interface.segments[2]"),
    "negative_length": ("interference_mm = 0.01", "interference_mm = -0.01", "interface.interference_mm"),
    "fraction": ("from = 0.38\nto = 1.0", "from = 0.38\nto = 1.2", "interface.segments[2].to"),
    "self_locking_f": ("coulomb_f = 0.3", "coulomb_f = 0.6", "interface.coulomb_f"),
    "unknown_material": ('"titanium"', '"unobtainium"', "global.implant_material"),
    "bad_param": ('mesh = "coarse"', 'mesh = "coarse"\nparams = { no_such = 1.0 }', "global.params"),
    "unknown_mesh_count": ('mesh = "coarse"', 'mesh = "coarse"\nmesh_counts = { iface = 12, radial = 3 }',
                           "global.mesh_counts.radial"),
    "zero_mesh_count": ('mesh = "coarse"', 'mesh = "coarse"\nmesh_counts = { iface = 0 }', "global.mesh_counts.iface"),
    "float_mesh_count": ('mesh = "coarse"', 'mesh = "coarse"\nmesh_counts = { iface = 2.5 }', "global.mesh_counts.iface"),
}


@pytest.mark.parametrize("what", sorted(BAD))
def test_validate_bad_exit_2_one_line(what, tmp_path, capsys):
    old, new, field = BAD[what]
    text = GOOD.read_text()
    assert old in text
    bad = tmp_path / f"{what}.toml"
    bad.write_text(text.replace(old, new, 1))
    assert main(["validate", str(bad)]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1
    assert str(bad) in err and f": {field}:" in err, err


@pytest.mark.parametrize("old, new, words", [
    ("max_iterations = 60", "max_iteratons = 60", "run: unknown key(s) max_iteratons (did you mean max_iterations?)"),
    ('model = "screw"', 'modle = "screw"', "interface.segments[0]: unknown key(s) modle (did you mean model?)"),
    ("[loads]", "[lodas]", "unknown key(s) lodas (did you mean loads?)"),
    ("coulomb_f = 0.3", "coulomb_f = 0.3\nzzz = 1", "interface: unknown key(s) zzz"),
])
def test_validate_suggests_the_key_meant(old, new, words, tmp_path, capsys):
    text = (ROOT / "cases" / "examples" / "quickstart.toml").read_text()
    assert old in text
    bad = tmp_path / "typo.toml"
    bad.write_text(text.replace(old, new, 1))
    assert main(["validate", str(bad)]) == 2
    err = capsys.readouterr().err.strip()
    assert err.endswith(words) and len(err.splitlines()) == 1
    assert new.startswith("coulomb") is ("did you mean" not in err)


def test_console_script_help_is_quick_and_explains():
    out = subprocess.run([sys.executable, "-m", "hipstab.cli.main", "--help"], capture_output=True,
                         text=True, check=True).stdout
    assert "validate" in out and "plugins" in out and "loop" in out


def test_help_loads_no_numerical_or_heavy_library():
    code = ("import sys\nfrom hipstab.cli.main import main\ntry:\n    main(['--help'])\n"
            "except SystemExit:\n    pass\n"
            "print(sorted(m for m in ('numpy', 'scipy', 'numba', 'matplotlib', 'dask', 'zarr', "
            "'gmsh') if m in sys.modules))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip().splitlines()[-1] == "[]"
