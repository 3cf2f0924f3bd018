"""GKI2012's plane (issue 38): collisions given by the impact angle θ and speed V_i/v_esc at first
contact, their outcomes, and where merging ends beside Genda, Kokubo & Ida (2012) eq. 16.

``collect`` turns sweep folders (``protoimpact sweep --angle … --v-imp …``) into one text file,
docs/gki2012/runs.csv, a row per run with θ and V_i recovered from the run's orbit (x, v∞/v_esc:
SPEC §10, :func:`protoimpact.scaling_laws.impact_parameter`); ``render`` writes docs/gki2012.md
from that file alone (tests/test_generated_docs.py checks the committed document).

The end of merging v_cr is bracketed on each θ line between the fastest run that still merges,
all slower ones merging too, and the next faster run, under two definitions side by side:
Table 1's (the run's phase is I or II, :data:`protoimpact.analysis.outcome.KIND_OF_STATE`) and a
majority rule (more than half the impactor's mass merges, M_m > 0.5 M_i).
"""

from __future__ import annotations

import csv
import math
from collections import defaultdict
from pathlib import Path

from ..analysis.outcome import KIND_OF_STATE, PHASE_OF_STATE
from ..scaling_laws import gki_critical_velocity, gki_fitted, impact_parameter, impact_speed_ratio

__all__ = ["RUN_COLUMNS", "collect", "read_runs", "bracket", "render"]

#: the columns of runs.csv: the line (kind of body, M_i/M_t, N), the point (θ [°], V_i/v_esc), and
#: what the sweep's summary says of the run (fractions of M_i)
RUN_COLUMNS = ("kind", "mass_ratio", "particles", "angle", "v_imp", "outcome", "M_m", "M_b", "M_e", "M_iso",
               "largest_mass", "steps", "wall_time_s")
#: the fraction of the impactor that must merge under the majority rule
MAJORITY = 0.5


def _point(x: float, w: float) -> tuple[float, float]:
    """(θ [°], V_i/v_esc) of the orbit (x, v∞/v_esc), rounded to what a sweep was asked for."""
    theta = math.degrees(math.asin(min(1.0, impact_parameter(x, w))))
    return round(theta, 6), round(impact_speed_ratio(w), 6)


def collect(sweeps: list[tuple[str, Path]], out: Path, add: bool = False) -> Path:
    """runs.csv in ``out`` from (kind, sweep folder) pairs: every finished run of each folder's
    summary.csv, sorted by line and point; with ``add``, beside the runs ``out``/runs.csv already
    holds (sweeps run at another time, whose folders are gone).  A run given twice (the same line
    and point) is an error."""
    rows = {}
    existing = out / "runs.csv"
    if add and existing.exists():
        with open(existing, newline="") as f:
            for r in csv.DictReader(f):
                key = (r["kind"], float(r["mass_ratio"]), int(r["particles"]), float(r["angle"]), float(r["v_imp"]))
                rows[key] = {k: r[k] for k in RUN_COLUMNS}
    for kind, folder in sweeps:
        with open(folder / "summary.csv", newline="") as f:
            for r in csv.DictReader(f):
                if r["status"] != "done":
                    continue
                theta, v_imp = _point(float(r["x"]), float(r["vinf"]))
                key = (kind, float(r["mass_ratio"]), int(r["particles"]), theta, v_imp)
                if key in rows:
                    raise ValueError(f"{folder}: the run at θ = {theta}°, V_i = {v_imp} v_esc is given twice")
                rows[key] = {"kind": kind, "mass_ratio": r["mass_ratio"], "particles": r["particles"],
                             "angle": f"{theta:g}", "v_imp": f"{v_imp:g}",
                             **{k: r[k] for k in RUN_COLUMNS[5:]}}
    out.mkdir(parents=True, exist_ok=True)
    path = out / "runs.csv"
    with open(path, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=RUN_COLUMNS, lineterminator="\n")
        w.writeheader()
        for key in sorted(rows):
            w.writerow(rows[key])
    return path


