"""The plugin registry: built-ins, API version, misspelt hooks, lookups by name."""

import sys
import types

import attrs
import pytest

from hipstab.support.errors import PluginAPIError, UnknownPluginError
from hipstab.hookspecs import API_VERSION, hookimpl
from hipstab.registry import BUILTIN_PLUGINS, Registry, create_plugin_manager, get_registry


def _fake_plugin(monkeypatch, name, version=API_VERSION, **hooks):
    mod = types.ModuleType(name)
    mod.HIPSTAB_API_VERSION = version
    for hook, fn in hooks.items():
        setattr(mod, hook, hookimpl(fn))
    monkeypatch.setitem(sys.modules, name, mod)
    return name


def test_builtins_listed():
    reg = get_registry()
    assert set(reg.local_models) >= {"screw", "bead", "slot"}
    assert set(reg.global_models) >= {"global_axisym", "global_sideplate"}
    assert "volumetric" in reg.stimuli


def test_unknown_name_lists_known():
    with pytest.raises(UnknownPluginError, match=r"known: bead, screw, slot"):
        get_registry().local_model("scerw")


def test_misspelt_hook_is_caught(monkeypatch):
    name = _fake_plugin(monkeypatch, "fake_misspelt", hipstab_local_modles=lambda: [])
    with pytest.raises(PluginAPIError, match="hipstab_local_modles"):
        create_plugin_manager(builtins=BUILTIN_PLUGINS + (name,), entry_points=False)


def test_other_api_version_is_refused(monkeypatch):
    name = _fake_plugin(monkeypatch, "fake_old", version=API_VERSION + 1)
    with pytest.raises(PluginAPIError, match="HIPSTAB_API_VERSION"):
        create_plugin_manager(builtins=(name,), entry_points=False)


def test_third_party_model_is_found(monkeypatch):
    @attrs.frozen
    class Groove(get_registry().local_model("screw")):
        name = "groove"
        version = "0"

    name = _fake_plugin(monkeypatch, "fake_groove", hipstab_local_models=lambda: [Groove])
    reg = Registry.from_plugin_manager(
        create_plugin_manager(builtins=BUILTIN_PLUGINS + (name,), entry_points=False))
    assert reg.local_model("groove") is Groove


def test_duplicate_names_are_refused(monkeypatch):
    @attrs.frozen
    class Screw2(get_registry().local_model("screw")):
        name = "screw"
        version = "0"

    name = _fake_plugin(monkeypatch, "fake_dup", hipstab_local_models=lambda: [Screw2])
    with pytest.raises(PluginAPIError, match="two plugins"):
        Registry.from_plugin_manager(
            create_plugin_manager(builtins=BUILTIN_PLUGINS + (name,), entry_points=False))


def test_a_broken_plugin_is_left_out_and_named(monkeypatch):
    """With a problems dict, a plugin of another API version or with a misspelt hook is left
    out (the others still load) and a lookup of a name it might provide repeats the reason."""
    old = _fake_plugin(monkeypatch, "fake_old2", version=API_VERSION + 1)
    typo = _fake_plugin(monkeypatch, "fake_typo", hipstab_local_modles=lambda: [])
    problems = {}
    pm = create_plugin_manager(builtins=BUILTIN_PLUGINS + (old, typo), entry_points=False,
                               problems=problems)
    assert set(problems) == {old, typo}
    assert "HIPSTAB_API_VERSION" in problems[old] and "hipstab_local_modles" in problems[typo]
    assert all("\n" not in why for why in problems.values())
    reg = Registry.from_plugin_manager(pm, problems)
    assert reg.local_model("screw").name == "screw"          # commands that do not need it work
    with pytest.raises(UnknownPluginError, match=r"'groove'.*fake_old2.*not loaded"):
        reg.local_model("groove")


def test_a_plugin_that_fails_to_import_is_reported(monkeypatch):
    problems = {}
    create_plugin_manager(builtins=BUILTIN_PLUGINS + ("no_such_plugin_module",), entry_points=False,
                          problems=problems)
    assert problems["no_such_plugin_module"].startswith("ModuleNotFoundError")
    with pytest.raises(PluginAPIError, match="no_such_plugin_module"):
        create_plugin_manager(builtins=("no_such_plugin_module",), entry_points=False)


