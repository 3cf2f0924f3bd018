"""What a sweep runs: the grid of run configurations and where each one lives."""

from __future__ import annotations

import hashlib
import json
import math
from dataclasses import asdict, dataclass
from typing import Any

from ..config import ConfigError, RunConfig, from_dict

__all__ = ["SweepSpec", "coarse_first", "expand_grid", "parse_values", "run_folder_name", "PAPER_X", "REPRODUCTION_X", "GRID_KEYS", "PRESETS"]

#: the paper's r_min values: 0.1 … 2.0 in steps of 0.1, plus 0.05 and 2.5 (SPEC §3)
PAPER_X = (0.05,) + tuple(round(0.1 * k, 10) for k in range(1, 21)) + (2.5,)
#: the reproduction's grid: 0.1 … 2.0 in steps of 0.05 (issue 6), plus 0.05 and 2.5
REPRODUCTION_X = (0.05,) + tuple(round(0.05 * k, 10) for k in range(2, 41)) + (2.5,)
GRID_KEYS = ("x", "mass_ratio", "vinf", "gamma")
#: More values on one axis, or runs in one sweep, than this is a mistake (a step of 1e-12 for
#: '0:1:STEP'), refused before the grid is built: 10,000 runs of 2,120 particles are a week on 2 cores.
MAX_GRID_VALUES = 10_000
MAX_RUNS = 10_000
#: bisection levels of the refinement: 30 halve a gap a billion times, beyond the 1e-10 to which
#: refinement x values are rounded
MAX_REFINE_DEPTH = 30

#: named sweeps; "quick" is the README's main job (≤ 15 minutes on 2 cores)
PRESETS: dict[str, dict[str, Any]] = {
    "quick": {"x": (0.05, 0.3, 0.5, 0.7, 0.9, 1.1, 1.3, 1.5, 1.75, 2.0, 2.5), "particles": 2120, "t_end": 14.3,
              "snapshot_every": 1.0, "refine_depth": 1},
    # the reproduction (issue 6): x = 0.1 … 2.0 in steps of 0.05 — twice the paper's density, so
    # it holds the Table 2 cases 1.35 and 1.75 — plus 0.05 and 2.5; one bisection at each phase
    # boundary (Δx = 0.025 there).  One sweep gives Table 2 and Figs. 8–10.
    "paper": {"x": REPRODUCTION_X, "particles": 21_200, "t_end": 14.3, "snapshot_every": 1.0, "refine_depth": 1},
}


def parse_values(text: str, name: str) -> tuple[float, ...]:
    """'0.05,1.35,2.5' or a range 'START:STOP:STEP' (inclusive) → sorted unique values."""
    text = text.strip()
    if not text:
        raise ConfigError(f"{name}: empty list of values")
    values: list[float] = []
    for part in text.split(","):
        part = part.strip()
        try:
            numbers = [float(v) for v in part.split(":")]
        except ValueError:
            raise ConfigError(f"{name}: cannot read {part!r} as a number or START:STOP:STEP") from None
        if not all(math.isfinite(v) for v in numbers):
            raise ConfigError(f"{name}: values must be finite, got {part!r}")
        if len(numbers) == 1:
            values.append(numbers[0])
            continue
        if len(numbers) != 3:
            raise ConfigError(f"{name}: a range is START:STOP:STEP, got {part!r}")
        start, stop, step = numbers
        if not step > 0:
            raise ConfigError(f"{name}: range step must be > 0 in {part!r}")
        if stop < start:
            raise ConfigError(f"{name}: inverted range {part!r} (stop < start)")
        span = (stop - start) / step  # counted before a single value is made
        if not span < MAX_GRID_VALUES:
            raise ConfigError(f"{name}: the range {part!r} has {span + 1:.3g} values, more than the "
                              f"{MAX_GRID_VALUES:,} a sweep axis may have")
        count = int(math.floor(span + 1e-9)) + 1
        values.extend(round(start + k * step, 12) for k in range(count))
        if len(values) > MAX_GRID_VALUES:
            break
    values = sorted(set(values))
    if len(values) > MAX_GRID_VALUES:
        raise ConfigError(f"{name}: {len(values):,} values or more, more than the {MAX_GRID_VALUES:,} a sweep axis "
                          "may have")
    return tuple(values)


