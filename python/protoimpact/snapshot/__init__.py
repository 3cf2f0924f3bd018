"""HDF5 snapshots in SWIFT's layout: one field registry, a writer and readers derived from it,
and the ``Collision`` group that makes a snapshot self-describing (docs/snapshots.md).

Public surface::

    write_snapshot(path, Snapshot, system=INTERNAL_UNITS, kernel_gamma=2)   atomic, SWIFT's layout
    read_snapshot(path, require=REQUIRED) -> Snapshot                       ours (0.1.0 too) or SWIFT's
    FIELDS, FIELD                          the field registry
    Collision                              what the analysis needs to know about the collision
"""

from .collision import Collision
from .data import Snapshot, SnapshotError
from .fields import FIELD, FIELDS, MATERIAL_IMPACTOR, MATERIAL_TARGET, ORIGIN_IMPACTOR, ORIGIN_TARGET, REQUIRED, Field
from .reader import SWIFT_CUBIC_KERNEL_GAMMA, read_snapshot
from .unit_system import INTERNAL_UNITS, UnitSystem
from .writer import KERNEL_GAMMA, write_snapshot

__all__ = ["Snapshot", "SnapshotError", "write_snapshot", "read_snapshot", "Collision", "Field", "FIELDS", "FIELD",
           "REQUIRED", "UnitSystem", "INTERNAL_UNITS", "KERNEL_GAMMA", "SWIFT_CUBIC_KERNEL_GAMMA",
           "MATERIAL_TARGET", "MATERIAL_IMPACTOR", "ORIGIN_TARGET", "ORIGIN_IMPACTOR"]