def _groove(**fields):
    """A local model class that passes registration, with ``fields`` (name → attrs field) added."""
    return attrs.make_class("Groove", fields, bases=(get_registry().local_model("screw"),), frozen=True)


def test_a_model_class_that_breaks_the_contract_is_refused_in_one_line(monkeypatch):
    """Registration checks the class (protocol members, declared ranges, capabilities) once:
    strict mode raises naming the model and what it breaks; with a problems dict the model is
    left out, the others load and a lookup repeats the reason."""
    bare = _groove(depth_mm=attrs.field(default=0.1, metadata={"unit": "mm", "doc": "groove depth"}))
    bare.name = "groove"

    @attrs.frozen
    class Half:
        name = "half"
        version = "0"

        def s_max(self, h, pressure, f):
            return 0.0

    name = _fake_plugin(monkeypatch, "fake_half", hipstab_local_models=lambda: [bare, Half])
    pm = create_plugin_manager(builtins=BUILTIN_PLUGINS + (name,), entry_points=False)
    with pytest.raises(PluginAPIError, match=r"local model '(groove|half)'"):
        Registry.from_plugin_manager(pm)
    problems = {}
    reg = Registry.from_plugin_manager(pm, problems)
    assert problems == {} and set(reg.problems) == {"groove", "half"}
    assert reg.problems["groove"] == ("local model 'groove': parameter(s) depth_mm declare no range: give "
                                      "param(..., gt=/ge=/lt=/le=) or param(..., unbounded=True)")
    assert reg.problems["half"].startswith("local model 'half': lacks the protocol member(s) h_min, h_max,")
    assert reg.local_model("screw").name == "screw"
    with pytest.raises(UnknownPluginError, match=r"'groove'.*declare no range"):
        reg.local_model("groove")


def test_global_capabilities_are_checked_against_the_members(monkeypatch):
    Sideplate = get_registry().global_model("global_sideplate")
    assert {"remesh", "remesh_surface_size", "slide_ends"} <= Sideplate.capabilities
    undeclared = attrs.make_class("Undeclared", {}, bases=(Sideplate,), frozen=True)
    undeclared.name, undeclared.capabilities = "undeclared", frozenset({"slide_ends"})
    misspelt = attrs.make_class("Misspelt", {}, bases=(Sideplate,), frozen=True)
    misspelt.name, misspelt.capabilities = "misspelt", Sideplate.capabilities | {"remsh"}
    name = _fake_plugin(monkeypatch, "fake_caps", hipstab_global_models=lambda: [undeclared, misspelt])
    reg = Registry.from_plugin_manager(create_plugin_manager(builtins=BUILTIN_PLUGINS + (name,),
                                                             entry_points=False), {})
    assert reg.problems["undeclared"] == (
        "global model 'undeclared': has remeshed(geometry, size_mm, refine=False) but does not declare "
        "the capability 'remesh' (capabilities = frozenset({'remesh', ...})); has remeshed(..., "
        "surface_size_mm=None) but does not declare the capability 'remesh_surface_size' "
        "(capabilities = frozenset({'remesh_surface_size', ...}))")
    assert reg.problems["misspelt"] == ("global model 'misspelt': unknown capability 'remsh' (known: remesh, "
                                        "remesh_surface_size, slide_ends, 3d)")


def test_a_model_module_that_fails_to_import_is_left_out(monkeypatch):
    """A collecting hook that raises (its model module fails to import) costs only its plugin."""
    def broken():
        raise ImportError("No module named 'scipy.spatial.qhull_typo'")

    name = _fake_plugin(monkeypatch, "fake_broken_model", hipstab_local_models=broken)
    pm = create_plugin_manager(builtins=BUILTIN_PLUGINS + (name,), entry_points=False)
    with pytest.raises(PluginAPIError, match=r"plugin 'fake_broken_model': hipstab_local_models failed: "
                                             r"ImportError: No module named"):
        Registry.from_plugin_manager(pm)
    reg = Registry.from_plugin_manager(pm, {})
    assert reg.problems == {name: "hipstab_local_models failed: ImportError: No module named "
                                  "'scipy.spatial.qhull_typo'"}
    assert {"screw", "bead", "slot"} <= set(reg.local_models)
