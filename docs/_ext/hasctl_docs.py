"""Local Sphinx extension of the hasctl documentation: generated CLI and API references.

Two things are generated from the code, so that neither can fall behind it:

* ``.. hasctl-cli::`` renders the command line reference by walking
  ``hasctl.cli.build_parser()`` and its subparsers (:func:`cli_reference_rst`);
* at ``builder-inited``, one page per public package is written into
  ``generated/api/`` listing that package's ``__all__`` in an ``autosummary`` table
  (:func:`api_pages`); autosummary then writes one stub per object.

Each public object is documented once, under the first package of :data:`PUBLIC_PACKAGES`
that exports it; the other packages that re-export it link to it.
"""

from __future__ import annotations

import argparse
import importlib
import importlib.util
import inspect
import re
from pathlib import Path

from docutils import nodes
from docutils.statemachine import StringList
from sphinx.util.docutils import SphinxDirective
from sphinx.util.nodes import nested_parse_with_titles

# the packages whose ``__all__`` is the public API, in the order objects are homed
PUBLIC_PACKAGES = (
    "hasctl",
    "hasctl.plant",
    "hasctl.controllers",
    "hasctl.controllers.fuzzy",
    "hasctl.simulation",
    "hasctl.analysis",
    "hasctl.study",
    "hasctl.tuning",
    "hasctl.montecarlo",
    "hasctl.report",
)

_RST_SPECIAL = re.compile(r"([\\`*_|\[\]<>])")


def _escape(text: str) -> str:
    """Text as literal reStructuredText (inline markup characters escaped)."""
    return _RST_SPECIAL.sub(r"\\\1", text)


def _underline(title: str, char: str) -> list[str]:
    return [title, char * len(title), ""]


def subcommands(parser: argparse.ArgumentParser) -> dict[str, argparse.ArgumentParser]:
    """The subcommand parsers of ``parser``, by name, in the order they were added."""
    out: dict[str, argparse.ArgumentParser] = {}
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            out.update(action.choices)
    return out


def _help_of(parser: argparse.ArgumentParser, name: str) -> str:
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            for choice in action._choices_actions:
                if choice.dest == name:
                    return choice.help or ""
    return ""


def _arguments_rst(parser: argparse.ArgumentParser) -> list[str]:
    formatter = parser._get_formatter()
    lines: list[str] = []
    for action in parser._actions:
        if isinstance(action, (argparse._HelpAction, argparse._SubParsersAction)):
            continue
        if action.help == argparse.SUPPRESS:
            continue
        names = ", ".join(action.option_strings) or action.metavar or action.dest
        if action.option_strings and action.nargs != 0:
            metavar = action.metavar or action.dest.upper()
            if isinstance(metavar, tuple):
                metavar = " ".join(metavar)
            names += f" {metavar}"
        help_text = " ".join((formatter._expand_help(action) if action.help else "").split())
        extra = []
        if action.choices is not None and not isinstance(action.choices, dict):
            extra.append("choices: " + ", ".join(str(c) for c in action.choices))
        if (action.option_strings and action.nargs != 0 and action.default is not None
                and action.default != argparse.SUPPRESS and "default" not in help_text):
            extra.append(f"default: {action.default}")
        lines.append(f"``{names}``")
        body = _escape(help_text) or "(no help)"
        if extra:
            body += " (" + _escape("; ".join(extra)) + ")"
        lines += [f"    {body}", ""]
    return lines


def cli_reference_rst(parser: argparse.ArgumentParser | None = None) -> str:
    """The command line reference as reStructuredText, generated from the parsers.

    Parameters
    ----------
    parser : argparse.ArgumentParser, optional
        The top-level parser; ``hasctl.cli.build_parser()`` by default.

    Returns
    -------
    str
        One section per subcommand (its help, usage and every argument), after the
        top-level usage and options.
    """
    if parser is None:
        from hasctl.cli import build_parser
        parser = build_parser()
    lines = ["Usage of ``hasctl`` itself:", "", ".. code:: text", ""]
    lines += ["   " + ln for ln in parser.format_usage().strip().splitlines()] + [""]
    lines += _arguments_rst(parser)
    for name, sub in subcommands(parser).items():
        lines += _underline(f"hasctl {name}", "-")
        summary = _help_of(parser, name)
        if summary:
            lines += [_escape(summary[0].upper() + summary[1:]) + ".", ""]
        if sub.description and sub.description != summary:
            lines += [_escape(sub.description), ""]
        lines += [".. code:: text", ""]
        lines += ["   " + ln for ln in sub.format_usage().strip().splitlines()] + [""]
        lines += _arguments_rst(sub)
        if sub.epilog:
            lines += [_escape(sub.epilog), ""]
    return "\n".join(lines) + "\n"


class CLIReference(SphinxDirective):
    """``.. hasctl-cli::``: the generated command line reference."""

    has_content = False

    def run(self):
        node = nodes.section()
        node.document = self.state.document
        source = self.get_source_info()[0]
        content = StringList(cli_reference_rst().splitlines(), source=source)
        nested_parse_with_titles(self.state, content, node)
        return node.children


def public_names(package: str) -> list[str]:
    """The public names of ``package`` (its ``__all__`` without dunder names)."""
    mod = importlib.import_module(package)
    return [n for n in mod.__all__ if not (n.startswith("__") and n.endswith("__"))]


