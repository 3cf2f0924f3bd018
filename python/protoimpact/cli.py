"""The `protoimpact` command."""

from __future__ import annotations

import argparse
import math
import os
import sys

from . import __version__


def _sizes(text: str) -> list[int]:
    from .config import MAX_PARTICLES

    try:
        sizes = [int(s.replace("_", "")) for s in text.split(",") if s.strip()]
    except ValueError:
        raise argparse.ArgumentTypeError(f"sizes must be comma-separated integers, got {text!r}") from None
    if not sizes or any(not 2 <= n <= MAX_PARTICLES for n in sizes):
        raise argparse.ArgumentTypeError(f"every size must be in 2 … {MAX_PARTICLES:,}, got {text!r}")
    return sizes


def _positive_float(text: str) -> float:
    """A finite number > 0 (lengths, extents)."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number, got {text!r}") from None
    if not (math.isfinite(value) and value > 0):
        raise argparse.ArgumentTypeError(f"must be a finite number > 0, got {text!r}")
    return value


#: counts given on the command line beyond these are typos: steps, samples, frames per second;
#: processes and threads (each one a process or an OS thread started at once)
MAX_COUNT = 1_000_000
MAX_PROCESSES = 1024


def _count(limit: int):
    """An argparse type: a whole number in 1 … limit."""
    def count(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected a whole number, got {text!r}") from None
        if value < 1:
            raise argparse.ArgumentTypeError(f"must be at least 1, got {value}")
        if value > limit:
            raise argparse.ArgumentTypeError(f"must be at most {limit:,}, got {value}")
        return value

    return count


_positive_int = _count(MAX_COUNT)
_process_count = _count(MAX_PROCESSES)


def _viscosities(text: str) -> list[str]:
    """A comma-separated list of the engine's viscosity names (the run key's choices)."""
    from .config import KEY

    names = [v.strip() for v in text.split(",") if v.strip()]
    choices = KEY["viscosity"].choices
    bad = [v for v in names if v not in choices]
    if not names or bad:
        raise argparse.ArgumentTypeError(f"viscosities must be among {', '.join(choices)}, got {text!r}")
    return names


def _output_file(text: str) -> str:
    """An output file whose folder exists and is writable: checked before any work is done."""
    from .files import check_writable_file

    try:
        check_writable_file(text)
    except ValueError as exc:
        raise argparse.ArgumentTypeError(str(exc)) from None
    return text


def cmd_bench(args: argparse.Namespace) -> int:
    from . import bench

    # The JSON is written before the table is printed, and atomically, so that a closed stdout
    # (`protoimpact bench --json out | head`) or a crash cannot lose what was measured.
    if args.collision:
        from pathlib import Path
        from .files import write_json_atomic

        log = None if args.quiet else (lambda msg: print(msg, file=sys.stderr, flush=True))
        from .config import KEY

        rows = [bench.measure_collision(args.x, args.particles, args.t_end, progress=log, viscosity=v)
                for v in args.viscosity or [KEY["viscosity"].default]]
        if args.json:  # "collision": the first; with several viscosities, each beside it
            extra = {"by_viscosity": {r["viscosity"]: r for r in rows}} if len(rows) > 1 else {}
            write_json_atomic(Path(args.json), {"collision": rows[0], **extra})
        print("\n".join(bench.format_collision(row) for row in rows))
        return 0
    if args.analysis:
        from pathlib import Path
        from .files import write_json_atomic

        rows = [bench.measure_analysis(n) for n in args.sizes]
        if args.json:
            write_json_atomic(Path(args.json), {"analysis": rows})
        print(f"{'N':>9} {'analysis s':>11} {'aggregates':>11} {'isolated':>9} {'central':>8}")
        for r in rows:
            print(f"{r['N']:>9} {r['analysis_s']:>11.3f} {r['aggregates']:>11} {r['isolated']:>9} {r['central']:>8}")
        return 0
    conventions = {"all": list(bench.CONVENTIONS), "both": ["paper", "2h"]}.get(args.convention, [args.convention])
    log = None if args.quiet else (lambda msg: print(msg, file=sys.stderr, flush=True))
    rows = bench.run(args.sizes, conventions, args.steps, args.sample, progress=log)
    if args.json:
        bench.write_json(rows, args.json)
        if not args.quiet:
            print(f"wrote {args.json}", file=sys.stderr)
    print(bench.format_table(rows))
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


#: the options of `protoimpact body` that only a layered body takes (dest: flag)
LAYERED_ONLY = {"surface_pressure": "--surface-pressure", "surface_temperature": "--surface-temperature",
                "t_rho": "--t-rho", "particles": "--particles", "tables": "--table"}


def cmd_body(args: argparse.Namespace) -> int:
    if args.layers is not None:
        return _layered_body(args)
    given = [flag for name, flag in LAYERED_ONLY.items() if getattr(args, name) is not None]
    if given:
        raise ValueError(f"{', '.join(given)} needs --layers (a polytrope body has no surface pressure or temperature)")
    if args.json not in (None, True):
        raise ValueError("--json FILE needs --layers (a polytrope body prints its JSON: --json alone)")
    from .polytrope import Polytrope

    body = Polytrope.from_mass(args.mass, gamma=args.gamma, k=args.k)
    _print_summary(body.summary(), bool(args.json))
    return 0


def _tables(entries: list[str] | None) -> dict[int, str]:
    """--table ID=PATH entries as {ID: PATH}."""
    out: dict[int, str] = {}
    for entry in entries or []:
        mid, sep, path = entry.partition("=")
        if not sep or not mid.strip().isdigit() or not path:
            raise ValueError(f"--table takes ID=PATH (e.g. 400=ANEOS_forsterite.txt), got {entry!r}")
        out[int(mid)] = path
    return out


def _layered_body(args: argparse.Namespace) -> int:
    """`protoimpact body --layers …`: the hydrostatic profile of a layered body (SPEC §10)."""
    from pathlib import Path

    from .files import write_json_atomic
    from .layered_body import layer_counts
    from .planet import PLANET_KEYS, T_RHO_KEY, Planet, parse_layers
    from .polytrope import polytropic_k

    defaults = {key.name: key.default for key in PLANET_KEYS}
    t_rho = T_RHO_KEY.default if args.t_rho is None else args.t_rho
    why = T_RHO_KEY.refusal(t_rho)
    if why:
        raise ValueError(why)
    polytrope = {"gamma": args.gamma, "K": polytropic_k(args.gamma) if args.k is None else args.k}
    layers = parse_layers(args.layers, t_rho, _tables(args.tables), polytrope)
    planet = Planet(layers, mass=args.mass,
                    surface_pressure=defaults["surface_pressure"] if args.surface_pressure is None
                    else args.surface_pressure,
                    surface_temperature=defaults["surface_temperature"] if args.surface_temperature is None
                    else args.surface_temperature)
    counts = layer_counts(planet, args.particles) if args.particles is not None else None
    profile = planet.profile()
    summary = profile.summary(counts)
    if args.json is True:
        import json

        print(json.dumps(summary, indent=2))
        return 0
    if args.json:
        path = Path(args.json)
        csv_path = path.with_name(path.stem + ".profile.csv")
        summary["profile_csv"] = csv_path.name
        profile.write_csv(csv_path)
        write_json_atomic(path, summary)
    names = ", ".join(f"{layer['name']} {layer['mass_fraction']:g}" for layer in summary["layers"])
    rows = [("layers (centre out)", names), ("mass", f"{planet.mass:.6g} M⊕"),
            ("radius", f"{summary['radius']:.6g} R⊕"),
            ("layer radii", ", ".join(f"{r:.6g}" for r in summary["layer_radii"]) + " R⊕"),
            ("central density", f"{summary['central_density']:.6g} kg/m³"),
            ("central pressure", f"{summary['central_pressure']:.6g} Pa"),
            ("central temperature", f"{summary['central_temperature']:.6g} K"),
            ("surface density", f"{summary['surface_density']:.6g} kg/m³"),
            ("t_rho", str(summary["t_rho"]))]
    if counts is not None:
        rows.append(("particles per layer", ", ".join(str(c) for c in counts)))
    if args.json:
        rows.append(("wrote", f"{args.json} and {summary['profile_csv']}"))
    width = max(len(k) for k, _ in rows)
    print("\n".join(f"{k:<{width}}  {v}" for k, v in rows))
    return 0


#: the most points an EOS grid may have (a typo of a range would otherwise fill the memory)
MAX_EOS_POINTS = 1_000_000


def _eos_values(text: str) -> list[float]:
    """A number, or START:STOP:N — N values spaced evenly in log from START to STOP (both > 0)."""
    parts = text.split(":")
    try:
        numbers = [float(p) for p in parts]
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number or START:STOP:N, got {text!r}") from None
    if not all(math.isfinite(v) for v in numbers):
        raise argparse.ArgumentTypeError(f"values must be finite, got {text!r}")
    if len(numbers) == 1:
        return numbers
    if len(numbers) != 3 or not numbers[2].is_integer() or not 2 <= numbers[2] <= MAX_EOS_POINTS:
        raise argparse.ArgumentTypeError(f"a range is START:STOP:N with N a whole number in 2 … {MAX_EOS_POINTS:,}, "
                                         f"got {text!r}")
    start, stop, n = numbers
    if not (start > 0 and stop > 0):
        raise argparse.ArgumentTypeError(f"a range is spaced in log: START and STOP must be > 0, got {text!r}")
    import numpy as np

    return list(np.geomspace(start, stop, int(n)))


def cmd_eos(args: argparse.Namespace) -> int:
    import itertools

    import numpy as np

    from . import materials

    description = materials.spec(args.material, gamma=args.gamma, K=args.k, c_v=args.c_v, table=args.table)
    name = materials.info(description)["name"]  # (refuses a bad description before any work)
    if (args.u is None) == (args.temperature is None):
        raise ValueError("give the state as --u (J/kg) or as --temperature (K), one of them")
    second = args.u if args.u is not None else args.temperature
    if len(args.rho) * len(second) > MAX_EOS_POINTS:
        raise ValueError(f"the grid has {len(args.rho) * len(second):,} points: at most {MAX_EOS_POINTS:,}")
    rho, other = (list(v) for v in zip(*itertools.product(args.rho, second)))
    u = other if args.u is not None else materials.energy_of_temperature(description, rho, other)
    if args.u is None and any(not math.isfinite(v) for v in u):
        raise ValueError(f"{name} does not reach the temperatures given (it has none, or they lie beyond it)")
    outside = ~materials.covers(description, rho, u)
    if outside.any():
        i = int(np.argmax(outside))
        raise ValueError(f"ρ = {rho[i]:.6g} kg/m³, u = {u[i]:.6g} J/kg lies outside the table of {name} "
                         f"({int(outside.sum())} of {len(rho)} states): its values there would be extrapolated")
    result = materials.state(description, rho, u)
    columns = ("density", "internal_energy", "pressure", "sound_speed", "temperature")
    if args.json:
        from pathlib import Path
        from .files import write_json_atomic

        write_json_atomic(Path(args.json), {"material": description, "name": name,
                                            "units": {"density": "kg/m^3", "internal_energy": "J/kg",
                                                      "pressure": "Pa", "sound_speed": "m/s", "temperature": "K"},
                                            **{c: [v if math.isfinite(v) else None for v in result[c].tolist()]
                                               for c in columns}}, allow_nan=False)
    if len(rho) == 1:
        print(name)
        for c, unit in zip(columns, ("kg/m³", "J/kg", "Pa", "m/s", "K")):
            print(f"{c:<16} {result[c][0]:.6g} {unit}")
    else:
        import csv

        w = csv.writer(sys.stdout, lineterminator="\n")
        w.writerow([f"{c} [{u}]" for c, u in zip(columns, ("kg/m^3", "J/kg", "Pa", "m/s", "K"))])
        for i in range(len(rho)):
            w.writerow([repr(float(result[c][i])) for c in columns])
    return 0


def cmd_encounter(args: argparse.Namespace) -> int:
    from .config import MAX_SEPARATION
    from .encounter import encounter_from_polytropes
    from .polytrope import target_and_impactor

    if not (args.mass_ratio > 0 and args.mass_ratio <= 1):
        raise ValueError(f"--mass-ratio must be in (0, 1], got {args.mass_ratio}")
    if args.separation is not None and not args.separation <= MAX_SEPARATION:  # (as a run: config.py)
        raise ValueError(f"--separation must be at most {MAX_SEPARATION:g} R_t, where the two-body encounter "
                         f"ends, got {args.separation:g}")
    target, impactor = target_and_impactor(1.0, args.mass_ratio, args.gamma)
    enc = encounter_from_polytropes(target, impactor, x=args.x, v_inf=args.vinf,
                                    d0=None if args.separation is None else args.separation * target.radius)
    _print_summary(enc.summary(), args.json)
    return 0


#: `protoimpact run` flags: RunConfig keys (protoimpact.config.RUN_KEYS gives each its type, meaning and
#: default; flags left out keep the config file's or default value)
RUN_FLAGS = ("x", "particles", "mass_ratio", "gamma", "vinf", "separation", "t_end", "snapshot_every", "seed",
             "count", "n_sph", "h_max", "viscosity", "list_skin", "far_prediction", "checkpoint_every",
             # layered bodies (SPEC §10), with the flags and defaults of `protoimpact body --layers`
             "target", "impactor", "surface_pressure", "surface_temperature", "t_rho")


def _add_run_flag(parser: argparse.ArgumentParser, key: str) -> None:
    """The run flag ``key``: its type, choices and help text from the key's declaration."""
    from .config import KEY

    k = KEY[key]
    text = k.help(default=False) + " (required unless given by --config)" if key == "x" else k.help()
    flag = "--" + key.replace("_", "-")
    if k.kind is bool:  # --key / --no-key: a bool read from text ("false") would be true
        parser.add_argument(flag, dest=key, action=argparse.BooleanOptionalAction, default=None, help=text)
        return
    parser.add_argument(flag, dest=key, type=k.kind, choices=k.choices, default=None, help=text)


