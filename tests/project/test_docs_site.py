"""The documentation site's sources are consistent, checked without building it.

The build itself (``python -m sphinx -W --keep-going -b html docs docs/_build/html``)
runs in ``.ci/run`` after the tests; these checks are the cheap part that can fail here:
every page is reachable from a toctree, the generated CLI reference covers every
subcommand and option of ``hasctl.cli.build_parser()`` and is valid reStructuredText,
the API reference documents every public name once, and every ``analyses/`` script
follows the gallery convention.
"""

from __future__ import annotations

import argparse
import ast
import importlib.util
import io
import pkgutil
import re
import runpy
import tomllib
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
DOCS = ROOT / "docs"
ANALYSES = ROOT / "analyses"


# the site's own extension imports Sphinx and docutils (the `docs` extra, which .ci/run
# installs); without them this file is skipped with that reason (pytest -ra lists it)
pytest.importorskip("sphinx", reason="the docs site checks need the docs extra: "
                    "pip install -e '.[docs]'")


def _load_ext():
    spec = importlib.util.spec_from_file_location("hasctl_docs",
                                                  DOCS / "_ext" / "hasctl_docs.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


ext = _load_ext()


def _toctree_entries(text: str) -> list[str]:
    """The entries of every MyST ``{toctree}`` fence of a Markdown page."""
    entries, inside = [], False
    for line in text.splitlines():
        s = line.strip()
        if s.startswith("```{toctree}"):
            inside = True
        elif inside and s.startswith("```"):
            inside = False
        elif inside and s and not s.startswith(":"):
            entries.append(s)
    return entries


def test_toctree_parser_finds_entries_and_options():
    # the parser the next test relies on: entries yes, options and other fences no
    text = "# t\n```{toctree}\n:maxdepth: 2\n\nmodel\ncli\n```\n```python\nnot_a_page\n```\n"
    assert _toctree_entries(text) == ["model", "cli"]


def test_every_page_is_in_a_toctree():
    entries = set(_toctree_entries((DOCS / "index.md").read_text(encoding="utf-8")))
    pages = {p.stem for p in DOCS.glob("*.md")} | {p.stem for p in DOCS.glob("*.rst")}
    missing = sorted(pages - entries - {"index"})
    assert not missing, f"docs pages in no toctree of docs/index.md: {missing}"
    generated = {"generated/tutorial/tutorial", "generated/analyses/index",
                 "generated/api/index"}
    assert generated <= entries, f"not linked from docs/index.md: {generated - entries}"
    # and nothing listed that does not exist (a page renamed or removed)
    stale = sorted(e for e in entries - generated - pages)
    assert not stale, f"toctree entries without a page: {stale}"


def test_cli_reference_covers_every_subcommand_and_option():
    from hasctl.cli import build_parser
    parser = build_parser()
    text = ext.cli_reference_rst(parser)
    subs = ext.subcommands(parser)
    assert len(subs) >= 9  # model, frequency, ..., report: the discovery finds them
    for name, sub in subs.items():
        title = f"hasctl {name}"
        assert f"\n{title}\n{'-' * len(title)}\n" in text, f"no section for {title}"
        section = text.split(f"\n{title}\n", 1)[1].split("\nhasctl ", 1)[0]
        for action in sub._actions:
            if action.help == argparse.SUPPRESS or isinstance(action, argparse._HelpAction):
                continue
            for opt in action.option_strings or [action.metavar or action.dest]:
                assert f"``{opt}" in section, f"{title}: {opt} missing from the reference"
    assert "hasctl-cli" in (DOCS / "cli.rst").read_text(encoding="utf-8")


def test_cli_reference_is_valid_rst_and_escapes_help_text():
    # a toy parser with inline-markup characters in its help: they must come out literally
    from docutils.core import publish_doctree
    p = argparse.ArgumentParser(prog="toy")
    sp = p.add_subparsers(metavar="COMMAND")
    a = sp.add_parser("alpha", help="first *one*", description="uses `x` and |y| and k_")
    a.add_argument("--gain", type=float, default=2.0, help="gain [A/m]")
    a.add_argument("--at", nargs=2, metavar=("E", "DE"), help="a pair")
    sp.add_parser("beta", help="second")
    for text in (ext.cli_reference_rst(p), ext.cli_reference_rst()):
        err = io.StringIO()
        publish_doctree(text, settings_overrides={"warning_stream": err, "report_level": 2})
        assert err.getvalue() == "", err.getvalue()
    toy = publish_doctree(ext.cli_reference_rst(p)).astext()
    assert "uses `x` and |y| and k_" in toy and "First *one*." in toy  # literally
    assert "--at E DE" in toy and "default: 2.0" in toy
    assert "toy beta" in toy


def test_api_reference_documents_every_public_name_once():
    pages = ext.api_pages()
    assert list(pages) == list(ext.PUBLIC_PACKAGES)
    documented = []
    for package, text in pages.items():
        for name in ext.public_names(package):
            _obj, entry = ext.public_object(package, name)
            own = re.search(rf"^   {re.escape(entry)}$", text, re.M)
            linked = f"``{package}.{entry}``:" in text
            assert bool(own) != bool(linked), f"{package}.{name}: listed {own}, {linked}"
            if own:
                documented.append(f"{package}.{entry}")
    homes = ext.homes()
    assert sorted(documented) == sorted(set(homes.values()))  # one page per object


def test_every_public_subpackage_is_in_the_api_reference():
    # a new subpackage with an __all__ must be added to PUBLIC_PACKAGES (or listed here)
    import hasctl
    internal = {"hasctl.commands"}  # the CLI's argument helpers
    found = {"hasctl"}
    for info in pkgutil.walk_packages(hasctl.__path__, "hasctl."):
        if info.ispkg and "__all__" in (Path(importlib.util.find_spec(info.name).origin)
                                        .read_text(encoding="utf-8")):
            found.add(info.name)
    assert found - internal == set(ext.PUBLIC_PACKAGES)


SCRIPTS = sorted(ANALYSES.glob("*.py"))


@pytest.mark.parametrize("path", SCRIPTS, ids=lambda p: p.name)
def test_analyses_scripts_follow_the_gallery_convention(path):
    # sphinx-gallery titles a page by the docstring's reST title: first line + '=' underline
    doc = ast.get_docstring(ast.parse(path.read_text(encoding="utf-8")), clean=False)
    assert doc, f"{path.name}: no module docstring"
    lines = doc.lstrip("\n").splitlines()
    assert len(lines) >= 2 and lines[0].strip(), f"{path.name}: no title line"
    assert re.fullmatch(r"=+", lines[1]) and len(lines[1]) >= len(lines[0].strip()), \
        f"{path.name}: the title line must be underlined with '=' (at least as long)"


def test_gallery_configuration():
    conf = runpy.run_path(str(DOCS / "conf.py"))
    sg = conf["sphinx_gallery_conf"]
    pattern = re.compile(sg["filename_pattern"])
    header = (ANALYSES / "GALLERY_HEADER.rst").read_text(encoding="utf-8")
    assert SCRIPTS and len(conf["NOT_EXECUTED"]) < len(SCRIPTS)
    for name in conf["NOT_EXECUTED"]:
        assert (ANALYSES / name).exists(), f"NOT_EXECUTED names a missing script {name}"
        assert f"``{name}``" in header, f"{name}: not executed, but the page does not say so"
    for path in SCRIPTS:
        executed = bool(pattern.search(str(path)))
        assert executed == (path.name not in conf["NOT_EXECUTED"]), path.name
    # a new script that follows the convention is picked up and executed
    assert pattern.search(str(ANALYSES / "lead_lag_ema.py"))
    assert any(Path(d).resolve() == ANALYSES for d in sg["examples_dirs"])


def test_docs_extra_and_ci_build():
    extras = tomllib.loads((ROOT / "pyproject.toml").read_text(encoding="utf-8"))
    docs = {re.split(r"[<>=!~ \[]", r, maxsplit=1)[0].lower()
            for r in extras["project"]["optional-dependencies"]["docs"]}
    assert docs == {"sphinx", "numpydoc", "myst-parser", "sphinx-gallery"}
    ci = (ROOT / ".ci" / "run").read_text(encoding="utf-8")
    assert '".[dev,dask,sensitivity,docs]"' in ci
    assert "python -m sphinx -W --keep-going -b html docs docs/_build/html" in ci
    ignored = (ROOT / ".gitignore").read_text(encoding="utf-8").split()
    assert "docs/_build/" in ignored and "docs/generated/" in ignored
