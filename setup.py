"""Package layout: the folders ``core/`` and ``plugins/`` install as ``hipstab.core`` and
``hipstab.plugins``; ``hipstab/`` holds the top-level package (the public API). Everything
else about the distribution is in pyproject.toml."""

from setuptools import find_packages, setup

SUBPACKAGES = {"core": "core", "plugins": "plugins"}

setup(
    packages=["hipstab", "hipstab.testing"] + ["hipstab." + p for p in find_packages(include=[f"{r}*" for r in SUBPACKAGES])],
    package_dir={"hipstab": "hipstab", **{f"hipstab.{k}": v for k, v in SUBPACKAGES.items()}},
)
