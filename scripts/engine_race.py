"""Two builds of the engine, side by side, on the same collision (docs/engine.md, Performance).

    # the initial conditions, made once with the installed protoimpact (bodies from its cache)
    python scripts/engine_race.py prepare --x 0.7 --particles 21200 --out /tmp/ic-21200.npz

    # alternate the interpreters of two virtual environments (e.g. one with v0.1.0 installed)
    python scripts/engine_race.py race /tmp/ic-21200.npz --t-end 14.3 --rounds 1 \\
        --python /work/venv-ref/bin/python --python /work/venv/bin/python --json race-21200.json

Each run is a fresh process of the given interpreter that loads
python/protoimpact/collision_bench.py of this checkout by path and integrates the saved
initial conditions with *its own* installed engine; the runs alternate A, B, A, B, … so that a
machine's drift in speed falls on both.  The table gives, per run, the wall time, steps, ms per
hydro step, the phases and the drift of momentum and L_z, and the mean wall-time ratio.
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
from pathlib import Path

BENCH = Path(__file__).resolve().parent.parent / "python" / "protoimpact" / "collision_bench.py"

CHILD = """
import importlib.util, json, sys
spec = importlib.util.spec_from_file_location("collision_bench", sys.argv[1])
cb = importlib.util.module_from_spec(spec)
spec.loader.exec_module(cb)
row = cb.run(cb.load_initial_conditions(sys.argv[2]), float(sys.argv[3]))
row["python"] = sys.executable
print(json.dumps(row))
"""


def prepare(args: argparse.Namespace) -> None:
    from protoimpact import collision_bench
    from protoimpact.config import RunConfig
    from protoimpact.run import build_initial_conditions

    cfg = RunConfig(x=args.x, particles=args.particles, seed=args.seed)
    ic = build_initial_conditions(cfg, progress=lambda m: print(m, file=sys.stderr))
    collision_bench.save_initial_conditions(args.out, ic, cfg.engine_params(), {"x": args.x, "config": cfg.to_dict()})
    print(f"wrote {args.out}: {cfg.particles} particles at x = {args.x}")


def race(args: argparse.Namespace) -> None:
    rows = []
    for r in range(args.rounds):
        for py in args.python:
            out = subprocess.run([py, "-c", CHILD, str(BENCH), args.ic, str(args.t_end)], capture_output=True,
                                 text=True, cwd="/")
            if out.returncode != 0:
                sys.exit(f"{py} failed:\n{out.stderr[-3000:]}")
            row = json.loads(out.stdout.strip().splitlines()[-1])
            row["round"] = r
            rows.append(row)
            print(f"round {r} {py}: engine {row['engine_version']}, {row['wall_s']:.1f} s, {row['steps']} steps, "
                  f"{row['ms_per_step']:.2f} ms/step, momentum drift {row['momentum_drift']:.2e}, "
                  f"L_z drift {row['angular_momentum_drift']:.2e}, phases "
                  + ", ".join(f"{k} {v:.1f}" for k, v in row["phases"].items()), flush=True)
    by_py = {py: [r["wall_s"] for r in rows if r["python"] == py or r["python"].endswith(py)] for py in args.python}
    means = {py: sum(v) / len(v) for py, v in by_py.items() if v}
    if len(means) == 2:
        (a, ta), (b, tb) = means.items()
        print(f"mean wall time {ta:.1f} s ({a}) / {tb:.1f} s ({b}) = {ta / tb:.2f}")
    if args.json:
        Path(args.json).write_text(json.dumps({"t_end_tP": args.t_end, "runs": rows}, indent=2) + "\n")


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = p.add_subparsers(dest="command", required=True)
    a = sub.add_parser("prepare", help="write the initial conditions of a collision")
    a.add_argument("--x", type=float, default=0.7)
    a.add_argument("--particles", type=int, default=21_200)
    a.add_argument("--seed", type=int, default=0)
    a.add_argument("--out", required=True)
    a.set_defaults(func=prepare)
    b = sub.add_parser("race", help="integrate them with each interpreter in turn")
    b.add_argument("ic")
    b.add_argument("--t-end", type=float, default=14.3, help="t_P")
    b.add_argument("--rounds", type=int, default=1)
    b.add_argument("--python", action="append", required=True, help="an interpreter (give two)")
    b.add_argument("--json")
    b.set_defaults(func=race)
    args = p.parse_args()
    args.func(args)


if __name__ == "__main__":
    main()