def add_run_options(p: argparse.ArgumentParser) -> None:
    """The run options of `run`: the run keys' flags, and the impact given at first contact."""
    from .config import IMPACT_KEYS

    for key in RUN_FLAGS:
        _add_run_flag(p, key)
    for key in IMPACT_KEYS.values():
        p.add_argument("--" + key.name.replace("_", "-"), dest=key.name, type=key.kind, default=None,
                       help=key.help(default=False))
    p.add_argument("--config", metavar="TOML", help="read the run configuration from a TOML file "
                   "(flags given as well override it)")


def run_config_from_args(args: argparse.Namespace):
    from .config import RunConfig, from_dict, read_toml

    base = read_toml(args.config) if args.config else {}  # only the keys the file sets: x has a default
    if args.config:
        from_dict(base, args.config)  # an error in the file names the file
    from .config import IMPACT_KEYS, impact_orbit

    flags = {k: getattr(args, k) for k in (*RUN_FLAGS, *IMPACT_KEYS) if getattr(args, k, None) is not None}
    if not ({"x", "angle"} & (set(base) | set(flags))):
        raise ValueError("give --x (r_min / (R_t + R_i)), or --angle and --v-imp, or a --config file that sets one")
    if set(flags) & set(IMPACT_KEYS):  # flags of an impact replace the file's orbit, and the other way round
        base = {k: v for k, v in base.items() if k not in ("x", "vinf")}
    elif {"x", "vinf"} & set(flags):
        base = {k: v for k, v in base.items() if k not in IMPACT_KEYS}
    given = impact_orbit({**base, **flags}, "run options")
    return from_dict({**RunConfig().to_dict(), **given}, "run options")


