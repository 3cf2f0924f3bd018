"""Carries unfinished computations from one checkout of the repository to the next (issue 6).

Sweep folders (``sweeps/``) and the body cache are not in git: a fresh checkout on another
machine — or this one after its disk was reset — starts without them.  Finished runs travel as
their committed summaries (``protoimpact sweep --adopt docs/reproduction/sweep.csv``); a run or
a body relaxation that needs more wall time than one machine session (the 212,000-particle run
of the resolution study: its 200,000-particle target relaxes at 0.085 t_dyn per minute on 2 cores,
measured 3.1 h for the 13 t_dyn of relaxation and check; the run's own measured speed is in
docs/reproduction/notes.md, "Resolution at x = 0.5": many hours) travels as its
checkpoint, which this script puts under ``carry/`` (committed) and puts back:

    python scripts/carry.py save      # after stopping the sweeps: what resumes, into carry/
    python scripts/carry.py restore   # in a fresh checkout, before resuming the sweeps

``save`` keeps, for every run that has a checkpoint and is not done, the three files
``protoimpact.run.resume_run`` reads (config.toml, run.json, checkpoint.h5 — not the snapshots),
and, while a body relaxation is in progress (``.body-*.partial.h5``), it and the finished bodies
in the cache (a run that has a checkpoint resumes without its bodies); what is no longer
unfinished is removed from ``carry/``.  ``restore`` never overwrites a file that is
already there (that one is newer).  Each save of a 212,000-particle checkpoint adds about 25 MB
to the repository's history; the carry ends when the run does.
"""

from __future__ import annotations

import argparse
import json
import shutil
from pathlib import Path

from protoimpact.bodies import cache_dir

ROOT = Path(__file__).resolve().parent.parent
SWEEPS = ROOT / "sweeps"
CARRY = ROOT / "carry"
RUN_FILES = ("config.toml", "run.json", "checkpoint.h5")


def _unfinished_runs() -> list[Path]:
    runs = []
    for checkpoint in sorted(SWEEPS.glob("*/runs/*/checkpoint.h5")):
        info = json.loads((checkpoint.parent / "run.json").read_text())
        if info.get("status") != "done":
            runs.append(checkpoint.parent)
    return runs


def save() -> list[Path]:
    """Replaces carry/ by the unfinished runs and the body cache; returns the files kept."""
    staging = CARRY.with_name("carry.new")
    shutil.rmtree(staging, ignore_errors=True)
    kept = []
    for run in _unfinished_runs():
        target = staging / "sweeps" / run.relative_to(SWEEPS)
        target.mkdir(parents=True)
        for name in RUN_FILES:
            shutil.copy2(run / name, target / name)
            kept.append(target / name)
    bodies = sorted(cache_dir().glob("*.h5"))  # finished bodies and (dot files) relaxations in progress
    # Bodies matter only while one is still relaxing (the sweep then relaxes the rest of its
    # runs' bodies too): a run with a checkpoint resumes without its bodies (the sweep skips
    # them, runner._prepare_bodies), and the 200,000-particle target is 32 MB a save.
    if any(p.name.endswith(".partial.h5") for p in bodies):
        (staging / "bodies").mkdir(parents=True, exist_ok=True)
        for p in bodies:
            shutil.copy2(p, staging / "bodies" / p.name)
            kept.append(staging / "bodies" / p.name)
    shutil.rmtree(CARRY, ignore_errors=True)
    if kept:  # else nothing was staged
        (staging / "README.md").write_text(
            "Checkpoints of unfinished runs and body relaxations, carried to the next checkout by\n"
            "`python scripts/carry.py save`; put back with `python scripts/carry.py restore`.\n")
        staging.rename(CARRY)
    return [CARRY / p.relative_to(staging) for p in kept]


def restore() -> list[Path]:
    """Copies carry/ back where the sweeps and the body cache look; returns the files restored."""
    restored = []
    for src in sorted(CARRY.rglob("*")) if CARRY.is_dir() else []:
        rel = src.relative_to(CARRY)
        if not src.is_file() or rel.parts[0] not in ("sweeps", "bodies"):
            continue
        dest = (SWEEPS.joinpath(*rel.parts[1:]) if rel.parts[0] == "sweeps"
                else cache_dir().joinpath(*rel.parts[1:]))
        if dest.exists():
            continue
        dest.parent.mkdir(parents=True, exist_ok=True)
        tmp = dest.with_name(dest.name + ".carry-tmp")
        shutil.copy2(src, tmp)
        tmp.rename(dest)  # atomic: a half-copied checkpoint never looks like a checkpoint
        restored.append(dest)
    return restored


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("action", choices=["save", "restore"])
    args = ap.parse_args()
    files = save() if args.action == "save" else restore()
    size = sum(f.stat().st_size for f in files)
    print(f"{args.action}: {len(files)} file(s), {size / 2**20:.1f} MiB")
    for f in files:
        print(f"  {f}")


if __name__ == "__main__":
    main()
