"""The case file (docs/case-file.md, generated from these classes): TOML → frozen attrs
classes, strictly typed.

Keys carry their unit in their name; unknown keys, wrong types (no ``"2.5"`` → 2.5, no
3.9 → 3, no ``true`` → 1.0) and impossible values are errors naming the field. Plugin
names are resolved through the registry by :func:`check_case`.

>>> case = loads('[global]\\nmodel = "global_axisym"\\n[[interface.segments]]\\nmodel = "screw"\\n')
>>> case.interface.segments[0].initial_ingrowth_mm
0.48
"""

from __future__ import annotations

import difflib
import math
import tomllib
from pathlib import Path
from typing import Any

import attrs
import cattrs
from attrs import validators as v
from cattrs.gen import make_dict_structure_fn, make_dict_unstructure_fn, override

from hipstab.support.errors import InputError
from hipstab.config.materials import Material

SIDES = ("medial", "lateral", "anterior", "posterior", "both")
"""Segment sides; anterior and posterior exist on 3-D models (global_3d) only."""
WALLS = ("roller", "fixed", "free")
MESHES = ("coarse", "default", "fine")
LOCAL_MODES = ("database", "direct")
INTERFACE_ENDS = ("follow", "slide")
INTERFERENCE_RULES = ("constant", "resorption", "until_resorbed")
DETACHMENT_RULES = ("none", "gap")
NO_CAP = "none"
SMOOTH = "smooth"


class FieldError(ValueError):
    """A validator's complaint about one field (``field`` is its key, ``reason`` the text)."""

    def __init__(self, field: str, reason: str):
        self.field, self.reason = field, reason
        super().__init__(f"{field}: {reason}")


def _named(check):
    """Turn a validator's ValueError into a FieldError carrying the field's key."""
    def wrapped(instance, attribute, value):
        try:
            check(instance, attribute, value)
        except FieldError:
            raise
        except ValueError as exc:
            key = {"from_": "from", "global_": "global"}.get(attribute.name, attribute.name)
            raise FieldError(key, str(exc)) from None
    return wrapped


def _nonneg(instance, attribute, value):
    if not value >= 0:
        raise ValueError(f"must be >= 0 ({attribute.metadata.get('unit', '')}), got {value}")


def _positive(instance, attribute, value):
    if not value > 0:
        raise ValueError(f"must be > 0 ({attribute.metadata.get('unit', '')}), got {value}")


def _fraction(instance, attribute, value):
    if not 0.0 <= value <= 1.0:
        raise ValueError(f"must be a fraction in [0, 1], got {value}")


def _within(lo, hi, *, lo_open=False, hi_open=False):
    """A physical-range check: finite but absurd values (a 5 mm interference, a 1e9 N load)
    are refused with the range. Checked after the type, before anything runs."""
    left, right = "(" if lo_open else "[", ")" if hi_open else "]"

    def check(instance, attribute, value):
        ok = (lo < value if lo_open else lo <= value) and (value < hi if hi_open else value <= hi)
        if not ok:
            unit = attribute.metadata.get("unit", "")
            unit = f" {unit}" if unit and unit != "1" else ""
            raise ValueError(f"must lie in {left}{lo:g}, {hi:g}{right}{unit} (the physically "
                             f"plausible range), got {value!r}")
    check.bounds = (lo, hi)
    return check


def _every(instance, attribute, value):
    if value < -1:
        raise ValueError(f"must be >= -1 (-1 = never), got {value}")


def _times(instance, attribute, value):
    if any(not (math.isfinite(t) and t >= 0) for t in value):
        what = "calendar times (months)" if attribute.name.endswith("months") else "remodeling times"
        raise ValueError(f"must be finite {what} >= 0, got {list(value)}")


def _one_of(choices):
    def check(instance, attribute, value):
        if value not in choices:
            raise ValueError(f"must be one of {', '.join(map(repr, choices))}, got {value!r}")
    return check


def _f(default, unit, doc, validator=None):
    return attrs.field(default=default, validator=_named(validator) if validator else None,
                       metadata={"unit": unit, "doc": doc})


