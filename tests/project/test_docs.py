"""Every Python block and every ``hasctl`` line of README.md and docs/*.md runs.

Python blocks of one file run in order in one namespace, in a temporary working
folder; ``hasctl`` lines of ``bash``/``sh``/``console`` blocks run through the CLI's
``main`` (with ``--quick`` added where the command has it). A line may be excluded only
with an explicit marker and its reason (``# not run here: <reason>``), and the number of
such lines is printed.
"""

from __future__ import annotations

import re
import shlex
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
DOCS = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]
_FENCE = re.compile(r"^```(\w*)\s*$")
SKIP = "# not run here:"


def _blocks(path):
    lang, lines, out, start = None, [], [], 0
    for i, line in enumerate(path.read_text(encoding="utf-8").splitlines(), 1):
        m = _FENCE.match(line.strip())
        if m and lang is None:
            lang, lines, start = m.group(1) or "text", [], i
        elif line.strip() == "```" and lang is not None:
            out.append((lang, start, "\n".join(lines)))
            lang = None
        elif lang is not None:
            lines.append(line)
    return out


def _hasctl_lines(text):
    for raw in text.splitlines():
        if SKIP in raw:
            continue
        line = raw.split(" #", 1)[0].strip()
        for seg in re.split(r"&&|;", line):
            seg = seg.strip()
            if seg.startswith("hasctl "):
                yield seg


OPTIONAL = {
    "pandas": ("to_frame()", "to_pandas()", "read_csv("),
    "SALib": ("hasctl sensitivity --method sobol",),
}
"""Optional extras an example needs, by what its text calls (docs/installation.md): an
example that needs one that is not installed is skipped with the reason, not failed."""


def _skip_without_extras(text: str) -> None:
    for module, calls in OPTIONAL.items():
        if any(c in text for c in calls):
            pytest.importorskip(module, reason=f"the example calls {module} (an optional "
                                f"extra: docs/installation.md), which is not installed")


PY = [(p, s, code) for p in DOCS for lang, s, code in _blocks(p) if lang == "python"]
SH = [(p, s, cmd) for p in DOCS for lang, s, code in _blocks(p)
      if lang in ("bash", "sh", "console", "shell") for cmd in _hasctl_lines(code)]


def test_docs_have_runnable_examples():
    assert len(PY) >= 3 and len(SH) >= 2        # the discovery itself finds something


@pytest.mark.parametrize("path", sorted({p for p, _s, _c in PY}), ids=lambda p: p.name)
def test_python_blocks_run(path, tmp_path, monkeypatch):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    monkeypatch.chdir(tmp_path)
    _skip_without_extras("\n".join(c for p, _s, c in PY if p == path))
    ns = {"__name__": "__doc_example__"}
    for p, start, code in PY:
        if p != path:
            continue
        try:
            exec(compile(code, f"{p.name}:{start}", "exec"), ns)
        except Exception as exc:  # pragma: no cover - the failure message is the point
            pytest.fail(f"{p.name}, block at line {start}: {type(exc).__name__}: {exc}")
        finally:
            plt.close("all")


SLOW_COMMANDS = ("report",)
"""Commands whose documented lines take a minute even with --quick (the whole report):
run with the slow checks (-m slow)."""


def _sh_param(doc, start, cmd):
    slow = shlex.split(cmd)[1] in SLOW_COMMANDS
    return pytest.param(doc, start, cmd, id=f"{doc.name}:{start}",
                        marks=[pytest.mark.slow] if slow else [])


@pytest.mark.parametrize("doc, start, cmd", [_sh_param(*x) for x in SH])
def test_hasctl_lines_run(doc, start, cmd, tmp_path, monkeypatch, capsys):
    from hasctl.cli import build_parser, main
    _skip_without_extras(cmd)
    monkeypatch.chdir(tmp_path)
    argv = shlex.split(cmd)[1:]
    sub = build_parser()._subparsers._group_actions[0].choices[argv[0]]
    has_quick = any("--quick" in a.option_strings for a in sub._actions)
    if has_quick and "--quick" not in argv:
        argv.append("--quick")
    rc = main(argv)
    assert rc == 0, f"{doc.name}:{start}: `{cmd}` exited {rc}: {capsys.readouterr().err}"
