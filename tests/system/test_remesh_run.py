"""Feedback runs that remesh the bone (issue 17), on the coarse side-plate model.

Interface increments come from an analytic stand-in (as in test_feedback_mechanics.py); the
free surfaces move by the real stimulus, so the outline changes and is remeshed. The runs draw
no figures (``figures=False``: the history is the same) except the run whose VTU series is
checked and the resume in a new process.
"""

import attrs
import numpy as np
import pytest

from hipstab.config.case import loads
from hipstab.support.errors import InputError
from hipstab.feedback import resume, run
from hipstab.feedback.history import History
from hipstab.feedback.iteration import initial_state, iterate
from hipstab.feedback.run import setup
from hipstab.globalmodel.bone_remesh import RemeshError
from hipstab.config.resolve import resolve

CASE = """
[global]
model = "global_sideplate"
mesh = "coarse"
implant_material = "titanium"
[interface]
interference_mm = 0.01
detachment = "{detach}"
[[interface.segments]]
model = "screw"
initial_ingrowth_mm = 0.25
[remodeling]
max_step_free_mm = 0.5
offset_corners = {offset}
interface_ends = "{ends}"
[run]
max_iterations = {n}
capacity_every = -1
min_scaled_jacobian = {jac}
remesh = {remesh}
remesh_every = {every}
remesh_below_scaled_jacobian = {below}
remesh_size_mm = 3.0
remesh_surface_size_mm = {surface}
{counts}"""


def _case_text(case_n=4, remesh="true", every=2, jac=0.2, below=0.3, surface=0.0, offset="false",
               ends="follow") -> str:
    counts = "[global.mesh_counts]\nband = 5\n" if surface else ""
    return CASE.format(n=case_n, remesh=remesh, every=every, jac=jac, below=below, surface=surface,
                       counts=counts, offset=offset, ends=ends,
                       detach="gap" if ends == "slide" else "none")  # ends slide where sites detached


def make_case(n=4, remesh="true", every=2, jac=0.2, below=0.3, surface=0.0, offset="false",
              ends="follow"):
    """``surface`` > 0: that size on calcar and corner, the interface's top 5 mm in 1 mm rows."""
    return loads(_case_text(n, remesh, every, jac, below, surface, offset, ends))


def grow_or_resorb(g, h, sx, sy, m, dt, dt_max=None):
    return np.clip(h + np.where(sy < 0, 2e-4, -2e-4) * dt, 0.02, 0.48), 0


TOP_SEGMENT = """[[interface.segments]]
model = "screw"
to = 0.3
initial_ingrowth_mm = 0.1
[[interface.segments]]
model = "screw"
from = 0.3
initial_ingrowth_mm = 0.25"""


def resorb_top(g, h, sx, sy, m, dt, dt_max=None):
    """grow_or_resorb, with the sites of :data:`TOP_SEGMENT`'s top 30 % (h < 0.2 mm) resorbed
    at once: they detach, so the interface ends there may slide."""
    h_new, _ = grow_or_resorb(g, h, sx, sy, m, dt, dt_max)
    return np.where(h < 0.2, 0.0, h_new), 0


class Killed(Exception):
    pass


def _arrays(h: History) -> dict:
    out = {}
    for name in h.array_names():
        if not name.endswith(("t_global_s", "t_local_s")):
            out[name] = np.asarray(h.group[name][:])
    return out


@pytest.mark.parametrize("surface, offset, ends", [(0.0, "false", "follow"), (1.0, "true", "follow"),
                                                   (0.0, "true", "slide")])  # 1 mm on calcar, corner