Distribution = tuple[tuple[float, float], ...]
MAX_INTERFERENCE_MM = 0.5
"""Largest radial overclosure accepted (press fits are 0.01–0.1 mm)."""
MAX_LOAD_N = 5.0e4
MAX_MOMENT_NMM = 1.0e6
Vector = tuple[float, float, float]
"""A force vector (x medial → lateral, y posterior → anterior, z distal → proximal)."""


def _vector_ok(instance, attribute, value):
    if value is not None and not all(abs(x) <= MAX_LOAD_N for x in value):
        raise ValueError(f"every component must lie in [{-MAX_LOAD_N:g}, {MAX_LOAD_N:g}] N, got {list(value)}")


def _vector(value, _type):
    if value is None:
        return None
    if not (isinstance(value, (list, tuple)) and len(value) == 3):
        raise TypeError(f"expected [x, y, z] (three numbers), got {_clip(value)}")
    return tuple(_strict(float, (int, float))(x, float) for x in value)


def _tau_cap_ok(instance, attribute, value):
    if isinstance(value, str):
        if value != NO_CAP:
            raise ValueError(f"must be a stress in MPa or {NO_CAP!r}, got {value!r}")
    elif not 0 < value <= 1000.0:
        raise ValueError(f"must lie in (0, 1000] MPa (the physically plausible range) or {NO_CAP!r}, "
                         f"got {value}")


def _tau_cap(value, _type):
    if isinstance(value, str):
        return value
    return _strict(float, (int, float))(value, float)


def _interference_ok(instance, attribute, value):
    if isinstance(value, tuple):
        if not value:
            raise ValueError("a distribution needs at least one [s_fraction, value] pair")
        s = [p[0] for p in value]
        if any(not 0.0 <= x <= 1.0 for x in s):
            raise ValueError("s_fraction values must lie in [0, 1]")
        if any(b <= a for a, b in zip(s, s[1:])):
            raise ValueError("s_fraction values must increase")
        if any(not 0 <= p[1] <= MAX_INTERFERENCE_MM for p in value):
            raise ValueError(f"interference values must lie in [0, {MAX_INTERFERENCE_MM:g}] mm "
                             "(the physically plausible range)")
    elif value is not None and not 0 <= value <= MAX_INTERFERENCE_MM:
        raise ValueError(f"must lie in [0, {MAX_INTERFERENCE_MM:g}] mm (the physically plausible "
                         f"range), got {value!r}")


@attrs.frozen
class GlobalSection:
    model: str = attrs.field(metadata={"doc": "registered global plugin"})
    variant: str | None = _f(None, "", "kept for old case files: the global model's 'variant' "
                             "parameter (global_sideplate: A | B), like [global.params] variant")
    implant_material: str = _f("titanium", "", "steel | titanium | bone | a [materials] name")
    mesh: str = _f("default", "", "coarse | default | fine", _one_of(MESHES))
    params: dict[str, Any] = attrs.field(factory=dict, metadata={
        "doc": "the global model's parameters, structured and checked by the model's own class"})
    mesh_counts: dict[str, int] = attrs.field(factory=dict, metadata={
        "doc": "explicit element counts by the global plugin's names (override the mesh level's)"})


@attrs.frozen
class Loads:
    moment_Nmm: float = _f(80000.0, "N*mm", "couple at the stem top (medial compression > 0)",
                           _within(-MAX_MOMENT_NMM, MAX_MOMENT_NMM))
    axial_N: float = _f(0.0, "N", "axial load on the stem top, downward > 0",
                        _within(-MAX_LOAD_N, MAX_LOAD_N))
    abductor_axial_N: float | None = _f(None, "N", "a global model's own load (global_sideplate B: "
                                        "abductor pull, proximal > 0), passed when given",
                                        v.optional(_within(-MAX_LOAD_N, MAX_LOAD_N)))
    abductor_moment_Nmm: float | None = _f(None, "N*mm", "a global model's own load (global_sideplate "
                                           "B: couple on the trochanter), passed when given",
                                           v.optional(_within(-MAX_MOMENT_NMM, MAX_MOMENT_NMM)))
    head_force_N: Vector | None = _f(None, "N", "a global model's own load (global_3d: force vector "
                                     "[x, y, z] on the stem top, e.g. Table 4's H), passed when given",
                                     _vector_ok)
    abductor_force_N: Vector | None = _f(None, "N", "a global model's own load (global_3d B: force "
                                         "vector [x, y, z] on the trochanter top, e.g. Table 4's A), "
                                         "passed when given", _vector_ok)


