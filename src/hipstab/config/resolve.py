"""Resolve a case's names through the registry: plugin models, materials, stimulus.

Everything a case names is checked here, before any output is written; problems are
:class:`~hipstab.support.errors.InputError` naming file and field.
"""

from __future__ import annotations

import inspect
from typing import Any

import attrs
import cattrs

from hipstab.config.case import SMOOTH, Case, Loads, _first_error, converter
from hipstab.contract import capabilities
from hipstab.support.errors import InputError, UnknownPluginError, warn_input
from hipstab.config.materials import BUILTIN_MATERIALS, Material
from hipstab.local import supported_walls
from hipstab.registry import Registry, get_registry
from hipstab.science.remodeling import RemodelingLaw


@attrs.frozen
class ResolvedSegment:
    """One interface segment with its local model instance (None for ``smooth``)."""

    index: int
    spec: Any
    model: Any | None
    coulomb_f: float
    interference: Any


@attrs.frozen
class ResolvedCase:
    case: Case
    global_model: Any
    implant: Material
    bone: Material
    segments: tuple[ResolvedSegment, ...]
    stimulus: Any
    loads: dict[str, float]


LEGACY_GLOBAL_KEYS = {"variant": "variant"}
"""[global] keys docs/spec.md §9.1 names that now set a parameter of the global model: key → parameter."""
LEGACY_INTERFACE_KEYS = {"k_MPa_per_mm": "k_MPa_per_mm"}
"""[interface] keys that set a parameter of every local model that has it: key → parameter."""
OLD_DEFAULTS = {"global.variant": "A", "loads.abductor_axial_N": 0.0, "loads.abductor_moment_Nmm": 0.0}
"""Values the schema before ``params`` wrote for these keys by default (stored cases and
histories carry them): accepted and ignored where the model has no such parameter or load."""


def _model_loads(gmodel, case: Case, file: str) -> dict[str, float]:
    """The case's [loads] that the global model's ``loads`` method takes. The generic loads
    (moment, axial) are passed with their case defaults; a model's own loads only when the
    case gives them. A load the model does not take is an error unless it keeps its default."""
    params = inspect.signature(gmodel.loads).parameters
    accepted = {n for n, p in params.items() if p.kind is p.KEYWORD_ONLY or
                (p.kind is p.POSITIONAL_OR_KEYWORD and n != "geometry")}
    defaults = attrs.asdict(Loads())
    out = {}
    for name, value in attrs.asdict(case.loads).items():
        if value is None:
            continue
        if name in accepted:
            out[name] = value
        elif value not in (defaults[name], OLD_DEFAULTS.get(f"loads.{name}")):
            raise InputError(f"{gmodel.name} takes no load {name!r} (it takes: "
                             f"{', '.join(sorted(accepted))})", file=file, field=f"loads.{name}")
    return out


def _field_of(cls, message: str) -> str | None:
    """The parameter a validator's message names (the longest field name in it), if any."""
    names = sorted((f.name for f in attrs.fields(cls) if f.init), key=len, reverse=True)
    return next((n for n in names if n in message), None)


def structure_params(cls, params: dict, file: str | None = "<case>", field: str = "params"):
    """An instance of the plugin model class ``cls`` from a case's ``params`` table.

    Strict types and unknown keys as for the case file itself; the class's own validators
    check the values. Every problem is an :class:`InputError` naming ``field.key``.

    >>> import attrs
    >>> @attrs.frozen
    ... class Groove:
    ...     name = "groove"
    ...     depth_mm: float = 0.1
    >>> structure_params(Groove, {"depth_mm": 1}).depth_mm
    1.0
    >>> structure_params(Groove, {"depth_mm": "1"}, "c.toml", "interface.segments[0].params")
    Traceback (most recent call last):
    ...
    hipstab.support.errors.InputError: c.toml: interface.segments[0].params.depth_mm: expected float, got str '1'
    """
    known = {f.name for f in attrs.fields(cls) if f.init}
    unknown = sorted(set(params) - known)
    if unknown:
        raise InputError(f"unknown parameter(s) {', '.join(unknown)} of {cls.name} "
                         f"(known: {', '.join(sorted(known))})", file=file, field=field)
    try:
        attrs.resolve_types(cls)
    except Exception:  # noqa: BLE001 - unresolvable annotations: cattrs reports the field
        pass
    try:
        return converter.structure(dict(params), cls)
    except cattrs.ClassValidationError as exc:
        where, reason = _first_error(exc)
        where = where or _field_of(cls, reason)
        raise InputError(reason, file=file, field=f"{field}.{where}" if where else field) from None
    except (TypeError, ValueError) as exc:
        key = _field_of(cls, str(exc))
        raise InputError(str(exc), file=file, field=f"{field}.{key}" if key else field) from None


