"""Every docstring example in hipstab and hipstab.plugins runs (imported by package name,
so the examples see the installed modules, not a second copy loaded from a file path)."""

import doctest
import importlib
import pkgutil

import pytest

import hipstab
import hipstab.plugins


def _modules():
    for pkg in (hipstab, hipstab.plugins):
        yield pkg.__name__
        for info in pkgutil.walk_packages(pkg.__path__, pkg.__name__ + "."):
            yield info.name


MODULES = sorted(set(_modules()))


def test_modules_found():
    assert "hipstab.engines.bem.solution" in MODULES and "hipstab.plugins.screw.model" in MODULES


@pytest.mark.parametrize("name", MODULES)
def test_doctests(name):
    module = importlib.import_module(name)
    finder = doctest.DocTestFinder(exclude_empty=True)
    runner = doctest.DocTestRunner(optionflags=doctest.ELLIPSIS | doctest.NORMALIZE_WHITESPACE)
    for test in finder.find(module, name):
        runner.run(test)
    failed, attempted = runner.summarize(verbose=False)
    assert failed == 0, f"{failed} of {attempted} doctest examples failed in {name}"
