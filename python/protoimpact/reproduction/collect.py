"""Collecting the reproduction's results: from the sweep folders that exist to the small result
files of ``docs/reproduction/`` (JSON, CSV, figures) that are committed, where snapshots are not.

A run whose folder is not here (a fresh checkout: the sweep adopted it from the committed
summary) keeps the record committed for it; every snapshot of the Table 2 runs and of the
resolution runs is analysed, so that the time of analysis can be discussed.  The catalogues are
read through :class:`protoimpact.sweep.catalog.Catalog`, read-only (a sweep may be running).
"""

from __future__ import annotations

import csv
import io
import json
import shutil
from collections.abc import Callable
from pathlib import Path

from .. import units
from ..analysis import analyze_file
from ..config import from_dict, load_config
from ..files import write_text_atomic
from ..paper import TABLE_2
from ..run import RunFolder, snapshot_times
from ..sweep.catalog import Catalog

__all__ = ["collect_cases", "collect_sweep", "collect_time_sensitivity", "collect_resolution",
           "collect_resolution_series", "collect_seed_ensemble", "collect_current_engine", "EARLIER_ANALYSIS_TP",
           "SERIES_COLUMNS", "ENSEMBLE_COLUMNS", "CURRENT_CASES", "CURRENT_SEEDS"]


def _catalogue_rows(sweep: Path, status: str | None = None) -> list[dict]:
    """The runs of a sweep's catalogue, read-only (the sweep may be running), by N and x."""
    catalog = Catalog(sweep / "catalog.sqlite", readonly=True)
    try:
        rows = [dict(r) for r in catalog.rows(status)]
    finally:
        catalog.close()
    return sorted(rows, key=lambda r: (r["particles"], r["x"]))


def _done_runs(sweep: Path, with_folder: bool = True) -> list[dict]:
    """The finished runs of a sweep; with ``with_folder``, only those whose run folder is here
    (a run adopted from a committed summary, ``protoimpact sweep --adopt``, has none)."""
    return [r for r in _catalogue_rows(sweep, "done") if not with_folder or (sweep / "runs" / r["folder"]).is_dir()]


def _key(row: dict, columns: tuple[str, ...]) -> tuple[float, ...]:
    return tuple(float(row[c]) for c in columns)


def _committed_csv(results: Path, name: str, key_columns: tuple[str, ...]) -> dict[tuple, dict]:
    """The rows of a committed result CSV by key: the records of runs whose folders are not here
    are kept, those analysed again replace theirs."""
    path = results / name
    if not path.exists():
        return {}
    with open(path, newline="") as f:
        return {_key(r, key_columns): r for r in csv.DictReader(f)}


def _write_csv(results: Path, name: str, columns: list[str], rows: dict[tuple, dict]) -> None:
    buf = io.StringIO()
    w = csv.DictWriter(buf, fieldnames=columns, lineterminator="\n")
    w.writeheader()
    for k in sorted(rows):
        w.writerow({c: rows[k][c] for c in columns})
    write_text_atomic(results / name, buf.getvalue())


def _case_record(analysis: dict) -> dict:
    return {
        "central": {k: analysis["central"][k] for k in ("n", "n_t", "n_i")},
        "aggregates": [{k: a[k] for k in ("index", "n", "n_t", "n_i", "a", "e", "class")}
                       for a in analysis["aggregates"][:12]],
        "n_aggregates": len(analysis["aggregates"]), "isolated": analysis["isolated"],
        "redistribution": {k: analysis["redistribution"][k] for k in ("M_m", "M_b", "M_e", "M_iso", "L_m", "L_b",
                                                                        "L_e")},
        "outcome": analysis["outcome"], "time_tP": analysis["time"] / units.T_P,
    }


