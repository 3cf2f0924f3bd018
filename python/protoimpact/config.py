"""The configuration of one collision run (SPEC §2–4 defaults), its validation and TOML I/O.

Every key has the paper's value as default; times are in t_P (SPEC §1), lengths in R_t,
masses in M_t.  Validation happens before any work, and each message names the key.
"""

from __future__ import annotations

import hashlib
import json
import math
import os
from dataclasses import asdict, dataclass, fields
from pathlib import Path
from typing import Any

try:  # Python ≥ 3.11
    import tomllib
except ModuleNotFoundError:  # pragma: no cover - Python 3.10
    import tomli as tomllib  # type: ignore[no-redef]

from .polytrope import validate_gamma

__all__ = ["RunConfig", "load_config", "read_toml", "dump_toml", "ConfigError", "MAX_PARTICLES", "MAX_SNAPSHOTS",
           "MAX_SEPARATION", "particle_split", "minimum_particles",
           "least_body_particles"]


#: More snapshots than this is a mistake (the paper writes 15; 10,000 of 2,120 particles are 2 GB).
MAX_SNAPSHOTS = 10_000


#: More particles than this is a mistake, refused before anything is allocated (ten million take
#: about 5 GB of engine state and hours per t_P; the paper's largest run has 212,000).
MAX_PARTICLES = 10_000_000


#: The farthest start [R_t]: an Earth-mass target's Hill radius is 240 R_t at 1 AU, 1,200 at 5 AU;
#: beyond it the two-body orbit of SPEC §3 no longer describes the encounter (the paper starts at 5).
MAX_SEPARATION = 10_000.0


#: Keys that 0.1.0 configurations do not have (see RunConfig.digest).
ADDED_SINCE_0_1 = ("far_ratio", "far_tolerance")


def particle_split(n: int, mass_ratio: float) -> tuple[int, int]:
    """(N_t, N_i) of N equal-mass particles: N_t = round(N M_t / (M_t + M_i)), N_i = N − N_t (SPEC §2)."""
    n_t = int(round(n / (1.0 + mass_ratio)))
    return n_t, n - n_t


def least_body_particles(n_sph: float) -> int:
    """The fewest particles a body may have: N_SPH neighbours besides each particle (eq. 5), the
    engine's own rule (:func:`protoimpact.engine.least_particles`), which refuses a body with fewer."""
    from .engine import least_particles

    return least_particles(n_sph)


def minimum_particles(mass_ratio: float, n_sph: float) -> int | None:
    """The smallest N whose impactor (N_i ≈ N q/(1+q)) has :func:`least_body_particles`, or None
    when the mass ratio is too small for any N a float can split (1 + q rounds to 1)."""
    q = mass_ratio
    least = least_body_particles(n_sph)

    def enough(n: int) -> bool:  # N_i(N) never decreases with N: bisect
        return particle_split(n, q)[1] >= least

    low, high = 0, int((least + 1.0) * (1.0 + q) / q) + 2
    if not enough(high):
        return None
    while high - low > 1:
        mid = (low + high) // 2
        low, high = (low, mid) if enough(mid) else (mid, high)
    return high


class ConfigError(ValueError):
    """An invalid run configuration (the message names the key)."""