def coarse_first(n: int) -> list[int]:
    """The indices 0 … n−1 of a sorted grid in the order that covers its range soonest: both
    ends, then the middle, then the middles of the halves, and so on (breadth-first bisection).
    A sweep that stops part-way (a session ends, a cluster allocation runs out) then leaves a
    coarse map of the whole range rather than a fine map of one end."""
    if n <= 0:
        return []
    order = [0] if n == 1 else [0, n - 1]
    intervals = [(0, n - 1)]
    while intervals:
        nxt = []
        for a, b in intervals:
            if b - a > 1:
                m = (a + b) // 2
                order.append(m)
                nxt += [(a, m), (m, b)]
        intervals = nxt
    return order


@dataclass(frozen=True)
class SweepSpec:
    """A sweep: the run options shared by every run, the grid, and the refinement settings."""

    base: RunConfig
    x: tuple[float, ...] = PAPER_X
    mass_ratio: tuple[float, ...] = (0.06,)
    vinf: tuple[float, ...] = (0.0,)
    gamma: tuple[float, ...] = (4.0,)
    refine_depth: int = 0           # bisection levels between x neighbours of different outcome
    refine_tolerance: float = 0.02  # stop bisecting below this Δx

    def __post_init__(self) -> None:
        for key in GRID_KEYS:
            if len(getattr(self, key)) == 0:
                raise ConfigError(f"sweep: empty list of {key} values")
        runs = math.prod(len(getattr(self, key)) for key in GRID_KEYS)
        if runs > MAX_RUNS:  # before a single configuration is built
            raise ConfigError(f"sweep: {' × '.join(str(len(getattr(self, k))) for k in GRID_KEYS)} = {runs:,} runs "
                              f"(x × M_i/M_t × v_inf × gamma), more than the {MAX_RUNS:,} a sweep may have")
        depth = self.refine_depth
        if isinstance(depth, bool) or not isinstance(depth, int) or not 0 <= depth <= MAX_REFINE_DEPTH:
            raise ConfigError(f"refine_depth must be an integer in 0 … {MAX_REFINE_DEPTH}, got {depth!r}")
        tolerance = self.refine_tolerance
        if isinstance(tolerance, bool) or not isinstance(tolerance, (int, float)) or not tolerance >= 1e-9:
            raise ConfigError(f"refine_tolerance must be >= 1e-9 (refinement x values are rounded to 1e-10), "
                              f"got {self.refine_tolerance!r}")
        for cfg in expand_grid(self):  # every run must be valid before any work
            pass

    def base_digest(self) -> str:
        """Identifies the shared run options: a sweep folder belongs to one of them."""
        shared = {k: v for k, v in self.base.to_dict().items() if k not in GRID_KEYS}
        return hashlib.sha256(json.dumps(shared, sort_keys=True).encode()).hexdigest()[:16]

    def to_dict(self) -> dict[str, Any]:
        d = asdict(self)
        d["base"] = self.base.to_dict()
        return d


def config_for(spec: SweepSpec, x: float, q: float, v: float, g: float) -> RunConfig:
    return from_dict({**spec.base.to_dict(), "x": x, "mass_ratio": q, "vinf": v, "gamma": g}, "sweep run")


def expand_grid(spec: SweepSpec) -> list[RunConfig]:
    """Every (x, mass ratio, v_∞, γ) combination, as full run configurations."""
    return [config_for(spec, x, q, v, g) for q in spec.mass_ratio for v in spec.vinf for g in spec.gamma
            for x in spec.x]


def run_folder_name(cfg: RunConfig) -> str:
    """A readable, unique folder name for a run of a sweep."""
    return f"x{cfg.x:.4f}-q{cfg.mass_ratio:g}-v{cfg.vinf:g}-g{cfg.gamma:g}-{cfg.digest()[:8]}"
