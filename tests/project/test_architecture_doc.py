"""docs/architecture.md against the package: every module it lists exists, every module of
the package is listed, and every home it names (``module.name``) is importable there."""

from __future__ import annotations

import importlib
import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
PKG = ROOT / "src" / "hasctl"
DOC = (ROOT / "docs" / "architecture.md").read_text(encoding="utf-8")


def _section(title: str) -> str:
    start = DOC.index(f"## {title}")
    nxt = DOC.find("\n## ", start + 1)
    return DOC[start:] if nxt < 0 else DOC[start:nxt]


def listed_modules() -> tuple[set[str], set[str]]:
    """(module files, folders whose every module is covered) named in the Modules table,
    relative to src/hasctl; ``a/b.py, c.py`` means ``a/c.py``."""
    files, folders = set(), set()
    for line in _section("Modules").splitlines():
        if not line.startswith("| `"):
            continue
        cell = line.split("|")[1]
        folder = ""
        for tok in re.findall(r"`([^`]+)`", cell):
            if tok.endswith("/"):
                folders.add(tok.rstrip("/"))
                continue
            if tok.endswith("/*.py"):
                folders.add(tok[:-5])
                continue
            if tok.startswith("hasctl/"):
                tok = tok[len("hasctl/"):]
            if "/" in tok:
                folder = tok.rsplit("/", 1)[0] + "/"
                files.add(tok)
            else:
                files.add(folder + tok)
    return files, folders


def test_every_listed_module_exists():
    files, folders = listed_modules()
    assert len(files) > 100  # the parser found the table
    missing = sorted(f for f in files if not (PKG / f).is_file())
    assert missing == [], f"docs/architecture.md lists modules that do not exist: {missing}"
    assert all((PKG / d).is_dir() for d in folders), folders


def test_every_module_is_listed():
    files, folders = listed_modules()
    unlisted = []
    for path in sorted(PKG.rglob("*.py")):
        rel = path.relative_to(PKG).as_posix()
        if rel in files or any(rel.startswith(d + "/") for d in folders):
            continue
        if rel.endswith("__init__.py") and rel != "__init__.py":
            continue  # a subpackage's facade, named by its folder
        unlisted.append(rel)
    assert unlisted == [], f"modules missing from docs/architecture.md: {unlisted}"


def _homes() -> list[str]:
    text = _section("Where each equation lives") + _section("Where each constant lives")
    return re.findall(r"`([A-Za-z_][\w/]*\.[A-Za-z_][\w.]*)`", text)


def test_every_named_home_exists():
    checked = 0
    for tok in _homes():
        if tok.endswith((".py", ".md", ".toml", ".json")):
            assert (ROOT / tok).exists() or (PKG / tok).exists(), f"{tok} does not exist"
            continue
        module, _, attrs = tok.partition(".")
        parts = module.split("/")
        # the longest module prefix: "plant/rhs.actuator_forces", "parameters.value" ...
        candidates = [(".".join(parts), attrs)]
        mod_path = PKG.joinpath(*parts).with_suffix(".py")
        if not mod_path.is_file():
            continue  # a class attribute (e.g. HASParameters.value) with no module part
        mod = importlib.import_module("hasctl." + candidates[0][0])
        obj = mod
        for a in attrs.split("."):
            assert hasattr(obj, a), f"docs/architecture.md names {tok}: no {a!r} there"
            obj = getattr(obj, a)
        checked += 1
    assert checked > 20  # the homes were found and checked (23 on 2026-12-24)
