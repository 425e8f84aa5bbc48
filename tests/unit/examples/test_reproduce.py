"""examples/reproduce.py: the job list and the renderer's verdicts (no simulation run)."""

import sys
from pathlib import Path

import pytest

EX = Path(__file__).resolve().parents[3] / "examples"
sys.path.insert(0, str(EX))

import reproduce  # noqa: E402
import reproduce_text as rt  # noqa: E402


def _r(kind, sx, sy, h0, wall, ds, h_m, h_b, plan="default", step=0.002, status="equilibrium"):
    return dict(job=[kind, sx, sy, h0, wall, ds, plan, step], h_m=h_m, h_b=h_b, status=status, steps=10)


def test_job_list_covers_table1_at_every_depth():
    jobs = reproduce.jobs(quick=False)
    slot = {(j[0], j[3], j[4], j[5]) for j in jobs if j[0].startswith("slot") and j[6] == "default"}
    for xi, wall, corner, _, _ in reproduce.TABLE1:
        for ds in reproduce.DS + (reproduce.DS_FINEST,):
            assert (f"slot:{corner}", xi, wall, ds) in slot
    assert len(jobs) == len({tuple(j[:-1]) for j in jobs})     # no duplicate simulation


@pytest.mark.parametrize("got, verdict", [((-0.0220, 0.0255), "agrees"), ((0.0051, 0.1000), "disagrees"),
                                          ((-0.0226, 0.0100), "disagrees")])
def test_table1_verdict(got, verdict):
    ds = rt._default_ds()
    res = [_r("slot:none", -20.0, -20.0, 0.01, "fixed", ds, *got)]
    data = dict(results=res, table5={v: dict(R=1, r=1, h_i=1, w_i=1, h_b=1, w_b=1, h_p=1, w_p=1) for v in "AB"})
    text = rt.render(data, reproduce.TABLE1[:1], (ds,))
    row = next(line for line in text.splitlines() if line.startswith("| §3.2–3.3, Table 1"))
    assert f"| {verdict} |" in row


def _ms(inner, end):
    """A mesh study whose fine mesh differs from the coarse one by ``inner`` MPa away from the
    ends and by ``end`` MPa at the two end nodes."""
    y = [60.0 + 5.0 * k for k in range(21)]
    line = lambda d, e: {"y": y, "sigma_tt": [-10.0 + (e if k in (0, 20) else d) for k in range(21)],  # noqa: E731
                         "sigma_nn": [0.0] * 21, "tau_nt": [0.0] * 21}
    return {"coarse": {"nodes": 100, "medial": line(0.0, 0.0), "lateral": line(0.0, 0.0)},
            "fine": {"nodes": 200, "medial": line(inner, end), "lateral": line(inner, end)}}


@pytest.mark.parametrize("inner, end, away, everywhere", [(1.0, 2.0, "agrees", "agrees"),
                                                          (1.0, 6.0, "agrees", "disagrees"),
                                                          (4.5, 6.0, "disagrees", "disagrees")])
def test_mesh_study_verdicts_follow_the_4_mpa_finding(inner, end, away, everywhere):
    tally = rt.Tally()
    rt._mesh_study([], _ms(inner, end), tally)
    (ref1, *_, v1, _), (ref2, *_, v2, _) = tally.rows
    assert ref1.startswith("§5.5") and ref2 == "§5.5" and (v1, v2) == (away, everywhere)
