"""``params`` tables in case files: structured by the plugin's own class, old keys kept,
initial ingrowth checked against the model's range, the case's stimulus in the local settings."""

from __future__ import annotations

import pytest

from hipstab.config.case import loads
from hipstab.support.errors import InputError
from hipstab.config.resolve import resolve

BASE = '''
[global]
model = "global_axisym"
{glob}
[interface]
{iface}
[[interface.segments]]
from = 0.0
to = 0.5
model = "screw"
initial_ingrowth_mm = {h}
{params}
[[interface.segments]]
from = 0.5
to = 1.0
model = "smooth"
'''


def _resolve(h=0.25, params="", glob="", iface=""):
    return resolve(loads(BASE.format(h=h, params=params, glob=glob, iface=iface), "c.toml"), "c.toml")


def test_segment_params_reach_the_model():
    r = _resolve(params="params = { tooth_height_mm = 0.3, half_angle_deg = 25 }")
    m = r.segments[0].model
    assert (m.tooth_height_mm, m.half_angle_deg) == (0.3, 25.0)
    assert m.h_max == pytest.approx(0.288)


@pytest.mark.parametrize("params, field, reason", [
    ('params = { tooth_height_mm = "0.3" }', "interface.segments[0].params.tooth_height_mm", "expected float"),
    ("params = { tooth_height_mm = 0.01 }", "interface.segments[0].params.tooth_height_mm", ">= 0.05"),
    ("params = { toth = 0.3 }", "interface.segments[0].params", "unknown parameter(s) toth of screw"),
    ("params = 3", "interface.segments[0].params", "expected a table"),
])
def test_bad_params_name_file_and_key(params, field, reason):
    with pytest.raises(InputError) as err:
        _resolve(params=params)
    assert err.value.file == "c.toml" and err.value.field == field and reason in err.value.reason
    assert "\n" not in str(err.value)


def test_initial_ingrowth_outside_the_model_range():
    with pytest.raises(InputError, match=r"segments\[0\].initial_ingrowth_mm: 0.4 mm is outside \[0.012, 0.288\]"):
        _resolve(h=0.4, params="params = { tooth_height_mm = 0.3 }")


def test_old_k_key_still_sets_the_parameter_and_conflicts_are_named():
    assert _resolve(iface="k_MPa_per_mm = 400.0").segments[0].model.k_MPa_per_mm == 400.0
    assert _resolve().segments[0].model.k_MPa_per_mm == 600.0
    with pytest.raises(InputError, match="interface.k_MPa_per_mm: .* contradicts"):
        _resolve(iface="k_MPa_per_mm = 400.0", params="params = { k_MPa_per_mm = 500.0 }")


def test_old_variant_key_and_global_params():
    text = BASE.format(h=0.25, params="", glob="", iface="").replace("global_axisym", "global_sideplate")
    side = text.replace('model = "global_sideplate"', 'model = "global_sideplate"\nvariant = "B"')
    assert resolve(loads(side)).global_model.variant == "B"
    via_params = text.replace('model = "global_sideplate"', 'model = "global_sideplate"\n'
                              '[global.params]\nvariant = "B"\nbone_length = 170')
    g = resolve(loads(via_params)).global_model
    assert (g.variant, g.bone_length) == ("B", 170.0)
    with pytest.raises(InputError, match="global.variant: global_axisym has no parameter 'variant'"):
        _resolve(glob='variant = "B"')
    with pytest.raises(InputError, match=r"global.params.variant: .*'C'"):
        resolve(loads(text.replace('model = "global_sideplate"',
                                   'model = "global_sideplate"\n[global.params]\nvariant = "C"')))


def test_smooth_segment_takes_no_params():
    text = BASE.format(h=0.25, params="", glob="", iface="").replace(
        'model = "smooth"', 'model = "smooth"\nparams = { x = 1.0 }')
    with pytest.raises(InputError, match=r"segments\[1\].params: a smooth segment"):
        resolve(loads(text))


def test_case_stimulus_reaches_the_local_settings_and_the_database_identity():
    from hipstab.database.grid import StressGrid, TimeGrid
    from hipstab.database.identity import digest, identity
    from hipstab.feedback.lookups import local_settings

    text = BASE.format(h=0.25, params="", glob="", iface="")
    default = local_settings(loads(text))
    sed = local_settings(loads(text + '\n[remodeling]\nstimulus = "strain_energy_density"\n'))
    assert default.stimulus == "volumetric" and sed.stimulus == "strain_energy_density"
    model = _resolve().segments[0].model
    ids = [identity(model, "roller", s, StressGrid(step=10.0), TimeGrid(), 7) for s in (default, sed)]
    assert ids[0]["settings"]["stimulus"] == "volumetric"
    assert digest(ids[0]) != digest(ids[1])


def test_local_simulation_uses_the_stimulus():
    from hipstab.local import LocalSettings, simulate

    model = _resolve().segments[0].model
    a = simulate(model, 0.0, -10.0, 0.2, settings=LocalSettings(max_steps=1))
    b = simulate(model, 0.0, -10.0, 0.2, settings=LocalSettings(max_steps=1, stimulus="strain_energy_density"))
    assert not (a.stimulus == b.stimulus).all()


def test_old_defaults_stored_in_old_cases_still_resolve():
    """Before params, every unstructured case carried variant "A", the abductor loads 0.0 and
    k 600: those stored cases (and run histories) resolve as before for every model."""
    r = _resolve(glob='variant = "A"', iface="k_MPa_per_mm = 600.0")
    assert r.segments[0].model.k_MPa_per_mm == 600.0
    text = BASE.format(h=0.25, params="", glob="", iface="") + "\n[loads]\nabductor_axial_N = 0.0\n"
    assert "abductor_axial_N" not in resolve(loads(text)).loads
    with pytest.raises(InputError, match="loads.abductor_axial_N: global_axisym takes no load"):
        resolve(loads(text.replace("abductor_axial_N = 0.0", "abductor_axial_N = 10.0")))