@attrs.frozen
class SegmentSpec:
    side: str = _f("both", "", "medial | lateral | anterior | posterior | both "
                   "(anterior, posterior: 3-D global models)", _one_of(SIDES))
    from_: float = _f(0.0, "1", "start, fraction of interface length from the proximal end", _fraction)
    to: float = _f(1.0, "1", "end, fraction of interface length from the proximal end", _fraction)
    model: str = _f("screw", "", "registered local plugin, or 'smooth'")
    initial_ingrowth_mm: float = _f(0.48, "mm", "initial ingrowth (at most the model's h_max)",
                                    _within(0.0, 10.0))
    wall: str = _f("roller", "", "roller (smooth flank) | fixed (bonded) | free (traction-free)", _one_of(WALLS))
    interference_mm: float | None = _f(None, "mm", "overrides [interface] interference_mm", _interference_ok)
    coulomb_f: float | None = _f(None, "1", "overrides [interface] coulomb_f",
                                 v.optional(_within(0.0, 2.0)))
    params: dict[str, Any] = attrs.field(factory=dict, metadata={
        "doc": "the local model's parameters, structured and checked by the model's own class"})

    @to.validator
    def _order(self, attribute, value):
        if not value > self.from_:
            raise FieldError("to", f"must be > from ({self.from_}), got {value}")


@attrs.frozen
class InterfaceSection:
    segments: tuple[SegmentSpec, ...] = attrs.field(metadata={"doc": "cover [0, 1] per side"})
    interference_mm: float | Distribution = _f(0.01, "mm", "radial overclosure, or [[s, value], ...]",
                                               _interference_ok)
    initial_f_eff: float = _f(1.0, "1", "initial effective friction, uniform", _within(0.0, 10.0))
    coulomb_f: float = _f(0.3, "1", "plain Coulomb coefficient f (eq. 7, smooth segments)",
                          _within(0.0, 2.0))
    tau_cap_MPa: float | str = _f(50.0, "MPa", "bone shear strength, cap of S_max; \"none\": uncapped",
                                  _tau_cap_ok)
    k_MPa_per_mm: float | None = _f(None, "MPa/mm", "kept for old case files: sets the parameter "
                                    "k_MPa_per_mm of every local model that has one",
                                    v.optional(_within(0.0, 1e5)))
    max_slip_mm: float = _f(1.0, "mm", "slip beyond this is a mechanical failure",
                            _within(0.0, 100.0, lo_open=True))
    interference_rule: str = _f("constant", "", "constant: δ0 until a site detaches | resorption: "
                                "δ0 less the ingrowth lost below the initial ingrowth, ≥ 0 | "
                                "until_resorbed: δ0, 0 once the site's ingrowth is below h_min",
                                _one_of(INTERFERENCE_RULES))
    detachment: str = _f("none", "", "none: a resorbed site stays in no-tension Coulomb contact "
                         "with S_max = f·P (the dissertation) | gap: a site resorbing at h_min "
                         "detaches, opens a gap and carries nothing (an extension beyond the "
                         "dissertation; docs/feedback.md)", _one_of(DETACHMENT_RULES))
    interlock_band_mm: float = _f(0.005, "mm", "S_max fades from eq. 7 at h_min + band to f·P at "
                                  "h_min, smoothly (0: the hard switch at h_min)",
                                  _within(0.0, 1.0))

    end_zone_mm: float = _f(5.0, "mm", "sites this close to an interface end take the stresses "
                            "at this distance from it (singular end points, docs/convergence.md); "
                            "0 = nodal values", _within(0.0, 100.0))

    @property
    def tau_cap(self) -> float:
        """τ_cap in MPa as a number (inf for "none")."""
        return math.inf if self.tau_cap_MPa == NO_CAP else float(self.tau_cap_MPa)

    @segments.validator
    def _cover(self, attribute, value):
        check_coverage(value)


