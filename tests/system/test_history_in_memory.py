"""A run whose history is held in memory and written once at its end (an ensemble member's,
``run(..., history_in_memory=True)``) gives the store of a run that writes it chunk by chunk,
array for array; a killed one leaves no history and starts again from ``run.json``."""

import json
import sys
from pathlib import Path

import pytest

from hipstab.feedback import resume, run
from hipstab.feedback.history import History

sys.path.insert(0, str(Path(__file__).parent))  # the remeshing case of test_remesh_run
from test_remesh_run import Killed, _arrays, grow_or_resorb, make_case  # noqa: E402


def _summary(d):
    s = json.loads((d / "summary.json").read_text())
    s.pop("timings")
    return s


def test_an_in_memory_history_is_the_store_of_a_chunked_one(tmp_path):
    case = make_case(n=4, every=2)  # remeshes after rows 2 and 4: padded mesh rows
    run(case, tmp_path / "disk", increment=grow_or_resorb, quiet=True, figures=False)
    run(case, tmp_path / "mem", increment=grow_or_resorb, quiet=True, figures=False,
        history_in_memory=True)
    disk, mem = (History.open(tmp_path / d / "history.zarr") for d in ("disk", "mem"))
    assert mem.verify() == disk.n_committed == 4
    a, b = _arrays(disk), _arrays(mem)
    assert a.keys() == b.keys()
    for name in a:
        assert a[name].tobytes() == b[name].tobytes(), name
        assert mem.group[name].attrs["unit"] == disk.group[name].attrs["unit"], name
    assert {k: v for k, v in mem.attrs.items()} == {k: v for k, v in disk.attrs.items()}
    assert _summary(tmp_path / "mem") == _summary(tmp_path / "disk")
    assert not (tmp_path / "mem" / "run.lock").exists()


def test_a_killed_in_memory_run_leaves_no_history_and_runs_again_to_the_same_result(tmp_path):
    case = make_case(n=4, every=2)
    calls = {"n": 0, "limit": 10**9}

    def dies(*args):
        calls["n"] += 1
        if calls["n"] > calls["limit"]:
            raise Killed()
        return grow_or_resorb(*args)

    run(case, tmp_path / "disk", increment=dies, quiet=True, figures=False)
    calls.update(limit=int(0.85 * calls["n"]), n=0)  # dies in iteration 4

    with pytest.raises(Killed):
        run(case, tmp_path / "mem", increment=dies, quiet=True, figures=False,
            history_in_memory=True)
    assert not (tmp_path / "mem" / "history.zarr").exists()
    assert (tmp_path / "mem" / "run.json").is_file()
    resume(tmp_path / "mem", increment=grow_or_resorb, quiet=True, figures=False,
           history_in_memory=True)
    a = _arrays(History.open(tmp_path / "disk" / "history.zarr"))
    b = _arrays(History.open(tmp_path / "mem" / "history.zarr"))
    for name in a:
        assert a[name].tobytes() == b[name].tobytes(), name
