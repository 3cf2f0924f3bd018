"""protoimpact.reproduction: the computations behind docs/reproduction.md — the paper's census,
its statements tested on our runs, what Table 3 implies, the resolution series and the seed
ensemble — and the collection of results from sweep catalogues."""

from __future__ import annotations

import csv

import pytest

from protoimpact import reproduction
from protoimpact.config import RunConfig, dump_toml
from protoimpact.reproduction.collect import collect_resolution, collect_seed_ensemble
from protoimpact.sweep.catalog import Catalog, CatalogError


def _catalogue(sweep, runs):
    """A sweep folder whose catalogue holds ``runs``: (config, folder, summary or None for pending)."""
    sweep.mkdir(parents=True, exist_ok=True)
    catalog = Catalog(sweep / "catalog.sqlite")
    for config, folder, summary in runs:
        catalog.add(config, folder)
        if summary is not None:
            catalog.mark_done(config.digest(), summary)
    catalog.close()


def test_paper_census_from_table_2():
    # x = 0.7: 523 impactor particles in the central body + two merging aggregates (674, 2)
    c = reproduction.paper_census(0.70)
    assert c["M_m"] == pytest.approx(1199 / 1200) and c["M_b"] == 0 and c["M_e"] == 0
    assert c["M_iso"] == pytest.approx(1 / 1200)
    # x = 0.6: 964 merged; bounded 30 + 15; escaping 6 + 4 + 2 + 2; the rest isolated
    c = reproduction.paper_census(0.60)
    assert (c["M_m"], c["M_b"], c["M_e"]) == pytest.approx((964 / 1200, 45 / 1200, 14 / 1200))
    assert sum(c.values()) == pytest.approx(1.0)


def test_paper_statements_are_tested_on_the_runs_they_name():
    def row(x, outcome, **values):
        base = dict(M_m=0.0, M_b=0.0, M_e=0.0, L_m=0.0, L_b=0.0, L_e=0.0, largest_mass=0.0, largest_L_orb=0.0,
                    largest_l_spec=0.0)
        return {"x": str(x), "status": "done", "outcome": outcome, **{k: str(v) for k, v in {**base, **values}.items()}}

    rows = [row(0.5, "merging", M_m=0.9, L_m=0.55),  # below 60 % of L_ini in phase I: the statement fails
            row(0.7, "merging", M_m=0.7, L_m=0.5),  # outside the paper's x < 0.65: not counted for phase I
            row(1.2, "disruption escaping", M_m=0.3, L_m=0.15, M_e=0.6, L_e=0.8, largest_mass=0.6,
                largest_l_spec=1.3),
            row(1.7, "trapping", M_b=0.99, L_b=0.98, largest_mass=0.99, largest_l_spec=1.0),
            row(0.75, "trapping", M_b=0.6, L_b=0.67, largest_mass=0.6)]  # in II's range: not phase IV
    lines = reproduction.paper_statements(rows, f_m=(1.1, 0.97), f1_mb=2.89)
    table = {line.split(" | ")[0].lstrip("| "): line for line in lines if line.startswith("| ")}

    def verdict(prefix):
        line = next(v for k, v in table.items() if k.startswith(prefix))
        return line, line.rsplit(" | ", 1)[1].rstrip(" |")

    line, ok = verdict('I: "the central body receives')
    assert "lowest 0.550 (x = 0.5); holds in 0 of 1" in line and "x < 0.65 (1 run)" in line and ok == "**no**"
    assert verdict('III: "less than 20%')[1] == "yes"
    line, ok = verdict('IV: "almost all')
    assert "x > 1.5 (1 run)" in line and "lowest 0.980 (x = 1.7)" in line and ok == "yes"
    assert "0.65 ≤ x < 1 (2 runs)" in verdict('II: "a large amount')[0]
    assert verdict("V: almost all")[1] == "—"  # no passing run yet
    assert verdict("Fig. 10c")[1] == "yes"  # median 1.3 against 1.0
    assert verdict("Sec. 3.4: for M = M_m + M_b")[1] == "yes"  # √2.89 = 1.7
    assert verdict('Sec. 3.4: for M = M_m "both')[1] == "yes"


