"""Writing result files so that nothing is half-written and no link is followed.

Every file goes to a fresh temporary name in its own folder (``tempfile.mkstemp`` creates it
exclusively, so an existing link of that name cannot redirect it) and is then renamed over
the destination; a rename replaces a symbolic link itself, never the file it points to.
"""

from __future__ import annotations

import contextlib
import csv
import datetime
import functools
import json
import math
import os
import tempfile
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

from .version import __version__

__all__ = [
    "read_csv_rows",
    "write_text_atomic", "replacing", "replacing_folder", "temporary_beside", "save_figure",
    "strict_json",
    "InputFileError", "read_toml", "check_input_file", "about",
]  # fmt: skip

#: the largest parameter file read (a TOML of parameters is a few kB)
MAX_TOML_BYTES = 16 << 20


@functools.cache
def _umask() -> int:
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


def temporary_beside(path: str | Path, suffix: str = ".tmp") -> tuple[int, Path]:
    """A fresh file of its own name beside ``path`` (``.NAME.xxxx<suffix>``), open, with the
    mode the umask gives (mkstemp's 0600 would hide results from the group): its descriptor
    and its path. Two writers to one destination never share it."""
    path = Path(path)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=suffix, dir=path.parent)
    os.fchmod(fd, 0o666 & ~_umask())
    return fd, Path(tmp)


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
    fd, tmp = temporary_beside(path)
    os.close(fd)
    try:
        yield Path(tmp)
        os.replace(tmp, path)
    except BaseException as exc:
        with contextlib.suppress(OSError):
            os.unlink(tmp)
        if isinstance(exc, OSError) and exc.filename in (None, tmp):
            raise OSError(exc.errno, exc.strerror or str(exc), str(path)) from exc
        raise


@contextlib.contextmanager
def replacing_folder(
    path: str | Path, owns: Callable[[str], bool] = lambda name: True
) -> Iterator[Path]:
    """A fresh temporary folder beside ``path`` to fill; it takes the place of ``path`` when
    the block ends without an error, and is removed otherwise, so a full disk halfway
    through a set of figures leaves the earlier set, not half of one.

    Parameters
    ----------
    path : str or Path
        The destination folder.
    owns : callable
        Whether a file name in the old folder is the writer's own (an old figure): those go
        with the old folder; any other file (a user's note left beside the figures) is moved
        into the new one, not deleted. A folder inside the old one is kept the same way.
    """
    import shutil

    path = Path(path)
    tmp = Path(tempfile.mkdtemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent))
    tmp.chmod(0o777 & ~_umask())
    try:
        yield tmp
        if path.is_dir() and not path.is_symlink():
            for item in path.iterdir():
                keep = item.is_dir() or not owns(item.name)
                if keep and not (tmp / item.name).exists():
                    os.replace(item, tmp / item.name)
        old = None
        if path.is_symlink() or path.is_file():
            path.unlink()
        elif path.exists():
            old = Path(tempfile.mkdtemp(prefix=f".{path.name}.", suffix=".old", dir=path.parent))
            os.replace(path, old / path.name)
        os.replace(tmp, path)
        if old is not None:
            shutil.rmtree(old, ignore_errors=True)
    except BaseException as exc:
        shutil.rmtree(tmp, ignore_errors=True)
        name = getattr(exc, "filename", None)
        if isinstance(exc, OSError) and isinstance(name, str) and name.startswith(str(tmp)):
            final = str(path) + name[len(str(tmp)) :]  # name the file, not its temporary copy
            raise OSError(exc.errno, exc.strerror or str(exc), final) from exc
        raise


def save_figure(fig: Any, path: str | Path, dpi: int = 110) -> None:
    """Save a matplotlib figure as PNG through a temporary file and a rename, then close it
    (a failed write leaves no half-written image and no open figure).

    Parameters
    ----------
    fig : matplotlib.figure.Figure
        The figure.
    path : str or Path
        The PNG file.
    dpi : int
        Resolution.
    """
    import matplotlib.pyplot as plt

    try:
        with replacing(path) as tmp:
            fig.savefig(tmp, dpi=dpi, format="png")
    finally:
        plt.close(fig)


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


class InputFileError(ValueError):
    """An input file that cannot be read as asked; ``path`` and ``message`` (the rule)."""

    def __init__(self, path: str | Path, message: str) -> None:
        super().__init__(f"{path}: {message}")
        self.path, self.message = str(path), message


def check_input_file(path: str | Path, max_bytes: int | None = None) -> Path:
    """``path`` as a readable regular file (a FIFO would block for ever, ``/dev/zero`` never
    end) of at most ``max_bytes``; :class:`InputFileError` otherwise."""
    p = Path(path)
    if not p.exists():
        raise InputFileError(p, "no such file")
    if not p.is_file():
        raise InputFileError(p, "not a regular file")
    if max_bytes is not None and p.stat().st_size > max_bytes:
        raise InputFileError(
            p, f"{p.stat().st_size / 2**20:.1f} MiB; at most {max_bytes / 2**20:g} MiB are read"
        )
    return p


def read_csv_rows(path: str | Path) -> tuple[list[str], list[list[str]]]:
    """A CSV input file's header (names stripped) and rows, as text, checked as
    :func:`check_input_file` and decoded as UTF-8; every failure is an
    :class:`InputFileError` naming the file and the rule."""
    p = check_input_file(path)
    try:
        with p.open(newline="", encoding="utf-8") as fh:
            reader = csv.reader(fh)
            header = [h.strip() for h in next(reader, [])]
            return header, list(reader)
    except OSError as exc:
        raise InputFileError(p, f"cannot read ({exc.strerror})") from None
    except UnicodeDecodeError as exc:
        raise InputFileError(p, f"not UTF-8 text (byte {exc.start})") from None


def read_toml(path: str | Path) -> dict[str, Any]:
    """A TOML input file, checked as :func:`check_input_file` and decoded as UTF-8; every
    failure is an :class:`InputFileError` naming the file and the rule."""
    import tomllib

    p = check_input_file(path, MAX_TOML_BYTES)
    try:
        return tomllib.loads(p.read_text(encoding="utf-8"))
    except OSError as exc:
        raise InputFileError(p, f"cannot read ({exc.strerror})") from None
    except UnicodeDecodeError as exc:
        raise InputFileError(p, f"not UTF-8 text (byte {exc.start})") from None
    except tomllib.TOMLDecodeError as exc:
        raise InputFileError(p, f"not valid TOML ({exc})") from None


def about() -> dict[str, str]:
    """What every JSON result carries under ``"buoyland"``: the version that wrote it and
    when (UTC, ISO 8601), so a result found later says where it came from."""
    now = datetime.datetime.now(datetime.UTC).replace(microsecond=0)
    return {"version": __version__, "written_utc": now.isoformat()}