def public_object(package: str, name: str) -> tuple[object, str]:
    """``(object, autosummary entry)`` of a public name of ``package``.

    A lazy name that is also the name of a submodule (``hasctl.plant.modes``,
    ``hasctl.study.tuning_summary``) is shadowed by that submodule once it is imported;
    such a name is reached through the submodule and documented as ``package.name.name``.
    """
    try:
        if importlib.util.find_spec(f"{package}.{name}") is not None:
            importlib.import_module(f"{package}.{name}")   # the same state every time
    except ModuleNotFoundError:
        pass
    obj = getattr(importlib.import_module(package), name)
    if inspect.ismodule(obj) and hasattr(obj, name):
        return getattr(obj, name), f"{name}.{name}"
    return obj, name


def homes() -> dict[int, str]:
    """Where each public object is documented: ``id(object) -> "package.entry"``."""
    out: dict[int, str] = {}
    for package in PUBLIC_PACKAGES:
        for name in public_names(package):
            obj, entry = public_object(package, name)
            out.setdefault(id(obj), f"{package}.{entry}")
    return out


def api_pages() -> dict[str, str]:
    """One reStructuredText page per public package: ``{package: text}``."""
    home = homes()
    pages = {}
    for package in PUBLIC_PACKAGES:
        mod = importlib.import_module(package)
        own, elsewhere = [], []
        for name in public_names(package):
            obj, entry = public_object(package, name)
            target = home[id(obj)]
            (own if target == f"{package}.{entry}" else elsewhere).append((entry, target))
        doc = (mod.__doc__ or "").strip().splitlines()
        lines = _underline(f"``{package}``", "=")
        if doc:
            lines += [_escape(doc[0]), ""]
        lines += [f".. currentmodule:: {package}", ""]
        if own:
            lines += [".. autosummary::", "   :toctree: .", ""]
            lines += [f"   {name}" for name, _ in own] + [""]
        if elsewhere:
            lines += ["Also exported here (documented where first listed):", ""]
            lines += [f"- ``{package}.{name}``: :py:obj:`{target}`" for name, target in
                      elsewhere] + [""]
        pages[package] = "\n".join(lines)
    return pages


def _write_api_pages(app):
    out = Path(app.srcdir) / "generated" / "api"
    out.mkdir(parents=True, exist_ok=True)
    index = _underline("API reference", "=")
    index += ["The public API: the ``__all__`` of each public package, generated from the",
              "docstrings (numpydoc). Import paths are the ones listed here.", "",
              ".. toctree::", "   :maxdepth: 1", ""]
    for package, text in api_pages().items():
        path = out / f"{package}.rst"
        if not path.exists() or path.read_text(encoding="utf-8") != text:
            path.write_text(text, encoding="utf-8")
        index.append(f"   {package}")
    text = "\n".join(index) + "\n"
    path = out / "index.rst"
    if not path.exists() or path.read_text(encoding="utf-8") != text:
        path.write_text(text, encoding="utf-8")


def gallery_argv(gallery_conf, script_vars):
    """sphinx-gallery ``reset_argv``: an output folder in the build directory, ``--quick``.

    Every analyses/ script takes ``[OUT] [--quick]``; the folder is
    ``docs/_build/gallery-output/<script>/``, so that nothing is written into the
    repository's tracked files during the build.
    """
    out = Path(gallery_conf["src_dir"]) / "_build" / "gallery-output"
    out = out / Path(script_vars["src_file"]).stem
    out.mkdir(parents=True, exist_ok=True)
    return [str(out), "--quick"]


def value_summary(obj) -> str:
    """One line of reStructuredText describing a public constant's type and value."""
    kind = type(obj).__name__
    if isinstance(obj, str):
        return f"``{kind}``: {_escape(obj)}"
    if isinstance(obj, bool | int | float):
        return f"``{kind}``: ``{obj!r}``"
    if hasattr(obj, "keys"):
        keys = [str(k) for k in obj.keys()]
        shown = ", ".join(f"``{k}``" for k in keys[:30]) + (", ..." if len(keys) > 30 else "")
        return f"``{kind}`` of {len(keys)} entries: {shown}"
    if isinstance(obj, tuple | list | frozenset | set):
        simple = all(isinstance(v, str | int | float) and ". " not in str(v) for v in obj)
        text = repr(obj)
        if simple and len(text) <= 300:  # (a ". " would end autosummary's summary inside)
            return f"``{kind}`` of {len(obj)} items: ``{text}``"
        return f"``{kind}`` of {len(obj)} items"
    first = (inspect.getdoc(type(obj)) or "").split("\n\n")[0].replace("\n", " ")
    return f"``{kind}``" + (f": {first}" if first else "")


def _data_docstring(app, what, name, obj, options, lines):
    """A public constant without its own doc comment gets its value, not its type's doc.

    autodoc falls back to the docstring of the value's type (``str``, ``dict``, ...) for
    data without a ``#:`` comment; that text describes Python, not hasctl.
    """
    if what != "data":
        return
    own = " ".join(" ".join(lines).split())
    type_doc = " ".join((inspect.getdoc(type(obj)) or "").split())
    if not own or own == type_doc:
        lines[:] = [value_summary(obj), ""]


def _on_config_inited(app, config):
    _write_api_pages(app)
    # the pages autosummary writes stubs for, named (not found_docs, which an incremental
    # build takes from its previous run, missing a page added since)
    config.autosummary_generate = [f"generated/api/{p}.rst" for p in PUBLIC_PACKAGES]


def setup(app):
    app.add_directive("hasctl-cli", CLIReference)
    # at config-inited, before the source files are discovered and autosummary reads them
    app.connect("config-inited", _on_config_inited)
    # before numpydoc's handler (priority 500) reformats the docstring
    app.connect("autodoc-process-docstring", _data_docstring, priority=400)
    return {"parallel_read_safe": True, "parallel_write_safe": True}
