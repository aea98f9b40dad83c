"""Where numba keeps compiled kernels: a folder keyed by a hash of buoyland's own sources.

numba's on-disk cache is keyed by the source file of each kernel, but kernels freeze the
module-level constants they import (the array layouts of ``plant.layout``, say) at compile
time. A change in one file could then leave a stale kernel cached for another. Keying the
whole cache folder by a hash of every source file makes any change start a fresh cache.

Only buoyland's own kernels go there: a cache locator placed first in numba's list claims the
functions whose source lies in this package and nothing else, so a user's own
``@njit(cache=True)`` kernels stay where numba would put them (``__pycache__``, or the
user's ``NUMBA_CACHE_DIR``), out of a folder marked safe to delete (setting numba's
``CACHE_DIR`` for the whole process sent them into it, and pruning removed them).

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

__all__ = ["configure_cache", "prune_caches", "cache_is_cold", "own_subfolders", "MARKER",
           "mark_complete", "current_folder"]  # fmt: skip

#: the file that marks a folder as a buoyland numba cache (its content names the tool)
MARKER = ".buoyland-numba-cache"


def _base() -> Path:
    return Path(
        os.environ.get("NUMBA_CACHE_DIR")
        or os.path.join(
            os.environ.get("XDG_CACHE_HOME") or os.path.join(Path.home(), ".cache"), "numba"
        )
    )


#: the package's folder, and the cache folder :func:`configure_cache` chose for its kernels
PACKAGE = Path(__file__).resolve().parent.parent
_FOLDER: dict[str, Path] = {}


def current_folder() -> Path:
    """The cache folder of buoyland's kernels in this process (:func:`configure_cache`)."""
    return _FOLDER.get("now") or configure_cache()


def _install_locator() -> None:
    """Put the locator of buoyland's kernels first in numba's list, once."""
    from numba.core import caching

    impl = caching.CacheImpl
    if any(getattr(k, "_buoyland", False) for k in impl._locator_classes):
        return

    class BuoylandLocator(caching.UserProvidedCacheLocator):
        """buoyland's kernels in :func:`current_folder`; any other function: not mine."""

        _buoyland = True

        def __init__(self, py_func: object, py_file: str) -> None:
            self._py_file = py_file
            self._lineno = py_func.__code__.co_firstlineno  # type: ignore[attr-defined]
            self._cache_path = os.path.join(str(current_folder()),
                                            self.get_suitable_cache_subpath(py_file))  # fmt: skip

        @classmethod
        def from_function(cls, py_func: object, py_file: str) -> object:
            try:
                ours = Path(py_file).resolve().is_relative_to(PACKAGE)
            except (OSError, ValueError):
                ours = False
            if not ours:
                return None
            return super(caching.UserProvidedCacheLocator, cls).from_function(py_func, py_file)

    impl._locator_classes.insert(0, BuoylandLocator)


def configure_cache() -> Path:
    """Keep buoyland's kernels in ``<base>/buoyland-<hash>`` and return that folder; the
    folder and its marker are written when they can be (best effort: numba falls back to its
    own places if not)."""
    digest = hashlib.sha256()
    for path in sorted(PACKAGE.rglob("*.py")):
        digest.update(str(path.relative_to(PACKAGE)).encode())
        digest.update(path.read_bytes())
    folder = _base() / f"buoyland-{digest.hexdigest()[:16]}"
    _FOLDER["now"] = folder
    _install_locator()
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

    current = current_folder()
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

    dirs = sorted({path.parent for path in PACKAGE.rglob("*.py")})
    return [folder / _CacheLocator.get_suitable_cache_subpath(str(d / "x.py")) for d in dirs]


def _own_kernels(folder: Path) -> list[str]:
    """The index files of this checkout's compiled kernels in ``folder``."""
    return sorted(f"{sub.name}/{nbi.name}" for sub in own_subfolders(folder)
                  for nbi in sub.glob("*.nbi"))  # fmt: skip


def _complete_marker(folder: Path) -> Path:
    key = hashlib.sha256("\n".join(str(p) for p in own_subfolders(folder)).encode())
    return folder / f".complete-{key.hexdigest()[:16]}.json"


def mark_complete(folder: Path) -> int:
    """Record, after a ``buoyland compile`` that finished every group, which kernels this
    checkout's cache holds; returns their number."""
    import json

    kernels = _own_kernels(folder)
    _complete_marker(folder).write_text(json.dumps({"kernels": kernels}) + "\n")
    return len(kernels)


def cache_is_cold() -> bool:
    """Whether this checkout's cache lacks a kernel a mission needs: no ``buoyland compile``
    finished into it (one stopped by Ctrl-C left 60 of 93 kernels and was counted as done),
    or a kernel that compile recorded is gone. Kernels another checkout of the same version
    compiled into the same folder do not count (:func:`own_subfolders`)."""
    import json

    folder = current_folder()
    try:
        recorded = json.loads(_complete_marker(folder).read_text())["kernels"]
        return not set(recorded) <= set(_own_kernels(folder))
    except (OSError, ValueError, KeyError, TypeError):
        return True