def cmd_run(args: argparse.Namespace) -> int:
    from .pipeline import resume_collision, run_collision

    log = None if args.quiet else (lambda msg: print(msg, file=sys.stderr, flush=True))
    if args.resume:
        out = args.resume
    else:
        config = run_config_from_args(args)
        out = args.out or f"run-x{config.x:g}-N{config.particles}"
    try:
        if args.resume:
            folder = resume_collision(out, quiet=args.quiet, log=log)
        else:
            folder = run_collision(config, out, quiet=args.quiet, log=log)
    except KeyboardInterrupt:
        from .stopping import interrupt_exit_code

        print(f"interrupted: continue with `protoimpact run --resume {out}`", file=sys.stderr)
        return interrupt_exit_code()
    info = folder.read_info()
    if info.get("analysis_error"):  # the run is complete; its analysis is not (a damaged final snapshot)
        print(f"protoimpact: error: {folder.path}: the run is done but its analysis failed: "
              f"{_one_line(info['analysis_error'])}", file=sys.stderr)
        return 1
    if not args.quiet:
        print(f"{folder.path}: {info.get('status')} at t = {info.get('time_tP', 0):.3f} t_P, "
              f"{info.get('steps', 0)} steps, {info.get('wall_time_s', 0):.1f} s", file=sys.stderr)
    return 0


