"""What the registry checks of a model class when its plugin registers it: once, without
building a model, with one line per problem (pluggy checks a hook implementation against its
specification the same way).

A local or global model class must be an attrs class with the protocol's required members
(:data:`LOCAL_MEMBERS`, :data:`GLOBAL_MEMBERS`) and a declared range for every numeric
parameter (:func:`hipstab.config.params.undeclared_ranges`). A global model's optional
abilities are **declared** in its ``capabilities`` class attribute, a frozenset of names of
:data:`GLOBAL_CAPABILITIES`; core asks :func:`capabilities`, never the members. The
declaration must match the members both ways (a declared ability needs its member, a member
of an ability needs its declaration), so an ability is neither claimed nor lost silently.

>>> class Tube:
...     capabilities = frozenset({"remesh"})
...     def moved(self, geometry, surface_node_displacements): ...
>>> capability_problems(Tube)
["declares 'remesh' but has no remeshed(geometry, size_mm, refine=False)"]
"""

from __future__ import annotations

import inspect
from typing import Any

import attrs

from hipstab.config.params import undeclared_ranges
from hipstab.protocols import LOCAL_MEMBERS

GLOBAL_MEMBERS = ("name", "version", "mesh_count_names", "build", "loads", "moved", "metadata")
"""Required members of a global model (:class:`hipstab.globalmodel.protocol.GlobalModel`)."""

GLOBAL_CAPABILITIES: dict[str, tuple[str, str | None, str | None]] = {
    "remesh": ("remeshed(geometry, size_mm, refine=False) -> GlobalGeometry: the bone meshed anew "
               "from its current outline (RemeshError when it cannot be); [run] remesh needs it",
               "remeshed", None),
    "remesh_surface_size": ("remeshed(..., surface_size_mm=None): the element size (mm) on the "
                            "remodeling surfaces at the bone top; [run] remesh_surface_size_mm "
                            "needs it (with 'remesh')", "remeshed", "surface_size_mm"),
    "slide_ends": ("moved(geometry, surface_node_displacements, node_displacements=None): interface "
                   "bone nodes moved as well (node -> (dim,) mm); [remodeling] interface_ends = "
                   "\"slide\" needs it", "moved", "node_displacements"),
    "3d": ("build() gives a 3-D geometry: mesh a Solid (quadratic tetrahedra, dim 3), loads "
           "(N_nodes, 3), surfaces Surface3D, interface pairs ConePairs (checked by the kit)",
           None, None),
}
"""Optional abilities of a global model: name → (contract, member, keyword the member takes)."""

_SIGNATURE = {"remesh": "remeshed(geometry, size_mm, refine=False)",
              "remesh_surface_size": "remeshed(..., surface_size_mm=None)",
              "slide_ends": "moved(..., node_displacements=None)"}


def capabilities(model: Any) -> frozenset[str]:
    """The capabilities a global model class or instance declares (none declared: empty)."""
    return frozenset(getattr(model, "capabilities", ()))


def _takes(function, keyword: str) -> bool:
    params = inspect.signature(function).parameters
    return keyword in params or any(p.kind is p.VAR_KEYWORD for p in params.values())


def _has(cls, member: str, keyword: str | None) -> bool:
    function = getattr(cls, member, None)
    return callable(function) and (keyword is None or _takes(function, keyword))


def capability_problems(cls: type) -> list[str]:
    """Where the ``capabilities`` of the global model class ``cls`` and its members disagree."""
    declared = getattr(cls, "capabilities", frozenset())
    if not isinstance(declared, (frozenset, set)) or not all(isinstance(c, str) for c in declared):
        return [f"capabilities must be a frozenset of names (of {', '.join(GLOBAL_CAPABILITIES)}), "
                f"got {declared!r}"]
    problems = [f"unknown capability {c!r} (known: {', '.join(GLOBAL_CAPABILITIES)})"
                for c in sorted(set(declared) - set(GLOBAL_CAPABILITIES))]
    for name, (_, member, keyword) in GLOBAL_CAPABILITIES.items():
        if member is None:
            continue
        has = _has(cls, member, keyword)
        if name in declared and not has:
            problems.append(f"declares {name!r} but has no {_SIGNATURE[name]}")
        elif name not in declared and has:
            problems.append(f"has {_SIGNATURE[name]} but does not declare the capability {name!r} "
                            f"(capabilities = frozenset({{{name!r}, ...}}))")
    if "remesh_surface_size" in declared and "remesh" not in declared:
        problems.append("declares 'remesh_surface_size' without 'remesh'")
    return problems


def model_problems(cls: Any, kind: str) -> list[str]:
    """What the model class ``cls`` of ``kind`` ("local" | "global") breaks of the checks above."""
    if not isinstance(cls, type) or not attrs.has(cls):
        return [f"{cls!r} is not an attrs class (its parameters must be attrs fields)"]
    members = LOCAL_MEMBERS if kind == "local" else GLOBAL_MEMBERS
    problems = []
    missing = [m for m in members if not hasattr(cls, m)]
    if missing:
        problems.append(f"lacks the protocol member(s) {', '.join(missing)}")
    bare = undeclared_ranges(cls)
    if bare:
        problems.append(f"parameter(s) {', '.join(bare)} declare no range: give param(..., gt=/ge=/"
                        "lt=/le=) or param(..., unbounded=True)")
    if kind == "global":
        problems += capability_problems(cls)
    return problems