@dataclass(frozen=True)
class RunConfig:
    """One encounter.  Units: times t_P, lengths R_t, masses M_t (= M⊕ by default)."""

    # the encounter (SPEC §3)
    x: float = 1.0                  # r_min / (R_t + R_i)
    mass_ratio: float = 0.06        # M_i / M_t
    vinf: float = 0.0               # v_∞ / v_esc (eq. 25); 0 = parabolic
    separation: float = 5.0         # initial distance [R_t]
    target_mass: float = 1.0        # M_t [M⊕]
    gamma: float = 4.0              # polytropic exponent of both bodies (SPEC §2)
    # resolution and duration
    particles: int = 21_200         # N = N_t + N_i, equal masses (SPEC §2)
    t_end: float = 14.3             # [t_P]
    snapshot_every: float = 1.0     # [t_P]
    seed: int = 0                   # rotation of the body lattices
    # SPH (SPEC §4)
    n_sph: float = 32.0
    # n_SPH counted within the kernel support 2h (default) or within h (the paper's words).
    # "2h" reproduces the paper's Table 2 at x = 0.6 and 0.7 (docs/reproduction.md); "h" leaves
    # the debris dispersed, so the paper's code must have counted within 2h.
    count: str = "2h"
    h_alpha: float = 0.2
    h_max: float = 1.0              # cap on h [R_t] for lone particles (SPEC §4)
    alpha: float = 1.0
    beta: float = 2.0
    eta2: float = 0.01
    theta: float = 0.5
    # the far field of gravity takes at most far_ratio hydro steps per step, and changes by at
    # most far_tolerance of its largest value between evaluations (docs/engine.md)
    far_ratio: int = 16
    far_tolerance: float = 0.01
    courant: float = 0.6            # docs/engine.md, "The Courant factor"
    accel: float = 0.3
    # relaxation of the bodies [dynamical times of each body]
    relax_time: float = 10.0
    damping_time: float = 0.5
    check_time: float = 3.0
    # bookkeeping
    checkpoint_every: float = 120.0  # wall-clock seconds between checkpoints
    history_every: int = 10          # steps between energy/momentum records

    def __post_init__(self) -> None:
        self.validate()

    # ------------------------------------------------------------------------------------
    def validate(self) -> None:
        def finite(name: str) -> float:
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
                raise ConfigError(f"{name} must be a finite number, got {value!r}")
            return float(value)

        def positive(name: str) -> float:
            value = finite(name)
            if value <= 0:
                raise ConfigError(f"{name} must be > 0, got {value:g}")
            return value

        for name in ("x", "separation", "target_mass", "t_end", "snapshot_every", "n_sph", "eta2", "relax_time", "damping_time", "check_time", "checkpoint_every"):
            positive(name)
        if self.separation > MAX_SEPARATION:
            raise ConfigError(f"separation = {self.separation:g} R_t is beyond the {MAX_SEPARATION:g} R_t where the "
                              "two-body encounter (SPEC §3) ends: the Sun's tide rules there")
        if self.t_end / self.snapshot_every > MAX_SNAPSHOTS:  # each one a full HDF5 file
            raise ConfigError(f"snapshot_every = {self.snapshot_every:g} t_P gives {self.t_end / self.snapshot_every:.3g} "
                              f"snapshots up to t_end = {self.t_end:g}: at most {MAX_SNAPSHOTS} are allowed")
        if isinstance(self.h_max, bool) or not isinstance(self.h_max, (int, float)) or not self.h_max > 0:
            raise ConfigError(f"h_max must be > 0 (inf: no cap), got {self.h_max!r}")
        for name in ("alpha", "beta"):
            if finite(name) < 0:
                raise ConfigError(f"{name} must be >= 0, got {getattr(self, name):g}")
        q = finite("mass_ratio")
        if not 0 < q <= 1:
            raise ConfigError(f"mass_ratio M_i/M_t must be in (0, 1], got {q:g}")
        if finite("vinf") < 0:
            raise ConfigError(f"vinf (v_∞ / v_esc) must be >= 0, got {self.vinf:g}")
        try:
            validate_gamma(finite("gamma"))
        except ValueError as exc:
            raise ConfigError(f"gamma: {exc}") from None
        if not 0 <= finite("h_alpha") < 1:
            raise ConfigError(f"h_alpha must be in [0, 1), got {self.h_alpha:g}")
        for name in ("theta", "courant", "accel"):
            if not 0 < finite(name) <= 1:
                raise ConfigError(f"{name} must be in (0, 1], got {getattr(self, name):g}")
        if self.count not in ("h", "2h"):
            raise ConfigError(f"count must be 'h' or '2h', got {self.count!r}")
        if not 0 < finite("far_tolerance") < 1:
            raise ConfigError(f"far_tolerance must be in (0, 1), got {self.far_tolerance:g}")
        for name in ("particles", "seed", "history_every", "far_ratio"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int):
                raise ConfigError(f"{name} must be an integer, got {value!r}")
            if not -2**63 <= value < 2**63:  # (every key is an HDF5 attribute of every snapshot)
                raise ConfigError(f"{name} must fit in 64 bits, got {value}")
        if not 2 <= self.particles <= MAX_PARTICLES:
            raise ConfigError(f"particles must be in 2 … {MAX_PARTICLES:,}, got {self.particles:,}")
        if self.seed < 0:
            raise ConfigError(f"seed must be >= 0, got {self.seed}")
        if self.history_every < 1:
            raise ConfigError(f"history_every must be >= 1, got {self.history_every}")
        if not 1 <= self.far_ratio <= 1024:
            raise ConfigError(f"far_ratio must be in 1..1024, got {self.far_ratio}")
        n_t, n_i = self.particle_split()
        if n_i < least_body_particles(self.n_sph):
            enough = self.minimum_particles()
            advice = (f"use at least {enough} particles" if enough is not None and enough <= MAX_PARTICLES else
                      f"no particle number up to {MAX_PARTICLES:,} does at M_i/M_t = {self.mass_ratio:g}")
            raise ConfigError(f"particles = {self.particles} gives the impactor {n_i} particles, fewer than "
                              f"N_SPH + 1 = {least_body_particles(self.n_sph)} (N_SPH = {self.n_sph:g} neighbours "
                              f"besides each, eq. 5): {advice}")

        try:  # the bodies (SPEC §2) and their orbit (SPEC §3) must exist: checked here, before any work
            self.encounter()
        except ValueError as exc:
            raise ConfigError(str(exc)) from None

    def encounter(self):
        """The point-mass orbit of the run's bodies (SPEC §3; :func:`protoimpact.encounter.collision_encounter`)."""
        from .encounter import collision_encounter

        return collision_encounter(self.target_mass, self.mass_ratio, self.gamma, x=self.x, vinf=self.vinf,
                                   separation=self.separation)

    def particle_split(self, n: int | None = None) -> tuple[int, int]:
        """(N_t, N_i) with N_t = round(N M_t / (M_t + M_i)) (SPEC §2), for N = particles or n."""
        return particle_split(self.particles if n is None else n, self.mass_ratio)

    def minimum_particles(self) -> int | None:
        """The smallest N whose impactor is a valid body (see :func:`minimum_particles`)."""
        return minimum_particles(self.mass_ratio, self.n_sph)

    # ------------------------------------------------------------------------------------
    def engine_params(self) -> dict[str, Any]:
        """Engine parameters of the run (SPEC §4); h_max converted from R_t to R⊕."""
        from .polytrope import Polytrope

        r_t = Polytrope.from_mass(self.target_mass, gamma=self.gamma).radius
        return {"n_sph": float(self.n_sph), "count": self.count, "h_alpha": self.h_alpha,
                "h_max": self.h_max * r_t, "alpha": self.alpha, "beta": self.beta, "eta2": self.eta2,
                "theta": self.theta, "far_ratio": self.far_ratio, "far_tolerance": self.far_tolerance,
                "courant": self.courant, "accel": self.accel}

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)

    def digest(self) -> str:
        """A hash of the configuration.  Keys added since 0.1.0 count only where they differ
        from their default, so that a 0.1.0 run folder keeps its digest and can be resumed."""
        default = RunConfig.__dataclass_fields__
        data = {k: v for k, v in self.to_dict().items() if not (k in ADDED_SINCE_0_1 and v == default[k].default)}
        return hashlib.sha256(json.dumps(data, sort_keys=True).encode()).hexdigest()[:16]

    def replace(self, **changes: Any) -> "RunConfig":
        return from_dict({**self.to_dict(), **changes})


