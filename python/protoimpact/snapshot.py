"""HDF5 snapshots with SWIFT-style names, written atomically.

Layout (SWIFT conventions, so that swiftsimio-style readers and our own analysis read it):

* ``Header`` attributes: ``Time`` (internal units), ``Time_tP``, ``Step``, ``NumPart_ThisFile``,
  ``NumPart_Total``, ``MassTable``, ``Dimension``, ``Code``, ``CodeVersion``;
* ``Units`` attributes: ``Unit mass in cgs (U_M)``, ``Unit length in cgs (U_L)``,
  ``Unit time in cgs (U_t)``, ``Unit current in cgs (U_I)``, ``Unit temperature in cgs (U_T)``
  — our internal units (M⊕, R⊕, √(R⊕³/(G M⊕))) expressed in cgs, G = 1 in them;
* ``Parameters`` attributes: the full run configuration;
* ``PartType0`` datasets: ``Coordinates``, ``Velocities``, ``Masses``, ``SmoothingLengths``,
  ``Densities``, ``Pressures``, ``InternalEnergies`` (u = P/((γ−1)ρ) of the barotrope),
  ``SoundSpeeds``, ``Potentials``, ``Accelerations`` (total), ``HydroAccelerations`` (pressure +
  viscosity, what eq. 17 needs), ``NeighbourCounts`` (n_SPH of eq. 5), ``ParticleIDs`` and
  ``Origin`` (0 = target, 1 = impactor).

Writes go to a temporary file in the same folder that is renamed over the final name, so a
crash never leaves a half-written file under a real snapshot name.
"""

from __future__ import annotations

import json
import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from . import __version__, units

__all__ = ["Snapshot", "write_snapshot", "read_snapshot", "SnapshotError", "atomic_path", "open_particle_file"]

UNIT_ATTRS = {
    "Unit mass in cgs (U_M)": units.MASS_SI * 1e3,
    "Unit length in cgs (U_L)": units.LENGTH_SI * 1e2,
    "Unit time in cgs (U_t)": units.TIME_SI,
    "Unit current in cgs (U_I)": 1.0,
    "Unit temperature in cgs (U_T)": 1.0,
}

#: snapshot field name → dataset name in PartType0
DATASETS = {
    "positions": "Coordinates",
    "velocities": "Velocities",
    "masses": "Masses",
    "h": "SmoothingLengths",
    "density": "Densities",
    "pressure": "Pressures",
    "internal_energy": "InternalEnergies",
    "sound_speed": "SoundSpeeds",
    "potential": "Potentials",
    "acceleration": "Accelerations",
    "acc_hydro": "HydroAccelerations",
    "n_sph": "NeighbourCounts",
    "ids": "ParticleIDs",
    "origin": "Origin",
}


class SnapshotError(ValueError):
    """A snapshot file that cannot be read: missing, corrupt, truncated, or incomplete."""


@dataclass
class Snapshot:
    """One snapshot in internal units (G = M⊕ = R⊕ = 1).

    ``fields`` maps the keys of :data:`DATASETS` to arrays (a reader may have only some);
    ``time`` internal units; ``parameters`` the run configuration; ``path`` where it was read.
    """

    time: float
    fields: dict[str, np.ndarray]
    parameters: dict[str, Any] = field(default_factory=dict)
    step: int = 0
    path: Path | None = None

    def __getitem__(self, key: str) -> np.ndarray:
        try:
            return self.fields[key]
        except KeyError:
            raise KeyError(f"snapshot {self.path or ''} has no field '{key}'") from None

    @property
    def n(self) -> int:
        return len(self.fields["masses"])

    @property
    def time_t_p(self) -> float:
        return self.time / units.T_P


def atomic_path(path: Path) -> Path:
    """A temporary sibling of ``path`` (same folder, so the final rename is atomic)."""
    return path.with_name(f".{path.name}.{os.getpid()}.tmp")


def _attr_value(value: Any) -> Any:
    if value is None:
        return "none"
    if isinstance(value, (dict, list, tuple)):
        return json.dumps(value)
    return value