def _id_range(text: str) -> tuple[int, int]:
    try:
        start, stop = (int(v) for v in text.split(":"))
    except ValueError:
        raise argparse.ArgumentTypeError(f"an ID range is START:STOP (impactor IDs START ≤ id < STOP), got {text!r}") from None
    if stop <= start:
        raise argparse.ArgumentTypeError(f"empty ID range {text!r}")
    return start, stop


def cmd_analyze(args: argparse.Namespace) -> int:
    from .analysis import ANALYSIS_KEYS, AnalysisParams, OutcomeRules, analyze_file
    from .analysis.table2 import format_table, write_json

    given = {key.name: getattr(args, key.name) for key in ANALYSIS_KEYS if getattr(args, key.name) is not None}
    params = AnalysisParams(**given, rules=OutcomeRules())
    result = analyze_file(args.snapshot, params, impactor_ids=args.impactor_ids,
                          impactor_material=args.impactor_material, gamma=args.gamma, r_t=args.target_radius,
                          m_t=args.target_mass, l_ini=args.l_ini)
    if args.json:  # before the table: `protoimpact analyze … | head` must not lose the file
        write_json(result, args.json)
    print(format_table(result))
    return 0


SWEEP_GRID_FLAGS = {
    "x": "r_min/(R_t + R_i) values: a list '0.05,1.35,2.5' or a range 'START:STOP:STEP' (default: the paper's)",
    "mass_ratio": "M_i/M_t values (default 0.06)",
    "vinf": "v_∞/v_esc values (default 0)",
    "gamma": "γ values (default 4)",
    "angle": "impact angles θ [°] at first contact, with --v-imp in place of --x and --vinf (GKI2012's plane)",
    "v_imp": "impact speeds V_i/v_esc at first contact, with --angle",
}


