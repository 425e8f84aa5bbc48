"""Case options for choices the dissertation leaves open (issue 12): τ_cap "none",
interference_rule, wall "free"; the interference rules themselves."""

import math

import numpy as np
import pytest

from hipstab.config import case as C
from hipstab.support.errors import InputError
from hipstab.feedback.sites import Sites, interference_now

HEAD = '[global]\nmodel = "global_axisym"\n'
SEG = '[[interface.segments]]\nmodel = "screw"\n'


def test_tau_cap_none_means_uncapped():
    c = C.loads(HEAD + '[interface]\ntau_cap_MPa = "none"\n' + SEG)
    assert c.interface.tau_cap_MPa == "none" and c.interface.tau_cap == math.inf
    assert C.structure(C.unstructure(c)) == c
    assert C.loads(HEAD + SEG).interface.tau_cap == 50.0


@pytest.mark.parametrize("value, reason", [('"unlimited"', "none"), ("-5.0", "(0, 1000]"), ("true", "")])
def test_bad_tau_cap_names_the_field(value, reason):
    with pytest.raises(InputError) as err:
        C.loads(HEAD + f"[interface]\ntau_cap_MPa = {value}\n" + SEG, "bad.toml")
    assert err.value.field == "interface.tau_cap_MPa" and reason in str(err.value)


def test_interference_rule_and_free_wall_are_case_options():
    c = C.loads(HEAD + '[interface]\ninterference_rule = "resorption"\n' + SEG + 'wall = "free"\n')
    assert c.interface.interference_rule == "resorption" and c.interface.segments[0].wall == "free"
    with pytest.raises(InputError) as err:
        C.loads(HEAD + '[interface]\ninterference_rule = "linear"\n' + SEG, "bad.toml")
    assert err.value.field == "interface.interference_rule"


def _sites(delta, h0):
    m = len(h0)
    z = np.zeros(m)
    return Sites(z, z, z, z, (), z, np.asarray(delta, float), z, z, np.asarray(h0, float))


def test_interference_rules():
    s = _sites([0.01, 0.01, 0.02, 0.0], [0.48, 0.48, 0.25, 0.0])
    h = np.array([0.50, 0.475, 0.20, 0.0])
    assert np.array_equal(interference_now("constant", s, h), s.interference)
    # grown: δ0; lost 5 µm: δ0 − 5 µm; lost 50 µm > δ0: closed to 0; smooth site: δ0
    assert np.allclose(interference_now("resorption", s, h), [0.01, 0.005, 0.0, 0.0])
    with pytest.raises(ValueError):
        interference_now("linear", s, h)


def test_until_resorbed_rule_drops_only_resorbed_coated_sites():
    z = np.zeros(3)
    group = np.array([0, 0, -1])                      # two coated sites, one smooth
    s = Sites(z, z, z, group, (), z, np.full(3, 0.01), np.array([0.02, 0.02, 0.0]), z,
              np.array([0.25, 0.25, 0.0]))
    got = interference_now("until_resorbed", s, np.array([0.10, 0.01, 0.0]))
    assert np.allclose(got, [0.01, 0.0, 0.01])


def test_free_wall_on_a_screw_segment_is_bad_input():
    from hipstab.config.resolve import resolve

    case = C.loads(HEAD + SEG + 'wall = "free"\n', "bad.toml")
    with pytest.raises(InputError) as err:
        resolve(case, "bad.toml")
    assert err.value.field == "interface.segments[0].wall" and "roller | fixed" in str(err.value)