def test_resume_across_a_remesh_is_bit_identical(tmp_path, surface, offset, ends):
    case = make_case(n=4, every=2, surface=surface, offset=offset, ends=ends)
    law = grow_or_resorb
    if ends == "slide":  # sliding ends move only once their zone is detached
        case = loads(_case_text(case_n=4, every=2, surface=surface, offset=offset, ends=ends)
                     .replace('[[interface.segments]]\nmodel = "screw"\ninitial_ingrowth_mm = 0.25',
                              TOP_SEGMENT))
        law = resorb_top
    calls = {"n": 0, "limit": 10**9}

    def counted(*args):
        calls["n"] += 1
        if calls["n"] > calls["limit"]:
            raise Killed()
        return law(*args)

    run(case, tmp_path / "full", increment=counted, quiet=True, figures=False)
    calls.update(limit=int(0.85 * calls["n"]), n=0)  # dies in iteration 4, after row 2's remesh
    killer = counted

    with pytest.raises(Killed):
        run(case, tmp_path / "part", increment=killer, quiet=True, figures=False)
    part = History.open(tmp_path / "part" / "history.zarr")
    assert part.remeshed_rows()[:2].tolist() == [False, True] and 2 <= part.n_committed < 4
    resume(tmp_path / "part", increment=law, quiet=True, figures=False)
    a = _arrays(History.open(tmp_path / "full" / "history.zarr"))
    b = _arrays(History.open(tmp_path / "part" / "history.zarr"))
    assert a.keys() == b.keys()
    for name in a:
        assert a[name].tobytes() == b[name].tobytes(), name
    full = History.open(tmp_path / "full" / "history.zarr")
    assert full.remeshed_rows().tolist() == [False, True, False, True]
    if ends == "slide":  # the run slid interface nodes (the unit tests check where to)
        xy = np.stack([a["sites/x"], a["sites/y"]], axis=-1)
        slid = np.linalg.norm(xy[-1] - xy[0], axis=1)
        assert slid.max() > 1e-6
    calcar_edges = (full.surface("calcar", "position").shape[1] - 1) // 2  # a 5 mm calcar
    assert calcar_edges >= (5.0 / surface if surface else 2)


_KILLED_RUN = """
import os, sys
sys.path.insert(0, {here!r})
from test_remesh_run import grow_or_resorb, make_case
import hipstab.feedback.history as history
from hipstab.feedback import run
history.ROWS_PER_CHUNK = 1  # each row committed as it is written: a kill keeps them all
calls = [0]
def dies(*args):
    calls[0] += 1
    if calls[0] > {limit}:
        os._exit(9)  # killed: no clean-up, no flush
    return grow_or_resorb(*args)
run(make_case(n=4, every=2), {out!r}, increment=dies, quiet=True)
"""

_RESUME = """
import sys
sys.path.insert(0, {here!r})
from test_remesh_run import grow_or_resorb
from hipstab.feedback import resume
resume({out!r}, increment=grow_or_resorb, quiet=True)
"""


def test_a_run_killed_after_a_remesh_resumes_bit_identically_in_a_new_process(tmp_path):
    import os
    import subprocess
    import sys

    calls = {"n": 0}

    def counted(*args):
        calls["n"] += 1
        return grow_or_resorb(*args)

    run(make_case(n=4, every=2), tmp_path / "full", increment=counted, quiet=True, figures=False)
    here, part = os.path.dirname(os.path.abspath(__file__)), str(tmp_path / "part")
    killed = subprocess.run([sys.executable, "-c", _KILLED_RUN.format(
        here=here, limit=int(0.85 * calls["n"]), out=part)], capture_output=True, text=True)
    assert killed.returncode == 9, killed.stderr
    assert History.open(tmp_path / "part" / "history.zarr").remeshed_rows()[:2].tolist() == [False, True]
    subprocess.run([sys.executable, "-c", _RESUME.format(here=here, out=part)], check=True,
                   capture_output=True)
    a = _arrays(History.open(tmp_path / "full" / "history.zarr"))
    b = _arrays(History.open(tmp_path / "part" / "history.zarr"))
    assert a.keys() == b.keys()
    for name in a:
        assert a[name].tobytes() == b[name].tobytes(), name


def test_history_rows_hold_each_iterations_mesh(tmp_path):
    s = run(make_case(n=3, every=1), tmp_path / "r", increment=grow_or_resorb, quiet=True)
    h = History.open(tmp_path / "r" / "history.zarr")
    assert h.remeshing and s["metrics"]["remeshes"] == 3
    for row in range(3):
        nodes, elements, region = h.mesh(row)
        assert len(nodes) == h.scalar("n_nodes")[row] and np.isfinite(nodes).all()
        assert elements.max() == len(nodes) - 1 and elements.min() == 0
        assert len(region) == len(elements) == h.scalar("n_elements")[row]
    # the interface sites stay where they are (only the two end nodes per side, which the
    # calcar/corner and endosteal surfaces share, move with those surfaces)
    side = np.asarray(h.attrs["site_side"])
    inner = np.ones(len(side), bool)
    for sd in ("medial", "lateral"):
        idx = np.flatnonzero(side == sd)
        inner[idx[[0, -1]]] = False
    for k in ("x", "y"):
        assert (h.site(k)[:, inner] == h.site(k)[0, inner]).all()
    # the VTU series follows the meshes
    import meshio

    sizes = {len(meshio.read(tmp_path / "r" / "vtu" / f"iter_{k:04d}.vtu").points) for k in (1, 2, 3)}
    assert sizes == set(h.scalar("n_nodes").astype(int).tolist())