@attrs.frozen
class RemodelingSection:
    s0_minus: float = _f(0.00044, "1", "lazy zone lower threshold", _within(0.0, 1.0))
    s0_plus: float = _f(0.00132, "1", "lazy zone upper threshold (1: no deposition)",
                        _within(0.0, 1.0))
    rate_K: float = _f(1.0, "mm/time", "rate constant K", _within(0.0, 1e6, lo_open=True))
    stimulus_factor: float = _f(1.0, "1", "loading factor lambda", _within(0.0, 100.0, lo_open=True))
    micromotion_critical_mm: float = _f(0.1, "mm", "critical micromotion Mc",
                                        _within(0.0, 10.0, lo_open=True))
    periosteal: bool = _f(True, "", "periosteal surfaces remodel")
    max_step_interface_mm: float = _f(0.01, "mm", "largest interface ingrowth change per iteration",
                                      _within(0.0, 1.0, lo_open=True))
    max_step_free_mm: float = _f(0.1, "mm", "largest free-surface move per iteration",
                                 _within(0.0, 10.0, lo_open=True))
    stimulus: str = _f("volumetric", "", "registered stimulus function")
    sampling_depth_mm: float = _f(0.0025, "mm", "local models: stimulus sampling depth d_s "
                                  "(default from the study in docs/reproduction.md)",
                                  _within(0.0, 0.1, lo_open=True))
    offset_corners: bool = _f(False, "", "a free-surface kink (a corner node where the outline "
                              "turns by more than 30 degrees) whose front stays sharp (a resorbing "
                              "convex or an apposing reflex corner) moves like the offset outline, "
                              "1/cos(turn/2) times its normal move (at most 2 times), so it keeps "
                              "its angle, and the node where two moving surfaces meet moves to "
                              "where both faces' offsets meet; false: every node by its normal "
                              "move (such corners then sharpen into spikes)")
    interface_ends: str = _f("follow", "", "follow: a free surface's end node on the interface "
                             "moves with that surface like its other nodes, the interface's other "
                             "nodes stay | slide: as follow while a site of the side's end fifth is "
                             "attached; once all are detached it moves only along the interface "
                             "(the bone front slides down the stem, never past the built end), the "
                             "end fifth's interface nodes re-spaced with it (docs/remeshing.md; needs "
                             "[interface] detachment = \"gap\")",
                             _one_of(INTERFACE_ENDS))
    stimulus_length_mm: float = _f(0.0, "mm", "free surfaces sense their stimulus averaged over "
                                   "this length of surface on either side of each node (a hat "
                                   "window, docs/remeshing.md): the rates at outline corners, "
                                   "where the nodal stresses are singular, then converge with "
                                   "the mesh; 0: each node's own stimulus",
                                   _within(0.0, 50.0))
    months_per_T: float | None = _f(None, "months/time", "calendar months per remodeling time "
                                    "unit T (a calibration, e.g. by hipstab calibrate; "
                                    "docs/clinical.md): with it every output gives time_months "
                                    "beside time; absent: time stays in T, and the outputs say so",
                                    attrs.validators.optional(_within(0.0, 1000.0, lo_open=True)))

    @s0_plus.validator
    def _above(self, attribute, value):
        if not value >= self.s0_minus:
            raise FieldError("s0_plus", f"must be >= s0_minus ({self.s0_minus}), got {value}")


def _grid_step(instance, attribute, value):
    _within(0.0, 60.0, lo_open=True)(instance, attribute, value)
    if abs(60.0 / value - round(60.0 / value)) > 1e-9:
        raise ValueError(f"must divide the -30…30 MPa grid (60 MPa) into whole steps, got {value!r}")


