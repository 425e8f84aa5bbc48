"""The tests run as the command line runs: one BLAS thread (``hipstab.cli.main`` sets it before
numpy loads, and dask's workers are started with it). The compiled fronts of
``src/hipstab/engines/contact/frontal.py`` call BLAS's trsm and syrk, whose rounding depends on the number
of threads, so a run in this process and the same run in a worker agree bit for bit only
when both have one (``tests/system/test_sweep.py::test_dask_sweep_equals_serial``)."""

import os

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")
# MKL (PARDISO, tests/unit/contact/test_pardiso.py) on its sequential layer: in a pytest-xdist
# worker that had loaded other OpenMP code first, MKL's own threading layer aborted the
# process ("Fatal Python error: Aborted", reproducible with -n 2 over tests/unit)
os.environ.setdefault("MKL_THREADING_LAYER", "SEQUENTIAL")

from pathlib import Path  # noqa: E402

import pytest  # noqa: E402

from hipstab.warmup import compile_groups  # noqa: E402  (light: loads no compiled code)


WARM_SESSION_TESTS = 200
"""A session of at least this many tests compiles (nearly) every kernel: on a cold numba
cache its workers compile the kernel groups first, side by side (:mod:`hipstab.warmup`),
instead of each compiling every kernel it meets."""


def pytest_collection_finish(session):
    if len(session.items) >= WARM_SESSION_TESTS:
        from hipstab.config.case import load_case
        from hipstab.registry import get_registry

        case = Path(__file__).resolve().parents[1] / "cases" / "examples" / "quickstart.toml"
        compile_groups(model=get_registry().local_model("screw")(), case=load_case(case))


@pytest.fixture(scope="session")
def shared_db_cache(tmp_path_factory):
    """One database cache directory for the whole test session, shared by the pytest-xdist
    workers (the session's base temporary directory; a worker's own is one level down): the
    files that build the same database (the 10 MPa screw database of test_sweep.py and
    test_outcomes.py) build it once. Concurrent builds of one database wait for each other
    (:func:`hipstab.database.cache.build_lock`). Kept apart from the user's cache."""
    base = tmp_path_factory.getbasetemp()
    root = base.parent if os.environ.get("PYTEST_XDIST_WORKER") else base
    path = root / "db-cache"
    path.mkdir(exist_ok=True)
    return path
