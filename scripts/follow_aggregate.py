"""Where did an aggregate's particles go?  Follows the members of one aggregate of a snapshot
to later snapshots of the same run, and prints, at each, what fraction of the aggregate's
impactor mass is in the central body, in merging / bounded / escaping aggregates (Table 1),
or isolated.  Used for the 212,000-particle clump of the resolution study (docs/reproduction.md).

    python scripts/follow_aggregate.py RUN/snapshots/snapshot_0012.hdf5 1 RUN/snapshots/snapshot_0015.hdf5

The aggregate index is the one `protoimpact analyze` prints (1 = the largest).  Particles are
matched by index, which is their ParticleID in protoimpact snapshots (written in ID order).
"""

from __future__ import annotations

import argparse
import sys
from typing import Any

import numpy as np

FATES = ("central", "merging", "bounded", "escaping", "isolated")


def members(result: dict[str, Any], index: int) -> np.ndarray:
    """The particle indices of aggregate ``index`` (1-based, as printed) of an analysis result."""
    n_agg = len(result["aggregates"])
    if not 1 <= index <= n_agg:
        raise ValueError(f"aggregate {index} does not exist: this snapshot has {n_agg} aggregate(s)")
    return np.flatnonzero(result["_label"] == index - 1)


def fate(result: dict[str, Any], idx: np.ndarray, weights: np.ndarray) -> dict[str, float]:
    """The fraction of ``weights`` (per member of ``idx``) in each of FATES in ``result``."""
    label = result["_label"][idx]
    classes = np.array([a["class"] for a in result["aggregates"]] + [""], dtype=object)
    agg_class = classes[np.where(label >= 0, label, len(classes) - 1)]
    where = {"central": label == -1, "isolated": label <= -2,
             **{c: agg_class == c for c in ("merging", "bounded", "escaping")}}
    total = float(weights.sum())
    return {k: float(weights[where[k]].sum()) / total for k in FATES}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("snapshot", help="the snapshot where the aggregate is")
    ap.add_argument("index", type=int, help="the aggregate, 1-based, as `protoimpact analyze` prints it")
    ap.add_argument("later", nargs="+", help="later snapshots of the same run")
    args = ap.parse_args(argv)
    from protoimpact import units
    from protoimpact.analysis import analyze, analyze_file, load_particles

    try:
        ps = load_particles(args.snapshot)  # read once: analysed, and its origins and masses used below
        first = analyze(ps)
        idx = members(first, args.index)
        imp = idx[ps.origin[idx] == 1]
        weights = ps.masses[imp] / first["impactor_mass"]
        print(f"aggregate {args.index} at t = {first['time'] / units.T_P:.3f} t_P: {len(idx)} particles, "
              f"{len(imp)} of the impactor = {weights.sum():.4f} M_i")
        print(f"{'':<40} " + " ".join(f"{k:>9}" for k in FATES) + "   (fractions of M_i)")
        for path in args.later:
            later = analyze_file(path)
            if len(later["_label"]) != len(first["_label"]):
                raise ValueError(f"{path}: {len(later['_label'])} particles, not {len(first['_label'])}: "
                                 "not the same run")
            split = fate(later, imp, weights)
            print(f"t = {later['time'] / units.T_P:<7.3f} t_P" + " " * 28
                  + " ".join(f"{split[k] * weights.sum():>9.4f}" for k in FATES))
    except (ValueError, OSError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
