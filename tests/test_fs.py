"""atomic_directory: all or nothing."""

import pytest

from hasctl.fs import atomic_directory


def test_creates_and_replaces(tmp_path):
    out = tmp_path / "r"
    with atomic_directory(out) as t:
        (t / "a.txt").write_text("1")
        assert not out.exists()
    assert (out / "a.txt").read_text() == "1"
    with atomic_directory(out) as t:
        (t / "b.txt").write_text("2")
        assert (out / "a.txt").exists()  # old content still in place while writing
    assert sorted(p.name for p in out.iterdir()) == ["b.txt"]
    assert [p.name for p in tmp_path.iterdir()] == ["r"]  # no temp/backup left


def test_failure_leaves_previous(tmp_path):
    out = tmp_path / "r"
    out.mkdir()
    (out / "old.txt").write_text("old")
    with pytest.raises(RuntimeError), atomic_directory(out) as t:
        (t / "half.txt").write_text("x")
        raise RuntimeError("boom")
    assert [p.name for p in out.iterdir()] == ["old.txt"]
    assert [p.name for p in tmp_path.iterdir()] == ["r"]