def _grid_values(value, name: str) -> tuple[float, ...]:
    """A grid key's values as a sweep file gives them: a number, a list of numbers, or the
    command line's text ('0.05,1.35,2.5' or 'START:STOP:STEP')."""
    from .config import ConfigError
    from .sweep.plan import parse_values

    if isinstance(value, str):
        return parse_values(value, name)
    values = value if isinstance(value, (list, tuple)) else [value]
    if not all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in values):
        raise ConfigError(f"{name}: values must be numbers, got {value!r}")
    return tuple(sorted(set(float(v) for v in values)))


def sweep_spec_from_args(args: argparse.Namespace):
    from .config import ConfigError, RunConfig, from_dict, read_toml
    from .sweep.plan import GRID_KEYS, IMPACT_GRID_KEYS, SPEC_KEYS, SweepSpec, parse_values
    from .sweep.presets import PRESETS

    settings: dict = {}
    if args.preset:
        settings.update(PRESETS[args.preset])
    if args.config:
        settings.update(read_toml(args.config, "sweep file"))
    for key in RUN_FLAGS:
        if key not in GRID_KEYS and getattr(args, key, None) is not None:
            settings[key] = getattr(args, key)
    axes = GRID_KEYS + IMPACT_GRID_KEYS
    for key in axes:
        text = getattr(args, "grid_" + key)
        if text is not None:
            settings[key] = parse_values(text, "--" + key.replace("_", "-"))
    for key in SPEC_KEYS:
        if getattr(args, key) is not None:
            settings[key] = getattr(args, key)
    if any(k in settings for k in IMPACT_GRID_KEYS) and any(k in settings for k in ("x", "vinf")):
        raise ConfigError("give the grid as --angle × --v-imp (at first contact) or as --x × --vinf (the orbit), "
                          "not both")
    grid = {key: _grid_values(settings.pop(key), f"{args.config or 'sweep options'}: {key}")
            for key in axes if key in settings}
    own = {k: settings.pop(k) for k in SPEC_KEYS if k in settings}
    if own.get("target_particles") and "particles" in settings:
        raise ConfigError("particles and target_particles exclude each other: with target_particles each run's "
                          "particle number follows from its M_i/M_t")
    base = from_dict({**RunConfig().to_dict(), **settings}, args.config or "sweep options")
    return SweepSpec(base=base, **grid, **own)


def cmd_sweep(args: argparse.Namespace) -> int:
    from .report import build_report
    from .sweep import run_sweep

    spec = sweep_spec_from_args(args)
    log = None if args.quiet else (lambda msg: print(msg, file=sys.stderr, flush=True))
    folder = run_sweep(spec, args.out, workers=args.workers, threads=args.threads, scheduler=args.scheduler,
                       log=log, progress=not args.quiet, adopt=args.adopt, worker_timeout=args.worker_timeout)
    paths = build_report(folder.path)
    if not args.quiet:
        print(f"report: {paths['report']}", file=sys.stderr)
    counts = folder.counts()
    failed, total = counts.get("failed", 0), sum(counts.values())
    if failed:
        print(f"protoimpact: error: {failed} of {total} run(s) of the sweep in {folder.path} failed (their errors: "
              f"catalog.sqlite and summary.csv); run the sweep again to retry them", file=sys.stderr)
        return 1
    return 0


def cmd_report(args: argparse.Namespace) -> int:
    from .report import build_report

    if args.reanalyze:
        from .sweep.runner import reanalyse

        reanalyse(args.sweep_dir, log=lambda msg: print(msg, file=sys.stderr))
    paths = build_report(args.sweep_dir)
    print(paths["report"])
    return 0


def cmd_plot(args: argparse.Namespace) -> int:
    from pathlib import Path

    from .plots.snapshot_figures import plot_aggregate_map, plot_projection

    snap = Path(args.snapshot)
    out = Path(args.out) if args.out else snap.with_suffix(".png")
    plot_projection(snap, out, extent=args.extent)
    print(out)
    if not args.no_aggregates:
        from .analysis import analyze_file
        from .snapshot import read_snapshot

        result = analyze_file(snap)
        amap = out.with_name(out.stem + "-aggregates.png")
        plot_aggregate_map(result, read_snapshot(snap)["positions"], amap, extent=args.map_extent)
        print(amap)
    return 0


def cmd_export_swift(args: argparse.Namespace) -> int:
    from .swift_export import README_FILE, export_swift

    out = export_swift(args.run_dir, args.out)
    print(f"{out}: SWIFT initial conditions, parameters and EoS table (how to run: {out / README_FILE})")
    return 0


