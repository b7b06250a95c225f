"""The one folder publisher (hasctl.output.publish = hasctl.fs.output_folder): all or nothing."""

import pytest

from hasctl.fs import atomic_directory, output_folder
from hasctl.output import publish


def test_publish_is_output_folder():
    assert publish is output_folder


def test_creates_and_replaces(tmp_path):
    out = tmp_path / "r"
    with publish(out, "test") as t:
        (t / "a.txt").write_text("1")
        assert not (out / "a.txt").exists()          # nothing published while writing
    assert (out / "a.txt").read_text() == "1"
    with publish(out, "test") as t:
        (t / "b.txt").write_text("2")
        assert (out / "a.txt").read_text() == "1"    # old content in place while writing
    # the file this writer wrote last time and not this time is removed; no staging left
    assert sorted(p.name for p in out.iterdir() if not p.name.startswith(".")) == ["b.txt"]
    assert sorted(p.name for p in out.iterdir()) == [".hasctl-test.files.json", "b.txt"]


def test_failure_leaves_previous(tmp_path):
    out = tmp_path / "r"
    out.mkdir()
    (out / "old.txt").write_text("old")
    with pytest.raises(RuntimeError), publish(out, "test") as t:
        (t / "half.txt").write_text("x")
        raise RuntimeError("boom")
    assert [p.name for p in out.iterdir()] == ["old.txt"]
    assert [p.name for p in tmp_path.iterdir()] == ["r"]


def test_atomic_directory_is_deprecated_and_publishes_through_output_folder(tmp_path):
    out = tmp_path / "r"
    with pytest.warns(DeprecationWarning, match="hasctl.output.publish"), \
            atomic_directory(out) as t:
        (t / "a.txt").write_text("1")
    assert (out / "a.txt").read_text() == "1"
    assert (out / ".hasctl-directory.files.json").is_file()
