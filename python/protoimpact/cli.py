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
