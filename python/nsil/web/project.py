"""The outputs under the project folder the page may show, found by reading them.

The browser names an output by the id this module gave it (its path relative to the
folder, as listed), never by a path of its own: :meth:`Project.resolve` accepts only ids it
listed, and every file read (a node's picture, an evaluation's plot) must lie inside the
folder once symbolic links are resolved.
"""

from __future__ import annotations

import json
import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

KINDS = {"nsil-graph": "graph", "nsil-learned-domain": "domain", "nsil-evaluation": "evaluation",
         "nsil-solve": "episodes", "nsil-zero-shot": "episodes"}
"""The formats shown, by the ``format`` field of their JSON files."""

MAX_BYTES = 64 * 1024 * 1024
"""Larger JSON files are not listed (nothing nsil writes for the page is that big)."""

SKIPPED = {".git", "node_modules", "__pycache__", ".venv"}


@dataclass
class Project:
    """The folder the server was started on and the outputs found in it."""

    root: Path
    outputs: dict[str, str] = field(default_factory=dict)
    """id (relative path) -> kind."""

    def __post_init__(self) -> None:
        self.root = self.root.resolve()

    def scan(self, limit: int = 5000) -> dict[str, str]:
        """Lists the JSON files under the folder whose format the page shows."""
        found: dict[str, str] = {}
        seen = 0
        for folder, dirs, files in os.walk(self.root):
            dirs[:] = sorted(d for d in dirs if d not in SKIPPED and not d.startswith("."))
            for name in sorted(files):
                if not name.endswith(".json"):
                    continue
                seen += 1
                if seen > limit:
                    break
                path = Path(folder) / name
                kind = _kind_of(path)
                if kind is not None:
                    found[path.relative_to(self.root).as_posix()] = kind
        self.outputs = found
        return found

    def resolve(self, output: str, kind: str) -> Path:
        """The file of a listed output of ``kind``; KeyError for anything not listed."""
        if self.outputs.get(output) != kind:
            self.scan()
        if self.outputs.get(output) != kind:
            raise KeyError(f"no {kind} {output!r} in the project folder")
        return self.inside(self.root / output)

    def inside(self, path: Path) -> Path:
        """``path`` resolved, if it lies inside the project folder (KeyError otherwise)."""
        real = path.resolve()
        if real != self.root and self.root not in real.parents:
            raise KeyError("outside the project folder")
        return real

    def kind(self, output: str) -> str | None:
        """The kind of a listed output (scanning again if it is not listed yet)."""
        return self.outputs.get(output) or self.scan().get(output)

    def beside(self, output: str, kind: str, name: str) -> Path | None:
        """The file ``name`` (relative to the listed output's folder, as the output names it)
        if it is one; KeyError if it lies outside the project folder."""
        path = self.inside(self.resolve(output, kind).parent / name)
        return path if path.is_file() else None

    def read(self, output: str, kind: str) -> dict[str, Any]:
        body = json.loads(self.resolve(output, kind).read_text())
        assert isinstance(body, dict)
        return body


def _kind_of(path: Path) -> str | None:
    try:
        if path.is_symlink() or not path.is_file() or path.stat().st_size > MAX_BYTES:
            return None
        with path.open("rb") as f:
            head = f.read(4096)
        if b'"format"' not in head:
            return None
        body = json.loads(path.read_text())
    except (OSError, UnicodeDecodeError, ValueError):
        return None
    if not isinstance(body, dict):
        return None
    return KINDS.get(str(body.get("format")))
