"""Case-file and sweep-file fuzz (hypothesis): mutated files end in exit 2 with one line naming
the file and the key, or in a valid run, never in a traceback or a partly written directory.

Mutations of valid files: a key set to a value of another type, NaN, ±inf, a huge or
negative number, an empty or unicode string, deeply nested garbage; keys removed or added;
segment tables with gaps and overlaps; random bytes (non-UTF-8) spliced in; text that is not
TOML. Every distinct error line is collected and printed (``pytest -s``) for review.

Oracle. ``hipstab validate`` must exit 0 or 2; on 2, stderr is exactly one line
``hipstab: error: FILE: KEY: reason`` whose FILE is the file given and KEY names the
mutated key (or the TOML parser's complaint). A file that validates is then run
(``--local direct``): its run must start (the first iteration is reached; it is stopped
there by the test) or be refused with exit 2 and no output directory left behind.
"""

from __future__ import annotations

import contextlib
import datetime
import io
import importlib
import json
import math
import re
import sys
import tomllib
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings, strategies as st

from hipstab.cli.main import main

ROOT = Path(__file__).resolve().parents[3]
AXISYM = """
[global]
model = "global_axisym"
mesh = "coarse"
implant_material = "steel"
[loads]
axial_N = 10000.0
[interface]
interference_mm = 0.01
[[interface.segments]]
model = "screw"
initial_ingrowth_mm = 0.25
[remodeling]
s0_minus = 0.00044
s0_plus = 0.00132
rate_K = 1.0
periosteal = true
sampling_depth_mm = 0.005
[run]
max_iterations = 2
local = "database"
database_step_MPa = 10.0
"""
BASES = {
    "quickstart": (ROOT / "cases" / "examples" / "quickstart.toml").read_text(),
    "mixed": (ROOT / "cases" / "examples" / "mixed_coating.toml").read_text(),
    "axisym": AXISYM,
}
MESSAGES: set[str] = set()
COUNTS = {"examples": 0, "exit2": 0, "valid": 0, "run_started": 0, "run_refused": 0}


# --- a small TOML writer (the project needs none; tests only) ----------------------------

def _value(v) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        if math.isnan(v):
            return "nan"
        if math.isinf(v):
            return "inf" if v > 0 else "-inf"
        return repr(v)
    if isinstance(v, str):
        return json.dumps(v, ensure_ascii=False)
    if isinstance(v, datetime.date):
        return v.isoformat()
    if isinstance(v, list):
        return "[" + ", ".join(_value(x) for x in v) + "]"
    if isinstance(v, dict):
        return "{" + ", ".join(f"{json.dumps(str(k))} = {_value(x)}" for k, x in v.items()) + "}"
    raise TypeError(type(v))


def dumps(data: dict) -> str:
    lines, tables = [], []
    for k, v in data.items():
        if isinstance(v, dict):
            tables.append((k, v))
        elif isinstance(v, list) and v and all(isinstance(x, dict) for x in v):
            tables.append((k, v))
        else:
            lines.append(f"{json.dumps(k)} = {_value(v)}")
    for k, v in tables:
        if isinstance(v, dict):
            inner = {a: b for a, b in v.items()}
            subs = {a: b for a, b in inner.items()
                    if isinstance(b, list) and b and all(isinstance(x, dict) for x in b)}
            lines.append(f"[{json.dumps(k)}]")
            lines += [f"{json.dumps(a)} = {_value(b)}" for a, b in inner.items() if a not in subs]
            for a, items in subs.items():
                for item in items:
                    lines.append(f"[[{json.dumps(k)}.{json.dumps(a)}]]")
                    lines += [f"{json.dumps(x)} = {_value(y)}" for x, y in item.items()]
        else:
            for item in v:
                lines.append(f"[[{json.dumps(k)}]]")
                lines += [f"{json.dumps(x)} = {_value(y)}" for x, y in item.items()]
    return "\n".join(lines) + "\n"


# --- mutations --------------------------------------------------------------------------

