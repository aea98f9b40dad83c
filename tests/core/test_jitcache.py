"""The numba cache folders: marked by buoyland, pruned only by the command and only when
marked (issue 18, item 2: an import deleted a user's `buoyland-out`)."""

from __future__ import annotations

import os

from buoyland.core import jitcache as _jitcache


def _marked(base, name, age_s):
    folder = base / name
    folder.mkdir()
    marker = folder / _jitcache.MARKER
    marker.write_text("x")
    t = 1_700_000_000 - age_s
    os.utime(marker, (t, t))
    return folder


def test_import_configuration_deletes_nothing(tmp_path, monkeypatch):
    """configure_cache (what `import buoyland` runs) writes its own marked folder and leaves
    every other folder alone, `buoyland-*` names included."""
    (tmp_path / "buoyland-out").mkdir()
    (tmp_path / "buoyland-out" / "summary.json").write_text("{}")
    for k in range(5):
        (tmp_path / f"buoyland-{k}").mkdir()
    monkeypatch.setenv("NUMBA_CACHE_DIR", str(tmp_path))
    old = _jitcache.current_folder()
    try:
        folder = _jitcache.configure_cache()
    finally:
        _jitcache._FOLDER["now"] = old
    assert (folder / _jitcache.MARKER).is_file()
    assert (tmp_path / "buoyland-out" / "summary.json").read_text() == "{}"
    assert all((tmp_path / f"buoyland-{k}").is_dir() for k in range(5))


def test_prune_removes_only_old_marked_cache_folders(tmp_path, monkeypatch):
    """Five marked cache folders, the one in use among the oldest, and an unmarked
    `buoyland-out`: prune keeps the three newest and the one in use, removes the other
    one, and never touches the unmarked folder."""
    out = tmp_path / "buoyland-out"
    out.mkdir()
    (out / "runs.parquet").write_text("data")
    folders = [_marked(tmp_path, f"buoyland-{k:02d}", age_s=100 * k) for k in range(5)]
    monkeypatch.setenv("NUMBA_CACHE_DIR", str(tmp_path))
    monkeypatch.setitem(_jitcache._FOLDER, "now", folders[4])  # the oldest is the one in use
    removed = _jitcache.prune_caches(keep=3)
    assert removed == [folders[3]]
    assert [f.is_dir() for f in folders] == [True, True, True, False, True]
    assert (out / "runs.parquet").read_text() == "data"


def test_a_cache_is_cold_for_a_second_checkout_of_the_same_version(tmp_path, monkeypatch):
    """Two clones of one version share the ``buoyland-<hash>`` folder, but numba files each
    clone's kernels under a subfolder hashed from its source path: kernels compiled from
    another clone leave this one's cache cold (the CI found it: `buoyland compile` said
    "already compiled" and the run then compiled for 110 s); its own make it warm."""
    from numba.core.caching import _CacheLocator

    monkeypatch.setitem(_jitcache._FOLDER, "now", tmp_path)
    other = tmp_path / _CacheLocator.get_suitable_cache_subpath("/elsewhere/buoyland/plant/x.py")
    other.mkdir()
    for k in range(40):
        (other / f"k{k}.nbi").write_text("")
    assert _jitcache.cache_is_cold()
    own = _jitcache.own_subfolders(tmp_path)
    assert other not in own and len(own) >= 8  # the package's source folders
    for k, sub in enumerate(own[:4]):
        sub.mkdir()
        for j in range(3):
            (sub / f"k{k}_{j}.nbi").write_text("")
    assert _jitcache.mark_complete(tmp_path) == 12  # the other clone's 40 are not counted
    assert not _jitcache.cache_is_cold()


def test_a_users_own_cached_kernels_stay_where_numba_puts_them(tmp_path):
    """`import buoyland` set numba's CACHE_DIR for the whole process, so a user's own
    `@njit(cache=True)` kernel went into buoyland's folder, marked safe to delete, and was
    pruned with it. Now a user's kernel is cached beside its own source (numba's
    __pycache__), in a fresh process that imported buoyland first, and buoyland's folder
    holds none of it."""
    import subprocess
    import sys

    (tmp_path / "userkernels.py").write_text(
        "from numba import njit\n\n@njit(cache=True)\ndef twice(x):\n    return 2 * x\n"
    )
    code = ("import buoyland, sys; sys.path.insert(0, sys.argv[1]); import userkernels; "
            "assert userkernels.twice(21) == 42; "
            "from buoyland.core.jitcache import current_folder; print(current_folder())")
    out = subprocess.run([sys.executable, "-c", code, str(tmp_path)], capture_output=True,
                         text=True, timeout=300, check=True).stdout.strip()  # fmt: skip
    assert list((tmp_path / "__pycache__").glob("userkernels.twice-*.nbi"))
    from pathlib import Path

    assert not list(Path(out).rglob("userkernels*"))
