"""An installed copy's numba cache goes to the user cache directory, never beside its
sources (the installed copy itself is run by ``.ci/installed_copy``)."""

import sys
from pathlib import Path

import pytest

from hipstab.support import numbacache


@pytest.fixture
def clean_env(monkeypatch, tmp_path):
    monkeypatch.setenv("NUMBA_CACHE_DIR", "")  # restored afterwards, whatever configure sets
    config = sys.modules.get("numba.core.config")
    if config is not None:
        monkeypatch.setattr(config, "CACHE_DIR", config.CACHE_DIR)
    return monkeypatch


@pytest.mark.parametrize("where, expected", [
    ("/usr/lib/python3.11/site-packages/hipstab", True),
    ("/opt/venv/lib/python3/dist-packages/hipstab", True),
])
def test_a_package_under_site_packages_is_an_installed_copy(where, expected):
    assert numbacache.installed(Path(where)) is expected


def test_this_checkout_is_not_an_installed_copy():
    assert not numbacache.installed()  # tests run from the (writable) source tree


def test_an_installed_copy_caches_in_hipstab_cache(clean_env, tmp_path):
    clean_env.setattr(numbacache, "PACKAGE", Path("/x/lib/python3.11/site-packages/hipstab"))
    clean_env.setenv("HIPSTAB_CACHE", str(tmp_path / "cache"))
    assert numbacache.configure() == str(tmp_path / "cache" / "numba")
    import os

    assert os.environ["NUMBA_CACHE_DIR"] == str(tmp_path / "cache" / "numba")


def test_without_hipstab_cache_the_xdg_cache_is_used(clean_env, tmp_path):
    clean_env.setattr(numbacache, "PACKAGE", Path("/x/site-packages/hipstab"))
    clean_env.delenv("HIPSTAB_CACHE", raising=False)
    clean_env.setenv("XDG_CACHE_HOME", str(tmp_path / "xdg"))
    assert numbacache.configure() == str(tmp_path / "xdg" / "hipstab" / "numba")


def test_the_users_own_setting_and_a_checkout_are_left_alone(clean_env, tmp_path):
    clean_env.setenv("NUMBA_CACHE_DIR", str(tmp_path / "mine"))
    clean_env.setattr(numbacache, "PACKAGE", Path("/x/site-packages/hipstab"))
    assert numbacache.configure() is None
    clean_env.setenv("NUMBA_CACHE_DIR", "")
    clean_env.setattr(numbacache, "PACKAGE", Path(numbacache.__file__).resolve().parents[1])
    assert numbacache.configure() is None