def test_implied_iv_v_boundary_inverts_table_3():
    # m = 1 up to the last trapping run at x = 1: f₁ = f₂ = 1 there; the paper's 2.98 and 1.54 then
    # need m = 1 out to √(1 + 1.98) and to 1 + 0.54
    rows = [{"x": x, "status": "done", "outcome": o, "M_m": "1.0", "M_b": "0.0"}
            for x, o in (("0.5", "merging"), ("1.0", "trapping"))]
    rows.append({"x": "2.5", "status": "done", "outcome": "passing", "M_m": "0.0", "M_b": "0.0"})
    text = " ".join(reproduction.implied_iv_v_boundary(rows))
    assert f"out to x = {(1 + 1.98) ** 0.5:.3f}" in text and "out to x = 1.540" in text


def test_resolution_series_compares_equal_times_and_shows_a_run_in_progress(tmp_path):
    rows = ["particles,x,time_tP,status,outcome,M_m,M_b,M_e,M_iso,L_m,L_b,L_e",
            "21200,0.5,1.0,done,passing,0.0,0,0,0,0.0,0,0", "21200,0.5,2.0,done,merging,0.9,0,0,0.1,0.8,0,0",
            "21200,0.7,3.0,done,merging,0.9,0,0,0.1,0.8,0,0",  # another x: not the study's
            "212000,0.5,1.0,running,passing,0.0,0,0,0,0.0,0,0"]
    (tmp_path / "resolution-series.csv").write_text("\n".join(rows) + "\n")
    lines, reached = reproduction.resolution_series(tmp_path)
    assert reached == {21200: (2.0, "done"), 212000: (1.0, "running")}
    assert "| 2 | 0.900 | 0.800 |  |  |" in lines  # the larger run has not got there yet
    assert any(line.startswith("| t [t_P] | M_m 21,200 | L_m 21,200 | M_m 212,000") for line in lines)
    assert any(line.startswith("| t [t_P] | M_b 21,200 | isolated 21,200 | M_b 212,000") for line in lines)
    assert "| 2 | 0.000 | 0.100 |  |  |" in lines  # bounded and isolated, the same times
    text = reproduction.render(tmp_path)
    assert "| 212,000 | running at 1 t_P (the series below)" in text


def test_resolution_series_takes_the_runs_status_also_where_its_snapshots_are_gone(tmp_path):
    """A run resumed over several checkouts keeps the rows of snapshots deleted since; when it
    finishes, those rows must say so too (they said "running" before this was fixed)."""
    results = tmp_path / "results"
    results.mkdir()
    (results / "resolution-series.csv").write_text(
        "particles,x,time_tP,status,outcome,M_m,M_b,M_e,M_iso,L_m,L_b,L_e\n"
        "2120,0.5,1.0,running,passing,0.0,0,0,0,0.0,0,0\n"
        "21200,0.5,1.0,running,passing,0.0,0,0,0,0.0,0,0\n")  # another run, not in this sweep
    sweep = tmp_path / "sweep"
    config = RunConfig(x=0.5, particles=2120)
    _catalogue(sweep, [(config, "x0.5", {"outcome": "merging"})])
    run = sweep / "runs" / "x0.5"
    (run / "snapshots").mkdir(parents=True)  # no snapshot left
    (run / "config.toml").write_text(dump_toml(config))
    reproduction.collect_resolution_series(results, [sweep])
    statuses = [line.split(",")[3] for line in (results / "resolution-series.csv").read_text().splitlines()[1:]]
    assert statuses == ["done", "running"]


