"""Cohort files: the shipped ones read; a bad row is one line naming file, row and field."""

from pathlib import Path

import pytest

from hipstab.clinical.cohort import read_cohort
from hipstab.support.errors import InputError

ROOT = Path(__file__).resolve().parents[3]
HEADER = "# a comment\nzone,months,pct,sd,n,source\n"
GOOD = "7,60,-22,5,38,Acta Orthop 2010\n"


def test_shipped_cohorts_read_as_the_issue_gives_them():
    cohorts = {p.stem: read_cohort(p) for p in sorted((ROOT / "cases" / "clinical").glob("*.csv"))}
    assert set(cohorts) == {"tapered_rectangular_jbjs2004", "abg1_acta2011", "unique_acta2011", "cls_acta2010"}
    tapered = cohorts["tapered_rectangular_jbjs2004"].by_months()
    assert tapered == {60.0: {"1": -3, "2": 11, "4": 3, "5": 11, "6": -6, "7": -14}}
    assert cohorts["abg1_acta2011"].by_months()[60.0] == {"1": -15, "4": -1.6, "7": -28}
    assert cohorts["unique_acta2011"].by_months()[60.0] == {"1": -14, "4": -9.7, "7": -27}
    cls = cohorts["cls_acta2010"]
    assert cls.by_months()[60.0] == {"7": -22}
    early = [p for p in cls.points if p.months == 3]
    assert len(early) == 7 and all(p.pct_range == (-15, -8) and p.sigma == 3.5 for p in early)
    # no sd given anywhere: the points are weighed by DEXA's precision, 9 % at the medial neck
    assert {(p.zone, p.sigma, p.sigma_basis) for p in cohorts["abg1_acta2011"].points} == \
        {(1, 4.0, "DEXA precision"), (4, 4.0, "DEXA precision"), (7, 9.0, "DEXA precision")}
    assert all(c.comments for c in cohorts.values())


def test_sd_and_n_give_the_standard_error(tmp_path):
    f = tmp_path / "c.csv"
    f.write_text(HEADER + "7,60,-22,6,36,Acta Orthop 2010\n7,3,-10,6,,x\n")
    a, b = read_cohort(f).points
    assert a.sigma == pytest.approx(1.0) and a.sigma_basis == "sd/sqrt(n)"
    assert b.sigma == 6.0 and b.n is None


@pytest.mark.parametrize("row, field, reason", [
    ("8,60,-22,5,38,x", "zone", "must lie in [1, 7]"),
    ("seven,60,-22,5,38,x", "zone", "expected an integer"),
    ("7,0,-22,5,38,x", "months", "must be > 0"),
    ("7,60,abc,5,38,x", "pct", "expected a number"),
    ("7,60,-120,5,38,x", "pct", "must lie in [-100, 1000]"),
    ("7,60,,5,38,x", "pct", "required, but empty"),
    ("7,60,-22,-5,38,x", "sd", "must lie in"),
    ("7,60,-22,0,38,x", "sd", "must be > 0 or empty"),
    ("7,60,-22,5,3.5,x", "n", "expected an integer"),
    ("7,60,-22,5,38, ", "source", "required, but empty"),
    ("7,60,-22,5,38,Acta Orthop 2010", "zone", "also on row 3"),
])
def test_a_bad_row_is_one_line_naming_file_row_and_field(tmp_path, row, field, reason):
    f = tmp_path / "cohort.csv"
    f.write_text(HEADER + GOOD + row + "\n")
    with pytest.raises(InputError) as err:
        read_cohort(f)
    text = str(err.value)
    assert "\n" not in text
    assert text.startswith(f"{f}: row 4: {field}: "), text
    assert reason in text


def test_bad_headers_and_shapes(tmp_path):
    f = tmp_path / "c.csv"
    for body, words in [("zone,months,pct,n,source\n", "lacks column(s) sd"),
                        ("zone,months,pct,sd,n,source,weight\n", "unknown column(s) weight"),
                        ("zone,months,pct,sd,n,source\n7,60,-22,5\n", "row 2: 4 fields, the header has 6"),
                        ("zone,months,pct,sd,n,source\n", "no data rows"),
                        ("# only comments\n", "no header row"),
                        ("zone,months,pct,sd,n,source,pct_low,pct_high\n1,3,-20,,38,x,-15,-8\n",
                         "row 2: pct: must lie in [pct_low, pct_high]"),
                        ("zone,months,pct,sd,n,source,pct_low,pct_high\n1,3,-10,,38,x,-15,\n",
                         "row 2: pct_high: pct_low and pct_high go together")]:
        f.write_text(body)
        with pytest.raises(InputError, match=None) as err:
            read_cohort(f)
        assert words in str(err.value) and str(err.value).startswith(str(f)), (words, str(err.value))
    with pytest.raises(InputError, match="cannot read"):
        read_cohort(tmp_path / "missing.csv")
