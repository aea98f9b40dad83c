"""Writing result files so that nothing is half-written and no link is followed.

Every file goes to a fresh temporary name in its own folder (``tempfile.mkstemp`` creates it
exclusively, so an existing link of that name cannot redirect it) and is then renamed over
the destination; a rename replaces a symbolic link itself, never the file it points to.
"""

from __future__ import annotations

import contextlib
import json
import math
import os
import tempfile
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

__all__ = ["write_text_atomic", "replacing", "strict_json"]


@contextlib.contextmanager
def replacing(path: str | Path) -> Iterator[Path]:
    """A temporary path beside ``path`` to write; renamed over ``path`` when the block ends
    without an error, removed otherwise.

    Parameters
    ----------
    path : str or Path
        The destination.
    """
    path = Path(path)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    os.close(fd)
    try:
        yield Path(tmp)
        os.replace(tmp, path)
    except BaseException:
        with contextlib.suppress(OSError):
            os.unlink(tmp)
        raise


def write_text_atomic(
    path: str | Path, text: str = "", writer: Callable[[Path], None] | None = None
) -> None:
    """Write ``text`` (UTF-8) to ``path`` through a temporary file and a rename.

    Parameters
    ----------
    path : str or Path
        The destination.
    text : str
        The content.
    writer : callable, optional
        Writes the temporary path itself instead of ``text`` (for CSV writers and the like).
    """
    with replacing(path) as tmp:
        if writer is None:
            tmp.write_text(text, encoding="utf-8")
        else:
            writer(tmp)


def _finite(obj: Any) -> Any:
    if isinstance(obj, float):
        return obj if math.isfinite(obj) else None
    if isinstance(obj, dict):
        return {k: _finite(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_finite(v) for v in obj]
    if hasattr(obj, "tolist") and callable(obj.tolist):  # NumPy arrays and scalars
        return _finite(obj.tolist())
    return obj


def strict_json(obj: Any, indent: int | None = 2) -> str:
    """``obj`` as strict JSON (RFC 8259): every NaN or infinity becomes ``null`` (no value),
    which ``json.dumps`` would write as the non-JSON ``NaN`` / ``Infinity``.

    Parameters
    ----------
    obj : object
        Dicts, lists, tuples, numbers (NumPy scalars too), strings, booleans, None.
    indent : int, optional
        Indentation; None for one line.
    """
    return json.dumps(_finite(obj), indent=indent, allow_nan=False)