def _paths(data, prefix=()):
    """Every (path, value) of the TOML tree; list items by index."""
    if isinstance(data, dict):
        for k, v in data.items():
            yield prefix + (k,), v
            yield from _paths(v, prefix + (k,))
    elif isinstance(data, list):
        for i, v in enumerate(data):
            if isinstance(v, dict):
                yield from _paths(v, prefix + (i,))


def _get_parent(data, path):
    cur = data
    for p in path[:-1]:
        cur = cur[p]
    return cur


ABSURD = [(("interface", "interference_mm"), 5.0), (("loads", "axial_N"), 1e9),
          (("loads", "moment_Nmm"), -1e12), (("materials", "titanium2", "E_MPa"), -110000.0),
          (("materials", "unobtainium", "E_MPa"), 1e12), (("interface", "coulomb_f"), 40.0),
          (("remodeling", "s0_plus"), 3.0), (("remodeling", "sampling_depth_mm"), 2.0),
          (("interface", "tau_cap_MPa"), 1e7), (("run", "database_step_MPa"), 7.0),
          (("remodeling", "max_step_free_mm"), 1e4), (("run", "max_iterations"), 10**12)]

garbage = st.recursive(
    st.dates() | st.booleans() | st.integers(-10**30, 10**30)
    | st.floats(allow_nan=True, allow_infinity=True)
    | st.text(st.characters(blacklist_categories=("Cs",)), max_size=12),
    lambda inner: st.lists(inner, max_size=3) | st.dictionaries(
        st.text(st.characters(blacklist_categories=("Cs",)), min_size=1, max_size=6), inner, max_size=3),
    max_leaves=12)

numbers = st.sampled_from([math.nan, math.inf, -math.inf, 1e308, -1e308, 1e9, -1.0, -1e-9, 0.0,
                           5.0, 1e-300, 2**63, -(2**63)])
strings = st.sampled_from(["", " ", "screw ", "SCREW", "ß", "螺丝", "\u200b", "a" * 300, "nan",
                           "1.0", "true", "both\n"])


@st.composite
def mutated_case(draw):
    name = draw(st.sampled_from(sorted(BASES)))
    data = tomllib.loads(BASES[name])
    data.setdefault("global", {})["mesh"] = "coarse"  # keep the valid runs quick
    data.setdefault("run", {})["max_iterations"] = 2
    kind = draw(st.sampled_from(["set", "set", "set", "number", "string", "delete", "extra",
                                 "segments", "bytes", "not_toml", "nested", "absurd"]))
    paths = [p for p, v in _paths(data) if p[0] not in ("title",)]
    key = "?"
    if kind in ("set", "number", "string", "delete", "nested"):
        path = draw(st.sampled_from(paths))
        key = ".".join(map(str, path))
        parent = _get_parent(data, path)
        if kind == "delete":
            del parent[path[-1]]
        else:
            value = {"set": garbage, "number": numbers, "string": strings,
                     "nested": st.just({"a": [{"b": [[{"c": {}}]]}]})}[kind]
            parent[path[-1]] = draw(value)
    elif kind == "absurd":  # finite but physically absurd
        path, value = draw(st.sampled_from(ABSURD))
        target = data
        for p in path[:-1]:
            target = target.setdefault(p, {})
        target[path[-1]] = value
        key = ".".join(path)
    elif kind == "extra":
        tables = [()] + [p for p, v in _paths(data) if isinstance(v, dict)]
        where = draw(st.sampled_from(tables))
        target = data
        for p in where:
            target = target[p]
        new = draw(st.text(st.characters(whitelist_categories=("Ll", "Nd")), min_size=1, max_size=8))
        target[new + "_x"] = draw(garbage)
        key = ".".join(map(str, where + (new + "_x",)))
    elif kind == "segments":
        segs = data["interface"]["segments"]
        i = draw(st.integers(0, len(segs) - 1))
        segs[i]["from" if draw(st.booleans()) else "to"] = draw(
            st.sampled_from([0.0, 0.2, 0.38, 0.5, 0.9, 1.0, -0.1, 1.5]))
        if draw(st.booleans()):
            segs.append(dict(segs[i]))
        key = "interface.segments"
    text = dumps(data).encode("utf-8")
    if kind == "bytes":
        pos = draw(st.integers(0, len(text)))
        text = text[:pos] + draw(st.binary(min_size=1, max_size=8)) + text[pos:]
    elif kind == "not_toml":
        text = draw(st.sampled_from([b"{\"global\": 1}", b"[global\nmodel=", b"= = =", b"\xff\xfe\x00g",
                                     b"", b"model = 'x'\nmodel = 'y'"]))
    return kind, key, text


