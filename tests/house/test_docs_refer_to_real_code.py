"""Docs as reference: every ``buoyland.x.y`` name and every source or test path the reference
docs mention exists (the lab record, ``docs/lab/``, keeps the paths of its time)."""

from __future__ import annotations

import importlib
import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
DOCS = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md")),
        *sorted((ROOT / "docs" / "commands").glob("*.md"))]  # fmt: skip
NAME = re.compile(r"\bbuoyland(?:\.[A-Za-z_][A-Za-z0-9_]*)+")
PATH = re.compile(r"`((?:src/buoyland|tests|benchmarks)/[\w/]+\.py)`")


def _resolves(dotted: str) -> bool:
    parts = dotted.split(".")
    for i in range(len(parts), 0, -1):
        try:
            obj = importlib.import_module(".".join(parts[:i]))
        except ImportError:
            continue
        for attr in parts[i:]:
            if not hasattr(obj, attr):
                return False
            obj = getattr(obj, attr)
        return True
    return False


def test_every_named_object_exists():
    missing = []
    for doc in DOCS:
        for m in NAME.finditer(doc.read_text()):
            name = m.group(0).rstrip(".")
            if not _resolves(name):
                missing.append(f"{doc.relative_to(ROOT)}: {name}")
    assert not missing, missing


def test_every_named_file_exists():
    missing = [f"{doc.relative_to(ROOT)}: {m.group(1)}" for doc in DOCS
               for m in PATH.finditer(doc.read_text())
               if not (ROOT / m.group(1)).is_file()]  # fmt: skip
    assert not missing, missing
