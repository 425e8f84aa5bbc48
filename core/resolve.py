"""Resolve a case's names through the registry: plugin models, materials, stimulus.

Everything a case names is checked here, before any output is written; problems are
:class:`~hipstab.core.errors.InputError` naming file and field.
"""

from __future__ import annotations

from typing import Any

import inspect

import attrs

from hipstab.core.case import SMOOTH, Case, Loads
from hipstab.core.errors import InputError, UnknownPluginError
from hipstab.core.materials import BUILTIN_MATERIALS, Material
from hipstab.core.registry import Registry, get_registry
from hipstab.core.remodeling import RemodelingLaw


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


def _model_loads(gmodel, case: Case, file: str) -> dict[str, float]:
    """The case's [loads] that the global model's ``loads`` method takes; a load the model
    does not take is an error unless it keeps its default value."""
    params = inspect.signature(gmodel.loads).parameters
    accepted = {n for n, p in params.items() if p.kind is p.KEYWORD_ONLY or
                (p.kind is p.POSITIONAL_OR_KEYWORD and n != "geometry")}
    defaults = attrs.asdict(Loads())
    out = {}
    for name, value in attrs.asdict(case.loads).items():
        if name in accepted:
            out[name] = value
        elif value != defaults[name]:
            raise InputError(f"{gmodel.name} takes no load {name!r} (it takes: "
                             f"{', '.join(sorted(accepted))})", file=file, field=f"loads.{name}")
    return out


def _build(cls, kwargs: dict, file: str, field: str):
    known = {f.name for f in attrs.fields(cls) if f.init}
    unknown = sorted(set(kwargs) - known)
    if unknown:
        raise InputError(f"unknown parameter(s) {', '.join(unknown)} of {cls.name} "
                         f"(known: {', '.join(sorted(known))})", file=file, field=field)
    try:
        return cls(**kwargs)
    except (TypeError, ValueError) as exc:
        raise InputError(str(exc), file=file, field=field) from None


def remodeling_law(case: Case) -> RemodelingLaw:
    """The rate-law parameters of a case's [remodeling] section."""
    r = case.remodeling
    return RemodelingLaw(s0_minus=r.s0_minus, s0_plus=r.s0_plus, rate_K=r.rate_K,
                         stimulus_factor=r.stimulus_factor,
                         micromotion_critical_mm=r.micromotion_critical_mm)


def materials_of(case: Case) -> dict[str, Material]:
    return {**BUILTIN_MATERIALS, **case.materials}


def local_model_for(cls, case: Case, file: str = "<case>", field: str = "interface"):
    """Instance of a local model class with the case's interface parameters (k)."""
    kw = {}
    if "k_MPa_per_mm" in {f.name for f in attrs.fields(cls)}:
        kw["k_MPa_per_mm"] = case.interface.k_MPa_per_mm
    return _build(cls, kw, file, field)


def resolve(case: Case, file: str = "<case>", registry: Registry | None = None) -> ResolvedCase:
    """Check every name and value the registry knows about; return the resolved models."""
    reg = registry or get_registry()
    g = case.global_
    try:
        gcls = reg.global_model(g.model)
    except UnknownPluginError as exc:
        raise InputError(exc.reason, file=file, field="global.model") from None
    gkw = dict(g.params)
    gfields = {f.name for f in attrs.fields(gcls)}
    if "variant" in gfields:
        gkw.setdefault("variant", g.variant)
    elif g.variant != "A":
        raise InputError(f"{g.model} has no variants", file=file, field="global.variant")
    gmodel = _build(gcls, gkw, file, "global.params")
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
        if spec.model != SMOOTH:
            try:
                cls = reg.local_model(spec.model)
            except UnknownPluginError as exc:
                raise InputError(exc.reason + " or 'smooth'", file=file, field=f"{field}.model") from None
            model = local_model_for(cls, case, file, field)
            try:
                model.s_max(model.h_max, 1.0, f)
            except ValueError as exc:
                where = f"{field}.coulomb_f" if spec.coulomb_f is not None else "interface.coulomb_f"
                raise InputError(f"{spec.model}: {exc}", file=file, field=where) from None
        segs.append(ResolvedSegment(i, spec, model, f, interference))
    return ResolvedCase(case, gmodel, mats[g.implant_material], mats["bone"], tuple(segs), stim,
                        _model_loads(gmodel, case, file))
