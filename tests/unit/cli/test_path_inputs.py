"""Paths that are not what a command expects — a directory for a case file, a file for a run
directory, a missing database, a damaged run record — give exit 2 and one line naming the
path (and field) and the reason, and write nothing."""

import pytest

from hipstab.cli.main import main

CASE = """
[global]
model = "global_axisym"
mesh = "coarse"
[[interface.segments]]
model = "screw"
initial_ingrowth_mm = 0.25
[run]
max_iterations = 1
"""


def _one_line(capsys) -> str:
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1, err
    return err[0]


def _listing(root):
    return sorted(str(p.relative_to(root)) for p in root.rglob("*"))


@pytest.mark.parametrize("argv, words", [
    (["run", "{d}", "--out", "{t}/out"], "{d}: cannot read: Is a directory"),
    (["validate", "{d}"], "{d}: cannot read: Is a directory"),
    (["run", "{t}/case.toml", "--out", "{t}/case.toml"], "{t}/case.toml: --out: is a file"),
    (["resume", "{t}/case.toml"], "{t}/case.toml: is a file, expected a run directory"),
    (["resume", "{d}"], "{d}: no history.zarr or run.json to resume"),
    (["resume", "{t}/nothere"], "{t}/nothere: no history.zarr or run.json to resume"),
    (["db", "verify", "{t}/nothere.zarr"], "{t}/nothere.zarr: no ingrowth database here"),
    (["db", "verify", "{t}/case.toml"], "{t}/case.toml: no ingrowth database here"),
    (["db", "info", "{d}"], "{d}: no ingrowth database here"),
])
def test_a_path_of_the_wrong_kind_is_one_line_and_nothing_written(tmp_path, capsys, argv, words):
    (tmp_path / "case.toml").write_text(CASE)
    (tmp_path / "adir").mkdir()
    fill = {"t": str(tmp_path), "d": str(tmp_path / "adir")}
    before = _listing(tmp_path)
    assert main([a.format(**fill) for a in argv]) == 2
    assert words.format(**fill) in _one_line(capsys)
    assert _listing(tmp_path) == before


def test_a_damaged_run_record_is_named(tmp_path, capsys):
    (tmp_path / "run").mkdir()
    (tmp_path / "run" / "run.json").write_text("{not json")
    assert main(["resume", str(tmp_path / "run")]) == 2
    line = _one_line(capsys)
    assert f"{tmp_path / 'run' / 'run.json'}: damaged run record" in line
