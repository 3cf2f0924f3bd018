"""Atomic writes — text, JSON and HDF5 — and the one JSON encoder of the package.

Every file protoimpact writes goes to a temporary sibling ``.NAME.HOST-PID.tmp`` first and is
then renamed over ``NAME`` (``os.replace``, atomic on POSIX within one folder): an interrupted
write never leaves a half-written file under a real name.  A process killed mid-write
(``kill -9``) leaves its temporary file behind; :func:`remove_stale_temporaries` deletes those
of processes of this host that are gone (a folder on a shared disk may hold a live writer's of
another host), and the run folder, the sweep folder and the body cache call it when they are
opened again.

This module is the bottom layer of the package: it knows files, not planets.
"""

from __future__ import annotations

import contextlib
import json
import os
import re
import socket
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np

__all__ = ["atomic_path", "write_text_atomic", "write_json_atomic", "atomic_hdf5", "json_default",
           "remove_stale_temporaries"]

_HOST = re.sub(r"[^A-Za-z0-9_]", "_", socket.gethostname()) or "host"
_TEMPORARY = re.compile(r"^\.(?P<name>.+)\.(?P<host>\w+)-(?P<pid>\d+)\.tmp$")


def atomic_path(path: Path) -> Path:
    """The temporary sibling of ``path`` that this process writes before renaming it to ``path``."""
    return path.with_name(f".{path.name}.{_HOST}-{os.getpid()}.tmp")


@contextlib.contextmanager
def _replacing(path: Path) -> Iterator[Path]:
    """Yields the temporary path; on success renames it to ``path``, on failure deletes it."""
    tmp = atomic_path(path)
    try:
        yield tmp
        os.replace(tmp, path)
    finally:
        if tmp.exists():
            tmp.unlink()


def write_text_atomic(path: str | os.PathLike, text: str) -> None:
    """Writes ``text`` to ``path`` atomically."""
    with _replacing(Path(path)) as tmp:
        tmp.write_text(text)


def json_default(obj: Any) -> Any:
    """``json.dumps(default=...)`` for numpy arrays and scalars and paths (the package's one encoder)."""
    if isinstance(obj, np.ndarray):
        return obj.tolist()
    if isinstance(obj, np.generic):
        return obj.item()
    if isinstance(obj, Path):
        return str(obj)
    raise TypeError(f"not JSON serialisable: {obj!r}")


def write_json_atomic(path: str | os.PathLike, data: Any, *, allow_nan: bool = True) -> None:
    """Writes ``data`` as indented JSON to ``path`` atomically (``allow_nan=False``: strict JSON)."""
    write_text_atomic(path, json.dumps(data, indent=2, default=json_default, allow_nan=allow_nan) + "\n")


@contextlib.contextmanager
def atomic_hdf5(path: str | os.PathLike):
    """An ``h5py.File`` open for writing at a temporary name, renamed to ``path`` when the block
    ends without an exception (and deleted when it raises)."""
    import h5py

    with _replacing(Path(path)) as tmp:
        with h5py.File(tmp, "w") as f:
            yield f


def _process_alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:  # somebody else's live process
        return True
    return True


def remove_stale_temporaries(folder: str | os.PathLike) -> list[Path]:
    """Deletes the temporary files (``.NAME.HOST-PID.tmp``) in ``folder`` that processes of this
    host are no longer writing; returns what it deleted.  A live writer's file is left alone, and
    so is every other host's."""
    folder = Path(folder)
    removed = []
    if not folder.is_dir():
        return removed
    for path in folder.iterdir():
        match = _TEMPORARY.match(path.name)
        if match and match["host"] == _HOST and path.is_file() and not _process_alive(int(match["pid"])):
            path.unlink(missing_ok=True)
            removed.append(path)
    return removed
