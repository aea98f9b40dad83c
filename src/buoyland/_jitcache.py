"""Where numba keeps compiled kernels: a folder keyed by a hash of buoyland's own sources.

numba's on-disk cache is keyed by the source file of each kernel, but kernels freeze the
module-level constants they import (the array layouts of ``plant.layout``, say) at compile
time. A change in one file could then leave a stale kernel cached for another. Keying the
whole cache folder by a hash of every source file makes any change start a fresh cache.

A user's ``NUMBA_CACHE_DIR`` is respected as the parent folder.
"""

from __future__ import annotations

import hashlib
import os
from pathlib import Path

__all__ = ["configure_cache"]


def configure_cache() -> Path:
    """Point numba's cache at ``<base>/buoyland-<hash>`` and return that folder."""
    import numba.core.config as nb_config

    pkg = Path(__file__).resolve().parent
    digest = hashlib.sha256()
    for path in sorted(pkg.rglob("*.py")):
        digest.update(str(path.relative_to(pkg)).encode())
        digest.update(path.read_bytes())
    base = os.environ.get("NUMBA_CACHE_DIR") or os.path.join(
        os.environ.get("XDG_CACHE_HOME") or os.path.join(Path.home(), ".cache"), "numba"
    )
    folder = Path(base) / f"buoyland-{digest.hexdigest()[:16]}"
    nb_config.CACHE_DIR = str(folder)
    if not folder.exists():
        _prune(Path(base), keep=3)
    return folder


def _prune(base: Path, keep: int) -> None:
    """Remove all but the ``keep`` most recently used buoyland cache folders (best effort)."""
    import shutil

    try:
        old = sorted(base.glob("buoyland-*"), key=lambda p: p.stat().st_mtime, reverse=True)
    except OSError:
        return
    for path in old[keep:]:
        shutil.rmtree(path, ignore_errors=True)