def collect_cases(results: Path, sweep: Path, name: str, time_series: bool) -> None:
    """The Table 2 cases of a sweep → ``results``/<name>.json; with ``time_series`` every
    snapshot is analysed too (the state of each case at 0, 1, …, 14.3 t_P)."""
    path = results / f"{name}.json"
    cases = json.loads(path.read_text()) if path.exists() else {}  # kept for runs whose folder is not here
    for row in _done_runs(sweep):
        if not any(abs(row["x"] - x) < 1e-9 for x in TABLE_2) or row["particles"] != 21_200:
            continue
        run = sweep / "runs" / row["folder"]
        case = _case_record(json.loads((run / "analysis.json").read_text()))
        case.update(x=row["x"], particles=row["particles"], count=json.loads(row["config"])["count"],
                    wall_time_s=row["wall_time_s"], steps=row["steps"])
        if time_series:
            case["series"] = []
            for snap in sorted((run / "snapshots").glob("snapshot_*.hdf5")):
                rec = _case_record(analyze_file(snap))
                rec["aggregates"] = rec["aggregates"][:3]
                case["series"].append(rec)
        cases[f"{row['x']:.2f}"] = case
    write_text_atomic(path, json.dumps(dict(sorted(cases.items(), key=lambda kv: float(kv[0]))), indent=1) + "\n")


def collect_sweep(results: Path, sweep: Path) -> None:
    """The sweep's summary, results and figures (its report, built first) → ``results``."""
    shutil.copy(sweep / "summary.csv", results / "sweep.csv")
    shutil.copy(sweep / "results.json", results / "sweep-results.json")
    figs = results / "figures"
    figs.mkdir(exist_ok=True)
    for png in (sweep / "figures").glob("*.png"):
        shutil.copy(png, figs / png.name)


EARLIER_ANALYSIS_TP = 12.0  # the second time of analysis for the sweep (the paper's is 14.3 t_P)


def collect_time_sensitivity(results: Path, sweep: Path) -> None:
    """Every finished sweep run analysed again at EARLIER_ANALYSIS_TP (its snapshot there) →
    ``results``/sweep-t12.csv: how much the outcomes, Figs. 8-10 and Table 3 depend on the time of
    analysis."""
    columns = ["x", "time_tP", "outcome", "M_m", "M_b", "M_e", "M_iso"]
    rows = _committed_csv(results, "sweep-t12.csv", ("x",))
    for row in _done_runs(sweep):
        times = snapshot_times(from_dict(json.loads(row["config"]), "sweep run"))
        if EARLIER_ANALYSIS_TP not in times:
            continue
        a = analyze_file(RunFolder(sweep / "runs" / row["folder"]).snapshot(times.index(EARLIER_ANALYSIS_TP)))
        r = a["redistribution"]
        rows[_key(row, ("x",))] = dict(zip(columns, [row["x"], round(a["time"] / units.T_P, 6), a["outcome"]]
                                     + [r[k] for k in ("M_m", "M_b", "M_e", "M_iso")]))
    _write_csv(results, "sweep-t12.csv", columns, rows)


def collect_resolution(results: Path, sweeps: list[Path]) -> None:
    """One sweep folder per particle number (N is a run option, not a grid axis):
    protoimpact sweep --x 0.5 --particles N --out sweeps/resolution-N."""
    columns = ["particles", "x", "outcome", "M_m", "M_b", "M_e", "M_iso", "L_m", "L_b", "L_e", "largest_mass"]
    rows = _committed_csv(results, "resolution.csv", ("particles", "x"))
    for sweep in sweeps:
        for r in _done_runs(sweep, with_folder=False):  # the catalogue holds these results
            rows[_key(r, ("particles", "x"))] = r
    if rows:
        _write_csv(results, "resolution.csv", columns, rows)


SERIES_COLUMNS = ["particles", "x", "time_tP", "status", "outcome", "M_m", "M_b", "M_e", "M_iso", "L_m", "L_b", "L_e"]
SERIES_KEY = ("particles", "x", "time_tP")


