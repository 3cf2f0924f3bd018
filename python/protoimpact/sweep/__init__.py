"""Sweeps over x (and mass ratio, v_∞, γ): plan, SQLite catalogue, local and Dask executors,
adaptive refinement of phase boundaries (issue 5)."""

from .catalog import Catalog, CatalogError
from .plan import SweepSpec, expand_grid, parse_values, run_folder_name
from .runner import run_sweep

__all__ = ["Catalog", "CatalogError", "SweepSpec", "expand_grid", "parse_values", "run_folder_name", "run_sweep"]
