"""Python face of the Rust engine (SPEC §4).

Arrays go in and come out as numpy arrays in the caller's particle order
(internally the engine keeps particles in tree order).  Units are whatever the
caller uses with G given by ``params['G']`` (1 in protoimpact's internal units).

Parameters (keyword arguments, the paper's values as defaults):

=================  =======  ===================================================
name               default  meaning
=================  =======  ===================================================
hydro              True     pressure + viscosity forces
n_sph              32       N_SPH of eq. 5
h_alpha            0.2      h_α of eq. 5
count              "h"      n_SPH counted within h (paper) or "2h"
h_growth_max       2.0      largest growth factor of h per step
h_max              inf      cap on h (length units)
viscosity          True     Monaghan viscosity (eqs. 9–13)
alpha, beta        1, 2     viscosity coefficients
eta2               0.01     the 0.01 h² of eq. 10
gravity            True     self-gravity
G                  1.0      gravitational constant
gravity_method     "tree"   "tree" (Barnes–Hut, quadrupoles) or "direct"
theta              0.5      opening angle
leaf_size          8        particles per tree leaf
group_size         64       particles per interaction group
courant, accel     0.3      time-step factors (Courant and √(h/|a|))
dt_max             inf      largest step
dt_min             1e-12    a smaller step is a breakdown (error)
damping_time       inf      velocity damping time τ (relaxation only)
=================  =======  ===================================================
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np

from . import _core

BreakdownError = _core.BreakdownError

ARRAY_NAMES = (
    "positions", "velocities", "masses", "h", "tags", "density", "pressure",
    "sound_speed", "n_sph", "n_2h", "acc_hydro", "acc_grav", "potential", "max_mu",
)


def _vec3(name: str, a: Any) -> np.ndarray:
    arr = np.ascontiguousarray(a, dtype=np.float64)
    if arr.ndim != 2 or arr.shape[1] != 3:
        raise ValueError(f"{name} must have shape (N, 3), got {arr.shape}")
    return arr


def _vec1(name: str, a: Any, n: int, dtype: Any = np.float64) -> np.ndarray:
    arr = np.ascontiguousarray(a, dtype=dtype)
    if arr.ndim == 0:
        arr = np.full(n, arr, dtype=dtype)
    if arr.shape != (n,):
        raise ValueError(f"{name} must have shape ({n},), got {arr.shape}")
    return arr


def _inputs(positions, velocities, masses, h, tags=None):
    pos = _vec3("positions", positions)
    n = pos.shape[0]
    vel = _vec3("velocities", velocities)
    if vel.shape[0] != n:
        raise ValueError(f"velocities has {vel.shape[0]} rows, positions has {n}")
    m = _vec1("masses", masses, n)
    hh = _vec1("h", h, n)
    t = None if tags is None else _vec1("tags", tags, n, np.int32)
    return pos, vel, m, hh, t


class Simulation:
    """A running SPH simulation of a barotropic polytrope P = K ρ^γ.

    The constructor performs the first force evaluation, so every array is valid
    right away.  ``advance_to`` releases the GIL while the engine runs; Ctrl-C
    raises KeyboardInterrupt at a step boundary with the state intact.
    """

    def __init__(self, positions, velocities, masses, h, tags=None, *, gamma: float, K: float,
                 time: float = 0.0, **params: Any) -> None:
        pos, vel, m, hh, t = _inputs(positions, velocities, masses, h, tags)
        self.gamma, self.K, self.params = float(gamma), float(K), dict(params)
        self._sim = _core.Simulation(pos, vel, m, hh, t, gamma=self.gamma, k=self.K, time=float(time),
                                     params=self.params)

    @classmethod
    def restore(cls, state: dict[str, Any], *, gamma: float, K: float, **params: Any) -> "Simulation":
        """Continues from :meth:`checkpoint` output bit for bit."""
        self = cls.__new__(cls)
        self.gamma, self.K, self.params = float(gamma), float(K), dict(params)
        st = dict(state)
        n = len(np.asarray(st["masses"]))
        for key in ("positions", "velocities", "acc_hydro", "acc_grav"):
            st[key] = _vec3(key, st[key])
        for key in ("masses", "h"):
            st[key] = _vec1(key, st[key], n)
        st["tags"] = _vec1("tags", st["tags"], n, np.int32)
        st["n_sph"] = _vec1("n_sph", st["n_sph"], n, np.uint32)
        st["time"], st["dt"], st["steps"] = float(st["time"]), float(st["dt"]), int(st["steps"])
        self._sim = _core.Simulation.restore(st, gamma=self.gamma, k=self.K, params=self.params)
        return self

    def checkpoint(self) -> dict[str, Any]:
        """The complete state (positions, velocities, h, last accelerations, n_SPH, time, dt)."""
        return self._sim.checkpoint()

    def advance_to(self, t_end: float, callback: Callable[["Simulation"], Any] | None = None,
                   every: int = 1) -> bool:
        """Steps to ``t_end``; ``callback(self)`` every ``every`` steps may return False to stop.

        Returns True when ``t_end`` was reached.
        """
        cb = None if callback is None else (lambda _core_sim: callback(self))
        return self._sim.advance_to(float(t_end), cb, int(every))

    def step(self, n: int = 1) -> None:
        """Takes ``n`` adaptive steps."""
        self._sim.step(int(n))

    @property
    def time(self) -> float:
        return self._sim.time

    @property
    def dt(self) -> float:
        """The step size the next step will take."""
        return self._sim.dt

    @property
    def steps(self) -> int:
        return self._sim.steps

    def __len__(self) -> int:
        return len(self._sim)

    def array(self, name: str) -> np.ndarray:
        """Per-particle array by name (one of ``ARRAY_NAMES``), in caller order."""
        return self._sim.array(name)

    def diagnostics(self) -> dict[str, Any]:
        """Kinetic, internal, gravitational and total energy; momentum; angular momentum."""
        return self._sim.diagnostics()

    def timers(self) -> dict[str, float]:
        """Seconds spent per phase since the last ``reset_timers``."""
        return self._sim.timers()

    def reset_timers(self) -> None:
        self._sim.reset_timers()


def _make_property(name: str):
    return property(lambda self: self._sim.array(name), doc=f"Per-particle {name} (caller order).")


for _name in ARRAY_NAMES:
    setattr(Simulation, _name, _make_property(_name))


def compute_fields(positions, velocities, masses, h, tags=None, *, gamma: float, K: float,
                   **params: Any) -> dict[str, np.ndarray]:
    """Every per-particle field (ρ, P, c, n_SPH, hydro and gravity accelerations,
    potential) for a snapshot, without advancing it."""
    sim = Simulation(positions, velocities, masses, h, tags, gamma=gamma, K=K, **params)
    return {name: sim.array(name) for name in ARRAY_NAMES}


def hydro_accelerations(positions, velocities, masses, h, density, pressure, sound_speed,
                        **params: Any) -> np.ndarray:
    """Pressure + viscosity acceleration for given ρ, P and c (any EOS, any code's output)."""
    pos, vel, m, hh, _ = _inputs(positions, velocities, masses, h)
    n = pos.shape[0]
    return _core.hydro_accelerations(pos, vel, m, hh, _vec1("density", density, n),
                                     _vec1("pressure", pressure, n),
                                     _vec1("sound_speed", sound_speed, n), params)


def direct_gravity(positions, masses, h, G: float = 1.0, targets=None) -> tuple[np.ndarray, np.ndarray]:
    """Softened gravity by direct summation (the oracle): (accelerations, potentials),
    for all particles or only those indexed by ``targets``."""
    pos = _vec3("positions", positions)
    n = pos.shape[0]
    t = None if targets is None else np.ascontiguousarray(targets, dtype=np.int64)
    return _core.direct_gravity(pos, _vec1("masses", masses, n), _vec1("h", h, n), float(G), t)


def num_threads() -> int:
    """Threads in the engine's pool (RAYON_NUM_THREADS sets it)."""
    return _core.num_threads()