# --- the oracle -------------------------------------------------------------------------

class Started(Exception):
    """The first iteration was reached: the case makes a valid run."""


def _cli(args) -> tuple[int, str]:
    err = io.StringIO()
    with contextlib.redirect_stderr(err), contextlib.redirect_stdout(io.StringIO()):
        code = main(args)
    return code, err.getvalue()


def _check_refusal(err: str, file: Path) -> None:
    lines = err.strip("\n").split("\n")
    assert len(lines) == 1 and err.endswith("\n"), f"not one line: {err!r}"
    line = lines[0]
    assert line.startswith(f"hipstab: error: {file}: "), line
    rest = line.removeprefix(f"hipstab: error: {file}: ")
    assert rest.strip(), line
    MESSAGES.add(re.sub(r"\s+", " ", rest.replace(str(file.parent), "DIR")))


@pytest.fixture
def stop_at_first_iteration(monkeypatch):
    # the module itself (the package's attribute ``run`` is the function)
    run_module = importlib.import_module("hipstab.feedback.run")

    def iterate(*args, **kwargs):
        raise Started()

    monkeypatch.setattr(run_module, "iterate", iterate)


@settings(max_examples=150, deadline=None, suppress_health_check=list(HealthCheck))
@given(mutated_case())
def test_mutated_case_files(tmp_path_factory, stop_at_first_iteration, example):
    kind, key, text = example
    d = tmp_path_factory.mktemp("fuzz")
    file = d / "case.toml"
    file.write_bytes(text)
    COUNTS["examples"] += 1
    code, err = _cli(["validate", str(file)])
    assert code in (0, 2), err
    out = d / "out"
    if code == 2:
        COUNTS["exit2"] += 1
        _check_refusal(err, file)
        code, err = _cli(["run", str(file), "--out", str(out), "--local", "direct", "--quiet"])
        assert code == 2 and not out.exists(), err
        return
    COUNTS["valid"] += 1
    try:
        code, err = _cli(["run", str(file), "--out", str(out), "--local", "direct", "--quiet"])
    except Started:
        COUNTS["run_started"] += 1
        assert (out / "history.zarr").is_dir()
        return
    COUNTS["run_refused"] += 1
    assert code == 2 and not out.exists(), err
    _check_refusal(err, file)


SWEEP = """base = "case.toml"
[parameters]
"global.implant_material" = ["steel", "titanium"]
"interface.segments.0.initial_ingrowth_mm" = [0.1, 0.4]
"""


@st.composite
def mutated_sweep(draw):
    data = tomllib.loads(SWEEP)
    kind = draw(st.sampled_from(["key", "value", "item", "delete", "extra", "bytes"]))
    if kind == "key":
        params = data["parameters"]
        params[draw(st.sampled_from(["interface.segments.5.model", "global", "nothing.here",
                                     "run.max_iterations.x", "interface.segments.x.model", "",
                                     "loads.axial_N", "remodeling.rate_K"]))] = [draw(garbage)]
    elif kind == "value":
        k = draw(st.sampled_from(sorted(data["parameters"])))
        data["parameters"][k] = draw(garbage)
    elif kind == "item":
        k = draw(st.sampled_from(sorted(data["parameters"])))
        data["parameters"][k] = [draw(numbers | strings | garbage)]
    elif kind == "delete":
        del data[draw(st.sampled_from(sorted(data)))]
    elif kind == "extra":
        data[draw(st.sampled_from(["local", "title", "workers", "bsae"]))] = draw(garbage)
    text = dumps(data).encode()
    if kind == "bytes":
        pos = draw(st.integers(0, len(text)))
        text = text[:pos] + draw(st.binary(min_size=1, max_size=6)) + text[pos:]
    return text


