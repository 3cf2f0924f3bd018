"""The `protoimpact` command."""

from __future__ import annotations

import argparse
import sys

from . import __version__


def _sizes(text: str) -> list[int]:
    try:
        sizes = [int(s.replace("_", "")) for s in text.split(",") if s.strip()]
    except ValueError:
        raise argparse.ArgumentTypeError(f"sizes must be comma-separated integers, got {text!r}") from None
    if not sizes or any(n < 2 for n in sizes):
        raise argparse.ArgumentTypeError(f"every size must be >= 2, got {text!r}")
    return sizes


def cmd_bench(args: argparse.Namespace) -> int:
    from . import bench

    conventions = list(bench.CONVENTIONS) if args.convention == "both" else [args.convention]
    log = None if args.quiet else (lambda msg: print(msg, file=sys.stderr, flush=True))
    rows = bench.run(args.sizes, conventions, args.steps, args.sample, progress=log)
    print(bench.format_table(rows))
    if args.json:
        bench.write_json(rows, args.json)
        if not args.quiet:
            print(f"wrote {args.json}", file=sys.stderr)
    return 0


def _print_summary(summary: dict, as_json: bool) -> None:
    import json

    if as_json:
        print(json.dumps(summary, indent=2))
        return
    width = max(len(k) for k in summary)
    for key, value in summary.items():
        text = f"{value:.6g}" if isinstance(value, float) else str(value)
        print(f"{key:<{width}}  {text}")


def cmd_body(args: argparse.Namespace) -> int:
    from .polytrope import Polytrope

    body = Polytrope.from_mass(args.mass, gamma=args.gamma, k=args.k)
    _print_summary(body.summary(), args.json)
    return 0


def cmd_encounter(args: argparse.Namespace) -> int:
    from .encounter import encounter_from_polytropes
    from .polytrope import Polytrope

    if not (args.mass_ratio > 0 and args.mass_ratio <= 1):
        raise ValueError(f"--mass-ratio must be in (0, 1], got {args.mass_ratio}")
    target = Polytrope.from_mass(1.0, gamma=args.gamma)
    impactor = Polytrope.from_mass(args.mass_ratio, gamma=args.gamma, k=target.k)
    enc = encounter_from_polytropes(target, impactor, x=args.x, v_inf=args.vinf,
                                    d0=None if args.separation is None else args.separation * target.radius)
    _print_summary(enc.summary(), args.json)
    return 0


#: `protoimpact run` flags → RunConfig keys (flags left out keep the config file's or default value)
RUN_FLAGS = {
    "x": (float, "r_min / (R_t + R_i) (required unless given by --config)"),
    "particles": (int, "total particle number N (default 21200)"),
    "mass_ratio": (float, "M_i / M_t in (0, 1] (default 0.06)"),
    "gamma": (float, "polytropic exponent of both bodies (default 4)"),
    "vinf": (float, "v_∞ in units of the mutual escape speed (default 0: parabolic)"),
    "separation": (float, "initial separation in R_t (default 5)"),
    "t_end": (float, "end time in t_P (default 14.3)"),
    "snapshot_every": (float, "time between snapshots in t_P (default 1)"),
    "seed": (int, "seed of the body lattices' orientation (default 0)"),
    "count": (str, "n_SPH counted within 'h' (paper, default) or '2h'"),
    "n_sph": (float, "N_SPH of eq. 5 (default 32)"),
    "h_max": (float, "cap on h in R_t (default 1)"),
    "checkpoint_every": (float, "wall-clock seconds between checkpoints (default 120)"),
}


def add_run_options(p: argparse.ArgumentParser) -> None:
    """The run options, shared by `run` and (later) `sweep`."""
    for key, (kind, text) in RUN_FLAGS.items():
        p.add_argument("--" + key.replace("_", "-"), dest=key, type=kind, default=None, help=text)
    p.add_argument("--config", metavar="TOML", help="read the run configuration from a TOML file "
                   "(flags given as well override it)")


def run_config_from_args(args: argparse.Namespace):
    from .config import RunConfig, from_dict, load_config

    base = load_config(args.config).to_dict() if args.config else {}
    flags = {k: getattr(args, k) for k in RUN_FLAGS if getattr(args, k) is not None}
    if "x" not in base and "x" not in flags:
        raise ValueError("give --x (r_min / (R_t + R_i)) or a --config file that sets x")
    return from_dict({**RunConfig().to_dict(), **base, **flags}, "run options")


