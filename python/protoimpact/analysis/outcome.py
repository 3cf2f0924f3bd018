"""The outcome state of a run from its final analysis (SPEC §7; the paper's five states).

The paper names the states by what happens (Sec. 3.3, Fig. 8) but gives no rule.  Ours, applied in
this order to the final snapshot, with every threshold a parameter (fractions of M_i):

0. **not yet collided** — the largest aggregate holds ≥ ``intact`` (0.9) of M_i, is out of contact
   with the central body (farther than R_c + R_a), moves towards it, and is on an orbit with
   e ≥ ``approach_e`` (0.99): the impactor, whole, is still on its first approach, on the
   encounter's parabola (e = 1) or hyperbola (e > 1).  An impactor trapped by an earlier passage
   has lost orbital energy (e = 0.946 for the paper's trapped aggregate at x = 1.75) and falls back
   on an ellipse.  Not a phase: the snapshot is from before the collision (a t_end too short).
1. **passing** — the largest aggregate escapes and holds ≥ ``intact`` (0.9) of M_i: the impactor
   passed by essentially whole (phase V).
2. **trapping** — the largest aggregate is bounded and holds ≥ ``major`` (0.5) of M_i (phase IV).
3. **disruption escaping** — the largest aggregate escapes with ≥ ``reimpact`` (0.1) of M_i (but
   is not intact), or the escaping aggregates hold ≥ ``major`` of M_i: tidal disruption, a large
   part of the impactor leaves (phase III).  (A few escaping crumbs do not make a disruption.)
4. **multiple impact** — aggregates on merging orbits hold ≥ ``reimpact`` (0.1) of M_i, or the
   largest aggregate is bounded with a mass between ``reimpact`` and ``major`` of M_i: the impactor
   survived the first contact as a large aggregate that falls back or stays erratically bound
   (phase II).  Crumbs below ``reimpact`` decide no state.
5. **merging** — otherwise, when the central body and merging aggregates hold ≥ ``major`` of M_i
   (phase I).
6. otherwise **undetermined** (reported, never forced into a class).

Each state is one of the paper's phases along x (Fig. 8, SPEC §7): :data:`PHASE_OF_STATE`, and
:func:`phase_spans` gives the x ranges of a sweep's phases.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

__all__ = ["OutcomeRules", "outcome_state", "STATES", "PHASE_OF_STATE", "NOT_COLLIDED", "phase_spans", "KIND_OF_STATE",
           "merging_boundary"]

#: the state of a snapshot taken before the collision (rule 0): it says nothing about a phase
NOT_COLLIDED = "not yet collided"
STATES = ("merging", "multiple impact", "disruption escaping", "trapping", "passing", "undetermined", NOT_COLLIDED)

#: outcome state → the paper's phase (Fig. 8; SPEC §7: I merging, II multiple impact, III
#: disruption escaping, IV trapping, V passing); "–": no phase, the run ended before the collision
PHASE_OF_STATE = {"merging": "I", "multiple impact": "II", "disruption escaping": "III", "trapping": "IV",
                  "passing": "V", "undetermined": "?", NOT_COLLIDED: "–"}

#: outcome state → what happened to the impactor, in the terms of the published scaling laws
#: (GKI2012's merging or hit-and-run): it joined the target (phases I, II), it left (III, V), or it
#: stays bound in orbit (IV); None where the run says nothing (undetermined, not yet collided)
KIND_OF_STATE = {"merging": "merging", "multiple impact": "merging", "disruption escaping": "escaping",
                 "passing": "escaping", "trapping": "bounded", "undetermined": None, NOT_COLLIDED: None}


@dataclass(frozen=True)
class OutcomeRules:
    """Thresholds of the outcome rules (module docstring): fractions of M_i, and the smallest
    eccentricity of an impactor still on its first approach (dimensionless)."""

    intact: float = 0.9
    major: float = 0.5
    reimpact: float = 0.1
    approach_e: float = 0.99

    def __post_init__(self) -> None:
        for name in ("intact", "major", "reimpact", "approach_e"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, (int, float)) or not 0 < value <= 1:
                raise ValueError(f"outcome rule {name} must be in (0, 1], got {value!r}")


def outcome_state(result: dict[str, Any], rules: OutcomeRules = OutcomeRules()) -> str:
    """The state of an analysis result (the dict of :func:`protoimpact.analysis.analyze`)."""
    largest = result.get("largest")
    red = result["redistribution"]
    m_i = result["impactor_mass"]
    merging_aggregates = sum(a["mass_impactor"] for a in result["aggregates"] if a["class"] == "merging")
    if largest is not None:
        whole = result["aggregates"][largest["index"] - 1]
        if (largest["mass"] >= rules.intact and not whole["moving_away"] and whole["e"] >= rules.approach_e
                and whole["distance"] > result["central"]["radius"] + whole["radius"]):
            return NOT_COLLIDED
        if largest["class"] == "escaping" and largest["mass"] >= rules.intact:
            return "passing"
        if largest["class"] == "bounded" and largest["mass"] >= rules.major:
            return "trapping"
        if largest["class"] == "escaping" and largest["mass"] >= rules.reimpact:
            return "disruption escaping"
    if red["M_e"] >= rules.major:
        return "disruption escaping"
    if m_i > 0 and merging_aggregates / m_i >= rules.reimpact:
        return "multiple impact"
    if largest is not None and largest["class"] == "bounded" and largest["mass"] >= rules.reimpact:
        return "multiple impact"
    if red["M_m"] >= rules.major:
        return "merging"
    return "undetermined"


def phase_spans(x: Sequence[float], states: Sequence[str]) -> list[tuple[float, float, str]]:
    """Contiguous x ranges (from, to, phase) of one phase along a sweep, each boundary halfway
    between the neighbouring runs of different phase."""
    order = sorted(range(len(x)), key=lambda i: x[i])
    xs = [float(x[i]) for i in order]
    phases = [PHASE_OF_STATE.get(states[i], "?") for i in order]
    spans = []
    start = xs[0] if xs else 0.0
    for k in range(1, len(xs)):
        if phases[k] != phases[k - 1]:
            mid = 0.5 * (xs[k - 1] + xs[k])
            spans.append((start, mid, phases[k - 1]))
            start = mid
    if xs:
        spans.append((start, xs[-1], phases[-1]))
    return spans


def merging_boundary(x: Sequence[float], states: Sequence[str]) -> dict[str, Any] | None:
    """Where merging ends along a line: between the last run whose impactor merged (I, II) before the
    first run whose impactor escaped (III, V), and that run — {"between", "x", "uncertainty"} (half the
    gap) — or None when the line has no merging run followed by an escaping one.  Runs with no kind
    (undetermined, not yet collided) are skipped; a trapped run (IV) between them widens the gap."""
    runs = sorted((float(a), KIND_OF_STATE.get(s)) for a, s in zip(x, states))
    runs = [(a, k) for a, k in runs if k is not None]
    first_escape = next((k for k, (_, kind) in enumerate(runs) if kind == "escaping"), None)
    if first_escape is None:
        return None
    merged = [a for a, kind in runs[:first_escape] if kind == "merging"]
    if not merged:
        return None
    lo, hi = merged[-1], runs[first_escape][0]
    return {"between": [lo, hi], "x": 0.5 * (lo + hi), "uncertainty": 0.5 * (hi - lo)}
