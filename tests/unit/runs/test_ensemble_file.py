"""The ensemble file: members built from the sampled values, every member checked before
anything runs, bad input as one line naming file, key and reason."""

import tomllib

import pytest

from hipstab.config.case import structure
from hipstab.runs.ensemble import run_ensemble
from hipstab.runs.ensemble_file import load_ensemble, member_case_toml
from hipstab.support.errors import InputError

BASE = """
title = "smooth axisymmetric stem"
[global]
model = "global_axisym"
mesh = "coarse"
implant_material = "steel"
[loads]
axial_N = 3000.0
[interface]
interference_mm = 0.01
[[interface.segments]]
model = "smooth"
[global.mesh_counts]
[run]
max_iterations = 2
"""

ENSEMBLE = """
base = "base.toml"
[sample]
method = "lhs"
n = 5
seed = 3
[distributions]
"interface.interference_mm" = { dist = "uniform", low = 0.002, high = 0.02 }
"materials.bone.E_MPa" = { dist = "normal", mean = 18000, sd = 2000 }
"run.max_iterations" = { dist = "uniform", low = 1, high = 4 }
"global.implant_material" = { dist = "choice", values = ["steel", "titanium"] }
"""


@pytest.fixture
def files(tmp_path):
    (tmp_path / "base.toml").write_text(BASE)
    (tmp_path / "e.toml").write_text(ENSEMBLE)
    return tmp_path


def test_members_carry_their_sampled_inputs(files):
    ens = load_ensemble(files / "e.toml")
    assert len(ens.members) == 5 and [m.name for m in ens.members] == ["000", "001", "002", "003", "004"]
    for m in ens.members:
        inputs = dict(m.inputs)
        assert m.case.interface.interference_mm == inputs["interface.interference_mm"]
        assert m.case.materials["bone"].E_MPa == inputs["materials.bone.E_MPa"]
        assert m.case.materials["bone"].nu == 0.28  # the built-in bone's other values
        assert m.case.run.max_iterations == round(inputs["run.max_iterations"])  # an int key
        assert m.case.global_.implant_material == inputs["global.implant_material"]
        assert m.case.run.capacity_every == 0  # λ* at the first and last iteration
        assert m.resolved.bone.E_MPa == inputs["materials.bone.E_MPa"]
        # case.toml is the member's case exactly
        assert structure(tomllib.loads(member_case_toml(m.case))) == m.case
    assert ens.plan() == load_ensemble(files / "e.toml").plan()  # the seed fixes the members


def test_compare_overrides_make_design_b_on_the_same_inputs(files):
    (files / "c.toml").write_text(ENSEMBLE + '\n[compare]\nlabels = ["steel load", "double load"]\n'
                                  'overrides = { "loads.axial_N" = 6000.0 }\n')
    ens = load_ensemble(files / "c.toml")
    for m in ens.members:
        assert m.case_b.loads.axial_N == 6000.0 and m.case.loads.axial_N == 3000.0
        assert m.case_b.interface.interference_mm == m.case.interface.interference_mm
    assert ens.labels == ("steel load", "double load")


@pytest.mark.parametrize("text, field, words", [
    ("bogus = 1\n" + ENSEMBLE, "bogus", "unknown key"),
    (ENSEMBLE.replace('base = "base.toml"', 'base = "nowhere.toml"'), "base", "not found"),
    (ENSEMBLE.replace("[sample]", "[sample]\nsize = 3"), "sample.size", "unknown key"),
    (ENSEMBLE.replace('method = "lhs"', 'method = "sobol"'), "sample.n", "power of 2"),
    (ENSEMBLE.replace('"run.max_iterations"', '"run.nothere"'), "run", "unknown key(s) nothere"),
    (ENSEMBLE.replace('"run.max_iterations"', '"nothere.x"'), "distributions.nothere.x",
     "not a table"),
    (ENSEMBLE.replace('"titanium"', '"unobtainium"'), "global.implant_material", "unknown material"),
    (ENSEMBLE.replace("sd = 2000", "sd = -1"), "distributions.materials.bone.E_MPa.sd", "> 0"),
    (ENSEMBLE.replace("low = 0.002", "low = -0.5"), "interface.interference_mm", ""),
    (ENSEMBLE + '[compare]\nbase = "base.toml"\noverrides = { "loads.axial_N" = 1.0 }\n', "compare",
     "either"),
    (ENSEMBLE + '[compare]\noverrides = { "interface.interference_mm" = 0.01 }\n',
     "compare.overrides.interface.interference_mm", "also sampled"),
    (ENSEMBLE + '[members]\nfigures = "yes"\n', "members.figures", "true or false"),
    ('times = [0, 10, 5]\n' + ENSEMBLE, "times", "increasing"),
])
def test_bad_ensemble_files_are_one_line_naming_file_key_and_reason(files, text, field, words):
    (files / "bad.toml").write_text(text)
    with pytest.raises(InputError) as err:
        run_ensemble(files / "bad.toml", files / "out", workers=0, quiet=True)
    assert err.value.field == field and words in str(err.value)
    assert "bad.toml" in str(err.value) and "\n" not in str(err.value)
    assert not (files / "out").exists()  # every member is checked before anything is written
