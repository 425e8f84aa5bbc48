"""Shared fixtures: the screw cell with the closed-form synthetic trajectories."""

from __future__ import annotations

import pytest

from hipstab.database.build import build_database
from hipstab.database.lookup import DatabaseLookup
from hipstab.database.synthetic import SyntheticSettings, simulate
from hipstab.registry import get_registry


@pytest.fixture(scope="session")
def screw():
    return get_registry().local_model("screw")()


@pytest.fixture(scope="session")
def settings():
    return SyntheticSettings()


@pytest.fixture(scope="session")
def built(tmp_path_factory, screw, settings):
    """A complete 10 MPa synthetic screw database (built in-process)."""
    path = tmp_path_factory.mktemp("db") / "screw10.zarr"
    build_database(screw, path, settings=settings, step=10, workers=0, simulate=simulate,
                   progress=False)
    return path


@pytest.fixture(scope="session")
def lookup(built):
    return DatabaseLookup.open(built)


def store_bytes(path, names=("h_b", "h_m", "t_end", "status", "steps", "done")):
    """{relative chunk path: bytes} of the data arrays of a store."""
    out = {}
    for name in names:
        for f in sorted((path / name).rglob("*")):
            if f.is_file() and f.name != "zarr.json":
                out[str(f.relative_to(path))] = f.read_bytes()
    return out
