"""Test plugin ``groove``: a rectangular groove, written from docs/plugins.md alone (issue 34).

Loaded by ``tests/plugins/test_groove.py`` from this directory (not installed); its breakages
show what the conformance kit reports.
"""

from hipstab.plugin import API_VERSION, hookimpl

HIPSTAB_API_VERSION = API_VERSION


@hookimpl
def hipstab_local_models():
    from .model import GrooveModel

    return [GrooveModel]
