"""The repository holds sources, not builds: no large file and no binary file but the
documentation's figures (PNG under docs/)."""

import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[3]
MAX_BYTES = 1_000_000
"""No tracked file is larger (a figure of the docs is ≈ 0.1–0.4 MB)."""
BINARY_OK = (".png",)
"""Binary files allowed, under docs/ only: the documentation's figures."""


def _tracked() -> list[Path]:
    try:
        out = subprocess.run(["git", "ls-files", "-z"], cwd=ROOT, capture_output=True, check=True).stdout
    except (OSError, subprocess.CalledProcessError):
        pytest.skip("not a git checkout")
    return [ROOT / p for p in out.decode().split("\0") if p and (ROOT / p).is_file()]


def is_binary(data: bytes) -> bool:
    """A NUL byte in the first 8 kB, or bytes that are not UTF-8 text."""
    head = data[:8192]
    if b"\0" in head:
        return True
    try:
        head.decode("utf-8")
    except UnicodeDecodeError as exc:
        return exc.start < len(head) - 4  # a multi-byte character cut at the 8 kB boundary is text
    return False


def offending(paths: list[Path], root: Path = ROOT) -> list[str]:
    bad = []
    for p in paths:
        rel = p.relative_to(root).as_posix()
        size = p.stat().st_size
        if size > MAX_BYTES:
            bad.append(f"{rel}: {size / 1e6:.1f} MB > {MAX_BYTES / 1e6:g} MB")
        elif is_binary(p.read_bytes()) and not (rel.startswith("docs/") and p.suffix in BINARY_OK):
            bad.append(f"{rel}: binary")
    return bad


def test_no_large_or_binary_files_are_tracked():
    files = _tracked()
    assert len(files) > 100
    assert not offending(files), offending(files)


def test_the_check_finds_what_it_is_for(tmp_path):
    wheel, big, fig, src = (tmp_path / "x.whl", tmp_path / "data.csv", tmp_path / "docs" / "f.png",
                            tmp_path / "a.py")
    fig.parent.mkdir()
    wheel.write_bytes(b"PK\x03\x04\0\0binary")
    big.write_text("1,2\n" * 300_000)
    fig.write_bytes(b"\x89PNG\r\n\x1a\n\0")
    src.write_text("print('é')\n", encoding="utf-8")
    assert sorted(b.split(":")[0] for b in offending([wheel, big, fig, src], tmp_path)) == ["data.csv", "x.whl"]
