"""The file-system helpers of every command that writes: atomic files and output folders.

- :func:`atomic_write_text` replaces one file atomically (a reader sees the old
  file or the new one, never a partial one);
- :func:`output_folder` is how a command writes into a folder it shares with
  others (``hasctl-report/``, ``--out DIR``, ``--out .``): it takes an exclusive lock on
  the folder (a second concurrent writer is refused), stages the command's files
  in a hidden folder inside it, and on success moves each of them into place; it
  owns only the files it writes (recorded in ``.hasctl-<command>.files.json``),
  so a user's notes and other commands' outputs and sub-folders are kept. A
  failed or interrupted run (Ctrl-C or SIGTERM) publishes nothing and removes its
  staging folder.
- :func:`atomic_directory` is a deprecated name of :func:`output_folder`.
"""

from __future__ import annotations

import contextlib
import json
import os
import shutil
import tempfile
from pathlib import Path
from typing import TYPE_CHECKING, Any

from ._testhooks import pause_point
from .errors import ParameterError

if TYPE_CHECKING:
    from collections.abc import Iterator
    from typing import IO

__all__ = ["DEFAULT_REPORT_FOLDER", "atomic_directory", "atomic_open", "atomic_write_text",
           "display_path", "output_folder", "check_file_target", "check_folder_target",
           "new_file_mode", "LOCK_NAME"]

DEFAULT_REPORT_FOLDER = "hasctl-report"
"""The folder ``hasctl report`` writes without ``--out`` (in the working folder; git-ignored
in the repository, so that a report run from a checkout never modifies tracked files: the
committed ``reports/`` is written only by its own command, ``hasctl report --montecarlo
--out reports``)."""

LOCK_NAME = ".hasctl.lock"
"""Lock file every writing command holds (``flock``, exclusive) inside its output folder
while it runs (removed when it finishes)."""


def check_folder_target(path: str | Path, what: str = "--out") -> Path:
    """Refuse, before any work, an output folder that cannot be one.

    Parameters
    ----------
    path : str or pathlib.Path
        The folder given by the user.
    what : str
        The option that named it, for the message.

    Returns
    -------
    pathlib.Path

    Raises
    ------
    ParameterError
        ``path`` (or one of its parents) exists and is not a folder.
    """
    p = Path(path)
    for q in (p, *p.parents):
        if q.exists() and not q.is_dir():
            raise ParameterError(f"{what} {path}: {q} exists and is not a folder; allowed a "
                                 "folder (created if missing)")
        if q.exists():
            break
    return p


def check_file_target(path: str | Path, what: str) -> Path:
    """Refuse, before any work, an output file path that is a folder (or under a file).

    Parameters
    ----------
    path : str or pathlib.Path
        The file given by the user.
    what : str
        The option that named it, for the message (e.g. ``"--checkpoint"``).

    Returns
    -------
    pathlib.Path

    Raises
    ------
    ParameterError
        ``path`` is an existing folder, or a parent of it is an existing file.
    """
    p = Path(path)
    if p.is_dir() or str(path).endswith(("/", os.sep)):
        raise ParameterError(f"{what} {path}: is a folder; allowed a file path")
    check_folder_target(p.parent if str(p.parent) else Path("."), what)
    return p


class _FolderLock:
    """An exclusive, non-blocking ``flock`` on ``<folder>/.hasctl.lock``, removed on release.

    After locking, the file is checked to still be the one at the path (a writer
    releasing at that instant unlinks it); otherwise the lock is taken again.
    """

    def __init__(self, folder: Path, command: str):
        import fcntl
        self.path = folder / LOCK_NAME
        while True:
            fd = os.open(self.path, os.O_RDWR | os.O_CREAT, 0o644)
            try:
                fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except BlockingIOError:
                os.close(fd)
                holder = _read_lock_holder(self.path)
                raise ParameterError(
                    f"output folder {folder}: another hasctl command ({holder}) is writing "
                    "into it now; wait for it to finish or choose another folder") from None
            try:
                same = os.stat(self.path).st_ino == os.fstat(fd).st_ino
            except FileNotFoundError:
                same = False
            if same:
                break
            os.close(fd)
        self.fd = fd
        os.ftruncate(fd, 0)
        os.write(fd, f"{command} pid {os.getpid()}\n".encode())

    def release(self) -> None:
        import fcntl
        with contextlib.suppress(FileNotFoundError):
            os.unlink(self.path)
        fcntl.flock(self.fd, fcntl.LOCK_UN)
        os.close(self.fd)


def _read_lock_holder(path: Path) -> str:
    try:
        return path.read_text(encoding="utf-8", errors="replace").strip() or "unknown"
    except OSError:
        return "unknown"


def _record(folder: Path, command: str) -> Path:
    return folder / f".hasctl-{command}.files.json"


def _owned_before(folder: Path, command: str) -> list[str]:
    try:
        doc = json.loads(_record(folder, command).read_text(encoding="utf-8"))
        return [f for f in doc.get("files", []) if isinstance(f, str)]
    except (OSError, ValueError, AttributeError):
        return []


