"""What individual time steps would give a collision (issue 37 item 2): each particle's own limit
of the hydro step (``Simulation.time_step``: the Courant, acceleration and, with an energy equation,
cooling limits) in power-of-two bins below the global step, at several times of a run.

    python scripts/step_bins.py --x 0.7 --particles 21200 --at 0.5,1,2,4,8,14.3
    python scripts/step_bins.py --mass-ratio 0.1 --angle 45 --v-imp 1.5 --particles 6600 \\
        --target iron:0.3,granite:0.7 --impactor iron:0.3,granite:0.7 --at 0.5,1,2,4

With steps of dt_min 2^k (k the particle's bin, k ≤ K), a particle is evaluated on one step in 2^k:
the work of the hydro passes falls to Σ 2^-k / N of today's (``work``), an upper bound of the gain
(no neighbour limiter, no overheads; the far field is not counted).  The table is printed and,
with --json, written.
"""

from __future__ import annotations

import argparse
import json
import math

import numpy as np

from protoimpact import units
from protoimpact.config import RunConfig, impact_orbit
from protoimpact.run import build_initial_conditions, new_simulation

#: the deepest bin counted: steps 2^K longer than the shortest (SWIFT and GADGET allow far more; the
#: gravity step here already takes up to 16 hydro steps)
DEEPEST = 8


def bins(dt: np.ndarray) -> dict:
    """Each particle's bin k = ⌊log₂(dt_i / dt_min)⌋ (at most DEEPEST) and what it gives."""
    dt_min = float(dt.min())
    k = np.minimum(np.floor(np.log2(dt / dt_min)), DEEPEST).astype(int)
    share = np.bincount(k, minlength=DEEPEST + 1) / len(dt)
    work = float(np.mean(2.0 ** -k))
    return {"dt_min": dt_min, "share": [round(float(s), 4) for s in share], "work": work, "gain": 1.0 / work}


def main() -> None:
    a = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    a.add_argument("--at", default="0.5,1,2,4,8,14.3", help="times [t_P]")
    a.add_argument("--json")
    for key in ("x", "mass_ratio", "particles", "angle", "v_imp", "target", "impactor", "seed"):
        a.add_argument("--" + key.replace("_", "-"), dest=key)
    args = a.parse_args()
    given = {k: v for k, v in vars(args).items() if k not in ("at", "json") and v is not None}
    kinds = {"particles": int, "seed": int, "target": str, "impactor": str}
    given = {k: kinds.get(k, float)(v) for k, v in given.items()}
    config = RunConfig(**impact_orbit(given, "the command line"))
    sim = new_simulation(config, build_initial_conditions(config))
    rows = []
    for t in (float(s) for s in args.at.split(",")):
        sim.advance_to(t * units.T_P)
        row = {"t_tP": t, "steps": int(sim.steps), **bins(np.asarray(sim.time_step))}
        rows.append(row)
        print(f"t = {t:5.2f} t_P, step {row['steps']:6d}: dt_min {row['dt_min']:.3e}; share by bin "
              f"{' '.join(f'{s:.3f}' for s in row['share'])}; work {row['work']:.3f} (gain ≤ {row['gain']:.2f})",
              flush=True)
    if args.json:
        with open(args.json, "w") as f:
            json.dump({"config": config.to_dict(), "deepest_bin": DEEPEST, "rows": rows}, f, indent=1)


if __name__ == "__main__":
    main()