@attrs.frozen
class RunSection:
    max_iterations: int = _f(300, "", "stop after this many iterations", _within(1, 1_000_000))
    local: str = _f("database", "", "database | direct", _one_of(LOCAL_MODES))
    database_step_MPa: float = _f(1.0, "MPa", "stress grid step of the databases (divides 60)",
                                  _grid_step)
    max_time: float = _f(math.inf, "time", "stop at this remodeling time", _positive)
    min_scaled_jacobian: float = _f(0.2, "1", "stop (distortion) when a bone element's scaled "
                                    "Jacobian falls below this (3-D: below 0.9 × min(its initial "
                                    "value, this))", _fraction)
    vtu_every: int = _f(1, "", "write the vtu/ series every N iterations (and at the last)", _positive)
    report_times: tuple[float, ...] = _f((), "time", "remodeling times at which summary.json "
                                         "reports the metrics (metrics.at_times)", _times)
    report_times_months: tuple[float, ...] = _f((), "months", "calendar times (months) at which "
                                                "summary.json reports the metrics (at_months); "
                                                "needs [remodeling] months_per_T", _times)
    capacity_every: int = _f(50, "", "load capacity (load-factor bisection) every N iterations, "
                             "besides the first and the last; 0 = first and last only; -1 = never",
                             _every)
    remesh: bool = _f(False, "", "remesh the bone with gmsh from its current outline (interface, "
                      "stem and side plates kept) instead of stopping at distortion; needs a global "
                      "model that can remesh (docs/remeshing.md)")
    remesh_below_scaled_jacobian: float = _f(0.3, "1", "with remesh: remesh when a bone element's "
                                             "scaled Jacobian falls below this (>= "
                                             "min_scaled_jacobian)", _fraction)
    remesh_every: int = _f(0, "", "with remesh: also remesh every N iterations (0 = only by "
                           "quality)", _within(0, 1_000_000))
    remesh_size_mm: float = _f(4.0, "mm", "with remesh: bone element size; the run's first remesh "
                               "(before iteration 1) refines the outline to edges of at most this, "
                               "the inside is meshed up to it", _within(0.05, 100.0))
    remesh_surface_size_mm: float = _f(0.0, "mm", "with remesh: element size on the remodeling "
                                       "surfaces at the bone top beside the interface (side-plate "
                                       "model: calcar and lateral corner; axisymmetric: bone "
                                       "top), graded to "
                                       "remesh_size_mm away from them, on the outline and inside "
                                       "(0 = remesh_size_mm: no size control)", _within(0.0, 100.0))

    @remesh_below_scaled_jacobian.validator
    def _above_stop(self, attribute, value):
        if self.remesh and not value >= self.min_scaled_jacobian:
            raise FieldError("remesh_below_scaled_jacobian",
                             f"must be >= min_scaled_jacobian ({self.min_scaled_jacobian}), got {value}")

    @remesh_surface_size_mm.validator
    def _not_above_size(self, attribute, value):
        if value and not 0.05 <= value <= self.remesh_size_mm:
            raise FieldError("remesh_surface_size_mm", f"must be 0 or lie in [0.05, remesh_size_mm "
                             f"({self.remesh_size_mm:g})] mm, got {value!r}")

    @property
    def remesh_surface_size(self) -> float | None:
        """``remesh_surface_size_mm`` when it controls the size (set and below
        ``remesh_size_mm``), else None."""
        v = self.remesh_surface_size_mm
        return float(v) if v and v < self.remesh_size_mm else None


@attrs.frozen
class Case:
    """A whole case: global model, loads, interface segments, remodeling, run control."""

    global_: GlobalSection
    interface: InterfaceSection
    title: str = ""
    loads: Loads = attrs.field(factory=Loads)
    remodeling: RemodelingSection = attrs.field(factory=RemodelingSection)
    run: RunSection = attrs.field(factory=RunSection)
    materials: dict[str, Material] = attrs.field(factory=dict)

    @run.validator
    def _months_need_calibration(self, attribute, value):
        if value.report_times_months and self.remodeling.months_per_T is None:
            raise FieldError("run.report_times_months", "needs [remodeling] months_per_T (calendar "
                             "months per remodeling time unit T) to convert months to T")


COVERAGE_TOL = 1e-9
"""Gaps and overlaps between segments up to this fraction are accepted (and closed)."""


