"""Reading snapshots — protoimpact's, those of protoimpact 0.1.0, and SWIFT's own — into a
:class:`Snapshot` in internal units, from the field registry.

What differs between them, and is handled here:

* units — every field is converted from the file's ``Units`` group with the registry's
  dimensions (x 1.0, exactly, for our files); a dataset whose own SWIFT unit exponents differ
  from the registry's is refused, not misread;
* smoothing lengths — SWIFT stores h with the kernel reaching ``Kernel gamma`` × h (HydroScheme;
  1.825742 for its cubic spline, Dehnen & Aly 2012, assumed when the file does not say); our M4
  kernel reaches 2h, so h_ours = γ_K h_file / 2;
* the collision — the ``Collision`` group; for protoimpact 0.1.0 files, rebuilt from their
  ``Parameters``; none for other codes' files (the analysis then asks its caller).
"""

from __future__ import annotations

import json
import os
from pathlib import Path
from typing import Any

import numpy as np

from ..files import verify_hdf5
from .collision import GROUP as COLLISION_GROUP
from .collision import Collision
from .data import Snapshot, SnapshotError
from .fields import FIELDS, REQUIRED
from .unit_system import TIME, UnitSystem, cgs_expression, dims_of_attributes
from .writer import KERNEL_GAMMA

__all__ = ["read_snapshot", "SWIFT_CUBIC_KERNEL_GAMMA"]

SWIFT_CUBIC_KERNEL_GAMMA = 1.825742


def read_snapshot(path: str | os.PathLike, require: tuple[str, ...] = REQUIRED,
                  kernel_gamma: float | None = None) -> Snapshot:
    """Reads a snapshot (see the module docstring) in internal units.

    ``require``: field keys that must be there; ``kernel_gamma``: overrides the file's kernel
    convention.  Raises :class:`SnapshotError` naming the file and the problem when it is
    missing, not HDF5, truncated, not a particle snapshot, lacks a required field, or has
    inconsistent lengths, NaN values or units other than the registry's.
    """
    import h5py

    path = Path(path)
    if not path.is_file():
        raise SnapshotError(f"{path}: no such snapshot file")
    try:
        f = h5py.File(path, "r")
    except OSError as exc:
        raise SnapshotError(f"{path}: not a readable HDF5 file ({exc})") from None
    with f:
        damage = verify_hdf5(f)
        if damage:
            raise SnapshotError(f"{path}: {damage}")
        for group in ("PartType0", "Header"):
            if group not in f:
                raise SnapshotError(f"{path}: no {group} group (not a particle snapshot)")
        if "Units" not in f:
            raise SnapshotError(f"{path}: no Units group, cannot convert to internal units")
        try:
            system = UnitSystem.from_attributes(f["Units"].attrs)
        except KeyError as exc:
            raise SnapshotError(f"{path}: the Units group lacks {exc}") from None
        except ValueError as exc:
            raise SnapshotError(f"{path}: {exc}") from None
        header = f["Header"].attrs
        code = _text(header.get("Code", b""))
        if kernel_gamma is None:
            kernel_gamma = _kernel_gamma(f, code)
        fields = _read_fields(f["PartType0"], system, kernel_gamma, path)
        parameters = {k: _decode(v) for k, v in f["Parameters"].attrs.items()} if "Parameters" in f else {}
        if COLLISION_GROUP in f:
            collision = Collision.read(f[COLLISION_GROUP], system, str(path))
        elif _is_version_0_1(f, code):
            collision = Collision.from_run_parameters(parameters, str(path))
        else:
            collision = None
        time = float(np.ravel(header.get("Time", [0.0]))[0]) * system.to_internal(TIME)
        step = int(np.ravel(header.get("Step", [0]))[0])
        run_name = _text(header.get("RunName", b""))
    missing = [f.dataset for f in FIELDS if f.key in require and f.key not in fields]
    if missing:
        raise SnapshotError(f"{path}: missing dataset(s) {', '.join('PartType0/' + m for m in missing)}")
    return Snapshot(time=time, fields=fields, collision=collision, parameters=parameters, step=step,
                    run_name=run_name, code=code, path=path)


def _read_fields(part, system: UnitSystem, kernel_gamma: float, path: Path) -> dict[str, np.ndarray]:
    fields: dict[str, np.ndarray] = {}
    n = None
    for field in FIELDS:
        if field.dataset not in part:
            continue
        where = f"{path}: PartType0/{field.dataset}"
        dataset = part[field.dataset]
        declared = dims_of_attributes(dataset.attrs)
        if declared is not None and declared != field.dims:
            raise SnapshotError(f"{where} is in {cgs_expression(declared).strip()}, "
                                f"expected {cgs_expression(field.dims).strip()}")
        try:
            values = dataset[()]
        except OSError as exc:
            raise SnapshotError(f"{where} cannot be read ({exc})") from None
        n = len(values) if n is None else n
        if values.shape != field.shape(n):
            raise SnapshotError(f"{where} has shape {values.shape}, expected {field.shape(n)}")
        if any(field.dims.exponents()):
            values = np.asarray(values, dtype=np.float64) * system.to_internal(field.dims)
        if field.key == "h":
            values = values * (kernel_gamma / KERNEL_GAMMA)  # × 1.0, exactly, for our files
        if values.dtype.kind == "f" and not np.all(np.isfinite(values)):
            raise SnapshotError(f"{where} contains NaN or infinite values")
        fields[field.key] = values
    if not fields:
        raise SnapshotError(f"{path}: PartType0 holds none of the known datasets")
    if n == 0:
        raise SnapshotError(f"{path}: the snapshot holds no particles")
    return fields


def _is_version_0_1(f, code: str) -> bool:
    """A protoimpact 0.1.0 snapshot: written by protoimpact, without the Code group that later
    versions write (0.1.0 kept its version in Header/CodeVersion) and with its run's Parameters."""
    return code == "protoimpact" and "Code" not in f and "Parameters" in f


def _kernel_gamma(f, code: str) -> float:
    """The file's kernel convention: HydroScheme's "Kernel gamma", else ours for protoimpact 0.1.0
    files, else SWIFT's cubic spline."""
    if "HydroScheme" in f and "Kernel gamma" in f["HydroScheme"].attrs:
        return float(np.ravel(f["HydroScheme"].attrs["Kernel gamma"])[0])
    return KERNEL_GAMMA if _is_version_0_1(f, code) else SWIFT_CUBIC_KERNEL_GAMMA


def _text(value: Any) -> str:
    return value.decode() if isinstance(value, bytes) else str(value)


def _decode(value: Any) -> Any:
    """A Parameters attribute as written by protoimpact (numbers, strings, JSON for the rest)."""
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
