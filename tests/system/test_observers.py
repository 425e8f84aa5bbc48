"""Observers get read-only records and are registered per run (docs/spec.md §6 step 7)."""

import operator
import threading

import attrs
import numpy as np
import pytest

from hipstab.config.case import loads
from hipstab.feedback import run
from hipstab.feedback.history import SCALARS, SITE_FIELDS, History
from hipstab.hookspecs import hookimpl

CASE = """
[global]
model = "global_axisym"
mesh = "coarse"
implant_material = "steel"
[loads]
axial_N = 10000.0
[[interface.segments]]
model = "screw"
initial_ingrowth_mm = 0.25
[run]
max_iterations = {n}
"""
TIMING = {"t_global_s", "t_local_s"}


def grow_or_resorb(g, h, sx, sy, m, dt, dt_max=None):
    rate = np.where(sy < 0, 2e-4, -2e-4) * np.clip(1 - m / 0.1, 0, 1) ** (sy < 0)
    return np.clip(h + rate * dt, 0.02, 0.48), 0


class Vandal:
    """Tries every write an observer could make; counts those that were refused."""

    def __init__(self):
        self.refused, self.attempts = 0, 0

    def _try(self, write):
        self.attempts += 1
        try:
            write()
        except (ValueError, TypeError, attrs.exceptions.FrozenInstanceError):
            self.refused += 1  # read-only array, read-only mapping, frozen record

    @hookimpl
    def hipstab_iteration(self, state):
        rec = state
        self._try(lambda: rec.sites["h"].__setitem__(slice(None), 0.4))
        self._try(lambda: operator.setitem(rec.sites, "h", np.full(len(rec.sites["h"]), 0.4)))
        self._try(lambda: rec.state.h.__setitem__(slice(None), 0.4))
        self._try(lambda: rec.state.f_eff.__imul__(0.0))
        self._try(lambda: operator.setitem(rec.scalars, "time", 1e9))
        self._try(lambda: rec.mesh_nodes.__iadd__(1.0))
        name = next(iter(rec.surfaces))
        self._try(lambda: rec.surfaces[name]["position"].__iadd__(1.0))
        self._try(lambda: rec.geometry.mesh.nodes.__iadd__(1.0))
        self._try(lambda: rec.result.sigma_y.__imul__(-1.0))
        self._try(lambda: setattr(rec, "status", "equilibrium"))

    @hookimpl
    def hipstab_run_end(self, summary):
        summary["status"] = "tampered"  # a copy: the run's summary is not changed


def _rows(path):
    h = History.open(path / "history.zarr")
    arrays = {f"sites/{k}": h.site(k) for k in SITE_FIELDS}
    arrays |= {f"scalars/{k}": h.scalar(k) for k in SCALARS if k not in TIMING}
    arrays["mesh_nodes"] = np.asarray(h.group["mesh_nodes"][:h.n_committed])
    return arrays


def test_an_observer_cannot_change_the_run(tmp_path):
    reference = run(loads(CASE.format(n=3)), tmp_path / "ref", increment=grow_or_resorb, quiet=True,
                    figures=False)
    vandal = Vandal()
    summary = run(loads(CASE.format(n=3)), tmp_path / "vandal", increment=grow_or_resorb,
                  quiet=True, figures=False, observers=[vandal])
    assert vandal.attempts == 30 and vandal.refused == vandal.attempts
    assert summary["status"] == reference["status"] != "tampered"
    a, b = _rows(tmp_path / "ref"), _rows(tmp_path / "vandal")
    assert a.keys() == b.keys()
    for name in a:
        assert a[name].tobytes() == b[name].tobytes(), name


def test_observers_are_per_run_even_in_one_process(tmp_path):
    class Count:
        def __init__(self):
            self.seen = []

        @hookimpl
        def hipstab_iteration(self, state):
            self.seen.append(state.iteration)

    counts = {2: Count(), 4: Count()}
    errors = []

    def one(n):
        try:
            run(loads(CASE.format(n=n)), tmp_path / f"r{n}", increment=grow_or_resorb, quiet=True,
                observers=[counts[n]])
        except Exception as exc:  # pragma: no cover - reported below
            errors.append(exc)

    threads = [threading.Thread(target=one, args=(n,)) for n in counts]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert not errors
    assert counts[2].seen == [1, 2] and counts[4].seen == [1, 2, 3, 4]


def test_a_misspelt_observer_hook_is_refused(tmp_path):
    from pluggy import PluginValidationError

    class Typo:
        @hookimpl
        def hipstab_iterration(self, state):
            pass

    with pytest.raises(PluginValidationError):
        run(loads(CASE.format(n=1)), tmp_path / "r", increment=grow_or_resorb, quiet=True,
            observers=[Typo()])
    assert not (tmp_path / "r").exists()  # refused before anything is written
