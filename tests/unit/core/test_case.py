"""Case files: strict structuring, round trip, and bad-input messages (docs/spec.md §9.1, §11)."""

import math

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from hipstab.config import case as C
from hipstab.support.errors import InputError
from hipstab.config.materials import Material

MINIMAL = '[global]\nmodel = "global_sideplate"\n[[interface.segments]]\nmodel = "screw"\n'


def test_minimal_case_defaults():
    c = C.loads(MINIMAL)
    assert c.interface.coulomb_f == 0.3
    assert c.remodeling.s0_plus == 0.00132
    assert c.run.max_iterations == 300
    assert c.interface.segments[0].side == "both"


fractions = st.floats(0.05, 0.95).map(lambda x: round(x, 3))
finite = st.floats(0.0, 1e3, allow_nan=False, allow_infinity=False)


@st.composite
def segments(draw):
    cut = draw(fractions)
    med = draw(st.sampled_from(["screw", "bead", "smooth"]))
    return (
        C.SegmentSpec(side="both", from_=0.0, to=cut, model=med,
                      initial_ingrowth_mm=draw(st.floats(0.0, 0.5)),
                      wall=draw(st.sampled_from(C.WALLS))),
        C.SegmentSpec(side="medial", from_=cut, to=1.0, model="smooth",
                      coulomb_f=draw(st.none() | st.floats(0.0, 0.5))),
        C.SegmentSpec(side="lateral", from_=cut, to=1.0, model="slot",
                      interference_mm=draw(st.none() | st.floats(0.0, 0.1))),
    )


interference = st.floats(0.0, 0.1) | st.lists(
    st.tuples(st.floats(0.0, 0.1)), min_size=1, max_size=4).map(
    lambda vals: tuple((i / max(len(vals) - 1, 1), v[0]) for i, v in enumerate(vals)))

cases = st.builds(
    C.Case,
    global_=st.builds(C.GlobalSection, model=st.sampled_from(["global_axisym", "global_sideplate"]),
                      variant=st.sampled_from(["A", "B"]), mesh=st.sampled_from(C.MESHES),
                      params=st.dictionaries(st.sampled_from(["bone_length_mm", "r_mm"]), finite,
                                             max_size=2)),
    interface=st.builds(C.InterfaceSection, segments=segments(), interference_mm=interference,
                        coulomb_f=st.floats(0.0, 0.5)),
    title=st.text(st.characters(blacklist_categories=("Cc", "Cs")), max_size=20),
    loads=st.builds(C.Loads, moment_Nmm=finite, axial_N=finite),
    remodeling=st.builds(C.RemodelingSection, periosteal=st.booleans()),
    run=st.builds(C.RunSection, max_iterations=st.integers(1, 1000),
                  local=st.sampled_from(C.LOCAL_MODES), max_time=st.just(math.inf) | finite.filter(bool)),
    materials=st.dictionaries(st.sampled_from(["peek", "cocr"]),
                              st.builds(Material, E_MPa=st.floats(1.0, 3e5), nu=st.floats(0.0, 0.49)),
                              max_size=2),
)


@settings(max_examples=60, deadline=None)
@given(cases)
def test_round_trip(case):
    assert C.structure(C.unstructure(case)) == case


@settings(max_examples=30, deadline=None)
@given(cases)
def test_round_trip_through_toml_text(case):
    toml = to_toml(C.unstructure(case))
    assert C.loads(toml) == case


def to_toml(data, prefix=""):
    """A tiny TOML writer for the test (tables, arrays of tables, scalars, nested lists)."""
    import json

    def scalar(x):
        if isinstance(x, bool):
            return "true" if x else "false"
        if isinstance(x, float):
            return "inf" if x == math.inf else repr(x)
        if isinstance(x, list):
            return "[" + ", ".join(scalar(y) for y in x) + "]"
        return json.dumps(x, ensure_ascii=False)

    lines, tables = [], []
    for k, x in data.items():
        if isinstance(x, dict):
            tables.append((k, x))
        elif isinstance(x, list) and x and isinstance(x[0], dict):
            tables.append((k, x))
        else:
            lines.append(f"{json.dumps(k)} = {scalar(x)}")
    out = "\n".join(lines) + "\n"
    for k, x in tables:
        name = f"{prefix}{json.dumps(k)}"
        if isinstance(x, list):
            for item in x:
                out += f"[[{name}]]\n" + to_toml(item, name + ".")
        else:
            out += f"[{name}]\n" + to_toml(x, name + ".")
    return out


BAD = {
    "wrong type (string for float)": ('[interface]\ncoulomb_f = "2.5"\n', "interface.coulomb_f"),
    "float for int": ('[run]\nmax_iterations = 3.9\n', "run.max_iterations"),
    "int for bool": ('[remodeling]\nperiosteal = 1\n', "remodeling.periosteal"),
    "unknown key": ('[interface]\nfrictoin = 0.2\n', "interface"),
    "negative length": ('[interface]\ninterference_mm = -0.01\n', "interface.interference_mm"),
    "fraction outside [0, 1]": ("", "interface.segments[0].to"),
    "bad literal": ('[run]\nlocal = "lookup"\n', "run.local"),
    "surface size above the remesh size": ('[run]\nremesh_size_mm = 2.0\nremesh_surface_size_mm = 3.0\n',
                                           "run.remesh_surface_size_mm"),
}


@pytest.mark.parametrize("what", sorted(BAD))
def test_bad_values_name_the_field(what):
    extra, field = BAD[what]
    seg = '[[interface.segments]]\nmodel = "screw"\n' + ("to = 1.5\n" if "fraction" in what else "")
    text = '[global]\nmodel = "global_axisym"\n' + extra + seg
    with pytest.raises(InputError) as err:
        C.loads(text, "bad.toml")
    assert err.value.file == "bad.toml"
    assert err.value.field == field, str(err.value)
    assert "\n" not in str(err.value)


def test_remesh_surface_size_defaults_to_no_size_control():
    assert C.RunSection().remesh_surface_size is None  # 0: remesh_size_mm
    assert C.RunSection(remesh_surface_size_mm=4.0).remesh_surface_size is None
    assert C.RunSection(remesh_surface_size_mm=0.625).remesh_surface_size == 0.625


def test_overlapping_segments():
    text = ('[global]\nmodel = "global_axisym"\n[[interface.segments]]\nto = 0.6\n'
            '[[interface.segments]]\nfrom = 0.5\n')
    with pytest.raises(InputError, match="overlaps") as err:
        C.loads(text, "c.toml")
    assert err.value.field == "interface.segments[1]"


def test_gap_between_segments():
    text = ('[global]\nmodel = "global_axisym"\n[[interface.segments]]\nto = 0.4\n'
            '[[interface.segments]]\nfrom = 0.5\n')
    with pytest.raises(InputError, match="gap"):
        C.loads(text, "c.toml")


def test_missing_required_table():
    with pytest.raises(InputError) as err:
        C.loads('[global]\nmodel = "global_axisym"\n', "c.toml")
    assert err.value.field == "interface"
