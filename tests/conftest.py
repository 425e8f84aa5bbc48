"""The tests run as the command line runs: one BLAS thread (``hipstab.cli.main`` sets it before
numpy loads, and dask's workers are started with it). The compiled fronts of
``src/hipstab/engines/contact/frontal.py`` call BLAS's trsm and syrk, whose rounding depends on the number
of threads, so a run in this process and the same run in a worker agree bit for bit only
when both have one (``tests/system/test_sweep.py::test_dask_sweep_equals_serial``)."""

import os

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")