def cmd_run(args: argparse.Namespace) -> int:
    from . import run as runmod

    log = None if args.quiet else (lambda msg: print(msg, file=sys.stderr, flush=True))
    if args.resume:
        out = args.resume
    else:
        config = run_config_from_args(args)
        out = args.out or f"run-x{config.x:g}-N{config.particles}"
    try:
        if args.resume:
            folder = runmod.resume_run(out, quiet=args.quiet, log=log)
        else:
            folder = runmod.start_run(config, out, quiet=args.quiet, log=log)
    except KeyboardInterrupt:
        print(f"interrupted: continue with `protoimpact run --resume {out}`", file=sys.stderr)
        return 130
    info = folder.read_info()
    if not args.quiet:
        print(f"{folder.path}: {info.get('status')} at t = {info.get('time_tP', 0):.3f} t_P, "
              f"{info.get('steps', 0)} steps, {info.get('wall_time_s', 0):.1f} s", file=sys.stderr)
    return 0


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="protoimpact",
        description="Collisions between protoplanets: SPH + self-gravity, aggregate analysis "
                    "(Nouda, Emori & Nakazawa 2009).",
    )
    p.add_argument("--version", action="version", version=f"protoimpact {__version__}")
    sub = p.add_subparsers(dest="command", metavar="COMMAND")

    b = sub.add_parser("bench", help="benchmark the engine (time per step, phases, gravity error, memory)")
    b.add_argument("--sizes", type=_sizes, default=[2_120, 21_200, 212_000],
                   help="comma-separated particle numbers (default: 2120,21200,212000)")
    b.add_argument("--convention", choices=["paper", "2h", "both"], default="both",
                   help="neighbour convention: paper (N_SPH=32 within h), 2h (N_SPH=50 within 2h), or both")
    b.add_argument("--steps", type=int, default=20, help="steps timed per configuration (default 20)")
    b.add_argument("--sample", type=int, default=1000, help="particles checked against direct gravity")
    b.add_argument("--json", metavar="FILE", help="also write the results as JSON")
    b.add_argument("--quiet", action="store_true", help="no progress messages")
    b.set_defaults(func=cmd_bench)

    body = sub.add_parser("body", help="polytrope of a given mass: radius, K, central density and pressure, a(γ), b(γ)")
    body.add_argument("--mass", type=float, required=True, help="mass in M⊕")
    body.add_argument("--gamma", type=float, default=4.0, help="polytropic exponent γ (default 4)")
    body.add_argument("--k", type=float, default=None, help="polytropic constant K (default: eq. 16 for M⊕, R⊕)")
    body.add_argument("--json", action="store_true", help="print JSON")
    body.set_defaults(func=cmd_body)

    enc = sub.add_parser("encounter", help="the two-body orbit of an encounter: r_min, e, time to pericentre, L_ini")
    enc.add_argument("--x", type=float, required=True, help="r_min / (R_t + R_i)")
    enc.add_argument("--mass-ratio", type=float, default=0.06, help="M_i / M_t (default 0.06)")
    enc.add_argument("--vinf", type=float, default=0.0, help="v_∞ in units of the mutual escape speed (default 0)")
    enc.add_argument("--gamma", type=float, default=4.0, help="polytropic exponent of both bodies (default 4)")
    enc.add_argument("--separation", type=float, default=None, help="initial separation in R_t (default 5)")
    enc.add_argument("--json", action="store_true", help="print JSON")
    enc.set_defaults(func=cmd_encounter)

    run = sub.add_parser("run", help="simulate one encounter into a run folder (snapshots, checkpoints, history)")
    add_run_options(run)
    run.add_argument("--out", metavar="DIR", help="run folder, must be new or empty (default run-x<X>-N<N>)")
    run.add_argument("--resume", metavar="DIR", help="continue the interrupted run in DIR (other options ignored)")
    run.add_argument("--quiet", action="store_true", help="no progress bar or messages")
    run.set_defaults(func=cmd_run)
    return p


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    if not getattr(args, "func", None):
        parser.print_help()
        return 0
    try:
        return args.func(args)
    except KeyboardInterrupt:
        print("interrupted", file=sys.stderr)
        return 130
    except (ValueError, OSError, RuntimeError) as exc:
        print(f"protoimpact: error: {exc}", file=sys.stderr)
        return 2


def app() -> None:  # console-script entry point
    sys.exit(main())


if __name__ == "__main__":
    app()
