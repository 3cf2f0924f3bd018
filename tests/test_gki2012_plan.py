"""What remains of GKI2012's plane (protoimpact.reproduction.gki2012_plan): the bisections a bracket
needs, the runs a pair needs, a run's cost and the plan's rows."""

from __future__ import annotations

import pytest

from protoimpact.reproduction.gki2012 import line_brackets
from protoimpact.reproduction.gki2012_plan import bisections, pair_runs, plan, run_cost


def test_bisections_to_within_five_hundredths():
    # 1.125 – 1.1875 is 0.0625 wide: done; 3 – 3.35 needs 0.35 → 0.175 → 0.0875: two runs;
    # 4 – 5 needs four (1 → 0.5 → 0.25 → 0.125 → 0.0625); exactly 0.1 wide is done
    assert bisections((1.125, 1.1875)) == 0
    assert bisections((3.0, 3.35)) == 2
    assert bisections((4.0, 5.0)) == 4
    assert bisections((1.0, 1.1)) == 0
    # nothing merges at V_i = 1: no slower impact exists; nothing merges at 1.5: v_cr in 1 – 1.5, three runs
    assert bisections((None, 1.0)) == 0
    assert bisections((None, 1.5)) == 3
    # every run merges up to 3: one run at 6, then 3 wide → 1.5, 0.75, 0.375, 0.1875, 0.09375: five more
    assert bisections((3.0, None)) == 6


def test_runs_a_pair_needs():
    # not run: four starting speeds and two definitions' bisections of 0.5 (three each)
    assert pair_runs(set(), None) == 10
    # all starting speeds run; the two definitions share a bracket 0.5 wide: three runs, once
    both = {"Table 1": (1.5, 2.0), "majority": (1.5, 2.0)}
    assert pair_runs({1.0, 1.5, 2.0, 3.0}, both) == 3
    assert pair_runs({1.0, 1.5, 2.0, 3.0}, {"Table 1": (1.5, 2.0), "majority": (2.0, 3.0)}) == 3 + 4
    # one run at 1 that merges: the three starting speeds left, then a bracket 0.5 wide
    assert pair_runs({1.0}, {"Table 1": (1.0, None), "majority": (1.0, None)}) == 3 + 3


def _run(angle, v_imp, merges, particles=6600, wall=100.0, predicted=False, q=0.1):
    return {"kind": "k", "mass_ratio": q, "particles": particles, "angle": angle, "v_imp": v_imp,
            "outcome": "merging" if merges else "disruption escaping", "M_m": 0.9 if merges else 0.2,
            "xi_slr": None, "wall_time_s": wall, "far_prediction": predicted, "seed": 0, "t_end": 14.3}


def test_a_runs_cost_scales_as_n_to_the_four_thirds_from_the_kinds_runs():
    runs = [_run(45, 1, True, particles=1000, wall=10.0), _run(45, 2, True, particles=8000, wall=160.0)]
    # both runs give 10 s at 1,000 (160 s / 8^(4/3) = 160 / 16); at 27,000: 10 × 81
    assert run_cost(runs, 27_000) == pytest.approx(810.0)
    # a predicted run, where there is one, is the basis alone
    assert run_cost(runs + [_run(45, 3, False, particles=1000, wall=5.0, predicted=True)], 1000) == pytest.approx(5.0)


def test_plan_counts_pairs_done_and_what_is_left():
    # q = 0.1 at 45°: every starting speed, merging up to 1.125 of a bisection (done);
    # at 60°: nothing merges at 1 (done); the other three angles not run; the other mass ratios not run
    runs = [_run(45, v, v <= 1.125) for v in (1.0, 1.125, 1.1875, 1.5, 2.0, 3.0)]
    runs += [_run(60, v, False) for v in (1.0, 1.5, 2.0, 3.0)]
    rows = plan({("k", 0.1, 6600): runs}, line_brackets)
    q01 = next(r for r in rows if r["mass_ratio"] == 0.1)
    assert (q01["pairs_run"], q01["pairs_done"], q01["runs"]) == (2, 2, 30)
    # the hours: 30 runs of 100 s on two cores
    assert q01["hours"] == pytest.approx(30 * 100.0 / 2 / 3600)
    # q = 1: 50 runs of 12,000 particles, each (12,000/6,600)^(4/3) × 100 s
    q1 = next(r for r in rows if r["mass_ratio"] == 1.0)
    assert q1["runs"] == 50 and q1["hours"] == pytest.approx(50 * 100.0 * (12_000 / 6_600) ** (4 / 3) / 7200)
    # the resolution check: none of its four pairs run, two runs each at N = 22,000
    check = next(r for r in rows if r["mass_ratio"] is None)
    assert (check["pairs_run"], check["runs"], check["particles"]) == (0, 8, 22_000)
    # a line at N_t = 20,000 with a closed bracket counts as one pair of it
    fine = [_run(45, 1.125, True, particles=22_000), _run(45, 1.1875, False, particles=22_000)]
    check = next(r for r in plan({("k", 0.1, 6600): runs, ("k", 0.1, 22_000): fine}, line_brackets)
                 if r["mass_ratio"] is None)
    assert (check["pairs_run"], check["runs"]) == (1, 6)
    # a predicted run beside the brackets' runs sets the cost where given among every run
    faster = runs + [_run(45, 1.125, True, wall=50.0, predicted=True)]
    q01 = next(r for r in plan({("k", 0.1, 6600): runs}, line_brackets, faster) if r["mass_ratio"] == 0.1)
    assert q01["hours"] == pytest.approx(30 * 50.0 / 2 / 3600)
