"""A complete engine state in an HDF5 group — the one format of run checkpoints (``run.py``)
and of interrupted body relaxations (``bodies.py``).  Restoring it with
:meth:`Simulation.restore` continues bit for bit."""

from __future__ import annotations

from typing import Any

import numpy as np

__all__ = ["STATE_ARRAYS", "write_state", "read_state", "state_problem"]

STATE_ARRAYS = ("positions", "velocities", "masses", "h", "tags", "acc_hydro", "acc_grav", "n_sph")


def write_state(group, state: dict[str, Any]) -> None:
    """Writes :meth:`Simulation.checkpoint` output into an (empty) h5py group."""
    for key in STATE_ARRAYS:
        group[key] = state[key]
    group.attrs["time"] = state["time"]
    group.attrs["dt"] = state["dt"]
    group.attrs["steps"] = state["steps"]


def read_state(group) -> dict[str, Any]:
    """The state written by :func:`write_state` (KeyError if a part is missing)."""
    state = {key: group[key][()] for key in STATE_ARRAYS}
    state.update(time=float(group.attrs["time"]), dt=float(group.attrs["dt"]), steps=int(group.attrs["steps"]))
    return state


def state_problem(state: dict[str, Any], n: int) -> str | None:
    """What is wrong with a read state for ``n`` particles, or None."""
    for key in STATE_ARRAYS:
        arr = np.asarray(state[key])
        if len(arr) != n or (arr.dtype.kind == "f" and not np.all(np.isfinite(arr))):
            return f"state/{key} has {len(arr)} rows or non-finite values (expected {n} finite rows)"
    return None
