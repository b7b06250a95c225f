"""The command line as a new user meets it: help for every option, a closed pipe, where
``hasctl tune`` writes, the compilation notice (issue 16)."""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
from pathlib import Path

import pytest

from hasctl.cli import build_parser, main


def _actions(parser: argparse.ArgumentParser, path: tuple[str, ...] = ("hasctl",)):
    """(command path, action) of every option and positional of every subcommand."""
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            for name, sub in action.choices.items():
                yield from _actions(sub, (*path, name))
        else:
            yield path, action


def test_every_option_of_every_subcommand_has_help():
    parser = build_parser()
    found = list(_actions(parser))
    commands = {path for path, _a in found}
    # the walk reaches every subcommand (else the assertion below would be empty)
    assert {("hasctl", c) for c in ("model", "tune", "simulate", "report")} <= commands
    missing = [f"{' '.join(path)} {'/'.join(a.option_strings) or a.dest}"
               for path, a in found
               if not isinstance(a, argparse._HelpAction)
               and a.help != argparse.SUPPRESS  # hidden on purpose (--validate-only)
               and not (a.help or "").strip()]
    assert missing == []


def _run(args, **kw):
    env = {**os.environ, **kw.pop("env", {})}
    return subprocess.Popen([sys.executable, "-m", "hasctl", *args], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, env=env, cwd=kw.pop("cwd", None))


def test_closed_pipe_ends_quietly():
    # the reader goes away before hasctl writes (as `hasctl model | head -0`): Python
    # ignores SIGPIPE, so the write raises BrokenPipeError, and at exit the interpreter's
    # flush of stdout would raise it again ("Exception ignored ...")
    p = _run(["model"])
    p.stdout.close()
    err = p.stderr.read().decode()
    rc = p.wait()
    p.stderr.close()
    assert err == ""
    assert rc == 128 + 13  # a shell's status of a process ended by SIGPIPE (signal 13)


def test_tune_default_output_is_in_the_working_folder(tmp_path, monkeypatch):
    from hasctl.commands.tune import output_path
    from hasctl.controllers.tuned import data_path
    monkeypatch.chdir(tmp_path)
    args = build_parser().parse_args(["tune", "--strategy", "classical"])
    out = output_path(args).resolve()
    assert out.parent == tmp_path.resolve()
    # the stored file's name, not its folder inside the package
    assert out.name == data_path("classical").name and data_path().parent not in out.parents


def test_tune_refuses_the_installed_package_data(monkeypatch, capsys):
    import hasctl.commands.tune as tune_cmd
    from hasctl.controllers.tuned import data_path
    data = str(data_path().parent)
    # as from site-packages: refused, before any work, naming the folder
    monkeypatch.setattr(tune_cmd, "_source_checkout", lambda folder: False)
    assert main(["--validate-only", "tune", "--all", "--out-dir", data]) == 2
    err = capsys.readouterr().err
    assert "--out-dir" in err and "data folder of the installed hasctl package" in err
    assert len(err.strip().splitlines()) == 1
    assert main(["--validate-only", "tune", "--out", str(Path(data) / "x.toml")]) == 2
    assert "--out" in capsys.readouterr().err
    # from a source checkout, named explicitly: allowed (this is how the stored files are
    # regenerated)
    monkeypatch.setattr(tune_cmd, "_source_checkout", lambda folder: True)
    assert main(["--validate-only", "tune", "--all", "--out-dir", data]) == 0


def test_source_checkout_detection(tmp_path):
    from hasctl.commands.tune import _source_checkout
    data = tmp_path / "src" / "hasctl" / "data"
    data.mkdir(parents=True)
    assert not _source_checkout(data)  # no pyproject.toml beside src/
    (tmp_path / "pyproject.toml").write_text("", encoding="utf-8")
    assert _source_checkout(data)
    site = tmp_path / "lib" / "site-packages" / "hasctl" / "data"
    site.mkdir(parents=True)
    assert not _source_checkout(site)


@pytest.mark.slow
def test_compilation_notice_only_on_a_cache_miss_and_once_for_every_entry_point(tmp_path):
    # a fresh NUMBA_CACHE_DIR forces numba to compile; the first command (the fuzzy
    # surfaces) compiles every entry point (hasctl._warmup), so neither a second fuzzy run
    # nor a simulation (the engine, another entry point) compiles again
    env = {"NUMBA_CACHE_DIR": str(tmp_path / "cache")}
    args = ["fuzzy", "position", "--grid", "3", "--json"]
    first = _run(args, env=env)
    out, err = first.communicate()
    assert first.returncode == 0 and out
    assert err.decode().splitlines() == [
        "hasctl fuzzy: compiling the simulation engine and every other compiled entry "
        "point, once per installation (the compiled code is cached)"]
    second = _run(args, env=env)
    out, err = second.communicate()
    assert second.returncode == 0 and err == b""
    (tmp_path / "short.toml").write_text('name = "short"\nduration = 0.01\n[command]\n'
                                         'kind = "step"\n[load]\nenabled = false\n')
    third = _run(["simulate", "--scenario", str(tmp_path / "short.toml"), "--strategy",
                  "intelligent", "--json"], env=env)
    out, err = third.communicate()
    assert third.returncode == 0 and out
    assert b"compiling" not in err, err


def test_library_compiles_quietly(tmp_path):
    cache = tmp_path / "cache"
    env = {**os.environ, "NUMBA_CACHE_DIR": str(cache)}
    code = "from hasctl.controllers.fuzzy import POSITION; POSITION.surface(3)"
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, env=env)
    assert r.returncode == 0 and r.stderr == b""
    assert list(cache.rglob("*.nbi"))  # it did compile (and cache) something