def read_runs(path: Path) -> list[dict]:
    with open(path, newline="") as f:
        return [{**r, "mass_ratio": float(r["mass_ratio"]), "particles": int(r["particles"]), "angle": float(r["angle"]),
                 "v_imp": float(r["v_imp"]), "M_m": float(r["M_m"])} for r in csv.DictReader(f)]


def bracket(points: list[tuple[float, bool]]) -> tuple[float | None, float | None]:
    """(last merging V_i, first V_i that does not merge) on a line of (V_i, merges) points: the
    slowest run that does not merge and the run before it.  (None, v) when even the slowest run
    does not merge, (v, None) when every run merges."""
    below = None
    for v, merges in sorted(points):
        if not merges:
            return below, v
        below = v
    return below, None


def _bracket_text(lo: float | None, hi: float | None) -> str:
    if lo is None:
        return f"< {hi:g}"
    if hi is None:
        return f"> {lo:g}"
    return f"{lo:g} – {hi:g}"


def render(folder: Path) -> str:
    """docs/gki2012.md from ``folder``/runs.csv."""
    runs = read_runs(folder / "runs.csv")
    lines = defaultdict(list)
    for r in runs:
        lines[(r["kind"], r["mass_ratio"], r["particles"])].append(r)
    out = ["# GKI2012's plane: the end of merging by impact angle and speed", "",
           "Generated by `python scripts/gki2012.py render` from docs/gki2012/runs.csv (issue 38; module",
           "`protoimpact.reproduction.gki2012`).  Each run is a `protoimpact sweep --angle … --v-imp …` run",
           "to 14.3 t_P, analysed as every run is (docs/analysis.md).  Each cell is the run's phase (I merging,",
           "II multiple impact, III disruption escaping, IV trapping, V passing, ? undetermined) and in brackets",
           "the merging fraction M_m/M_i.  v_cr is bracketed between the fastest run that merges (every slower",
           "one merging too) and the next, by Table 1's outcome (phases I and II merge; an undetermined run",
           "does not count as merging) and by the majority rule",
           f"(M_m > {MAJORITY:g} M_i), beside GKI2012's eq. 16 (`scaling_laws.gki_critical_velocity`;",
           "† outside the mass ratios it was fitted to).", ""]
    for (kind, q, n), rs in sorted(lines.items()):
        speeds = sorted({r["v_imp"] for r in rs})
        angles = sorted({r["angle"] for r in rs})
        at = {(r["angle"], r["v_imp"]): r for r in rs}
        n_t = int(round(n / (1.0 + q)))
        out += [f"## {kind}, M_i/M_t = {q:g}, N = {n:,} (N_t = {n_t:,})", "",
                "| θ | " + " | ".join(f"V_i = {v:g}" for v in speeds) + " |",
                "|---|" + "---|" * len(speeds)]
        for a in angles:
            cells = [f"{PHASE_OF_STATE[at[a, v]['outcome']]} ({at[a, v]['M_m']:.2f})" if (a, v) in at
                     else "—" for v in speeds]
            out.append(f"| {a:g}° | " + " | ".join(cells) + " |")
        dagger = "" if gki_fitted(q) else " †"
        out += ["", "| θ | GKI2012 eq. 16 | v_cr, Table 1 | v_cr, majority |", "|---|---|---|---|"]
        for a in angles:
            line = [r for r in rs if r["angle"] == a]
            table1 = bracket([(r["v_imp"], KIND_OF_STATE[r["outcome"]] == "merging") for r in line])
            majority = bracket([(r["v_imp"], r["M_m"] > MAJORITY) for r in line])
            gki = gki_critical_velocity(q, math.sin(math.radians(a)))
            out.append(f"| {a:g}° | {gki:.3f}{dagger} | {_bracket_text(*table1)} | {_bracket_text(*majority)} |")
        wall = sum(float(r["wall_time_s"]) for r in rs)
        out += ["", f"{len(rs)} runs, {wall / 3600:.1f} h of wall time in all (2 cores, shared with other work as they ran).", ""]
    return "\n".join(out)
