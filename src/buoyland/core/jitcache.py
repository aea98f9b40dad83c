"""Where numba keeps compiled kernels: a folder keyed by a hash of buoyland's own sources.

numba's on-disk cache is keyed by the source file of each kernel, but kernels freeze the
module-level constants they import (the array layouts of ``plant.layout``, say) at compile
time. A change in one file could then leave a stale kernel cached for another. Keying the
whole cache folder by a hash of every source file makes any change start a fresh cache.

A user's ``NUMBA_CACHE_DIR`` is respected as the parent folder. Each cache folder carries a
marker file written by buoyland (:data:`MARKER`); old cache folders are pruned only by
:func:`prune_caches`, which the ``buoyland`` command calls, never at import, and which removes
only folders that carry the marker (a ``NUMBA_CACHE_DIR`` that points at a working folder
holding ``buoyland-out`` keeps it).
"""

from __future__ import annotations

import hashlib
import os
from pathlib import Path

__all__ = ["configure_cache", "prune_caches", "cache_is_cold", "own_subfolders", "MARKER"]

#: the file that marks a folder as a buoyland numba cache (its content names the tool)
MARKER = ".buoyland-numba-cache"


def _base() -> Path:
    return Path(
        os.environ.get("NUMBA_CACHE_DIR")
        or os.path.join(
            os.environ.get("XDG_CACHE_HOME") or os.path.join(Path.home(), ".cache"), "numba"
        )
    )


def configure_cache() -> Path:
    """Point numba's cache at ``<base>/buoyland-<hash>`` and return that folder; the folder
    and its marker are written when they can be (best effort: numba falls back if not)."""
    import numba.core.config as nb_config

    pkg = Path(__file__).resolve().parent.parent  # the package, this module in its core/
    digest = hashlib.sha256()
    for path in sorted(pkg.rglob("*.py")):
        digest.update(str(path.relative_to(pkg)).encode())
        digest.update(path.read_bytes())
    folder = _base() / f"buoyland-{digest.hexdigest()[:16]}"
    nb_config.CACHE_DIR = str(folder)
    try:
        folder.mkdir(parents=True, exist_ok=True)
        marker = folder / MARKER
        if marker.exists():
            os.utime(marker)  # the marker's time is the folder's last use
        else:
            marker.write_text("numba cache of buoyland's compiled kernels; safe to delete\n")
    except OSError:
        pass
    return folder


def prune_caches(keep: int = 3) -> list[Path]:
    """Remove all but the ``keep`` most recently used buoyland cache folders: only folders
    named ``buoyland-*`` that carry :data:`MARKER`, and never the one in use. Best effort;
    returns the folders removed.

    Parameters
    ----------
    keep : int
        How many marked cache folders to keep.
    """
    import shutil

    import numba.core.config as nb_config

    current = Path(str(nb_config.CACHE_DIR))
    try:
        marked = [p for p in _base().glob("buoyland-*") if (p / MARKER).is_file()]
        marked.sort(key=lambda p: (p / MARKER).stat().st_mtime, reverse=True)
    except OSError:
        return []
    removed = []
    for path in marked[keep:]:
        if path.resolve() == current.resolve() or path.is_symlink():
            continue
        shutil.rmtree(path, ignore_errors=True)
        removed.append(path)
    return removed


def own_subfolders(folder: Path) -> list[Path]:
    """The subfolders of the cache ``folder`` that hold this checkout's kernels: numba files
    each source folder's kernels under a name hashed from that folder's absolute path, so a
    second checkout of the same version (the same ``buoyland-<hash>`` folder) has its own."""
    from numba.core.caching import _CacheLocator

    pkg = Path(__file__).resolve().parent.parent  # the package, this module in its core/
    dirs = sorted({path.parent for path in pkg.rglob("*.py")})
    return [folder / _CacheLocator.get_suitable_cache_subpath(str(d / "x.py")) for d in dirs]


def cache_is_cold(minimum: int = 10) -> bool:
    """Whether this checkout's cache holds fewer than ``minimum`` compiled kernels (a mission
    uses about 30): the next flight compiles first. Kernels another checkout of the same
    version compiled into the same folder do not count (:func:`own_subfolders`)."""
    import numba.core.config as nb_config

    folder = Path(nb_config.CACHE_DIR or configure_cache())
    try:
        return sum(1 for sub in own_subfolders(folder) for _ in sub.glob("*.nbi")) < minimum
    except OSError:
        return True