def _with_legacy(cls, params: dict, legacy: dict[str, tuple[str, object]], file: str, field: str) -> dict:
    """``params`` plus the old case keys that set a parameter of ``cls`` (param → (key, value));
    a parameter given both ways with different values is an error."""
    names = {f.name for f in attrs.fields(cls) if f.init}
    out = dict(params)
    for param, (key, value) in legacy.items():
        if value is None or param not in names:
            continue
        if param in out and out[param] != value:
            raise InputError(f"{key} = {value!r} contradicts {field}.{param} = {out[param]!r}",
                             file=file, field=key)
        out.setdefault(param, value)
    return out


def local_settings(case: Case):
    """Local-simulation settings implied by a case's remodeling section."""
    from hipstab.local import LocalSettings

    return LocalSettings(law=remodeling_law(case), sampling_depth_mm=case.remodeling.sampling_depth_mm,
                         stimulus=case.remodeling.stimulus)


def remodeling_law(case: Case) -> RemodelingLaw:
    """The rate-law parameters of a case's [remodeling] section."""
    r = case.remodeling
    return RemodelingLaw(s0_minus=r.s0_minus, s0_plus=r.s0_plus, rate_K=r.rate_K,
                         stimulus_factor=r.stimulus_factor,
                         micromotion_critical_mm=r.micromotion_critical_mm)


def materials_of(case: Case) -> dict[str, Material]:
    return {**BUILTIN_MATERIALS, **case.materials}


def local_model_for(cls, case: Case, file: str = "<case>", field: str = "interface", params=None):
    """Instance of a local model class from a segment's ``params`` and the old [interface] keys."""
    legacy = {p: (f"interface.{k}", getattr(case.interface, k)) for k, p in LEGACY_INTERFACE_KEYS.items()}
    kw = _with_legacy(cls, dict(params or {}), legacy, file, f"{field}.params")
    return structure_params(cls, kw, file, f"{field}.params")


def global_model_for(cls, case: Case, file: str = "<case>"):
    """Instance of the global model class from [global.params] and the old [global] keys."""
    g = case.global_
    names = {f.name for f in attrs.fields(cls) if f.init}
    for key, param in LEGACY_GLOBAL_KEYS.items():
        value = getattr(g, key)
        if value is not None and param not in names and value != OLD_DEFAULTS.get(f"global.{key}"):
            raise InputError(f"{g.model} has no parameter {param!r}", file=file, field=f"global.{key}")
    legacy = {p: (f"global.{k}", getattr(g, k)) for k, p in LEGACY_GLOBAL_KEYS.items() if p in names}
    return structure_params(cls, _with_legacy(cls, dict(g.params), legacy, file, "global.params"),
                            file, "global.params")


def _check_ingrowth(model, spec, file: str, field: str) -> None:
    h = spec.initial_ingrowth_mm
    if not model.h_min <= h <= model.h_max:
        raise InputError(f"{h} mm is outside [{model.h_min:.6g}, {model.h_max:.6g}] mm of "
                         f"{model.name}", file=file, field=f"{field}.initial_ingrowth_mm")


REMESH_KEYS = ("remesh_below_scaled_jacobian", "remesh_every", "remesh_size_mm",
               "remesh_surface_size_mm")
"""``[run]`` keys that only act with ``remesh = true``."""


def _warn_unused_remesh_keys(case: Case, file: str) -> None:
    """One warning line (once per process) naming the ``remesh_*`` keys set away from their
    defaults while ``remesh`` is false: they are ignored. A warning, not a refusal: a sweep
    or ensemble over ``run.remesh`` keeps its remesh settings in the base case."""
    if case.run.remesh:
        return
    defaults = {f.name: f.default for f in attrs.fields(type(case.run))}
    unused = [k for k in REMESH_KEYS if getattr(case.run, k) != defaults[k]]
    if unused:
        warn_input(f"{', '.join(unused)} set but remesh = false: ignored (set remesh = true to "
                   f"remesh the bone)", file=file, field="run." + unused[0])


