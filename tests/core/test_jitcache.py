"""The numba cache folders: marked by buoyland, pruned only by the command and only when
marked (issue 18, item 2: an import deleted a user's `buoyland-out`)."""

from __future__ import annotations

import os

import numba.core.config as nb_config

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
    old = nb_config.CACHE_DIR
    try:
        folder = _jitcache.configure_cache()
    finally:
        nb_config.CACHE_DIR = old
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
    old = nb_config.CACHE_DIR
    nb_config.CACHE_DIR = str(folders[4])  # the oldest is the one in use
    try:
        removed = _jitcache.prune_caches(keep=3)
    finally:
        nb_config.CACHE_DIR = old
    assert removed == [folders[3]]
    assert [f.is_dir() for f in folders] == [True, True, True, False, True]
    assert (out / "runs.parquet").read_text() == "data"


def test_a_cache_is_cold_for_a_second_checkout_of_the_same_version(tmp_path, monkeypatch):
    """Two clones of one version share the ``buoyland-<hash>`` folder, but numba files each
    clone's kernels under a subfolder hashed from its source path: kernels compiled from
    another clone leave this one's cache cold (the CI found it: `buoyland compile` said
    "already compiled" and the run then compiled for 110 s); its own make it warm."""
    from numba.core.caching import _CacheLocator

    monkeypatch.setattr(nb_config, "CACHE_DIR", str(tmp_path))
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
    assert not _jitcache.cache_is_cold()