def cmd_movie(args: argparse.Namespace) -> int:
    from pathlib import Path

    from .plots.snapshot_figures import make_movie

    out = Path(args.out) if args.out else Path(args.run_dir) / "movie.gif"
    make_movie(args.run_dir, out, extent=args.extent, fps=args.fps)
    print(out)
    return 0


class _Parser(argparse.ArgumentParser):
    """argparse, its errors on one line (the usage is one ``--help`` away); the subcommands' parsers
    are of this class too."""

    def error(self, message: str):
        self.exit(2, f"{self.prog}: error: {_one_line(message)} (see `{self.prog} --help`)\n")


def build_parser() -> argparse.ArgumentParser:
    p = _Parser(
        prog="protoimpact",
        description="Collisions between protoplanets: SPH + self-gravity, aggregate analysis "
                    "(Nouda, Emori & Nakazawa 2009).",
    )
    p.add_argument("--version", action="version", version=f"protoimpact {__version__}")
    sub = p.add_subparsers(dest="command", metavar="COMMAND")

    b = sub.add_parser("bench", help="benchmark the engine (time per step, phases, gravity error, memory)")
    b.add_argument("--sizes", type=_sizes, default=[2_120, 21_200, 212_000],
                   help="comma-separated particle numbers (default: 2120,21200,212000)")
    b.add_argument("--convention", choices=["paper", "2h", "default", "both", "all"], default="all",
                   help="neighbour convention: paper (N_SPH=32 within h), 2h (N_SPH=50 within 2h), default "
                        "(N_SPH=32 within 2h, the runs' default), both (paper and 2h) or all")
    b.add_argument("--steps", type=_positive_int, default=20, help="steps timed per configuration (default 20)")
    b.add_argument("--sample", type=_positive_int, default=1000, help="particles checked against direct gravity")
    b.add_argument("--json", metavar="FILE", type=_output_file, help="also write the results as JSON")
    b.add_argument("--quiet", action="store_true", help="no progress messages")
    b.add_argument("--analysis", action="store_true",
                   help="time the aggregate analysis of a debris-like state instead of engine steps")
    b.add_argument("--collision", action="store_true",
                   help="time one whole collision (--x, --particles, --t-end) from relaxed bodies: wall time, "
                        "steps, phases, momentum drift")
    b.add_argument("--x", type=_positive_float, default=0.7, help="with --collision: r_min/(R_t + R_i) (default 0.7)")
    b.add_argument("--particles", type=int, default=21_200,
                   help="with --collision: particle number (default 21200)")
    b.add_argument("--t-end", type=_positive_float, default=14.3,
                   help="with --collision: end time in t_P (default 14.3)")
    b.add_argument("--viscosity", type=_viscosities, default=None,
                   help="with --collision: the artificial viscosities to time, one after the other, e.g. "
                        "'monaghan,balsara' (default: the runs' default)")
    b.set_defaults(func=cmd_bench)

    body = sub.add_parser("body", help="polytrope of a given mass: radius, K, central density and pressure, a(γ), b(γ); "
                                       "with --layers a differentiated body's hydrostatic profile (SPEC §10)")
    body.add_argument("--mass", type=float, required=True, help="mass in M⊕")
    body.add_argument("--gamma", type=float, default=4.0, help="polytropic exponent γ (default 4; with --layers, "
                                                               "of a polytrope layer)")
    body.add_argument("--k", type=float, default=None, help="polytropic constant K (default: eq. 16 for M⊕, R⊕)")
    body.add_argument("--json", nargs="?", const=True, default=None, metavar="FILE", type=_output_file,
                      help="print JSON; with --layers and FILE, write the summary there and the profile (SI) to "
                           "FILE's stem + .profile.csv beside it")
    from .config import MAX_PARTICLES
    from .planet import PLANET_KEYS, T_RHO_KEY

    keys = {key.name: key for key in PLANET_KEYS}
    body.add_argument("--layers", help="layers from the centre out, MATERIAL:MASS_FRACTION,… (e.g. iron:0.3,granite:0.7; "
                                       "a material by name or SWIFT ID, see `protoimpact eos`)")
    body.add_argument("--surface-pressure", type=float, help=keys["surface_pressure"].help())
    body.add_argument("--surface-temperature", type=float, help=keys["surface_temperature"].help())
    body.add_argument("--t-rho", help=T_RHO_KEY.help())
    body.add_argument("--particles", type=_count(MAX_PARTICLES),
                      help="with --layers: N, to check that every layer gets N_SPH + 1 particles or more")
    body.add_argument("--table", dest="tables", action="append", metavar="ID=PATH",
                      help="with --layers: the SESAME-style table file of a table material's ID (repeatable)")
    body.set_defaults(func=cmd_body)

    eos = sub.add_parser("eos", help="a material's pressure, sound speed and temperature at (ρ, u) or (ρ, T), in SI "
                                     "(SPEC §10); a grid as CSV")
    eos.add_argument("material", help="iron, granite, water, basalt (Tillotson 100–103), ideal-gas (0), polytrope "
                                      "(900), or a SWIFT material ID (a table's, with --table)")
    eos.add_argument("--rho", type=_eos_values, required=True,
                     help="density [kg/m³]: a number or START:STOP:N (N values, log-spaced)")
    eos.add_argument("--u", type=_eos_values, help="specific internal energy [J/kg]: a number or START:STOP:N")
    eos.add_argument("--temperature", type=_eos_values, help="temperature [K] instead of --u: a number or START:STOP:N")
    eos.add_argument("--gamma", type=float, help="γ of the ideal gas or the polytrope")
    eos.add_argument("--k", type=float, help="K of the polytrope (internal units)")
    eos.add_argument("--c-v", type=float, dest="c_v", help="C_V of the ideal gas [J/(kg K)], for its temperature")
    eos.add_argument("--table", help="a SWIFT SESAME-style table file (IDs 300–499, 902–999)")
    eos.add_argument("--json", metavar="FILE", type=_output_file, help="also write the result as JSON")
    eos.set_defaults(func=cmd_eos)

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

    an = sub.add_parser("analyze", help="central body, isolated particles, aggregates, their orbits and classes, "
                                        "redistribution and outcome of a snapshot (protoimpact or SWIFT)")
    an.add_argument("snapshot", help="HDF5 snapshot")
    an.add_argument("--json", metavar="FILE", type=_output_file, help="also write the full result as JSON")
    an.add_argument("--impactor-ids", type=_id_range, metavar="START:STOP",
                    help="foreign snapshots: impactor ParticleIDs range START <= id < STOP")
    an.add_argument("--impactor-material", type=int, metavar="ID", help="foreign snapshots: impactor MaterialIDs value")
    an.add_argument("--gamma", type=float, help="γ for the mass–radius relation and c when SoundSpeeds is absent "
                                                "(default: the snapshot's, else 4)")
    an.add_argument("--target-radius", type=float, help="R_t in R⊕ (default: the snapshot's, else R(M_t) of the "
                                                        "mass–radius relation, SPEC §2)")
    an.add_argument("--target-mass", type=float, help="M_t in M⊕ (default: the snapshot's, else the target-origin mass)")
    an.add_argument("--l-ini", type=float, help="L_ini in internal units (default: the snapshot's, else its own L_z)")
    from .analysis import ANALYSIS_KEYS

    for key in ANALYSIS_KEYS:  # (the Hill distance's flag keeps its short name)
        flag = "--hill-au" if key.name == "hill_distance_au" else "--" + key.name.replace("_", "-")
        an.add_argument(flag, dest=key.name, type=key.kind, choices=key.choices, default=None, help=key.help())
    an.set_defaults(func=cmd_analyze)

    sw = sub.add_parser("sweep", help="run a sweep over x (and mass ratio, v_∞, γ; or impact angle × speed) into a sweep folder with "
                                      "catalogue, summary and report")
    for key, text in SWEEP_GRID_FLAGS.items():
        sw.add_argument("--" + key.replace("_", "-"), dest="grid_" + key, default=None, help=text)
    for key in RUN_FLAGS:
        if key not in SWEEP_GRID_FLAGS:
            _add_run_flag(sw, key)
    sw.add_argument("--config", metavar="TOML", help="sweep file: run options, grid lists, refine_depth, refine_tolerance, "
                    "target_particles, start_factor")
    from .sweep.presets import PRESETS

    sw.add_argument("--preset", choices=list(PRESETS),
                    help="quick: 2,120 particles, 11 x values, ≤ 15 min on 2 cores; paper: 21,200 particles, x = 0.1 … "
                         "2.0 every 0.05 plus 0.05, 2.5; map-q, map-vinf, map-gamma: a plane of the outcome map "
                         "(docs/maps.md) at 2,120 particles (--target-particles 20000: 21,200)")
    from .sweep.plan import SWEEP_KEYS

    for key in SWEEP_KEYS:
        sw.add_argument("--" + key.name.replace("_", "-"), dest=key.name, type=key.kind, default=None, help=key.help())
    sw.add_argument("--out", metavar="DIR", required=True, help="sweep folder (created, or resumed if it is this sweep's)")
    sw.add_argument("--workers", type=_process_count, default=None, help="local processes (default: cores / threads)")
    sw.add_argument("--threads", type=_process_count, default=None,
                    help="engine threads per run (default: 1 below 10,000 particles, else all cores)")
    sw.add_argument("--scheduler", metavar="ADDRESS", help="run on a Dask distributed scheduler, e.g. tcp://host:8786")
    sw.add_argument("--worker-timeout", metavar="SECONDS", type=_positive_float, default=None,
                    help="with --scheduler: stop the sweep when the cluster has had no workers this long "
                         "(default 600; the runs left stay queued for the next sweep)")
    sw.add_argument("--adopt", metavar="CSV", action="append", default=[],
                    help="another sweep's summary.csv: its finished runs of this sweep (same run options) count as "
                         "done here, not run again (repeatable)")
    sw.add_argument("--quiet", action="store_true", help="no progress bar or messages")
    sw.set_defaults(func=cmd_sweep)

    rp = sub.add_parser("report", help="summary CSV, figures, Table 3 and the HTML report of a sweep folder")
    rp.add_argument("sweep_dir")
    rp.add_argument("--reanalyze", action="store_true",
                    help="first re-run the analysis of every finished run (after a change of its rules)")
    rp.set_defaults(func=cmd_report)

    pl = sub.add_parser("plot", help="x–y projection of a snapshot by origin, and its aggregate map")
    pl.add_argument("snapshot")
    pl.add_argument("--out", type=_output_file, help="PNG file (default: next to the snapshot)")
    pl.add_argument("--extent", type=_positive_float, default=None,
                    help="half width of the projection in R⊕ (default: all)")
    pl.add_argument("--map-extent", type=_positive_float, default=None,
                    help="half width of the aggregate map in R⊕ (default: one that holds every aggregate drawn)")
    pl.add_argument("--no-aggregates", action="store_true", help="skip the aggregate map")
    pl.set_defaults(func=cmd_plot)

    mv = sub.add_parser("movie", help="animated GIF of a run's snapshots")
    mv.add_argument("run_dir")
    mv.add_argument("--out", type=_output_file, help="GIF file (default RUN_DIR/movie.gif)")
    mv.add_argument("--extent", type=_positive_float, default=None,
                    help="half width of every frame in R⊕ (default: frames that follow the debris)")
    mv.add_argument("--fps", type=_positive_int, default=4, help="frames per second (default 4)")
    mv.set_defaults(func=cmd_movie)

    ex = sub.add_parser("export-swift", help="a run folder as a SWIFT planetary run: initial conditions, parameter "
                                             "file, the polytrope's EoS table, README (docs/swift.md)")
    ex.add_argument("run_dir", metavar="RUN", help="run folder (its config.toml and snapshots/snapshot_0000.hdf5)")
    ex.add_argument("--out", metavar="DIR", required=True, help="output folder, must be new or empty")
    ex.set_defaults(func=cmd_export_swift)
    return p


