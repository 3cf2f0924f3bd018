"""What remains of GKI2012's plane (issue 38, item 1), from the runs done so far: the plane's pairs
(M_i/M_t, θ) at N_t = 6,000 for each kind of body, the impact speeds every pair starts from, the
bisections that would bring each bracket of v_cr to ±0.05, the resolution check's pairs at
N_t ≥ 20,000, and the hours all of it would take on the project's two cores (each run on one core,
two at a time), the cost of a run scaled from the kind's own wall times.

It is an estimate, and says where it guesses: a pair not yet run counts its four starting speeds and,
for each definition, the bisections of a bracket 0.5 wide (the spacing of 1, 1.5, 2); a bracket open
above (every run merges) one run at twice its speed and then the bisections of a bracket that wide.
"""

from __future__ import annotations

import math
from collections.abc import Callable

from ..config import RunConfig
from ..sweep.plan import line_particles

__all__ = ["PLANE_RATIOS", "PLANE_ANGLES", "BASE_SPEEDS", "bisections", "run_cost", "plan", "plan_section"]

#: the plane the issue asks for: mass ratios, impact angles [°] and the speeds [v_esc] run at every pair
PLANE_RATIOS = (0.1, 0.2, 0.5, 1.0)
PLANE_ANGLES = (15.0, 30.0, 45.0, 60.0, 75.0)
BASE_SPEEDS = (1.0, 1.5, 2.0, 3.0)
#: the target's particles on the plane, and at least in the resolution check, with its number of pairs
PLANE_TARGET_PARTICLES = 6_000
RESOLUTION_TARGET_PARTICLES = 20_000
RESOLUTION_PAIRS = 4
#: a bracket of v_cr is done within ±HALF_WIDTH [v_esc]
HALF_WIDTH = 0.05
#: the definitions whose brackets are bisected (`gki2012.RULES`'s (a) and (b))
PLANNED_RULES = ("Table 1", "majority")
#: the slowest impact there is: V_i ≥ v_esc, so a line that does not merge at v_esc is closed
SLOWEST = 1.0
#: the width assumed of a bracket not yet known: the spacing of the starting speeds 1, 1.5, 2
UNKNOWN_WIDTH = 0.5
#: a run's cost grows as N^(4/3): N particles, and steps as 1/h ∝ N^(1/3)
COST_EXPONENT = 4.0 / 3.0
#: cores of the project's machine (runs on one core each, two at a time)
CORES = 2

Bracket = tuple[float | None, float | None]


def _halvings(width: float) -> int:
    """Bisections that bring a bracket ``width`` wide to 2 HALF_WIDTH or less."""
    if width <= 2 * HALF_WIDTH:
        return 0
    return math.ceil(math.log2(width / (2 * HALF_WIDTH)) - 1e-12)


def bisections(bracket: Bracket) -> int:
    """Runs that would close ``bracket`` (last merging V_i, first that does not) to ±HALF_WIDTH."""
    lo, hi = bracket
    if lo is None:  # no run merges: v_cr lies between the slowest impact and hi
        return _halvings(hi - SLOWEST)
    if hi is None:  # every run merges: one run at twice the speed, then its bisections
        return 1 + _halvings(lo)
    return _halvings(hi - lo)


def pair_runs(speeds: set[float], brackets: dict[str, Bracket | None] | None) -> int:
    """Runs still to do at one pair of a line: the starting speeds not run, and the bisections under
    each planned definition (a bracket two definitions share counted once)."""
    if not speeds or brackets is None:
        return len(BASE_SPEEDS) + len(PLANNED_RULES) * _halvings(UNKNOWN_WIDTH)
    missing = sum(v not in speeds for v in BASE_SPEEDS)
    shared = {brackets[rule] for rule in PLANNED_RULES if brackets.get(rule) is not None}
    # a bracket open above closes among the starting speeds still to run, where there are any
    return missing + sum(_halvings(UNKNOWN_WIDTH) if b[1] is None and missing else bisections(b) for b in shared)


def run_cost(runs: list[dict], particles: int) -> float:
    """The wall time [s] of one run of ``particles`` from the runs of one kind of body: their mean of
    wall/N^(4/3) (with the far field predicted where any run of the kind was, the integrator the rest
    will take) times particles^(4/3)."""
    predicted = [r for r in runs if r["far_prediction"]]
    basis = predicted or runs
    per = sum(float(r["wall_time_s"]) / r["particles"] ** COST_EXPONENT for r in basis) / len(basis)
    return per * particles ** COST_EXPONENT


def _particles(mass_ratio: float, target_particles: int) -> int:
    """N of a line with ``target_particles`` at ``mass_ratio`` (as `protoimpact sweep` sizes its lines)."""
    return line_particles(target_particles, mass_ratio, RunConfig().n_sph)


