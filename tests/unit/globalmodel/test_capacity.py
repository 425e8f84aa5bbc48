"""Load capacity λ*: the bisection itself, and a push-out test against closed forms."""

import attrs
import numpy as np
import pytest

from hipstab.globalmodel.analysis import two_state_analysis
from hipstab.globalmodel.capacity import bracket_and_bisect, load_capacity_factor
from hipstab.config.materials import Material
from hipstab.plugins.global_axisym.model import AxisymModel


@pytest.mark.parametrize("limit", [0.013, 0.4, 1.0, 2.7, 37.0])
def test_bisection_brackets_a_monotone_limit(limit):
    lam, calls = bracket_and_bisect(lambda x: x <= limit, rtol=1e-3)
    assert lam <= limit < lam * (1 + 1.01e-3)
    assert calls < 40


def test_bisection_ends():
    assert bracket_and_bisect(lambda x: True, lam_max=64.0)[0] == 64.0
    assert bracket_and_bisect(lambda x: False)[0] == 0.0
    # a known outcome at λ = 1 is not asked again
    seen = []
    bracket_and_bisect(lambda x: seen.append(x) or x < 3.0, known_one=True)
    assert 1.0 not in seen


MU, DELTA, RI, RO = 0.3, 0.01, 10.0, 15.0


def _pushout(level, nu):
    """Axisymmetric stem in a bone tube, held by interference and friction only, pushed
    axially (the stem tip is free: the canal below it is empty)."""
    model = AxisymModel()
    geo = model.build(level, Material(200000.0, nu))
    geo = attrs.evolve(geo, materials={"bone": Material(18000.0, nu), "stem": Material(200000.0, nu)})
    loads = model.loads(geo, axial_N=1000.0)
    return model, geo, loads


@pytest.mark.parametrize("level", ["coarse", "default"])
def test_pushout_capacity_matches_closed_form(level):
    """ν = 0: the axial push does not change the interface pressure, so the push-out force
    is f·Σ P_rest·A (the discrete closed form, to the bisection tolerance), and close to
    Lamé's shrink-fit pressure on the whole interface, F = 2π r L f p (end effects of the
    finite tube make the pressure non-uniform: measured +5%)."""
    model, geo, loads = _pushout(level, 0.0)
    rest = two_state_analysis(geo, MU, DELTA, 0.0 * loads).rest
    A = geo.interface.pairs.area
    discrete = MU * float(np.sum(rest.pressure * A))
    cap = load_capacity_factor(geo, MU, DELTA, loads, rtol=0.002)
    F = cap["factor"] * 1000.0
    assert discrete * 0.99 <= F <= discrete * 1.003
    length = model.bone_length - model.stem_tip_z
    p = DELTA / (RI * ((RO**2 + RI**2) / (RO**2 - RI**2) / 18000.0 + 1.0 / 200000.0))
    lame = 2 * np.pi * RI * length * MU * p
    assert abs(F / lame - 1.0) < 0.08


def test_pushout_capacity_is_the_coulomb_limit_under_load():
    """ν > 0: the push changes the pressure (Poisson), so Σ f·P_rest·A is not the capacity;
    at λ* every pair slips and the carried load equals f·Σ P·A of the loaded state."""
    model, geo, loads = _pushout("coarse", 0.28)
    cap = load_capacity_factor(geo, MU, DELTA, loads, rtol=0.002)["factor"]
    res = two_state_analysis(geo, MU, DELTA, cap * loads)
    assert res.equilibrium
    A = geo.interface.pairs.area
    carried = cap * 1000.0
    assert abs(MU * np.sum(res.peak.pressure * A) / carried - 1.0) < 0.01
    assert np.mean(res.peak.status == "slip") > 0.9
    assert not two_state_analysis(geo, MU, DELTA, cap * 1.01 * loads).equilibrium


def test_warm_trials_that_newton_fails_go_along_the_load_path_first(monkeypatch):
    """With ``warm``, a trial whose Newton iteration fails is solved along the path from the
    largest carried load (analysis.continue_load) before the reference solver decides: a
    trial forced to fail once gives the same λ* as without, and no extra fallback (the
    reference still confirms the trials beyond the limit)."""
    import hipstab.globalmodel.capacity as capacity

    model, geo, loads = _pushout("coarse", 0.28)
    real = capacity.solve

    def run(force: bool):
        seen = {"forced": 0, "fallback": 0}

        def flaky(problem, start, options):
            state = real(problem, start, options)
            seen["fallback"] += int(state.timings.get("fallback", 0))
            if force and not options.fallback and np.abs(problem.f).max() > 0 and not seen["forced"]:
                seen["forced"] += 1
                return attrs.evolve(state, converged=False, slipped=False, reason="forced failure")
            return state

        monkeypatch.setattr(capacity, "solve", flaky)
        lam = load_capacity_factor(geo, MU, DELTA, loads, rtol=0.002, warm=True)["factor"]
        return lam, seen

    plain, seen_plain = run(False)
    forced, seen_forced = run(True)
    assert seen_forced["forced"] == 1 and seen_forced["fallback"] == seen_plain["fallback"]
    assert forced == pytest.approx(plain, rel=0.002)


def test_3d_pushout_capacity_is_the_coulomb_limit():
    """3-D femur without taper or calcar cut, ν = 0, pushed axially: at λ* the carried load is
    μ Σ λ of the loaded state (the closed pairs slip, on the cone's edge), within 2 % of the rest state's
    μ Σ λ_rest (the axial push hardly changes the normal forces), and λ* · 1.05 finds no
    equilibrium. (The bracket starts at 0.9 of the rest state's limit: fewer trials; any start
    gives a λ* within the same tolerance.)"""
    from hipstab.plugins.global_3d.model import Global3DModel

    model = Global3DModel(taper=0.0, calcar_drop=0.0, high_order="elastic")   # none: inverted
    geo = model.build("coarse", Material(200000.0, 0.0), {"around": 8, "along": 8})
    geo = attrs.evolve(geo, materials={"bone": Material(18000.0, 0.0), "stem": Material(200000.0, 0.0)})
    loads = model.loads(geo, moment_Nmm=0.0, axial_N=1000.0)
    rest = two_state_analysis(geo, MU, DELTA, loads).rest
    discrete = MU * float(rest.contact.force_n.sum())
    cap = load_capacity_factor(geo, MU, DELTA, loads, rtol=0.01, known_one=True,
                               hint=0.9 * discrete / 1000.0, warm=True)       # as the loop calls it
    F = cap["factor"] * 1000.0
    at = two_state_analysis(geo, MU, DELTA, cap["factor"] * loads)
    assert at.equilibrium, at.reason
    assert abs(MU * at.peak.contact.force_n.sum() / F - 1.0) < 0.01
    closed = at.peak.contact.status != "open"
    assert np.mean(at.peak.contact.status[closed] == "slip") > 0.95
    assert abs(F / discrete - 1.0) < 0.02, (F, discrete)
    assert not two_state_analysis(geo, MU, DELTA, cap["factor"] * 1.05 * loads).equilibrium