def write_snapshot(path: str | os.PathLike, snap: Snapshot) -> Path:
    """Writes ``snap`` to ``path`` atomically; returns the path."""
    import h5py

    path = Path(path)
    n = snap.n
    tmp = atomic_path(path)
    try:
        with h5py.File(tmp, "w") as f:
            hdr = f.create_group("Header")
            hdr.attrs["Time"] = snap.time
            hdr.attrs["Time_tP"] = snap.time / units.T_P
            hdr.attrs["Step"] = snap.step
            hdr.attrs["NumPart_ThisFile"] = np.array([n, 0, 0, 0, 0, 0, 0], dtype=np.int64)
            hdr.attrs["NumPart_Total"] = np.array([n, 0, 0, 0, 0, 0, 0], dtype=np.int64)
            hdr.attrs["MassTable"] = np.zeros(7)
            hdr.attrs["Dimension"] = 3
            hdr.attrs["Code"] = "protoimpact"
            hdr.attrs["CodeVersion"] = __version__
            u = f.create_group("Units")
            for key, value in UNIT_ATTRS.items():
                u.attrs[key] = np.array([value])
            prm = f.create_group("Parameters")
            for key, value in snap.parameters.items():
                prm.attrs[key] = _attr_value(value)
            part = f.create_group("PartType0")
            for key, name in DATASETS.items():
                if key in snap.fields:
                    part[name] = snap.fields[key]
        os.replace(tmp, path)
    finally:
        if tmp.exists():
            tmp.unlink()
    return path


def _decode(value: Any) -> Any:
    if isinstance(value, bytes):
        value = value.decode()
    if isinstance(value, str) and value[:1] in "[{":
        try:
            return json.loads(value)
        except ValueError:
            return value
    if isinstance(value, np.generic):
        return value.item()
    return value


def open_particle_file(path: Path):
    """The open HDF5 file at ``path``; SnapshotError naming the file if it is missing, not HDF5,
    or has no PartType0 group.  Shared by every snapshot reader (ours and SWIFT's)."""
    import h5py

    if not path.is_file():
        raise SnapshotError(f"{path}: no such snapshot file")
    try:
        f = h5py.File(path, "r")
    except OSError as exc:
        raise SnapshotError(f"{path}: not a readable HDF5 file ({exc})") from None
    if "PartType0" not in f:
        f.close()
        raise SnapshotError(f"{path}: no PartType0 group (not a particle snapshot)")
    return f


def read_snapshot(path: str | os.PathLike, require: tuple[str, ...] = ("positions", "velocities", "masses")) -> Snapshot:
    """Reads a protoimpact snapshot (internal units).

    Raises :class:`SnapshotError` naming the file and the problem when it is missing,
    not HDF5, truncated, lacks a ``require``-d field, has inconsistent lengths or NaN values.
    """

    path = Path(path)
    with open_particle_file(path) as f:
        part = f["PartType0"]
        fields: dict[str, np.ndarray] = {}
        for key, name in DATASETS.items():
            if name in part:
                try:
                    fields[key] = part[name][()]
                except OSError as exc:
                    raise SnapshotError(f"{path}: dataset PartType0/{name} cannot be read ({exc})") from None
        missing = [DATASETS[k] for k in require if k not in fields]
        if missing:
            raise SnapshotError(f"{path}: missing dataset(s) {', '.join('PartType0/' + m for m in missing)}")
        hdr = f["Header"].attrs if "Header" in f else {}
        time = float(hdr.get("Time", np.nan))
        step = int(hdr.get("Step", 0))
        params = {k: _decode(v) for k, v in f["Parameters"].attrs.items()} if "Parameters" in f else {}
    if not fields:
        raise SnapshotError(f"{path}: PartType0 holds none of the known datasets")
    n = len(next(iter(fields.values())))
    for key, arr in fields.items():
        if len(arr) != n:
            raise SnapshotError(f"{path}: PartType0/{DATASETS[key]} has {len(arr)} rows, expected {n}")
        if arr.dtype.kind == "f" and not np.all(np.isfinite(arr)):
            raise SnapshotError(f"{path}: PartType0/{DATASETS[key]} contains NaN or infinite values")
    if n == 0:
        raise SnapshotError(f"{path}: the snapshot holds no particles")
    return Snapshot(time=time, fields=fields, parameters=params, step=step, path=path)
