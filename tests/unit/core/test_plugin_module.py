"""``hipstab.plugin``: the one module a plugin imports re-exports the real objects under the
names docs/api.md lists, and the old import paths of plugin-facing names still work."""

import re
from pathlib import Path

import hipstab.config.params
import hipstab.hookspecs
import hipstab.local.model
import hipstab.plugin as plugin
import hipstab.protocols
from hipstab.engines.fem import assembly, solid3d

ROOT = Path(__file__).resolve().parents[3]


def test_docs_api_lists_exactly_the_public_names():
    text = (ROOT / "docs" / "api.md").read_text(encoding="utf-8")
    table = re.search(r"<!-- plugin-names -->\n(.+?)\n\n", text, re.S).group(1)
    listed = [n for row in table.splitlines()[2:] for n in re.findall(r"`(\w+)`", row.split("|")[2])]
    assert sorted(listed) == sorted(plugin.__all__) and len(listed) == len(set(listed))
    assert all(hasattr(plugin, n) for n in plugin.__all__)


def test_the_old_paths_are_the_same_objects():
    assert plugin.hookimpl is hipstab.hookspecs.hookimpl
    assert plugin.param is hipstab.config.params.param
    assert plugin.LocalInterfaceModel is hipstab.protocols.LocalInterfaceModel
    assert plugin.LocalModelBase is hipstab.local.model.LocalModelBase
    assert plugin.traction_load is assembly.traction_load and plugin.traction_load3d is solid3d.traction_load
