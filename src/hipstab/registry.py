"""The plugin manager: built-in and third-party plugins, looked up by name.

Built-in plugins are listed by module name in :data:`BUILTIN_PLUGINS` and loaded exactly
like third-party ones (entry-point group ``hipstab``): by importing a module whose hook
implementations are then registered. Core holds no static import of any plugin.

>>> reg = get_registry()
>>> "screw" in reg.local_models and "global_axisym" in reg.global_models
True
"""

from __future__ import annotations

import functools
import importlib
import importlib.metadata
import sys
import types
from typing import Any

import attrs
import pluggy

from hipstab import hookspecs
from hipstab.contract import model_problems
from hipstab.support.errors import PluginAPIError, UnknownPluginError

BUILTIN_PLUGINS: tuple[str, ...] = (
    "hipstab.science.stimuli",
    "hipstab.plugins.screw",
    "hipstab.plugins.bead",
    "hipstab.plugins.slot",
    "hipstab.plugins.global_axisym",
    "hipstab.plugins.global_sideplate",
    "hipstab.plugins.global_3d",
)
"""Modules loaded by :func:`create_plugin_manager` before third-party entry points."""

ENTRY_POINT_GROUP = hookspecs.PROJECT


def _check_api_version(module: types.ModuleType) -> None:
    declared = getattr(module, "HIPSTAB_API_VERSION", None)
    if declared != hookspecs.API_VERSION:
        raise PluginAPIError(
            f"plugin {module.__name__!r} declares HIPSTAB_API_VERSION={declared!r}, "
            f"this hipstab needs {hookspecs.API_VERSION}"
        )


class _CheckedPluginManager(pluggy.PluginManager):
    def register(self, plugin: Any, name: str | None = None) -> str | None:
        if isinstance(plugin, types.ModuleType):
            _check_api_version(plugin)
        registered = super().register(plugin, name)
        misspelt = [c.name for c in self.get_hookcallers(plugin) or () if c.spec is None and not any(
            i.plugin is plugin and i.optionalhook for i in c.get_hookimpls())]
        if misspelt:
            self.unregister(plugin)
            raise PluginAPIError(f"plugin {name or plugin!r}: unknown hook(s) {', '.join(misspelt)} "
                                 "(misspelt?)")
        return registered


def _one_line(exc: BaseException) -> str:
    text = " ".join(str(exc).split()) or type(exc).__name__
    return text if isinstance(exc, PluginAPIError) else f"{type(exc).__name__}: {text}"


def create_plugin_manager(
    builtins: tuple[str, ...] = BUILTIN_PLUGINS, entry_points: bool = True,
    problems: dict[str, str] | None = None,
) -> pluggy.PluginManager:
    """Return a plugin manager with the hook specs, built-ins and entry-point plugins.

    A plugin of another API version, with a hook implementation that matches no
    specification (a misspelt hook) or that fails to import raises
    :class:`PluginAPIError`; with a ``problems`` dict it is left out instead and recorded
    there (plugin name → one-line reason), so only the commands that need it fail.
    """
    pm = _CheckedPluginManager(hookspecs.PROJECT)
    pm.add_hookspecs(hookspecs)
    plugins = [(modname, lambda m=modname: importlib.import_module(m)) for modname in builtins]
    if entry_points:
        plugins += [(ep.name, ep.load) for ep in importlib.metadata.entry_points(group=ENTRY_POINT_GROUP)]
    for name, load in plugins:
        if pm.has_plugin(name):
            continue
        try:
            pm.register(load(), name=name)
        except Exception as exc:  # noqa: BLE001 - any failure of a plugin is the plugin's
            if problems is None:
                if isinstance(exc, PluginAPIError):
                    raise
                raise PluginAPIError(f"plugin {name!r} failed to load: {_one_line(exc)}") from exc
            problems[name] = _one_line(exc)
    return pm


def _results(hook, problems: dict[str, str] | None) -> list:
    """The results of the collecting ``hook`` (no arguments). If it raises (a plugin's model
    module that fails to import, say), each implementation is called alone: one that raises
    raises :class:`PluginAPIError` naming its plugin, or with a ``problems`` dict is left out
    and recorded there under the plugin's name."""
    try:
        return hook()
    except Exception:  # noqa: BLE001 - find the plugin whose implementation fails
        pass
    out = []
    for impl in reversed(hook.get_hookimpls()):   # pluggy's order: the last registered first
        try:
            out.append(impl.function())
        except Exception as exc:  # noqa: BLE001 - any failure of a plugin is the plugin's
            reason = f"{hook.name} failed: {_one_line(exc)}"
            if problems is None:
                raise PluginAPIError(f"plugin {impl.plugin_name!r}: {reason}") from exc
            problems[impl.plugin_name] = reason
    return out