def _one_line(text: object) -> str:
    """A message on one line (HDF5's and other libraries' messages hold newlines)."""
    return " ".join(str(text).split())


def main(argv: list[str] | None = None) -> int:
    """The command line.  Exit status: 0 done; 2 input refused before any work (a bad value, a
    missing or corrupt file); 1 work that failed (a full disk, a failed run of a sweep); 128 +
    the signal's number when SIGINT (130) or SIGTERM (143) stopped it; 70 an internal error (a
    bug: one line, and the traceback with PROTOIMPACT_DEBUG=1)."""
    parser = build_parser()
    args = parser.parse_args(argv)
    if not getattr(args, "func", None):
        parser.print_help()
        return 0
    from .stopping import interrupt_exit_code, stop_cleanly_on_signals

    stop_cleanly_on_signals()  # kill / a batch system's SIGTERM: checkpoint and stop like Ctrl-C
    try:
        return args.func(args)
    except KeyboardInterrupt:
        print("interrupted", file=sys.stderr)
        return interrupt_exit_code()
    except (ValueError, OSError, RuntimeError) as exc:
        # a refusal (2), unless the error says it is a failure of work under way (exit_status 1:
        # a failed run, a file that could not be written, a sweep that stopped)
        print(f"protoimpact: error: {_one_line(exc)}", file=sys.stderr)
        return getattr(exc, "exit_status", 2)
    except Exception as exc:  # a bug: said in one line, not a traceback (which PROTOIMPACT_DEBUG=1 shows)
        if os.environ.get("PROTOIMPACT_DEBUG"):
            raise
        print(f"protoimpact: internal error: {type(exc).__name__}: {_one_line(exc)} (a bug; "
              "PROTOIMPACT_DEBUG=1 shows where)", file=sys.stderr)
        return 70


def app() -> None:  # console-script entry point
    sys.exit(main())


if __name__ == "__main__":
    app()