@contextlib.contextmanager
def output_folder(path: str | Path, command: str,
                  last: tuple[str, ...] = ("manifest.json", "results.json")) -> Iterator[Path]:
    """Context manager: lock ``path``, yield a staging folder, publish its files on success.

    Parameters
    ----------
    path : str or pathlib.Path
        The output folder (created with its parents if missing; ``.`` allowed).
    command : str
        The writing command (``"report"``, ``"simulate"``, ...): names the record of
        the files it owns, ``.hasctl-<command>.files.json``.
    last : tuple of str
        Files moved into place after every other (the index a reader opens first).

    Yields
    ------
    pathlib.Path
        An empty hidden staging folder inside ``path``; write every output into it
        (sub-folders allowed).

    Raises
    ------
    ParameterError
        ``path`` is not a folder, or another command holds the folder's lock (checked
        on entry, before any work), or a staged file would replace a folder.

    Notes
    -----
    On success every staged file replaces its namesake with ``os.replace`` (a reader
    sees the old file or the new one, never a partial one), files this command wrote
    last time and not this time are removed, and everything else in the folder is
    kept. On any exception (including Ctrl-C and, under the ``hasctl`` command,
    SIGTERM) the staging folder is removed and nothing is published.
    """
    final = check_folder_target(path)
    final.mkdir(parents=True, exist_ok=True)
    lock = _FolderLock(final, command)
    try:
        stage = Path(tempfile.mkdtemp(prefix=f".hasctl-{command}-stage-", dir=final))
        try:
            pause_point("output.staged")      # tests that interrupt here (_testhooks)
            yield stage
            _publish(stage, final, command, last)
        finally:
            shutil.rmtree(stage, ignore_errors=True)
    finally:
        lock.release()


def _publish(stage: Path, final: Path, command: str, last) -> None:
    files = sorted(p.relative_to(stage).as_posix() for p in stage.rglob("*")
                   if p.is_file() or p.is_symlink())
    for rel in files:                      # refuse before moving anything
        dest = final / rel
        if dest.is_dir() and not dest.is_symlink():
            raise ParameterError(f"output folder {final}: {dest} is a folder where "
                                 f"{command} writes a file; move it away")
    order = [f for f in files if f not in last] + [f for f in files if f in last]
    for rel in order:
        dest = final / rel
        dest.parent.mkdir(parents=True, exist_ok=True)
        os.replace(stage / rel, dest)
    for rel in _owned_before(final, command):
        old = final / rel
        if rel not in files and old.is_file() and final.resolve() in old.resolve().parents:
            old.unlink()
    atomic_write_text(_record(final, command),
                      json.dumps({"command": command, "files": files}, indent=1) + "\n")


@contextlib.contextmanager
def atomic_directory(path: str | Path) -> Iterator[Path]:
    """Deprecated: :func:`output_folder` (the one folder publisher) under another name.

    Parameters
    ----------
    path : str or pathlib.Path
        The output folder.

    Yields
    ------
    pathlib.Path
        The staging folder (:func:`output_folder` with the command name ``"directory"``):
        its files are published when the block ends normally, nothing on an exception.
        Unlike the former whole-folder rename, files this writer did not write are kept.
    """
    import warnings
    warnings.warn("hasctl.fs.atomic_directory is deprecated; use hasctl.output.publish "
                  "(hasctl.fs.output_folder), the one folder publisher", DeprecationWarning,
                  stacklevel=3)
    with output_folder(path, "directory") as stage:
        yield stage


def atomic_write_text(path: str | Path, text: str) -> None:
    """Write ``text`` to ``path`` atomically.

    A temporary file in the same folder is written, flushed to disk (fsync) and
    renamed over ``path`` (``os.replace``); on any failure it is removed and
    ``path`` is left as it was.

    Parameters
    ----------
    path : str or pathlib.Path
        Target file (its folder is created if missing).
    text : str
        Content, written as UTF-8.
    """
    with atomic_open(path, "w") as f:
        f.write(text)


@contextlib.contextmanager
def atomic_open(path: str | Path, mode: str = "wb") -> Iterator[IO[Any]]:
    """Context manager: an open temporary file that replaces ``path`` on success.

    For writers that stream into a file object (``numpy.savez``, ``scipy.io.savemat``,
    ``numpy.savetxt``): the temporary file beside ``path`` is flushed to disk (fsync)
    and renamed over ``path`` (``os.replace``) when the block ends normally; on any
    exception it is removed and ``path`` is left as it was.

    Parameters
    ----------
    path : str or pathlib.Path
        Target file (its folder is created if missing).
    mode : {"wb", "w"}
        Binary, or text written as UTF-8 (newlines written as given).

    Yields
    ------
    file object
    """
    if mode not in ("wb", "w"):
        raise ValueError(f"atomic_open mode {mode!r}; allowed 'wb' or 'w'")
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=path.name + ".", suffix=".tmp", dir=path.parent)
    try:
        kw: dict[str, Any] = {} if mode == "wb" else {"encoding": "utf-8", "newline": ""}
        with os.fdopen(fd, mode, **kw) as f:
            yield f
            f.flush()
            os.fsync(f.fileno())
        os.chmod(tmp, new_file_mode())
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise


def new_file_mode() -> int:
    """The permission bits of a newly created file under the process umask (e.g. 0o644).

    ``tempfile.mkstemp`` creates files readable only by their owner; a published
    output gets the mode an ordinary ``open(path, "w")`` would have given it.
    """
    um = os.umask(0)
    os.umask(um)
    return 0o666 & ~um


def display_path(path: str | Path) -> str:
    """A file's path as written in outputs: ``hasctl/data/<name>`` for package data, else as
    given (so that outputs do not depend on where the package is installed).

    Parameters
    ----------
    path : str or pathlib.Path
        A file (of any unit content, e.g. gains [A/m]).
    """
    p = Path(path)
    try:
        rel = p.resolve().relative_to(Path(__file__).resolve().parent)
    except ValueError:
        return str(path)
    return f"hasctl/{rel.as_posix()}"
