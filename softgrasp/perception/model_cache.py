"""Prepared models (``ModelSurface``) cached per model file and scale, in memory and on disk.

Preparing a mesh (outer-surface ray casting, the nearest-sample grid) costs a few hundred
milliseconds, more than localizing a frame; a command-line run is a fresh process, so the result is
kept on disk too. The key is the file's content (SHA-256), the scale and ``FORMAT``, so an edited
file or a new preparation code version never hits a stale entry. The folder is
``$SOFTGRASP_CACHE_DIR``, else ``$XDG_CACHE_HOME/softgrasp``, else ``~/.cache/softgrasp``;
``SOFTGRASP_CACHE_DIR=`` (empty) turns the disk cache off. An unreadable entry is rebuilt.
"""

from __future__ import annotations

import hashlib
import os
import tempfile
from pathlib import Path

import numpy as np

from .icp import ModelSurface

#: Bumped whenever preparation changes what it computes.
FORMAT = 4

_MEMORY: dict[tuple, ModelSurface] = {}


def cache_dir() -> Path | None:
    """The on-disk cache folder, or None when turned off."""
    env = os.environ.get("SOFTGRASP_CACHE_DIR")
    if env is not None:
        return Path(env) if env else None
    base = os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache"
    return Path(base) / "softgrasp"


def _key(path: Path, scale: float, kind: str) -> str:
    h = hashlib.sha256()
    h.update(f"{FORMAT}|{kind}|{scale!r}|".encode())
    h.update(path.read_bytes())
    return h.hexdigest()[:32]


def _save(file: Path, s: ModelSurface) -> None:
    file.parent.mkdir(parents=True, exist_ok=True)
    arrays = dict(
        name=np.array(s.name),
        points=s.points,
        normals=s.normals,
        symmetries=np.asarray(s.symmetries),
        z_order=np.array(s.z_order),
        grid_lo=s.grid_lo,
        grid_res=np.array(s.grid_res),
        grid_shape=np.asarray(s.grid_shape),
        grid_idx=s.grid_idx,
        sphere=np.array(s.sphere),
    )
    if s.mesh is not None:
        arrays["mesh_v"], arrays["mesh_t"] = s.mesh
    if s.rests is not None:
        arrays["rests"] = np.asarray(s.rests)
    fd, tmp = tempfile.mkstemp(dir=file.parent, prefix=f".{file.name}.", suffix=".npz")
    try:
        with os.fdopen(fd, "wb") as f:
            np.savez(f, **arrays)
        os.replace(tmp, file)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def _load(file: Path) -> ModelSurface:
    with np.load(file, allow_pickle=False) as z:
        mesh = (z["mesh_v"], z["mesh_t"]) if "mesh_v" in z else None
        rests = list(z["rests"]) if "rests" in z else None
        return ModelSurface(
            str(z["name"]),
            z["points"],
            z["normals"],
            list(z["symmetries"]),
            int(z["z_order"]),
            z["grid_lo"],
            float(z["grid_res"]),
            tuple(int(v) for v in z["grid_shape"]),
            z["grid_idx"],
            mesh,
            rests,
            bool(z["sphere"]),
        )


def prepared_from_file(path: str | Path, scale: float, build) -> ModelSurface:
    """The prepared model of the file ``path`` at ``scale``: from memory, else from the disk cache,
    else ``build()`` (which loads and prepares it) and stored in both. Warm (see ``ModelSurface.warm``)."""
    path = Path(path)
    stat = path.stat()
    mem_key = (str(path.resolve()), stat.st_mtime_ns, stat.st_size, float(scale))
    hit = _MEMORY.get(mem_key)
    if hit is not None:
        return hit
    folder = cache_dir()
    file = (
        folder / "models" / f"{_key(path, float(scale), path.suffix.lower())}.npz"
        if folder
        else None
    )
    surface = None
    if file is not None and file.exists():
        try:
            surface = _load(file)
        except (OSError, ValueError, KeyError):
            surface = None  # truncated or foreign entry: rebuild it
    if surface is None:
        surface = build()
        if file is not None:
            try:
                _save(file, surface)
            except OSError:
                pass  # a read-only home: the memory cache still serves
    _MEMORY[mem_key] = surface.warm()
    return surface
