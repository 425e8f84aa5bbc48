"""The dissertation's 26 cases are shipped, valid, and each names the figure it reproduces."""

import re
from pathlib import Path

import pytest

from hipstab.config.case import load_case
from hipstab.config.resolve import resolve

CASES = Path(__file__).resolve().parents[3] / "cases"
EXPECTED = {"table6": 3, "table7": 13, "table8": 5}


def test_all_26_cases_are_there():
    for table, n in EXPECTED.items():
        assert sorted(p.name for p in (CASES / table).glob("case*.toml")) == sorted(
            f"case{i}.toml" for i in range(1, n + 1))


SWEEPS = sorted(CASES.rglob("sweep_*.toml"))
ENSEMBLES = sorted(CASES.rglob("ensemble_*.toml"))


@pytest.mark.parametrize("path", sorted(set(CASES.rglob("*.toml")) - set(SWEEPS) - set(ENSEMBLES)),
                         ids=lambda p: f"{p.parent.name}/{p.name}")
def test_case_is_valid_and_names_its_figure(path):
    resolve(load_case(path), str(path))
    if path.parent.name.startswith("table"):
        assert re.search(r"^# .*Figure \d+", path.read_text(), re.M)


@pytest.mark.parametrize("path", SWEEPS, ids=lambda p: p.name)
def test_shipped_sweep_is_valid(path):
    from hipstab.runs.sweep import load_sweep

    _, cases = load_sweep(path)
    assert cases


@pytest.mark.parametrize("path", ENSEMBLES, ids=lambda p: p.name)
def test_shipped_ensemble_is_valid(path):
    from hipstab.runs.ensemble_file import load_ensemble

    ens = load_ensemble(path)  # every member structured and resolved
    assert ens.members and ens.title
    if "[compare]" in path.read_text():
        assert all(m.case_b is not None for m in ens.members)


def test_table7_case13_has_no_periosteal_remodeling_and_case9_axial_100():
    assert load_case(CASES / "table7" / "case13.toml").remodeling.periosteal is False
    assert load_case(CASES / "table7" / "case9.toml").loads.axial_N == 100.0