def check_coverage(segments) -> None:
    """Segments must cover [0, 1] per side without gap or overlap (FieldError naming one):
    medial and lateral always, anterior and posterior when a segment names them."""
    named = {s.side for s in segments}
    sides = ("medial", "lateral") + tuple(x for x in ("anterior", "posterior") if x in named)
    for side in sides:
        mine = sorted(((s.from_, s.to, i) for i, s in enumerate(segments) if s.side in (side, "both")))
        if not mine:
            raise FieldError("segments", f"no segment covers the {side} side")
        end = 0.0
        for start, stop, i in mine:
            if abs(start - end) > COVERAGE_TOL:
                what = ("overlaps the segment ending at" if start < end else
                        "leaves a gap after the segment ending at" if end > 0 else
                        "leaves a gap from")
                raise FieldError(f"segments[{i}]", f"{side} side, from {start} to {stop}: {what}"
                                 f" {end}")
            end = stop
        if abs(end - 1.0) > COVERAGE_TOL:
            raise FieldError("segments", f"the {side} side is covered only up to {end}, not to 1")


# --- strict converter -----------------------------------------------------------------

def _clip(value: Any, n: int = 60) -> str:
    text = repr(value)
    return text if len(text) <= n else text[:n - 1] + "…"


def _strict(kind, accept):
    def hook(value, _type):
        if isinstance(value, bool) and kind is not bool or not isinstance(value, accept):
            raise TypeError(f"expected {kind.__name__}, got {type(value).__name__} {_clip(value)}")
        return kind(value)
    return hook


def _table_first(structure_fn):
    """A class's structure hook that first insists on a TOML table (not a number, list, …)."""
    def hook(value, type_):
        if not isinstance(value, dict):
            raise TypeError(f"expected a table, got {type(value).__name__} {_clip(value)}")
        return structure_fn(value, type_)
    return hook


def _interference(value, _type):
    if isinstance(value, (list, tuple)):
        pairs = []
        for p in value:
            if not (isinstance(p, (list, tuple)) and len(p) == 2):
                raise TypeError(f"expected [s_fraction, value] pairs, got {p!r}")
            pairs.append(tuple(_strict(float, (int, float))(x, float) for x in p))
        return tuple(pairs)
    return _strict(float, (int, float))(value, float)


def _table(value, _type):
    """A ``params`` table: TOML key → value, kept as given (the plugin's class checks it)."""
    if not isinstance(value, dict):
        raise TypeError(f"expected a table {{ key = value, ... }}, got {type(value).__name__} {value!r}")
    return dict(value)


def _make_converter() -> cattrs.Converter:
    c = cattrs.Converter(forbid_extra_keys=True, detailed_validation=True)
    c.register_structure_hook(float, _strict(float, (int, float)))
    c.register_structure_hook(int, _strict(int, int))
    c.register_structure_hook(bool, _strict(bool, bool))
    c.register_structure_hook(str, _strict(str, str))
    c.register_structure_hook(float | Distribution, _interference)
    c.register_structure_hook(float | str, _tau_cap)
    c.register_structure_hook(float | None, lambda x, t: None if x is None else _strict(float, (int, float))(x, t))
    c.register_structure_hook(Vector | None, _vector)
    c.register_unstructure_hook(Vector | None, lambda x: None if x is None else list(x))
    c.register_structure_hook_func(lambda t: t == dict[str, Any], _table)
    c.register_unstructure_hook(float | Distribution,
                                lambda x: [list(p) for p in x] if isinstance(x, tuple) else x)
    # inner types first: a class's generated structure function looks its fields' hooks up
    # when it is made; containers get a type check in front of cattrs' own hook
    renames = {SegmentSpec: {"from_": "from"}, Case: {"global_": "global"}}

    def checked(type_, kind, words):
        base = c.get_structure_hook(type_)

        def hook(value, t):
            if not isinstance(value, kind):
                raise TypeError(f"expected {words}, got {type(value).__name__} {_clip(value)}")
            return base(value, t)
        c.register_structure_hook_func(lambda t: t == type_, hook)

    for cls in (Material, GlobalSection, Loads, SegmentSpec, InterfaceSection, RemodelingSection,
                RunSection, Case):
        if cls is GlobalSection:
            checked(dict[str, float], dict, "a table")
        if cls is InterfaceSection:
            checked(tuple[SegmentSpec, ...], list, "an array of tables ([[interface.segments]])")
        if cls is Case:
            checked(dict[str, Material], dict, "a table")
        ov = {k: override(rename=r) for k, r in renames.get(cls, {}).items()}
        c.register_structure_hook(cls, _table_first(
            make_dict_structure_fn(cls, c, _cattrs_forbid_extra_keys=True, **ov)))
        if ov:
            c.register_unstructure_hook(cls, make_dict_unstructure_fn(cls, c, **ov))
    return c


