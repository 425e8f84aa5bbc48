"""docs/case-file.md is what hipstab.config.casedoc generates from the case classes."""

from pathlib import Path

import attrs

from hipstab.config import case as C
from hipstab.config.casedoc import TABLES, describe_range, render

DOC = Path(__file__).resolve().parents[3] / "docs" / "case-file.md"


def test_the_case_file_reference_is_current():
    assert DOC.read_text(encoding="utf-8") == render(), (
        "docs/case-file.md is stale: python -m hipstab.config.casedoc > docs/case-file.md")


def test_every_case_key_is_in_the_reference():
    text = render()
    for _, cls, only in TABLES:
        for f in attrs.fields(cls):
            if only is None or f.name in only:
                key = {"from_": "from", "global_": "global"}.get(f.name, f.name)
                if not attrs.has(f.type if not isinstance(f.type, str) else type(None)):
                    assert f"| `{key}` |" in text or key in ("loads", "remodeling", "run"), key


def test_ranges_are_read_from_the_validators():
    fields = {f.name: f for f in attrs.fields(C.SegmentSpec)}
    assert describe_range(fields["side"].validator) == ('one of `"medial"`, `"lateral"`, `"anterior"`, '
                                                        '`"posterior"`, `"both"`')
    assert describe_range(fields["from_"].validator) == "0 … 1"
    assert describe_range(fields["coulomb_f"].validator) == "[0, 2], or absent"
    run = {f.name: f for f in attrs.fields(C.RunSection)}
    assert describe_range(run["max_iterations"].validator) == "[1, 1e+06]"
    from hipstab.config.materials import Material

    nu = {f.name: f for f in attrs.fields(Material)}["nu"]
    assert describe_range(nu.validator) == "> -1 and < 0.5"