def test_seed_ensemble_gives_the_scatter_of_one_resolution(tmp_path):
    rows = ["particles,x,seed,outcome,M_m,M_b,M_e,M_iso,L_m",
            "2120,0.5,0,merging,0.90,0,0,0.10,0.85", "2120,0.5,1,merging,0.80,0,0,0.20,0.75",
            "21200,0.5,0,merging,0.88,0,0,0.12,0.83"]  # one orientation: no scatter to give
    (tmp_path / "seed-ensemble.csv").write_text("\n".join(rows) + "\n")
    text = "\n".join(reproduction.seed_ensemble(tmp_path))
    # mean 0.85, sample standard deviation 0.0707
    assert "2,120 particles, the body lattices in 2 orientations (`--seed` 0, 1): M_m = 0.850 ± 0.071" in text
    assert "L_m = 0.800 ± 0.071 (range 0.750–0.850)" in text
    assert "21,200" not in text


def test_resolution_and_seed_ensemble_are_collected_from_the_catalogues(tmp_path):
    """The results of done runs come from the sweeps' catalogues (their folders need not be here);
    a pending run is left out, a committed row of a run not in these sweeps is kept."""
    results = tmp_path / "results"
    results.mkdir()
    (results / "seed-ensemble.csv").write_text("particles,x,seed,outcome,M_m,M_b,M_e,M_iso,L_m\n"
                                               "21200,0.5,0,merging,0.88,0,0,0.12,0.83\n")
    result = dict(outcome="merging", M_m=0.9, M_b=0.0, M_e=0.0, M_iso=0.1, L_m=0.8, L_b=0.0, L_e=0.0, largest_mass=0.0)
    runs = []
    for seed in (0, 1):
        config = RunConfig(x=0.5, particles=2120, seed=seed)
        sweep = tmp_path / f"seed-{seed}"
        _catalogue(sweep, [(config, "x0.5", {**result, "M_m": 0.9 - 0.1 * seed}),
                           (RunConfig(x=0.7, particles=2120, seed=seed), "x0.7", None)])
        runs.append(sweep)
    collect_seed_ensemble(results, runs)
    collect_resolution(results, runs[:1])
    rows = list(csv.DictReader((results / "seed-ensemble.csv").open()))
    assert [(r["particles"], r["seed"], r["M_m"]) for r in rows] == [("2120", "0", "0.9"), ("2120", "1", "0.8"),
                                                                     ("21200", "0", "0.88")]
    resolution = list(csv.DictReader((results / "resolution.csv").open()))
    assert [(r["particles"], r["x"], r["outcome"], r["M_m"]) for r in resolution] == [("2120", "0.5", "merging", "0.9")]


def test_catalogues_are_read_without_a_change(tmp_path):
    sweep = tmp_path / "sweep"
    _catalogue(sweep, [(RunConfig(x=0.5, particles=2120), "x0.5", None)])
    before = (sweep / "catalog.sqlite").read_bytes()
    reader = Catalog(sweep / "catalog.sqlite", readonly=True)
    assert [r["status"] for r in reader.rows()] == ["pending"]
    with pytest.raises(Exception, match="readonly"):
        reader.db.execute("UPDATE runs SET status = 'done'")
    reader.close()
    assert (sweep / "catalog.sqlite").read_bytes() == before
    with pytest.raises(CatalogError, match="not a usable sweep catalogue"):
        Catalog(tmp_path / "none.sqlite", readonly=True)