converter = _make_converter()


def _path_to_field(path: str) -> str:
    path = path.removeprefix("$").removeprefix(".")
    path = path.replace("global_", "global").replace("from_", "from")
    return path.replace("['", ".").replace("']", "")


def _first_error(exc: BaseException) -> tuple[str, str]:
    """(field, reason) of the first leaf error of a cattrs exception tree."""
    msgs = cattrs.transform_error(exc, path="$", format_exception=_format)
    msg = msgs[0] if msgs else str(exc)
    reason, _, where = msg.rpartition(" @ ")
    field = _path_to_field(where)
    if "\x00" in reason:  # a FieldError: its key completes the path
        key, reason = reason.split("\x00", 1)
        field = f"{field}.{key}" if field else key
    return field, reason


_RENAMED = {"from_": "from", "global_": "global"}


def _known_keys(cls) -> list[str]:
    """The case-file keys of an attrs class (its fields, as renamed in the TOML)."""
    return [_RENAMED.get(f.name, f.name) for f in attrs.fields(cls)] if attrs.has(cls) else []


def _unknown_keys(exc: cattrs.ForbiddenExtraKeysError) -> str:
    """"unknown key(s) …", each with the closest known key of its table when one is close."""
    known = _known_keys(exc.cl)
    words = []
    for key in sorted(exc.extra_fields):
        near = difflib.get_close_matches(key, known, n=1, cutoff=0.75)
        words.append(f"{key} (did you mean {near[0]}?)" if near else key)
    return f"unknown key(s) {', '.join(words)}"


def _format(exc: BaseException, type_) -> str:
    if isinstance(exc, cattrs.ForbiddenExtraKeysError):
        return _unknown_keys(exc)
    if isinstance(exc, FieldError):
        return f"{exc.field}\x00{exc.reason}"
    if isinstance(exc, KeyError):
        return "required, but missing"
    if isinstance(exc, (TypeError, ValueError)) and str(exc):
        return str(exc)
    return cattrs.v.format_exception(exc, type_)


def structure(data: dict[str, Any], file: str = "<case>") -> Case:
    """Build a :class:`Case` from parsed TOML; InputError naming file and field on failure."""
    try:
        return converter.structure(data, Case)
    except cattrs.ClassValidationError as exc:
        field, reason = _first_error(exc)
        raise InputError(reason, file=file, field=field) from None
    except FieldError as exc:  # a validator of the top-level class
        raise InputError(exc.reason, file=file, field=exc.field) from None
    except (TypeError, ValueError) as exc:
        raise InputError(str(exc), file=file) from None


def unstructure(case: Case) -> dict[str, Any]:
    """The TOML-shaped dict of ``case`` (inverse of :func:`structure`)."""
    data = converter.unstructure(case)
    _drop_none(data)
    return data


def _drop_none(d):
    if isinstance(d, dict):
        for k in [k for k, x in d.items() if x is None]:
            del d[k]
        for x in d.values():
            _drop_none(x)
    elif isinstance(d, list):
        for x in d:
            _drop_none(x)


def loads(text: str, file: str = "<case>") -> Case:
    """Parse TOML text into a Case (no registry checks)."""
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise InputError(f"not valid TOML: {exc}", file=file) from None
    return structure(data, file)


def load_case(path: str | Path) -> Case:
    """Read and structure a case file (no registry checks; see :func:`check_case`)."""
    path = Path(path)
    return loads(read_text(path), str(path))


def read_text(path: Path) -> str:
    """The UTF-8 text of a case or sweep file; InputError naming the file otherwise."""
    try:
        data = path.read_bytes()
    except OSError as exc:
        raise InputError(f"cannot read: {exc.strerror}", file=str(path)) from None
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as exc:
        line = data.count(b"\n", 0, exc.start) + 1
        raise InputError(f"not UTF-8 text: byte 0x{data[exc.start]:02x} at line {line} "
                         "(TOML files are UTF-8)", file=str(path)) from None
