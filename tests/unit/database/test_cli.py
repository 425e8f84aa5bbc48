"""``hipstab db`` commands, registered on a fresh parser."""

from __future__ import annotations

import argparse
import json

import pytest

from hipstab.cli import cmd_db as db
from hipstab.support.errors import InputError


def parser():
    p = argparse.ArgumentParser(prog="hipstab")
    p.add_argument("--quiet", action="store_true")
    db.register(p.add_subparsers(dest="command", required=True))
    return p


def run(argv, capsys):
    args = parser().parse_args(argv)
    assert args.func(args) == 0
    return capsys.readouterr().out


def test_info(built, capsys):
    info = json.loads(run(["db", "info", str(built)], capsys))
    assert info["plugin"] == "screw" and info["completeness"]["fraction"] == 1.0
    assert info["grid"]["step_MPa"] == 10.0 and info["size_bytes"] > 0


def test_query(built, capsys):
    out = json.loads(run(["db", "query", str(built), "--sigma-x", "-12", "--sigma-y", "-17",
                          "--h", "0.1", "--dt", "100"], capsys))
    assert out["h_new"] > 0.1 and not out["equilibrium"] and out["clamped"] == 0
    assert len(out["corners"]) == 4 and abs(sum(c["weight"] for c in out["corners"]) - 1) < 1e-12
    out = json.loads(run(["db", "query", str(built), "--sigma-x", "-50", "--sigma-y", "-10",
                          "--h", "0.3", "--dt", "100", "--micromotion", "0.2"], capsys))
    assert out["clamped"] == 1
    with pytest.raises(InputError, match="--dt"):
        run(["db", "query", str(built), "--sigma-x", "0", "--sigma-y", "0", "--h", "0.1",
             "--dt", "-1"], capsys)


def test_plot(built, tmp_path, capsys):
    out = tmp_path / "final.png"
    run(["db", "plot", str(built), "--out", str(out)], capsys)
    assert out.read_bytes()[:4] == b"\x89PNG"


def test_build_refuses_a_store_built_for_something_else(built, capsys):
    pytest.importorskip("hipstab.local")
    argv = ["--quiet", "db", "build", "screw", "--step", "10", "--out", str(built),
            "--workers", "0"]
    args = parser().parse_args(argv)
    assert args.quiet is True
    with pytest.raises(InputError, match="database built for"):
        args.func(args)
    with pytest.raises(InputError, match="--param"):
        args = parser().parse_args(["db", "build", "screw", "--param", "nope", "--out", "x"])
        args.func(args)
    with pytest.raises(InputError, match="unknown local model"):
        args = parser().parse_args(["db", "build", "nosuch", "--out", "x"])
        args.func(args)
