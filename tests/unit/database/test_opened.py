"""A database opened once per process: handed back while the store is unchanged, loaded
again after any chunk is rebuilt or the store is built anew."""

import os
import shutil

import numpy as np

from hipstab.database.build import build_database
from hipstab.database.opened import open_lookup, reopened
from hipstab.database.synthetic import SyntheticSettings, simulate


def _build(screw, path):
    build_database(screw, path, settings=SyntheticSettings(), step=30, workers=0,
                   simulate=simulate, progress=False)


def test_an_unchanged_store_is_reopened_a_rewritten_one_loaded_again(tmp_path, screw):
    path = tmp_path / "db.zarr"
    assert reopened(path) is None  # not there
    _build(screw, path)
    assert reopened(path) is None  # not opened by this process yet
    first = open_lookup(path)
    assert reopened(path) is first and reopened(str(path)) is first
    # a repaired chunk: its done marker rewritten last (a new file put in place)
    done = next(p for p in (path / "done").rglob("*") if p.is_file())
    copy = done.with_name(done.name + ".new")
    shutil.copyfile(done, copy)
    os.replace(copy, done)
    assert reopened(path) is None
    second = open_lookup(path)
    assert second is not first and reopened(path) is second
    assert np.array_equal(second.mono, first.mono)
    shutil.rmtree(path)  # built anew from scratch
    _build(screw, path)
    assert reopened(path) is None