def resolve(case: Case, file: str = "<case>", registry: Registry | None = None) -> ResolvedCase:
    """Check every name and value the registry knows about; return the resolved models."""
    reg = registry or get_registry()
    g = case.global_
    try:
        gcls = reg.global_model(g.model)
    except UnknownPluginError as exc:
        raise InputError(exc.reason, file=file, field="global.model") from None
    gmodel = global_model_for(gcls, case, file)
    caps = capabilities(gcls)
    if (case.remodeling.interface_ends == "slide" and case.interface.detachment != "gap"
            and "3d" not in caps):  # (a 3-D model refuses sliding ends as 2-D only)
        raise InputError('interface_ends = "slide" slides the ends of detached zones: it needs '
                         '[interface] detachment = "gap"', file=file, field="remodeling.interface_ends")
    if case.run.remesh and "remesh" not in caps:
        raise InputError(f"global model {g.model!r} cannot remesh its bone (it does not declare the "
                         "capability 'remesh')", file=file, field="run.remesh")
    if case.run.remesh and case.run.remesh_surface_size is not None and "remesh_surface_size" not in caps:
        raise InputError(f"global model {g.model!r} has no surface size control in remeshing (it does not "
                         "declare the capability 'remesh_surface_size')", file=file,
                         field="run.remesh_surface_size_mm")
    _warn_unused_remesh_keys(case, file)
    if case.remodeling.interface_ends == "slide" and "slide_ends" not in caps:
        raise InputError(f"global model {g.model!r} cannot slide interface nodes (it does not declare the "
                         "capability 'slide_ends')", file=file, field="remodeling.interface_ends")
    for name, count in g.mesh_counts.items():
        if name not in gcls.mesh_count_names:
            raise InputError(f"unknown mesh count {name!r} (known: {', '.join(gcls.mesh_count_names)})",
                             file=file, field=f"global.mesh_counts.{name}")
        if count < 1:
            raise InputError(f"must be >= 1 element, got {count}", file=file, field=f"global.mesh_counts.{name}")

    mats = materials_of(case)
    if g.implant_material not in mats:
        raise InputError(f"unknown material {g.implant_material!r} (known: {', '.join(sorted(mats))})",
                         file=file, field="global.implant_material")
    try:
        stim = reg.stimulus(case.remodeling.stimulus)
    except UnknownPluginError as exc:
        raise InputError(exc.reason, file=file, field="remodeling.stimulus") from None

    segs = []
    for i, spec in enumerate(case.interface.segments):
        field = f"interface.segments[{i}]"
        f = case.interface.coulomb_f if spec.coulomb_f is None else spec.coulomb_f
        interference = case.interface.interference_mm if spec.interference_mm is None else spec.interference_mm
        model = None
        if spec.model == SMOOTH and spec.params:
            raise InputError("a smooth segment has no parameters", file=file, field=f"{field}.params")
        if spec.model != SMOOTH:
            try:
                cls = reg.local_model(spec.model)
            except UnknownPluginError as exc:
                raise InputError(exc.reason + " or 'smooth'", file=file, field=f"{field}.model") from None
            model = local_model_for(cls, case, file, field, spec.params)
            _check_ingrowth(model, spec, file, field)
            if spec.wall not in supported_walls(model):
                raise InputError(f"{spec.model} takes wall {' | '.join(supported_walls(model))}, got "
                                 f"{spec.wall!r}", file=file, field=f"{field}.wall")
            try:
                model.s_max(model.h_max, 1.0, f)
            except ValueError as exc:
                where = f"{field}.coulomb_f" if spec.coulomb_f is not None else "interface.coulomb_f"
                raise InputError(f"{spec.model}: {exc}", file=file, field=where) from None
        segs.append(ResolvedSegment(i, spec, model, f, interference))
    return ResolvedCase(case, gmodel, mats[g.implant_material], mats["bone"], tuple(segs), stim,
                        _model_loads(gmodel, case, file))

