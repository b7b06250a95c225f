"""The README's first command leaves a fresh clone as it was (``git status --porcelain``).

``hasctl report`` without ``--out`` writes ``hasctl-report/`` in the working folder,
which the repository ignores; the committed ``reports/`` is written only by its own
command (``hasctl report --montecarlo --out reports``). The fast test runs the command
line's default-folder logic in a clone with the computation replaced by a stub that
publishes through the same staged folder; the slow one runs ``hasctl report --quick``
itself there.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from hasctl.fs import DEFAULT_REPORT_FOLDER

ROOT = Path(__file__).resolve().parents[2]


def _git(*args, cwd):
    return subprocess.run(["git", *args], cwd=cwd, capture_output=True, text=True,
                          check=True).stdout


@pytest.fixture
def clone(tmp_path):
    if shutil.which("git") is None:
        pytest.skip("git is not installed")
    try:
        _git("rev-parse", "HEAD", cwd=ROOT)
    except subprocess.CalledProcessError:
        pytest.skip("the tests do not run from a git checkout")
    dest = tmp_path / "clone"
    _git("clone", "--quiet", "--no-hardlinks", str(ROOT), str(dest), cwd=tmp_path)
    assert _git("status", "--porcelain", cwd=dest) == ""   # clean before
    return dest


def test_report_default_folder_is_ignored(clone, monkeypatch):
    from hasctl import report
    from hasctl.cli import main
    from hasctl.fs import output_folder
    seen = {}

    def stub(out, params, **kw):      # what write_report does with its folder
        seen["out"] = out
        with output_folder(out, "report") as tmp:
            (tmp / "README.md").write_text("stub\n", encoding="utf-8")
            (tmp / "results.json").write_text("{}\n", encoding="utf-8")
        return {"claims": []}

    monkeypatch.setattr(report, "write_report", stub)
    monkeypatch.chdir(clone)
    assert main(["report"]) == 0
    assert seen["out"] == DEFAULT_REPORT_FOLDER == "hasctl-report"
    assert (clone / "hasctl-report" / "README.md").is_file()
    assert _git("status", "--porcelain", "--untracked-files=all", cwd=clone) == ""
    # the committed report is untouched, its Monte Carlo folder included
    assert _git("diff", "--stat", "HEAD", cwd=clone) == ""


@pytest.mark.slow
def test_readme_first_command_leaves_the_clone_clean(clone):
    # the README's `hasctl report`, with --quick to keep it short (same folder logic);
    # the package under test is the one this test imports (PYTHONPATH of this run)
    env = dict(os.environ, MPLBACKEND="Agg")
    r = subprocess.run([sys.executable, "-m", "hasctl", "report", "--quick"], cwd=clone,
                       env=env, capture_output=True, text=True, timeout=900)
    assert r.returncode == 0, r.stderr[-2000:]
    assert (clone / DEFAULT_REPORT_FOLDER / "results.json").is_file()
    assert _git("status", "--porcelain", "--untracked-files=all", cwd=clone) == ""