def plan(lines: dict[tuple[str, float, int], list[dict]],
         brackets_of: Callable[[list[dict]], dict[float, dict[str, Bracket | None]]],
         every: list[dict] | None = None) -> list[dict]:
    """One row per kind of body and mass ratio of the plane, and one per kind for the resolution check:
    pairs run, pairs whose planned brackets are within ±HALF_WIDTH, runs still to do and their hours.
    ``lines``: (kind, M_i/M_t, N) → the runs of the brackets (`gki2012.lines_of`); ``brackets_of``:
    `gki2012.line_brackets`; ``every``: every run, those beside the brackets' too, for the cost of a
    run (default: the lines' runs)."""
    every = [r for rs in lines.values() for r in rs] if every is None else every
    rows = []
    for kind in sorted({k for k, _, _ in lines}):
        of_kind = [r for r in every if r["kind"] == kind]
        for q in PLANE_RATIOS:
            n = _particles(q, PLANE_TARGET_PARTICLES)
            runs = lines.get((kind, q, n), [])
            brackets = brackets_of(runs) if runs else {}
            todo = done = run = 0
            for a in PLANE_ANGLES:
                speeds = {r["v_imp"] for r in runs if r["angle"] == a}
                run += bool(speeds)
                left = pair_runs(speeds, brackets.get(a))
                done += speeds != set() and left == 0
                todo += left
            rows.append({"kind": kind, "mass_ratio": q, "particles": n, "pairs_run": run, "pairs_done": done,
                         "runs": todo, "hours": todo * run_cost(of_kind, n) / CORES / 3600})
        checked = [(q, a) for (k, q, n), rs in lines.items()
                   if k == kind and n >= _particles(q, RESOLUTION_TARGET_PARTICLES)
                   for a, by_rule in brackets_of(rs).items()
                   if (b := by_rule.get(PLANNED_RULES[0])) is not None and None not in b]
        left = max(0, RESOLUTION_PAIRS - len(set(checked)))
        # each pair left: its two bracket ends, at the plane's smallest mass ratio
        n = _particles(PLANE_RATIOS[0], RESOLUTION_TARGET_PARTICLES)
        rows.append({"kind": kind, "mass_ratio": None, "particles": n, "pairs_run": len(set(checked)),
                     "pairs_done": len(set(checked)), "runs": 2 * left,
                     "hours": 2 * left * run_cost(of_kind, n) / CORES / 3600})
    return rows


def plan_section(rows: list[dict]) -> list[str]:
    """docs/gki2012.md's account of what remains (`plan`)."""
    speeds = ", ".join(f"{v:g}" for v in BASE_SPEEDS)
    out = ["## What remains", "",
           f"Of the plane the issue asks for — {len(PLANE_RATIOS)} mass ratios × {len(PLANE_ANGLES)} angles for each kind",
           f"of body at N_t = {PLANE_TARGET_PARTICLES:,}, starting at V_i = {speeds} v_esc, brackets of v_cr within",
           f"±{HALF_WIDTH:g} under (a) and (b), and the resolution check, {RESOLUTION_PAIRS} pairs of each kind at",
           f"N_t ≥ {RESOLUTION_TARGET_PARTICLES:,} — the pairs run, those whose",
           "brackets are done (a line that does not merge at V_i = 1 is done: no impact is slower), and an",
           "estimate of the runs and hours still to go on two cores (`reproduction.gki2012_plan`: a pair not yet",
           f"run counts its {len(BASE_SPEEDS)} starting speeds and the bisections of brackets {UNKNOWN_WIDTH:g} wide; a run's cost",
           "is scaled as N^(4/3) from the kind's wall times, those with the far field predicted where there are any;",
           "the wall times come from different days of a shared machine, so the hours are a guide).", "",
           "| bodies | M_i/M_t | N | pairs run | pairs done | runs to go | hours to go |", "|---|---|---|---|---|---|---|"]
    for r in rows:
        q = "resolution" if r["mass_ratio"] is None else f"{r['mass_ratio']:g}"
        total = RESOLUTION_PAIRS if r["mass_ratio"] is None else len(PLANE_ANGLES)
        out.append(f"| {r['kind']} | {q} | {r['particles']:,} | {r['pairs_run']} of {total} | {r['pairs_done']} | "
                   f"{r['runs']} | {r['hours']:.1f} |")
    runs, hours = sum(r["runs"] for r in rows), sum(r["hours"] for r in rows)
    return out + ["", f"In all {runs} runs, {hours:.1f} h of the two-core machine.", ""]
