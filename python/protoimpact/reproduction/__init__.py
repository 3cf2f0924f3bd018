"""The reproduction of Nouda, Emori & Nakazawa (2009): docs/reproduction.md, our results beside
the paper's, made in two stages that ``scripts/reproduction.py`` runs as one command.

1. :func:`collect` — from the sweep folders that exist, the small result files of
   ``docs/reproduction/`` (committed; snapshots are not): :mod:`.collect`;
2. :func:`render` — the document from those files alone: :mod:`.render`.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from pathlib import Path

from .collect import (collect_cases, collect_current_engine, collect_resolution, collect_resolution_series,
                      collect_seed_ensemble, collect_sweep, collect_time_sensitivity)
from .render import (current_engine, implied_iv_v_boundary, paper_census, paper_statements, render, resolution_series,
                     seed_ensemble)

__all__ = ["collect", "render", "paper_census", "paper_statements", "implied_iv_v_boundary", "resolution_series", "current_engine",
           "seed_ensemble"]


def _has_catalogue(folder: Path) -> bool:
    return (folder / "catalog.sqlite").exists()


def collect(results: Path, *, sweep: Path, literal: Path, resolution: Sequence[Path] = (), seeds: Sequence[Path] = (),
            current: Path | None = None, current_seeds: Sequence[Path] = (), reanalyze: bool = False,
            log: Callable[[str], None] = print) -> None:
    """Writes the result files into ``results`` from the sweep folders that exist: ``sweep`` the
    paper preset (Table 2 cases, Figs. 8–10, Table 3), ``literal`` the Table 2 cases counted
    within h, ``resolution`` one folder per particle number at x = 0.5, ``seeds`` x = 0.5 in other
    lattice orientations; ``current`` the Table 2 cases and x = 0.5 run with the current engine and
    ``current_seeds`` x = 0.5 in other orientations with it.  ``reanalyze``: first re-run every
    finished run's analysis."""
    from ..report import build_report
    from ..sweep.runner import reanalyse

    results.mkdir(parents=True, exist_ok=True)
    if reanalyze:
        for folder in [sweep, literal, *resolution]:
            if _has_catalogue(folder):
                reanalyse(folder, log=log)
    if _has_catalogue(sweep):
        build_report(sweep)  # the figures of however far the sweep has got
        collect_cases(results, sweep, "table2", time_series=True)
        collect_sweep(results, sweep)
        collect_time_sensitivity(results, sweep)
    if _has_catalogue(literal):
        collect_cases(results, literal, "table2-count-h", time_series=False)
    ensemble = [p for p in [*resolution, *seeds] if _has_catalogue(p)]
    if ensemble:
        collect_seed_ensemble(results, ensemble)
    if current is not None and _has_catalogue(current):
        collect_current_engine(results, current, [p for p in current_seeds if _has_catalogue(p)])
    found = [p for p in resolution if _has_catalogue(p)]
    if found:
        collect_resolution(results, found)
        collect_resolution_series(results, found, reanalyze=reanalyze, log=log)
