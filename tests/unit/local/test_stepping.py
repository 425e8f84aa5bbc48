"""Step control (core/local/stepping.py): oscillation detection ignores round-off (issue 12)."""

from hipstab.core.local.stepping import MIN_SCALE, StepControl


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
