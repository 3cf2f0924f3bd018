"""Builds docs/reproduction.md — our results beside the paper's (protoimpact.reproduction).

Two stages, one command:

    python scripts/reproduction.py [--reanalyze] [--sweep DIR] [--literal DIR] [--resolution DIR ...]

The sweeps it reads (run them first; each resumes if interrupted, and a partial sweep is
reported as far as it got):

    protoimpact sweep --preset paper --out sweeps/paper-x        # Table 2 cases + the x grid
    protoimpact sweep --x 0.05,0.6,0.7,1.35,1.75,2.5 --count h --out sweeps/paper-cases
                                                                 # the same cases, eq. 5 "within h"
    protoimpact sweep --x 0.5 --particles N --out sweeps/resolution-N   (N = 2120, 21200, 212000)
    protoimpact sweep --x 0.5 --particles 2120 --seed S --out sweeps/seed-2120-sS   (S = 1, 2, 3, 4)
    protoimpact sweep --x 0.05,0.5,0.6,0.7,1.35,1.75,2.5 --particles 21200 --out sweeps/current-cases
    protoimpact sweep --x 0.5 --particles 21200 --seed S --out sweeps/current-seed-sS   (S = 1, 2)
    protoimpact sweep --x 0.6 --particles 21200 --seed S --out sweeps/current-seed-x06-sS   (S = 1, 2)
                                                                 # the cases again with this engine

1. collect (protoimpact.reproduction.collect): from the sweep folders that exist, the small
   result files are written to docs/reproduction/ (JSON, CSV, figures) — these are committed,
   snapshots are not; every
   snapshot of the Table 2 runs is analysed, so that the time of analysis can be discussed;
   a run whose folder is not here (a fresh checkout: the sweep adopted it from the committed
   summary, ``protoimpact sweep --preset paper --out sweeps/paper-x --adopt
   docs/reproduction/sweep.csv``) keeps the record committed for it;
   a run longer than one machine session (the 212,000-particle one) travels as its checkpoint:
   ``python scripts/carry.py save`` before the checkout ends, ``restore`` in the next one;
2. render (protoimpact.reproduction.render): docs/reproduction.md is written from the committed
   files alone, with docs/reproduction/notes.md (our findings on each difference) included.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from protoimpact import reproduction

ROOT = Path(__file__).resolve().parent.parent
OUT = ROOT / "docs" / "reproduction"
DOCUMENT = ROOT / "docs" / "reproduction.md"


def render() -> str:
    """The document from the committed result files."""
    return reproduction.render(OUT)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--sweep", default=ROOT / "sweeps" / "paper-x", type=Path,
                    help="the paper preset sweep (Table 2 cases, Figs. 8–10, Table 3)")
    ap.add_argument("--literal", default=ROOT / "sweeps" / "paper-cases", type=Path,
                    help="the Table 2 cases with n_SPH counted within h")
    ap.add_argument("--resolution", nargs="*", type=Path,
                    default=sorted((ROOT / "sweeps").glob("resolution-*")), help="sweep folders of the resolution study")
    ap.add_argument("--seeds", nargs="*", type=Path, default=sorted((ROOT / "sweeps").glob("seed-*")),
                    help="sweep folders of x = 0.5 with other lattice orientations (--seed)")
    ap.add_argument("--current", type=Path, default=ROOT / "sweeps" / "current-cases",
                    help="the Table 2 cases and x = 0.5 run with this version's engine")
    ap.add_argument("--current-seeds", nargs="*", type=Path, default=sorted((ROOT / "sweeps").glob("current-seed-*")),
                    help="x = 0.5 with other lattice orientations, run with this version's engine")
    ap.add_argument("--reanalyze", action="store_true",
                    help="first re-run the analysis of every finished run with the current code (stop the sweeps first)")
    args = ap.parse_args()
    reproduction.collect(OUT, sweep=args.sweep, literal=args.literal, resolution=args.resolution, seeds=args.seeds,
                         current=args.current, current_seeds=args.current_seeds, reanalyze=args.reanalyze)
    DOCUMENT.write_text(render())
    print(DOCUMENT)


if __name__ == "__main__":
    main()