def collect_resolution_series(results: Path, sweeps: list[Path], reanalyze: bool = False,
                              log: Callable[[str], None] = print) -> None:
    """Every snapshot of the resolution runs analysed → ``results``/resolution-series.csv:
    the three resolutions compared at equal times, including a run still in progress (the
    212,000-particle one runs over several checkouts; its earlier snapshots keep the rows
    committed for them).  A snapshot already in the file is not analysed again unless
    ``reanalyze``; one that cannot be read is reported (``log``) and skipped."""
    rows = _committed_csv(results, "resolution-series.csv", SERIES_KEY)
    for sweep in sweeps:
        for row in _catalogue_rows(sweep):  # the sweep's current runs only
            status = row["status"]
            folder = RunFolder(sweep / "runs" / row["folder"])
            if not folder.config.is_file():
                continue  # adopted from a committed summary: no snapshots here
            config = load_config(folder.config)
            run_key = (float(config.particles), float(config.x))
            for key in rows:  # the status is the run's: also on rows whose snapshots are gone
                if key[:2] == run_key:
                    rows[key]["status"] = status
            times = snapshot_times(config)
            for snap in folder.snapshot_files():
                key = (*run_key, round(times[int(snap.stem.split("_")[1])], 4))
                if key in rows and not reanalyze:
                    continue
                try:
                    a = analyze_file(snap)
                except Exception as exc:  # a damaged snapshot must not stop the document
                    log(f"skipped {snap}: {exc}")
                    continue
                r = a["redistribution"]
                rows[key] = {"particles": config.particles, "x": config.x, "time_tP": key[2], "status": status,
                             "outcome": a["outcome"], **{k: r[k] for k in SERIES_COLUMNS[5:]}}
    if rows:
        _write_csv(results, "resolution-series.csv", SERIES_COLUMNS, rows)


ENSEMBLE_COLUMNS = ["particles", "x", "seed", "outcome", "M_m", "M_b", "M_e", "M_iso", "L_m"]


def collect_seed_ensemble(results: Path, sweeps: list[Path], name: str = "seed-ensemble.csv") -> None:
    """The x = 0.5 runs with other orientations of the body lattices (``--seed``; one sweep
    folder per seed: protoimpact sweep --x 0.5 --particles N --seed S --out sweeps/seed-N-sS)
    and the resolution runs (seed 0) → ``results``/seed-ensemble.csv: the scatter of one
    resolution's result, against which the resolutions' differences are measured."""
    rows = _committed_csv(results, name, ("particles", "x", "seed"))
    for sweep in sweeps:
        for r in _done_runs(sweep, with_folder=False):
            rec = {**r, "seed": json.loads(r["config"])["seed"]}
            rows[_key(rec, ("particles", "x", "seed"))] = rec
    if rows:
        _write_csv(results, name, ENSEMBLE_COLUMNS, rows)


#: The Table 2 cases and the x = 0.5 lattice orientations run again with the engine of this
#: version (docs/engine.md: gravity steps, the Courant factor), against those of 0.1.0.
CURRENT_CASES, CURRENT_SEEDS = "table2-v0.2.json", "seed-ensemble-v0.2.csv"


def collect_current_engine(results: Path, cases: Path, seeds: list[Path]) -> None:
    """The Table 2 cases (and x = 0.5) of the sweep ``cases`` and the x = 0.5 runs of ``seeds``,
    made with the current engine → ``results``/CURRENT_CASES, CURRENT_SEEDS; the run
    configuration they share (its Courant factor) goes with the cases."""
    path = results / CURRENT_CASES
    done = [r for r in _done_runs(cases) if r["particles"] == 21_200]
    record = json.loads(path.read_text()) if path.exists() else {"cases": {}}
    for row in done:
        case = _case_record(json.loads((cases / "runs" / row["folder"] / "analysis.json").read_text()))
        config = json.loads(row["config"])
        case.update(x=row["x"], wall_time_s=row["wall_time_s"], steps=row["steps"])
        record["cases"][f"{row['x']:.2f}"] = case
        record["config"] = {k: config[k] for k in ("courant", "far_ratio", "far_tolerance", "count", "n_sph", "theta")}
    record["cases"] = dict(sorted(record["cases"].items(), key=lambda kv: float(kv[0])))
    write_text_atomic(path, json.dumps(record, indent=1) + "\n")
    collect_seed_ensemble(results, [cases, *seeds], CURRENT_SEEDS)
