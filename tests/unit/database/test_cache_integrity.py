"""A cached database built by other code is never used; ``hipstab db verify`` re-simulates.

The stale-cache test edits the source of a local model (no version bump) between two
calls, as a researcher changing a plugin's geometry would.
"""

import importlib.util
import json
import shutil
import sys

import pytest

from hipstab.cli.main import main
from hipstab.database import synthetic
from hipstab.database.cache import database_path, ensure_database
from hipstab.database.store import open_store
from hipstab.database.synthetic import SyntheticSettings, simulate
from hipstab.database.verify import verify_database
from hipstab.support.errors import InputError

MODEL_SOURCE = '''
import attrs
from hipstab.registry import get_registry

Screw = get_registry().local_model("screw")


@attrs.frozen
class EditedScrew(Screw):
    """A researcher's copy of the screw cell."""
'''


@pytest.fixture
def edited_model(tmp_path):
    """A model class whose source file lives in ``tmp_path/mycell`` (editable by the test)."""
    pkg = tmp_path / "mycell"
    pkg.mkdir()
    src = pkg / "cell.py"
    src.write_text(MODEL_SOURCE)
    spec = importlib.util.spec_from_file_location("hipstab_test_mycell", src)
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module
    spec.loader.exec_module(module)
    yield module.EditedScrew(), src
    del sys.modules[spec.name]


def test_stale_cache_is_never_used_silently(tmp_path, monkeypatch, edited_model, capsys):
    model, src = edited_model
    monkeypatch.setenv("HIPSTAB_CACHE", str(tmp_path / "cache"))
    settings = SyntheticSettings()
    old = ensure_database(model, "roller", settings, 10, workers=0, simulate=simulate,
                          progress=False)
    assert ensure_database(model, "roller", settings, 10, build=False, simulate=simulate) == old
    src.write_text(src.read_text() + "\n# the researcher's edit: no version bump\n")
    # the cache key changed with the code: the old store is not found, and named
    with pytest.raises(InputError) as err:
        ensure_database(model, "roller", settings, 10, build=False, simulate=simulate)
    msg = str(err.value)
    assert err.value.field == "code_fingerprint" and old.name in msg and "other code" in msg
    assert "hipstab db build screw --step 10" in msg
    stored_fp = open_store(old).attrs["code_fingerprint"]
    assert repr(stored_fp) in msg
    new = ensure_database(model, "roller", settings, 10, workers=0, simulate=simulate,
                          progress=False)
    assert new != old and new == database_path(model, "roller", settings, 10, simulate=simulate)
    assert open_store(new).attrs["code_fingerprint"] != stored_fp
    # a store of other code put at this code's path (copied, renamed) is refused or rebuilt
    shutil.rmtree(new)
    shutil.copytree(old, new)
    with pytest.raises(InputError, match=r"built by other code \(code_fingerprint = ") as err:
        ensure_database(model, "roller", settings, 10, build=False, simulate=simulate)
    assert "--force" in str(err.value)
    ensure_database(model, "roller", settings, 10, workers=0, simulate=simulate, progress=True)
    assert "rebuilding" in capsys.readouterr().err
    assert open_store(new).attrs["code_fingerprint"] != stored_fp


def test_the_injected_trajectory_function_is_part_of_the_key(tmp_path, screw):
    settings = SyntheticSettings()
    a = database_path(screw, "roller", settings, 10, root=tmp_path)
    b = database_path(screw, "roller", settings, 10, root=tmp_path, simulate=simulate)
    assert a != b


def test_verify_reports_zero_for_this_code_and_the_difference_after_a_physics_edit(
        tmp_path, screw, built, monkeypatch, capsys):
    report = verify_database(built, samples=5, seed=1)
    assert report["points"] == 5 and report["trajectories"] == 10
    assert report["max_abs_diff"] == {"h_b": 0.0, "h_m": 0.0, "t_end": 0.0}
    assert report["code_fingerprint"]["same"] and not report["status_mismatches"]
    assert main(["db", "verify", str(built), "--samples", "3"]) == 0
    assert json.loads(capsys.readouterr().out)["points"] == 3
    monkeypatch.setattr(synthetic, "A_UE", synthetic.A_UE * 1.05)  # "the physics changed"
    report = verify_database(built, samples=49)
    assert report["max_abs_diff"]["h_b"] > 1e-3
    worst = report["where"]["h_b"]
    assert set(worst) == {"sigma_x", "sigma_y", "h_init"}
    assert main(["db", "verify", str(built)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "differ from this code's by up to" in err and str(built) in err
