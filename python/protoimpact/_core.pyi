"""Type stubs of the compiled engine module (crates/python)."""

from collections.abc import Callable
from typing import Any

import numpy as np
import numpy.typing as npt

__version__: str

class BreakdownError(RuntimeError): ...

class Simulation:
    def __init__(
        self,
        positions: npt.NDArray[np.float64],
        velocities: npt.NDArray[np.float64],
        masses: npt.NDArray[np.float64],
        h: npt.NDArray[np.float64],
        tags: npt.NDArray[np.int32] | None = None,
        *,
        gamma: float,
        k: float,
        time: float = 0.0,
        params: dict[str, Any] | None = None,
    ) -> None: ...
    @staticmethod
    def restore(state: dict[str, Any], *, gamma: float, k: float, params: dict[str, Any] | None = None) -> Simulation: ...
    def checkpoint(self) -> dict[str, Any]: ...
    def advance_to(self, t_end: float, callback: Callable[[Simulation], Any] | None = None, every: int = 1) -> bool: ...
    def step(self, n: int = 1) -> None: ...
    @property
    def time(self) -> float: ...
    @property
    def dt(self) -> float: ...
    @property
    def steps(self) -> int: ...
    def __len__(self) -> int: ...
    def array(self, name: str) -> npt.NDArray[Any]: ...
    def diagnostics(self) -> dict[str, Any]: ...
    def timers(self) -> dict[str, float]: ...
    def reset_timers(self) -> None: ...

def hydro_accelerations(
    positions: npt.NDArray[np.float64],
    velocities: npt.NDArray[np.float64],
    masses: npt.NDArray[np.float64],
    h: npt.NDArray[np.float64],
    density: npt.NDArray[np.float64],
    pressure: npt.NDArray[np.float64],
    sound_speed: npt.NDArray[np.float64],
    params: dict[str, Any] | None = None,
) -> npt.NDArray[np.float64]: ...
def direct_gravity(
    positions: npt.NDArray[np.float64],
    masses: npt.NDArray[np.float64],
    h: npt.NDArray[np.float64],
    g: float = 1.0,
    targets: npt.NDArray[np.int64] | None = None,
) -> tuple[npt.NDArray[np.float64], npt.NDArray[np.float64]]: ...
def num_threads() -> int: ...
