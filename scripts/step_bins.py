"""What individual time steps would give a collision (issue 37 item 2): each particle's own limit
of the hydro step (``Simulation.time_step``) in power-of-two bins below the global step, at several
times of a run (protoimpact.collision_bench.step_bins; docs/engine.md, "Individual time steps").

    python scripts/step_bins.py --x 0.7 --particles 21200 --at 0.5,1,2,4,8
    python scripts/step_bins.py --mass-ratio 0.1 --angle 45 --v-imp 1.5 --particles 6600 \\
        --target iron:0.3,granite:0.7 --impactor iron:0.3,granite:0.7 --at 0.5,1,2,4,8
"""

from __future__ import annotations

import argparse
import json

from protoimpact.collision_bench import DEEPEST_BIN, step_bins_over_run
from protoimpact.config import RunConfig, impact_orbit

KINDS = {"x": float, "mass_ratio": float, "particles": int, "angle": float, "v_imp": float, "target": str,
         "impactor": str, "seed": int}


def show(row: dict) -> None:
    print(f"t = {row['t_tP']:5.2f} t_P, step {row['steps']:6d}: dt_min {row['dt_min']:.3e}; share by bin "
          f"{' '.join(f'{s:.3f}' for s in row['share'])}; work {row['work']:.3f} (gain ≤ {row['gain']:.2f})",
          flush=True)


def main() -> None:
    a = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    a.add_argument("--at", default="0.5,1,2,4,8,14.3", help="times [t_P]")
    a.add_argument("--json")
    for key, kind in KINDS.items():
        a.add_argument("--" + key.replace("_", "-"), dest=key, type=kind)
    args = a.parse_args()
    given = {k: getattr(args, k) for k in KINDS if getattr(args, k) is not None}
    config = RunConfig(**impact_orbit(given, "the command line"))
    rows = step_bins_over_run(config, [float(t) for t in args.at.split(",")], progress=show)
    if args.json:
        with open(args.json, "w") as f:
            json.dump({"config": config.to_dict(), "deepest_bin": DEEPEST_BIN, "rows": rows}, f, indent=1)


if __name__ == "__main__":
    main()