def test_table_2_cases_are_collected_from_their_run_folders(tmp_path):
    """The runs of Table 2's x at 21,200 particles give their case records (from analysis.json);
    other x and other particle numbers are left out; a case committed earlier is kept."""
    import json

    from protoimpact import units
    from protoimpact.reproduction.collect import collect_cases

    results = tmp_path / "results"
    results.mkdir()
    (results / "cases.json").write_text(json.dumps({"2.50": {"x": 2.5, "kept": True}}))
    analysis = {"central": {"n": 20498, "n_t": 19975, "n_i": 523, "mass": 1.0},
                "aggregates": [{"index": 1, "n": 699, "n_t": 25, "n_i": 674, "a": 6.3, "e": 0.783, "class": "merging"}],
                "isolated": {"n": 3}, "outcome": "multiple impact", "time": 14.3 * units.T_P,
                "redistribution": dict(M_m=0.99, M_b=0.0, M_e=0.0, M_iso=0.01, L_m=0.9, L_b=0.0, L_e=0.0)}
    sweep = tmp_path / "sweep"
    runs = [(RunConfig(x=x, particles=n), f"x{x}-N{n}", {"outcome": "merging"}) for x, n in
            ((0.7, 21_200), (0.8, 21_200), (0.7, 2120))]
    _catalogue(sweep, runs)
    for _, folder, _ in runs:
        (sweep / "runs" / folder).mkdir(parents=True)
        (sweep / "runs" / folder / "analysis.json").write_text(json.dumps(analysis))
    collect_cases(results, sweep, "cases", time_series=False)
    cases = json.loads((results / "cases.json").read_text())
    assert sorted(cases) == ["0.70", "2.50"] and cases["2.50"]["kept"]
    case = cases["0.70"]
    assert (case["x"], case["particles"], case["count"], case["n_aggregates"]) == (0.7, 21_200, "2h", 1)
    assert case["central"] == {"n": 20498, "n_t": 19975, "n_i": 523} and case["time_tP"] == pytest.approx(14.3)


def test_the_current_engine_is_set_beside_0_1_0(tmp_path):
    """The Table 2 cases run again with this version's engine (a sweep with its Courant factor)
    are collected from their run folders and shown beside 0.1.0's records, case by case, with
    the change of each fraction and the run setting they share."""
    import json

    from protoimpact.reproduction.collect import collect_current_engine

    results = tmp_path / "results"
    results.mkdir()
    old = {"redistribution": dict(M_m=0.80, M_b=0.04, M_e=0.03, M_iso=0.13, L_m=0.7, L_b=0.0, L_e=0.0),
           "outcome": "merging", "aggregates": [{"n": 28, "class": "bounded"}], "steps": 13_801, "wall_time_s": 953.0}
    (results / "table2.json").write_text(json.dumps({"0.60": old}))
    sweep = tmp_path / "cases"
    config = RunConfig(x=0.6, particles=21_200, courant=0.45)
    summary = dict(outcome="merging", M_m=0.78, M_b=0.01, M_e=0.03, M_iso=0.18, L_m=0.7, L_b=0.0, L_e=0.0,
                   largest_mass=0.0, wall_time_s=240.0, steps=10_000)
    _catalogue(sweep, [(config, "x0.6", summary)])
    run = sweep / "runs" / "x0.6"
    run.mkdir(parents=True)
    analysis = {"central": {"n": 20_900, "n_t": 19_980, "n_i": 920}, "isolated": {"n": 216},
                "aggregates": [{"index": 1, "n": 10, "n_t": 2, "n_i": 8, "a": -40.0, "e": 1.2, "class": "escaping"}],
                "redistribution": {k: summary[k] for k in ("M_m", "M_b", "M_e", "M_iso", "L_m", "L_b", "L_e")},
                "outcome": "merging", "time": 89.85}
    (run / "analysis.json").write_text(json.dumps(analysis))
    collect_current_engine(results, sweep, [])
    record = json.loads((results / "table2-v0.2.json").read_text())
    assert record["config"]["courant"] == 0.45 and list(record["cases"]) == ["0.60"]
    text = "\n".join(reproduction.current_engine(results))
    assert "Courant factor C = 0.45, where 0.1.0 took 0.3" in text
    row = next(line for line in text.splitlines() if line.startswith("| 0.6 |"))
    assert "0.780 (-0.020)" in row and "0.010 (-0.030)" in row and "0.180 (+0.050)" in row
    assert "10 escaping (0.1.0: 28 bounded)" in row and "10,000 (13,801)" in row
    assert "Largest change of a fraction in the cases 0.1.0 ran: 0.050 of M_i" in text
