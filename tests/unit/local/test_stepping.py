"""Step control (src/hipstab/local/stepping.py): oscillation detection ignores round-off (issue 12)."""

from hipstab.local.stepping import MIN_SCALE, StepControl


def test_round_off_at_rest_is_not_an_oscillation():
    # B at rest on a bonded wall: Δh_b flips between ±1e-17 mm from the re-seeding while the
    # middle still falls steadily. The old flip test halved the scale every step and reported
    # the front pinned ("equilibrium") after ten steps.
    ctrl = StepControl(0.002)
    for k in range(40):
        ctrl.accept(1.0, (-1) ** k * 1e-17, -1e-5)
    assert ctrl.scale == 1.0 and not ctrl.pinned


def test_a_real_oscillation_still_pins_the_front():
    ctrl = StepControl(0.002)
    for k in range(12):
        ctrl.accept(1.0, (-1) ** k * 1e-4, (-1) ** k * 1e-4)
    assert ctrl.scale < MIN_SCALE and ctrl.pinned


def test_reversal_across_a_rest_counts_once():
    # +, round-off, round-off, −: the direction is compared with the last directed change
    ctrl = StepControl(0.002)
    for d in (1e-4, 1e-18, -1e-18, -1e-4):
        ctrl.accept(1.0, d, -1e-5)
    assert ctrl.scale == 0.5 * 1.0


def test_a_front_that_folds_ends_the_trajectory_as_unmeshable():
    """The bead's resorbing front wraps round the bead at σ = (−5, 2) MPa from h0 = 0.25 mm
    until its cell cannot be meshed: the trajectory ends there with its own status (it used
    to raise and stop the database build), and h_b is still a valid ingrowth."""
    import numpy as np

    from hipstab.local import LocalSettings, simulate
    from hipstab.registry import get_registry

    bead = get_registry().local_model("bead")()
    res = simulate(bead, -5.0, 2.0, 0.25, "roller", LocalSettings(), t_end=1e6)
    assert res.status == "unmeshable"
    assert res.steps > 100 and len(res.h_b) == res.steps + 1
    assert np.all(np.isfinite(res.h_b)) and bead.h_min <= res.h_b[-1] <= bead.h_max