def test_remeshing_off_keeps_the_fixed_mesh_history(tmp_path):
    run(make_case(n=2, remesh="false"), tmp_path / "r", increment=grow_or_resorb, quiet=True, figures=False)
    h = History.open(tmp_path / "r" / "history.zarr")
    assert not h.remeshing and "mesh_elements" not in h.group
    assert not h.remeshed_rows().any()
    n0 = h.group["mesh_nodes"].shape[1]
    assert (h.scalar("n_nodes") == n0).all()


def test_a_model_that_cannot_remesh_is_refused_before_running(tmp_path):
    # the 3-D model has no ``remeshed`` (global_axisym and global_sideplate have)
    case = loads(CASE.format(n=1, remesh="true", every=0, jac=0.2, below=0.3, surface=0.0, counts="", detach="none",
                             offset="false", ends="follow").replace("global_sideplate", "global_3d"))
    with pytest.raises(InputError, match="cannot remesh"):
        run(case, tmp_path / "r", increment=grow_or_resorb, quiet=True)
    assert not (tmp_path / "r" / "history.zarr").exists()


class _Failing:
    """A side-plate model whose remesher always fails."""

    def __init__(self, model):
        self._model = model

    def __getattr__(self, name):
        return getattr(self._model, name)

    def remeshed(self, geometry, size_mm, refine=False):
        raise RemeshError("test: no mesh")


def _one_iteration(case, failing: bool):
    ctx, geometry = setup(resolve(case), "database", increment=grow_or_resorb)
    if failing:
        ctx = attrs.evolve(ctx, model=_Failing(ctx.model))
    state = initial_state(ctx, 1.0)
    rec, _, new_geometry = iterate(ctx, state, geometry)
    return rec, geometry, new_geometry


def test_a_failed_remesh_of_a_usable_mesh_keeps_the_moved_mesh():
    rec, geometry, new = _one_iteration(make_case(n=1, every=1), failing=True)
    assert rec.status == "running" and rec.scalars["remeshed"] == 0.0
    assert new.mesh.n_nodes == geometry.mesh.n_nodes  # moved, not remeshed


def test_an_outline_that_cannot_be_meshed_ends_the_run_with_the_reason():
    # every move counts as distorted (threshold 1): remeshing is due and fails
    rec, geometry, new = _one_iteration(make_case(n=1, every=0, jac=1.0, below=1.0), failing=True)
    assert rec.status == "unmeshable"
    assert "can no longer be meshed" in rec.reason and "test: no mesh" in rec.reason
    assert new is geometry  # the move is not applied, as for distortion


def test_remeshing_replaces_the_distortion_stop():
    off = make_case(n=1, remesh="false", jac=1.0)
    rec, _, _ = _one_iteration(off, failing=False)
    assert rec.status == "distortion"
    # same threshold with remeshing on: the new mesh is taken (it is better than the moved
    # one) and, being below the threshold too, is reported as unmeshable, not distortion
    rec, _, _ = _one_iteration(make_case(n=1, every=0, jac=1.0, below=1.0), failing=False)
    assert rec.status == "unmeshable" and "worst scaled Jacobian" in rec.reason


def test_sliding_ends_change_nothing_until_an_end_zone_detaches(tmp_path):
    # grow_or_resorb detaches no site in these 3 iterations: slide must be follow, bit for bit
    for ends in ("follow", "slide"):
        run(make_case(n=3, every=2, offset="true", ends=ends), tmp_path / ends,
            increment=grow_or_resorb, quiet=True, figures=False)
    a = _arrays(History.open(tmp_path / "follow" / "history.zarr"))
    b = _arrays(History.open(tmp_path / "slide" / "history.zarr"))
    assert not a["sites/detached"].any()
    for name in a:  # the resorbed- and detached-length series also count, with slide, the stem
        # surface an end left by following its surface (metrics.interface_length): a metric,
        # not a state
        if name.startswith(("scalars/interface_resorbed_", "scalars/interface_detached_")):
            continue
        assert a[name].tobytes() == b[name].tobytes(), name
