"""Adopting the finished runs of another sweep from its summary.csv.

A sweep's results live in its catalogue; its run folders (snapshots, checkpoints) are large and
often do not travel — a sweep split over machines that share no disk, a folder lost with a
scratch file system, a catalogue rebuilt on a laptop from the summaries a cluster sent back.  A
summary row carries everything the report, the figures and Table 3 read (see
:data:`protoimpact.report.SUMMARY_COLUMNS`), so a sweep given ``--adopt summary.csv`` counts
those runs as done instead of running them again.

A row is adopted only when it is the same run: the folder name it records must be the one this
sweep gives the same (x, M_i/M_t, v_∞, γ), and that name ends in the digest of the full run
configuration, so a summary from a sweep with other run options (particles, t_end, …) is never
mixed in.  Adopted runs have no run folder here: re-analysis skips them (it needs snapshots).
"""

from __future__ import annotations

import csv
import math
import os
from collections.abc import Callable
from pathlib import Path
from typing import Any

from ..analysis.outcome import STATES
from .catalog import RESULT_COLUMNS, Catalog, CatalogError
from .plan import SweepSpec, config_for, run_folder_name

__all__ = ["adopt_summary"]

_MASS_COLUMNS = ("M_m", "M_b", "M_e", "M_iso")

_NEEDED = ("x", "mass_ratio", "vinf", "gamma", "particles", "status", "outcome", *RESULT_COLUMNS, "wall_time_s",
           "steps", "origin", "depth", "folder")


def _number(text: str, column: str, where: str) -> float | None:
    if text == "":
        return None
    try:
        value = float(text)
    except ValueError:
        raise CatalogError(f"{where}: column {column} holds {text!r}, not a number") from None
    if not math.isfinite(value):
        raise CatalogError(f"{where}: column {column} holds {text}, not a finite number")
    return value


def _read_rows(path: Path) -> list[dict[str, str]]:
    try:
        with open(path, newline="") as f:
            reader = csv.DictReader(f)
            missing = [c for c in _NEEDED if c not in (reader.fieldnames or [])]
            if missing:
                raise CatalogError(f"{path}: not a sweep summary (no column {', '.join(missing)})")
            return list(reader)
    except FileNotFoundError:
        raise CatalogError(f"{path}: no such summary file to adopt") from None
    except (UnicodeDecodeError, csv.Error) as exc:
        raise CatalogError(f"{path}: not a readable CSV summary ({exc})") from None


def adopt_summary(catalog: Catalog, spec: SweepSpec, path: str | os.PathLike,
                  say: Callable[[str], None] = lambda msg: None) -> int:
    """Marks done, with the recorded results, every finished run of the summary at ``path`` that
    is a run of ``spec`` not yet done in ``catalog``; returns how many."""
    path = Path(path)
    adopted = foreign = 0
    for line, row in enumerate(_read_rows(path), start=2):
        if row["status"] != "done":
            continue
        where = f"{path}, line {line}"
        x, q, v, g = (_number(row[c], c, where) for c in ("x", "mass_ratio", "vinf", "gamma"))
        if None in (x, q, v, g) or not row["outcome"]:
            raise CatalogError(f"{where}: a finished run without x, M_i/M_t, v_inf, gamma or outcome")
        if row["outcome"] not in STATES:
            raise CatalogError(f"{where}: outcome {row['outcome']!r} is not one of {', '.join(STATES)}")
        cfg = config_for(spec, x, q, v, g)
        if run_folder_name(cfg) != row["folder"]:
            foreign += 1  # another sweep's run options: not this run
            continue
        catalog.add(cfg, row["folder"], origin=row["origin"] or "grid", depth=int(_number(row["depth"], "depth", where) or 0))
        summary: dict[str, Any] = {c: _number(row[c], c, where) for c in (*RESULT_COLUMNS, "wall_time_s")}
        blank = [c for c in _MASS_COLUMNS if summary[c] is None]
        if blank:  # (L fractions may be blank: undefined without angular momentum; masses never are)
            raise CatalogError(f"{where}: a finished run with blank {', '.join(blank)}")
        summary.update(outcome=row["outcome"], steps=int(_number(row["steps"], "steps", where) or 0),
                       adopted_from=str(path))
        adopted += catalog.adopt(cfg.digest(), summary)
    if adopted or foreign:
        say(f"adopted {adopted} finished run(s) from {path}"
            + (f"; {foreign} row(s) there are runs with other options and were left out" if foreign else ""))
    return adopted
