"""Repository hygiene: no binary package or archive is tracked, no large file outside
the generated folders.

A wheel or archive in the tree is a build output or a download, never a source: it
bloats every clone and nothing in the project may depend on it (dependencies come from
the package index through ``pyproject.toml``). Files over 1 MB are allowed only under
``reports/`` (the committed report, e.g. the Monte Carlo runs table) and ``docs/``.
"""

from __future__ import annotations

import shutil
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]

MAX_BYTES = 1_000_000
"""Largest tracked file outside the generated folders [bytes] (1 MB)."""

LARGE_ALLOWED = ("reports/", "docs/")
"""Folders whose files may exceed :data:`MAX_BYTES` (generated output)."""

ARCHIVE_SUFFIXES = (".whl", ".egg", ".zip", ".tar", ".tar.gz", ".tgz", ".tar.bz2", ".tbz2",
                    ".tar.xz", ".txz", ".gz", ".bz2", ".xz", ".7z", ".rar", ".jar")
"""File name endings of binary packages and archives."""

ARCHIVE_MAGIC = (b"PK\x03\x04", b"\x1f\x8b", b"BZh", b"\xfd7zXZ\x00", b"7z\xbc\xaf\x27\x1c",
                 b"Rar!")
"""Leading bytes of zip (wheels, eggs, jars), gzip, bzip2, xz, 7z and rar files."""


def offending_files(root: Path, names: list[str]) -> list[str]:
    """The tracked files that break the hygiene rules, each with its reason.

    Parameters
    ----------
    root : Path
        The working tree.
    names : list of str
        Paths relative to ``root`` (as ``git ls-files`` prints them).

    Returns
    -------
    list of str
        ``"<path>: <reason>"`` lines; empty when the tree is clean.
    """
    bad = []
    for name in names:
        path = root / name
        if not path.is_file():          # deleted in the working tree, or a submodule
            continue
        if name.lower().endswith(ARCHIVE_SUFFIXES):
            bad.append(f"{name}: a binary package or archive (by its name)")
            continue
        with path.open("rb") as f:
            head = f.read(8)
        if head.startswith(ARCHIVE_MAGIC):
            bad.append(f"{name}: a binary package or archive (by its first bytes)")
            continue
        size = path.stat().st_size
        if size > MAX_BYTES and not name.startswith(LARGE_ALLOWED):
            bad.append(f"{name}: {size / 1e6:.2f} MB, larger than 1 MB outside "
                       f"{' and '.join(LARGE_ALLOWED)}")
    return bad


def _tracked() -> list[str]:
    if shutil.which("git") is None or not (ROOT / ".git").exists():
        pytest.skip("not a git checkout: the hygiene rules read git's list of tracked files")
    out = subprocess.run(["git", "ls-files", "-z"], cwd=ROOT, capture_output=True, check=True)
    return [n for n in out.stdout.decode().split("\0") if n]


def test_no_tracked_binary_package_archive_or_large_file():
    bad = offending_files(ROOT, _tracked())
    assert not bad, "tracked files that do not belong in the repository:\n" + "\n".join(bad)


def test_the_rules_catch_each_kind(tmp_path):
    # the check must be able to fail: one file of each kind it refuses, and two it allows
    (tmp_path / "pkg-1.0-py3-none-any.whl").write_bytes(b"PK\x03\x04rest")
    (tmp_path / "renamed.bin").write_bytes(b"\x1f\x8b\x08\x00")          # a gzip by content
    (tmp_path / "big.npy").write_bytes(b"\0" * (MAX_BYTES + 1))
    (tmp_path / "reports").mkdir()
    (tmp_path / "reports" / "runs.csv").write_bytes(b"a,b\n" * (MAX_BYTES // 4 + 1))
    (tmp_path / "ok.py").write_text("x = 1\n")
    bad = offending_files(tmp_path, ["pkg-1.0-py3-none-any.whl", "renamed.bin", "big.npy",
                                     "reports/runs.csv", "ok.py"])
    assert [b.split(":")[0] for b in bad] == ["pkg-1.0-py3-none-any.whl", "renamed.bin",
                                             "big.npy"]


def test_gitignore_covers_build_and_venv_outputs():
    # what the README's and .ci/run's commands create must never show as untracked
    # (.venv-report, .venv-test, .venv-ci, build/, dist/, *.egg-info, caches)
    if shutil.which("git") is None or not (ROOT / ".git").exists():
        pytest.skip("not a git checkout")
    probes = [".venv-report/bin/python", ".venv-ci/pyvenv.cfg", "build/lib/x.py",
              "dist/hasctl-0.1.tar.gz", "src/hasctl.egg-info/PKG-INFO",
              "src/hasctl/__pycache__/engine.cpython-311.pyc", ".pytest_cache/v",
              ".mypy_cache/3.11/x.json", "docs/_build/html/index.html", "x.whl"]
    out = subprocess.run(["git", "check-ignore", "--no-index", *probes], cwd=ROOT,
                         capture_output=True, text=True)
    ignored = set(out.stdout.split())
    assert set(probes) - ignored == set()