def _collect(results: list, what: str, problems: dict[str, str] | None) -> dict[str, Any]:
    """Name → class of the model classes in ``results``; a class that breaks the checks of
    :func:`hipstab.contract.model_problems` raises :class:`PluginAPIError`, or with a
    ``problems`` dict is left out and recorded there under its name."""
    found: dict[str, Any] = {}
    for result in results:
        for cls in result or ():
            name = getattr(cls, "name", None)
            if not isinstance(name, str) or not name:
                raise PluginAPIError(f"{what} {cls!r} has no 'name'")
            if name in found and found[name] is not cls:
                raise PluginAPIError(f"two plugins provide the {what} {name!r}")
            wrong = model_problems(cls, what.split()[0])
            if wrong:
                reason = f"{what} {name!r}: " + "; ".join(wrong)
                if problems is None:
                    raise PluginAPIError(reason)
                problems[name] = reason
                continue
            found[name] = cls
    return found


@attrs.frozen
class Registry:
    """Name → class lookups built from one plugin manager."""

    pm: pluggy.PluginManager
    local_models: dict[str, type]
    global_models: dict[str, type]
    stimuli: dict[str, Any]
    problems: dict[str, str] = attrs.field(factory=dict)
    """Plugins left out because they failed to load: name → one-line reason."""

    @classmethod
    def from_plugin_manager(cls, pm: pluggy.PluginManager, problems: dict[str, str] | None = None) -> Registry:
        """The lookups of ``pm``'s plugins. A model class that breaks the registration checks
        (:func:`hipstab.contract.model_problems`) raises :class:`PluginAPIError`; with a
        ``problems`` dict it is left out and reported there (model name → one line)."""
        found = None if problems is None else dict(problems)
        stimuli: dict[str, Any] = {}
        for d in _results(pm.hook.hipstab_stimulus_functions, found):
            stimuli.update(d or {})
        local_models = _collect(_results(pm.hook.hipstab_local_models, found), "local model", found)
        global_models = _collect(_results(pm.hook.hipstab_global_models, found), "global model", found)
        return cls(pm=pm, local_models=local_models, global_models=global_models, stimuli=stimuli,
                   problems=found or {})

    def local_model(self, name: str) -> type:
        """The local interface model class called ``name``."""
        return _lookup(self.local_models, name, "local model", self.problems)

    def global_model(self, name: str) -> type:
        """The global model class called ``name``."""
        return _lookup(self.global_models, name, "global model", self.problems)

    def stimulus(self, name: str):
        """The stimulus function called ``name``."""
        return _lookup(self.stimuli, name, "stimulus", self.problems)


def _lookup(table: dict[str, Any], name: str, what: str, problems: dict[str, str] | None = None) -> Any:
    try:
        return table[name]
    except KeyError:
        known = ", ".join(sorted(table)) or "none"
        broken = "".join(f"; plugin {p!r} not loaded: {why}" for p, why in (problems or {}).items())
        raise UnknownPluginError(f"unknown {what} {name!r} (known: {known}){broken}") from None


@functools.cache
def get_registry() -> Registry:
    """The process-wide registry (built once, on first use).

    A plugin that fails to load is left out and reported in one line on stderr; looking
    up a name it would have provided is an error that repeats the reason.
    """
    problems: dict[str, str] = {}
    registry = Registry.from_plugin_manager(create_plugin_manager(problems=problems), problems)
    for name, why in registry.problems.items():
        print(f"hipstab: warning: plugin {name!r} not loaded: {why}", file=sys.stderr)
    return registry


def model_parameters(cls: type) -> list[dict[str, Any]]:
    """Describe a model class's attrs parameters: name, default, unit, doc, range."""
    rows = []
    for f in attrs.fields(cls):
        if not f.init:
            continue
        default = f.default
        if isinstance(default, attrs.Factory):  # type: ignore[arg-type]
            # a default that depends on other fields: the default instance's value
            default = getattr(cls(), f.name) if default.takes_self else default.factory()
        rows.append(
            {
                "name": f.name,
                "default": default,
                "unit": f.metadata.get("unit", ""),
                "doc": f.metadata.get("doc", ""),
                "range": "(-inf, inf)" if f.metadata.get("unbounded") else _range_text(f.metadata.get("bounds")),
            }
        )
    return rows


def _range_text(bounds) -> str:
    """``"[0.05, 2]"``-style text of a parameter's declared range ("" if none)."""
    if not bounds:
        return ""
    lo = (f"[{bounds['ge']:g}" if bounds.get("ge") is not None else
          f"({bounds['gt']:g}" if bounds.get("gt") is not None else "(-inf")
    hi = (f"{bounds['le']:g}]" if bounds.get("le") is not None else
          f"{bounds['lt']:g})" if bounds.get("lt") is not None else "inf)")
    return f"{lo}, {hi}"
