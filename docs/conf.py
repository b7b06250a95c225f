"""Sphinx configuration of the hasctl documentation.

Build (from the repository root; warnings are errors, as in CI)::

    python -m sphinx -W --keep-going -b html docs docs/_build/html

Why Sphinx: the docstrings are numpydoc (numpydoc renders them), the pages in docs/ are
Markdown and are included as they are (myst-parser), the analyses/ scripts become an
executed gallery (sphinx-gallery), and the CLI and API references are generated from the
code (docs/_ext/hasctl_docs.py, autosummary) - the stack of python-control's own site.
"""

from __future__ import annotations

import os
import sys
from pathlib import Path

DOCS = Path(__file__).resolve().parent
ROOT = DOCS.parent
sys.path.insert(0, str(DOCS / "_ext"))
os.environ.setdefault("MPLBACKEND", "Agg")

import hasctl  # noqa: E402

project = "hasctl"
author = "hasctl developers"
copyright = "hasctl developers"
release = version = hasctl.__version__

extensions = [
    "sphinx.ext.autodoc",
    "sphinx.ext.autosummary",
    "numpydoc",
    "myst_parser",
    "sphinx_gallery.gen_gallery",
    "hasctl_docs",
]

source_suffix = {".rst": "restructuredtext", ".md": "markdown"}
root_doc = "index"
templates_path = ["_templates"]
# generated/ is written by the build (gallery, API stubs); _ext and _templates are code
exclude_patterns = ["_build", "_ext", "_templates", "tutorial/GALLERY_HEADER.rst"]

# MyST: the GitHub-style heading anchors the pages link to (model.md's "#e8-..." etc.)
myst_heading_anchors = 4

# autodoc / autosummary / numpydoc
autosummary_generate = True
autosummary_imported_members = True
autodoc_member_order = "bysource"
autodoc_typehints = "none"          # the numpydoc sections state types and units
autodoc_preserve_defaults = True    # defaults as written (TABLE5), not their repr
numpydoc_show_class_members = False  # members are documented by the class template
numpydoc_class_members_toctree = False
numpydoc_xref_param_type = False

# sphinx-gallery: every analyses/*.py is a gallery example (title docstring + "# %%"
# cells); the slow ones are shown without execution (NOT_EXECUTED, stated on the page).
# Scripts are run with an output folder in the build directory as their argument and
# --quick, never writing into the repository.
NOT_EXECUTED = {
    "report.py": "the full report takes about a minute warm (hasctl report)",
    "pso_vs_de.py": "differential evolution on the tuning cost takes minutes",
}
_skip = "|".join(n.replace(".", r"\.") for n in NOT_EXECUTED)
sphinx_gallery_conf = {
    "examples_dirs": [str(DOCS / "tutorial"), str(ROOT / "analyses")],
    "gallery_dirs": ["generated/tutorial", "generated/analyses"],
    "filename_pattern": rf"^(?!.*[\\/]({_skip})$).*\.py$",
    "reset_argv": "hasctl_docs.gallery_argv",  # a name: the config stays picklable
    "write_computation_times": False,
    "download_all_examples": False,
    "remove_config_comments": True,
    "within_subsection_order": "sphinx_gallery.sorting.FileNameSortKey",
    "matplotlib_animations": False,
    "plot_gallery": "True",
    # a failing example fails the build (after all have run)
    "abort_on_example_error": False,
    "only_warn_on_example_error": False,
    "show_memory": False,
    "min_reported_time": 1,
}

html_theme = "alabaster"
html_title = f"hasctl {release}"
html_static_path: list[str] = []
