"""What produced a result: the package version and a fingerprint of the code and data it ran on.

A results row (and every study file written from trials) carries ``provenance()``, e.g.
``0.14.0+3f2a9c1e0b7d``. A stored row is kept, and its trial skipped, only when its provenance is
this checkout's; rows of other code are stale and rerun. The fingerprint covers

* every module of the package that the trial code can import (the static import closure of
  ``TRIAL_ENTRY_MODULES``), as source text without docstrings, comments and blank lines, so that
  editing documentation does not invalidate results while any change of code does;
* the data files those trials read (``TRIAL_DATA``: the estimated calibration and the trained
  finger classifiers), byte for byte.

Modules that only summarize or draw (``viz``, ``cli``, tables) are outside the closure, so
changing a figure never reruns a trial.
"""

from __future__ import annotations

import ast
import functools
import hashlib
import io
import tokenize
from pathlib import Path

from .. import __version__
from ..paths import data_dir

#: Where trials start: the assembly trials, the studies' trial functions and the mean poses.
TRIAL_ENTRY_MODULES = (
    "softgrasp.experiments.assembly",
    "softgrasp.experiments.capture_map",
    "softgrasp.experiments.sensitivity",
    "softgrasp.experiments.repeatability",
    "softgrasp.experiments.error_budget",
)
#: Data files (relative to ``data/``; folders mean every file in them) that trials read.
TRIAL_DATA = ("calibration.json", "classifiers")

_PACKAGE_ROOT = Path(__file__).resolve().parents[1]


def _module_path(name: str) -> Path | None:
    """The source file of package module ``name`` (``softgrasp.x.y``), or None if there is none."""
    parts = name.split(".")[1:]
    base = _PACKAGE_ROOT.joinpath(*parts)
    for path in (base.with_suffix(".py"), base / "__init__.py"):
        if path.is_file():
            return path
    return None


def _imports(name: str, path: Path) -> set[str]:
    """The ``softgrasp`` modules that module ``name`` (at ``path``) imports anywhere in its body,
    relative imports resolved; ``from pkg import name`` counts ``pkg.name`` when it is a module."""
    package = name if path.name == "__init__.py" else name.rsplit(".", 1)[0]
    found = set()
    for node in ast.walk(ast.parse(path.read_text(), str(path))):
        if isinstance(node, ast.Import):
            found.update(a.name for a in node.names)
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")
                base = base[: len(base) - node.level + 1]
                module = ".".join(base + ([node.module] if node.module else []))
            else:
                module = node.module or ""
            found.add(module)
            found.update(f"{module}.{a.name}" for a in node.names)
    out = set()
    for module in found:
        if module.split(".")[0] != "softgrasp":
            continue
        # importing a.b.c runs a/__init__ and a.b/__init__ too
        parts = module.split(".")
        out.update(".".join(parts[:i]) for i in range(1, len(parts) + 1))
    return {m for m in out if _module_path(m) is not None}


def trial_modules(entries=TRIAL_ENTRY_MODULES) -> list[str]:
    """The package modules trials can run: the import closure of ``entries``, sorted."""
    seen: set[str] = set()
    todo = list(entries)
    while todo:
        name = todo.pop()
        if name in seen:
            continue
        path = _module_path(name)
        if path is None:
            raise ValueError(f"provenance: no module {name!r} in {_PACKAGE_ROOT}")
        seen.add(name)
        todo.extend(_imports(name, path) - seen)
    return sorted(seen)


def code_text(source: str) -> str:
    """``source`` without its docstrings, comments, trailing spaces and blank lines: what runs."""
    lines = source.splitlines()
    drop: set[int] = set()
    for node in ast.walk(ast.parse(source)):
        body = getattr(node, "body", None)
        if isinstance(node, (ast.Module, ast.ClassDef, ast.FunctionDef, ast.AsyncFunctionDef)):
            first = body[0] if body else None
            if (
                isinstance(first, ast.Expr)
                and isinstance(first.value, ast.Constant)
                and isinstance(first.value.value, str)
            ):
                drop.update(range(first.lineno, first.end_lineno + 1))
    comment_at: dict[int, int] = {}
    for tok in tokenize.generate_tokens(io.StringIO(source).readline):
        if tok.type == tokenize.COMMENT:
            comment_at[tok.start[0]] = tok.start[1]
    kept = []
    for i, line in enumerate(lines, start=1):
        if i in drop:
            continue
        line = line[: comment_at[i]] if i in comment_at else line
        if line.strip():
            kept.append(line.rstrip())
    return "\n".join(kept)


def _data_files(root: Path) -> list[Path]:
    files = []
    for rel in TRIAL_DATA:
        path = root / rel
        if path.is_dir():
            files.extend(sorted(p for p in path.rglob("*") if p.is_file()))
        elif path.is_file():
            files.append(path)
    return files


@functools.lru_cache(maxsize=4)
def fingerprint(entries: tuple[str, ...] = TRIAL_ENTRY_MODULES) -> str:
    """12 hex digits of SHA-256 over the trial code (``code_text`` of ``trial_modules`` of
    ``entries``, default the tabletop experiments') and the trial data files (``TRIAL_DATA``)."""
    h = hashlib.sha256()
    for name in trial_modules(entries):
        h.update(name.encode() + b"\0" + code_text(_module_path(name).read_text()).encode() + b"\0")
    root = data_dir()
    for path in _data_files(root):
        h.update(path.relative_to(root).as_posix().encode() + b"\0" + path.read_bytes() + b"\0")
    return h.hexdigest()[:12]


def provenance(entries: tuple[str, ...] = TRIAL_ENTRY_MODULES) -> str:
    """This checkout's provenance, ``VERSION+FINGERPRINT``: what a results row records. A study
    whose trials start elsewhere (the in-air one) passes its own ``entries``, so that its code is
    covered and the tabletop results' fingerprint is not."""
    return f"{__version__}+{fingerprint(tuple(entries))}"