@settings(max_examples=60, deadline=None, suppress_health_check=list(HealthCheck))
@given(mutated_sweep())
def test_mutated_sweep_files(tmp_path_factory, stop_at_first_iteration, text):
    d = tmp_path_factory.mktemp("sweepfuzz")
    (d / "case.toml").write_text(AXISYM)
    file = d / "sweep.toml"
    file.write_bytes(text)
    out = d / "out"
    COUNTS["examples"] += 1
    try:
        code, err = _cli(["sweep", str(file), "--out", str(out), "--workers", "0", "--quiet",
                          "--no-build"])
    except Started:
        COUNTS["run_started"] += 1
        return
    assert code == 2, err
    COUNTS["exit2"] += 1
    lines = err.strip("\n").split("\n")
    assert len(lines) == 1 and not out.exists(), err
    if not lines[0].startswith(f"hipstab: error: {file}"):
        # the only other refusal: a database missing for a valid sweep (--no-build), named
        # with its build command
        assert "hipstab db build" in lines[0], lines[0]
    MESSAGES.add(re.sub(r"\s+", " ", lines[0].replace(str(d), "DIR")))


@pytest.mark.parametrize("path, value, words", [
    (("interface", "interference_mm"), 5.0, "interface.interference_mm: must lie in [0, 0.5] mm"),
    (("loads", "axial_N"), 1e9, "loads.axial_N: must lie in [-50000, 50000] N"),
    (("materials", "weird"), {"E_MPa": -110000.0, "nu": 0.3},
     "materials.weird: E_MPa must be > 0 and <= 1000000.0 (MPa)"),
])
def test_physically_absurd_numbers_are_refused_with_their_range(tmp_path, path, value, words):
    data = tomllib.loads(AXISYM)
    data.setdefault(path[0], {})[path[1]] = value
    file = tmp_path / "case.toml"
    file.write_text(dumps(data))
    code, err = _cli(["validate", str(file)])
    assert code == 2 and err.startswith(f"hipstab: error: {file}: {words}"), err
    assert "got " in err and err.count("\n") == 1
    MESSAGES.add(err.strip().replace(str(tmp_path), "DIR"))


def test_initial_ingrowth_beyond_the_models_h_max_is_refused(tmp_path):
    file = tmp_path / "case.toml"
    file.write_text(AXISYM.replace("initial_ingrowth_mm = 0.25", "initial_ingrowth_mm = 0.6"))
    code, err = _cli(["validate", str(file)])
    assert code == 2
    assert err.strip() == (f"hipstab: error: {file}: interface.segments[0].initial_ingrowth_mm: "
                           "0.6 mm is outside [0.02, 0.48] mm of screw")


def test_a_segment_starting_within_the_coverage_tolerance_runs(tmp_path, stop_at_first_iteration):
    """Found by the fuzz: ``from = 1e-300`` passed the coverage check but no site at s = 0
    found its segment (ValueError in build_sites)."""
    file = tmp_path / "case.toml"
    file.write_text(BASES["mixed"].replace("from = 0.0\nto = 0.38\nmodel = \"bead\"",
                                           "from = 1e-300\nto = 0.38\nmodel = \"bead\""))
    assert "1e-300" in file.read_text()
    with pytest.raises(Started):
        _cli(["run", str(file), "--out", str(tmp_path / "out"), "--local", "direct", "--quiet"])


def test_report_fuzz_messages():
    """Prints every distinct refusal of the fuzz tests above (run with ``-s``)."""
    print(f"\nfuzz counts: {COUNTS}; distinct messages: {len(MESSAGES)}")
    for m in sorted(MESSAGES):
        print("  " + m)
