"""The stale-cache guard deletes numba cache files when any source changes."""

from hasctl._numba_cache import STAMP_NAME, refresh


def test_refresh_deletes_on_source_change(tmp_path):
    pkg = tmp_path / "pkg"
    (pkg / "sub" / "__pycache__").mkdir(parents=True)
    (pkg / "a.py").write_text("x = 1\n")
    (pkg / "sub" / "b.py").write_text("y = 2\n")
    cache = pkg / "sub" / "__pycache__" / "b.f-1.py311.nbi"
    cache.write_text("stale")
    assert refresh(pkg)                       # first run: no stamp, caches dropped
    assert not cache.exists()
    assert (pkg / "__pycache__" / STAMP_NAME).exists()
    cache.write_text("fresh")
    assert not refresh(pkg)                   # sources unchanged: cache kept
    assert cache.exists()
    (pkg / "a.py").write_text("x = 3\n")      # a callee's module changed
    assert refresh(pkg)
    assert not cache.exists()
