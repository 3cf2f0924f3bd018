"""The in-memory snapshot, in internal units, and the error every snapshot reader raises."""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from .. import units

if TYPE_CHECKING:  # pragma: no cover
    from .collision import Collision

__all__ = ["Snapshot", "SnapshotError"]


class SnapshotError(ValueError):
    """A snapshot file that cannot be read: missing, corrupt, truncated, foreign or incomplete."""


@dataclass
class Snapshot:
    """One snapshot in internal units (G = M⊕ = R⊕ = 1).

    ``fields`` maps the keys of :data:`protoimpact.snapshot.fields.FIELDS` to arrays (a file
    may hold only some); ``time`` internal units; ``collision`` what the analysis needs to know
    about the collision (None for a snapshot of another code); ``parameters`` the run
    configuration; ``code`` the code that wrote it (Header ``Code``); ``path`` where it was read.
    """

    time: float
    fields: dict[str, np.ndarray]
    collision: Collision | None = None
    parameters: dict[str, Any] = field(default_factory=dict)
    step: int = 0
    run_name: str = ""
    code: str = "protoimpact"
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