def _coerce(name: str, value: Any, kind: type) -> Any:
    if kind is float and isinstance(value, int) and not isinstance(value, bool):
        return float(value)
    if kind is int and isinstance(value, float) and value.is_integer():
        return int(value)
    return value


def flatten(data: dict[str, Any]) -> dict[str, Any]:
    """The keys of a TOML table with its [sections] (allowed, for grouping) merged in."""
    flat: dict[str, Any] = {}
    for key, value in data.items():
        if isinstance(value, dict):
            flat.update(value)
        else:
            flat[key] = value
    return flat


def from_dict(data: dict[str, Any], source: str = "configuration") -> RunConfig:
    """RunConfig from a mapping; unknown keys are an error naming them."""
    known = {f.name: f for f in fields(RunConfig)}
    flat = flatten(data)
    unknown = sorted(set(flat) - set(known))
    if unknown:
        raise ConfigError(f"{source}: unknown key(s) {', '.join(unknown)} (known: {', '.join(known)})")
    types = {"int": int, "float": float, "str": str}
    args = {k: _coerce(k, v, types.get(str(known[k].type), object)) for k, v in flat.items()}
    return RunConfig(**args)


def read_toml(path: str | os.PathLike, what: str = "configuration file") -> dict[str, Any]:
    """The flattened keys of a TOML file, or a ConfigError naming the file."""
    path = Path(path)
    try:
        with open(path, "rb") as f:
            return flatten(tomllib.load(f))
    except FileNotFoundError:
        raise ConfigError(f"{path}: no such {what}") from None
    except IsADirectoryError:
        raise ConfigError(f"{path}: is a directory, not a {what}") from None
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as exc:
        raise ConfigError(f"{path}: not valid TOML ({exc})") from None


def load_config(path: str | os.PathLike) -> RunConfig:
    """Reads a TOML run configuration (flat keys, or keys grouped in tables)."""
    return from_dict(read_toml(path), str(path))


def _toml_value(value: Any) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        return repr(value) if math.isfinite(value) else ("inf" if value > 0 else "-inf")
    if isinstance(value, str):
        return json.dumps(value)  # a JSON string is a valid TOML basic string
    raise TypeError(f"cannot write {value!r} to TOML")


def dump_toml(config: RunConfig, header: str = "") -> str:
    """The configuration as TOML text (flat keys), readable by :func:`load_config`."""
    lines = [f"# {line}" for line in header.splitlines()]
    for key, value in config.to_dict().items():
        lines.append(f"{key} = {_toml_value(value)}")
    return "\n".join(lines) + "\n"
