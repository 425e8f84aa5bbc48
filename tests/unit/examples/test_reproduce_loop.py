"""examples/reproduce_loop.py: the criteria of the global-loop comparisons."""

import sys
from pathlib import Path

import pytest

EX = Path(__file__).resolve().parents[3] / "examples"
sys.path.insert(0, str(EX))

import reproduce_loop as rl  # noqa: E402


def _v(calcar=1.0, corner=1.0, med=0.0, lat=0.0, hm=0.0, hl=0.0, f=1.0, detached=0):
    return dict(calcar=calcar, corner=corner, iface_med=med, iface_lat=lat, hump_med=hm,
                hump_lat=hl, f_eff=f, detached=detached)


def test_similar_is_relative_above_the_floor_and_absolute_below():
    assert rl.similar(1.0, 0.8, "calcar") and not rl.similar(1.0, 0.7, "calcar")
    assert rl.similar(0.05, 0.0, "calcar")            # below the 0.1 mm² floor
    assert rl.similar(0.15, 0.0, "iface_med") and not rl.similar(25.0, 0.0, "iface_med")  # 0.2 mm² floor


@pytest.mark.parametrize("kind, a, b, holds", [
    ("similar", _v(), _v(calcar=1.1), True),
    ("similar", _v(), _v(med=25.0, detached=30), False),
    ("coating", _v(med=70.0, lat=80.0), _v(med=25.0, lat=24.0), True),
    ("coating", _v(), _v(), False),                   # "more" is strict
    ("friction", _v(f=2.7), _v(f=2.0), True),
    ("humps", _v(hm=0.04, hl=0.02), _v(hm=0.06, hl=0.01), True),
    ("humps", _v(hm=0.06, hl=0.01), _v(hm=0.04, hl=0.0), False),
])
def test_verdicts(kind, a, b, holds):
    ok, text = rl.verdict(kind, 300.0, {"x": a, "y": b}, ("x", "y"))
    assert ok is holds and "x vs y at t 300" in text
    if not ok and kind in ("similar", "coating"):
        assert "detached" in rl.cause(kind, {"x": a, "y": b}, ("x", "y"))


def test_stiffer_stem_ordering():
    vals = {"s": _v(0.47, 0.46), "t": _v(0.46, 0.43), "b": _v(0.20, 0.40)}
    assert rl.verdict("stiffer", 302.0, vals, ("s", "t", "b"))[0]
    vals["b"] = _v(0.5, 0.4)
    assert not rl.verdict("stiffer", 302.0, vals, ("s", "t", "b"))[0]


def test_every_comparison_names_shipped_cases():
    for _, _, groups, _ in rl.COMPARISONS:
        for g in groups:
            for name in g:
                assert rl.case_path(name).exists(), name


def test_extra_cases_sort_after_their_originals_and_options_have_plain_directory_names():
    assert sorted(["t7c6n", "t7c1", "t7c10", "t7c1n", "t7c6"], key=rl._key) == ["t7c1", "t7c1n", "t7c6", "t7c6n", "t7c10"]
    assert sorted(["t7c1", "t6c1b", "t6c2", "t6c1"], key=rl._key) == ["t6c1", "t6c1b", "t6c2", "t7c1"]
    assert all(rl.case_path(n).exists() for n in rl.EXTRA_CASES)
    for option in list(rl.OPTIONS) + list(rl.TROCHANTER_OPTIONS):
        assert rl._slug(option).isascii() and " " not in rl._slug(option)


CAP = "peak state: no equilibrium: friction capacity exceeded"
NC = "peak state: contact Newton iteration did not converge in 71 steps"


@pytest.mark.parametrize("bead, screw, sooner", [
    (dict(status="failure", time=50.0, reason=CAP), dict(status="distortion", time=1800.0), True),
    (dict(status="failure", time=50.0, reason=CAP), dict(status="failure", time=40.0, reason=CAP), False),
    (dict(status="failure", time=50.0, reason=NC), dict(status="distortion", time=1800.0), False),
    (dict(status="failure", time=50.0, reason=CAP), dict(status="failure", time=40.0, reason=NC), True),
    (dict(status="distortion", time=1800.0), dict(status="distortion", time=1800.0), False),
])
def test_beads_fail_sooner_only_by_a_mechanical_failure(bead, screw, sooner):
    assert rl._fails_sooner(bead, screw) is sooner


def test_a_failure_says_whether_the_solvers_or_the_interface_gave_up():
    nc = dict(status="failure", time=1090.0, iterations=46,
              reason="peak state: contact Newton iteration did not converge in 71 steps")
    mech = dict(status="failure", time=63.0, iterations=4, reason="peak state: no equilibrium: friction capacity exceeded")
    assert rl._fails("t7c1", nc) == "t7c1 fails at t 1090 (contact non-convergence)"
    assert rl._fails("t7c1", mech) == "t7c1 fails at t 63"
    assert "non-convergence" not in rl._how(dict(status="distortion", time=1805.0, iterations=88, reason="x"))
