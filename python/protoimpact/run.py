"""One collision, end to end: bodies → encounter → engine run → snapshots, in a run folder.

Run folder::

    config.toml          the full configuration (``protoimpact run --config`` reads it back)
    run.json             provenance and status: code version, threads, host, bodies' relaxation
                         reports, encounter, steps, wall time, time per phase
    history.csv          energy, momentum and angular momentum about every ``history_every`` hydro steps
                         (at the gravity step that completes them)
    checkpoint.h5        the latest complete engine state (bitwise restart)
    analysis.json        the aggregate analysis of the final snapshot (SPEC §5–7), written by
                         :mod:`protoimpact.pipeline` once the run is done (this module knows no analysis)
    snapshots/snapshot_NNNN.hdf5   self-describing, in SWIFT's layout (:mod:`protoimpact.snapshot`)

Every file is written atomically (temporary name + rename).  A checkpoint is written after
every snapshot, every ``checkpoint_every`` wall-clock seconds and on Ctrl-C; ``resume`` restarts
from it.  Because the engine state in the checkpoint is complete (positions, velocities, h,
accelerations, n_SPH, time, dt) and the snapshot schedule is fixed by the configuration, a
resumed run takes exactly the same steps as an uninterrupted one and ends bit for bit in the
same state at the same thread count (rayon reductions run in a fixed order).
"""

from __future__ import annotations

import contextlib
import csv
import fcntl
import io
import json
import os
import platform
import socket
import time
from dataclasses import dataclass
from datetime import datetime, timezone
from pathlib import Path
from typing import Any, Callable

import numpy as np

from . import __version__, units
from .bodies import BodyRequest, RelaxSettings, get_body
from .config import ConfigError, RunConfig, dump_toml, load_config
from .encounter import Encounter
from .engine import Simulation, num_threads, simd_info
from .files import (DiskFull, atomic_hdf5, checked_dataset, remove_stale_temporaries, verify_hdf5, write_json_atomic,
                    write_text_atomic)
from .layered_body import LayeredBodyRequest, distinct_materials, get_layered_body
from .materials import temperatures
from .snapshot import (MATERIAL_IMPACTOR, MATERIAL_TARGET, ORIGIN_IMPACTOR, ORIGIN_TARGET, Collision, Snapshot,
                       write_snapshot)
from .state_file import read_state, state_problem, write_state
from .stopping import raise_if_stop_requested

__all__ = ["RunFolder", "prepare_run_folder", "start_run", "resume_run", "RunError", "RunFolderInUse", "RunFailed", "snapshot_times",
           "build_initial_conditions", "body_requests", "relaxed_body", "run_eos", "describe_collision", "run_lock",
           "record_lost_run", "HISTORY_COLUMNS", "SWITCH_COLUMNS", "history_columns"]

HISTORY_COLUMNS = ("step", "time", "time_tP", "dt", "e_kin", "e_int", "e_grav", "e_tot",
                   "px", "py", "pz", "lx", "ly", "lz")
#: with the Balsara switch (SPEC §11), the history also records the mean factor f and the fraction of
#: the particles whose viscosity it cuts to less than a tenth
SWITCH_COLUMNS = ("switch_mean", "switch_below_0_1")


def history_columns(config: RunConfig) -> tuple[str, ...]:
    """The columns of a run's history (history.csv, its checkpoints)."""
    return HISTORY_COLUMNS + (SWITCH_COLUMNS if config.viscosity == "balsara" else ())


class RunError(RuntimeError):
    """A run that cannot start or continue (the message says why and what to do)."""


class RunFolderInUse(RunError):
    """Another process holds the run folder's lock."""


class RunFailed(RunError):
    """A run that started and failed (a full disk, a numerical breakdown): run.json says
    ``failed`` with the reason, and the run can be resumed from its last checkpoint."""

    exit_status = 1  # of the command (protoimpact.cli): a failure, not a refused input

    def __init__(self, message: str, disk_full: bool = False) -> None:
        super().__init__(message, disk_full)
        self.disk_full = disk_full  # a sweep stops handing out runs to a full disk

    def __str__(self) -> str:
        return str(self.args[0])


def _now() -> str:
    return datetime.now(timezone.utc).isoformat(timespec="seconds")


def snapshot_times(config: RunConfig) -> list[float]:
    """Snapshot times [t_P]: 0, Δ, 2Δ, … and t_end."""
    step = config.snapshot_every
    count = int(np.floor(config.t_end / step * (1 + 1e-12)))
    times = [k * step for k in range(count + 1)]
    if config.t_end - times[-1] > 1e-9 * config.t_end:
        times.append(config.t_end)
    else:
        times[-1] = config.t_end
    return times


# ----------------------------------------------------------------------------------------
# initial conditions
# ----------------------------------------------------------------------------------------
@dataclass
class InitialConditions:
    """The particles of a run's start (internal units); ``material`` and ``u`` (SWIFT IDs and specific
    internal energies, SPEC §10) for layered bodies, None for the paper's polytropes; ``target`` and
    ``impactor`` the body models (:meth:`RunConfig.bodies`)."""

    positions: np.ndarray
    velocities: np.ndarray
    masses: np.ndarray
    h: np.ndarray
    origin: np.ndarray
    target: Any
    impactor: Any
    encounter: Encounter
    bodies: dict[str, dict[str, Any]]
    material: np.ndarray | None = None
    u: np.ndarray | None = None


def body_requests(config: RunConfig) -> tuple[Any, Any]:
    """The two relaxed-body requests of a run (shared through the cache by every run alike): of
    polytropes (:class:`protoimpact.bodies.BodyRequest`) or of layered bodies (SPEC §10,
    :class:`protoimpact.layered_body.LayeredBodyRequest`)."""
    target, impactor = config.bodies()
    # the bodies are relaxed with the engine's default viscosity, the paper's, whatever the run's: runs
    # that differ only in their viscosity start from the same bodies (and the cache keys stay 0.2's)
    engine = {k: v for k, v in config.engine_params().items() if k != "viscosity"}
    relax = RelaxSettings(relax_time=config.relax_time, damping_time=config.damping_time,
                          check_time=config.check_time)
    n_t, n_i = config.particle_split()
    if not config.layered:
        return (BodyRequest(n=n_t, polytrope=target, engine=engine, relax=relax, seed=config.seed),
                BodyRequest(n=n_i, polytrope=impactor, engine=engine, relax=relax, seed=config.seed + 1))
    # a layered body relaxes with gravity on every hydro step (its own far_ratio of 1: the far field's
    # longer steps drain u from a body at rest, protoimpact.layered_body.ENGINE_DEFAULTS), whatever the run's
    engine.pop("far_ratio")
    return (LayeredBodyRequest(planet=target, n=n_t, seed=config.seed, relax=relax, engine=engine),
            LayeredBodyRequest(planet=impactor, n=n_i, seed=config.seed + 1, relax=relax, engine=engine))


def relaxed_body(request: Any, progress: Callable[[str], None] | None = None) -> Any:
    """The relaxed body of a request of :func:`body_requests`, from the cache or relaxed there."""
    if isinstance(request, LayeredBodyRequest):
        return get_layered_body(request, progress=progress)
    return get_body(request, progress=progress)


def _body_record(request: Any, body: Any) -> dict[str, Any]:
    """run.json's entry of a body: a polytrope's relaxation report; a layered body's description as
    `protoimpact body --layers --json` gives it (:meth:`protoimpact.planet.Planet.summary`) with its
    relaxation report under "relaxation"."""
    if isinstance(request, LayeredBodyRequest):
        return {**request.planet.summary(request.counts()), "relaxation": body.report}
    return body.report


def run_eos(config: RunConfig) -> dict[str, Any]:
    """The EOS keywords of the run's :class:`Simulation` (and of its restore): γ and K of the paper's
    polytrope (SPEC §2), or the layered bodies' materials (SPEC §10), each ID once."""
    if not config.layered:
        return {"gamma": config.gamma, "K": config.bodies()[0].k}
    return {"materials": distinct_materials(*config.bodies())}


def new_simulation(config: RunConfig, ic: InitialConditions) -> Simulation:
    """The run's engine simulation of its initial conditions (the run's EOS and engine parameters)."""
    thermal = {} if ic.material is None else {"material": ic.material, "u": ic.u}  # (SPEC §10)
    return Simulation(ic.positions, ic.velocities, ic.masses, ic.h, ic.origin, **run_eos(config), **thermal,
                      **config.engine_params())


def build_initial_conditions(config: RunConfig, progress: Callable[[str], None] | None = None) -> InitialConditions:
    """Relaxed target and impactor placed on the encounter orbit (SPEC §2–3, layered bodies §10)."""
    req_t, req_i = body_requests(config)
    target, impactor = config.bodies()
    encounter = config.encounter()
    body_t = relaxed_body(req_t, progress)
    body_i = relaxed_body(req_i, progress)
    # Equal particle masses m₀ = (M_t + M_i)/N (SPEC §2) make the bodies' particle masses N_t m₀ and
    # N_i m₀ differ slightly from M_t and M_i; split the relative orbit with those, so that the
    # centre of mass is exactly at rest at the origin (SPEC §3).
    m0 = (target.mass + impactor.mass) / config.particles
    w_t = -body_i.n / config.particles
    w_i = body_t.n / config.particles
    pos = np.concatenate([body_t.positions + w_t * encounter.rel_position,
                          body_i.positions + w_i * encounter.rel_position])
    vel = np.concatenate([np.broadcast_to(w_t * encounter.rel_velocity, body_t.positions.shape),
                          np.broadcast_to(w_i * encounter.rel_velocity, body_i.positions.shape)])
    origin = np.concatenate([np.full(body_t.n, ORIGIN_TARGET), np.full(body_i.n, ORIGIN_IMPACTOR)]).astype(np.int32)
    thermal = {}
    if config.layered:  # each particle's material and u from its body's relaxation (SPEC §10)
        thermal = {"material": np.concatenate([body_t.material, body_i.material]).astype(np.uint32),
                   "u": np.concatenate([body_t.u, body_i.u])}
    return InitialConditions(
        positions=np.ascontiguousarray(pos), velocities=np.ascontiguousarray(vel),
        masses=np.full(config.particles, m0), h=np.concatenate([body_t.h, body_i.h]), origin=origin,
        target=target, impactor=impactor, encounter=encounter,
        bodies={"target": _body_record(req_t, body_t), "impactor": _body_record(req_i, body_i)}, **thermal)


# ----------------------------------------------------------------------------------------
# run folder
# ----------------------------------------------------------------------------------------
class RunFolder:
    """Paths of a run folder (see the module docstring)."""

    def __init__(self, path: str | os.PathLike) -> None:
        self.path = Path(path)

    config = property(lambda self: self.path / "config.toml")
    info = property(lambda self: self.path / "run.json")
    history = property(lambda self: self.path / "history.csv")
    checkpoint = property(lambda self: self.path / "checkpoint.h5")
    analysis = property(lambda self: self.path / "analysis.json")
    snapshots = property(lambda self: self.path / "snapshots")

    def snapshot(self, index: int) -> Path:
        return self.snapshots / f"snapshot_{index:04d}.hdf5"

    def snapshot_files(self) -> list[Path]:
        return sorted(self.snapshots.glob("snapshot_[0-9][0-9][0-9][0-9].hdf5"))

    def final_snapshot(self) -> Path:
        files = self.snapshot_files()
        if not files:
            raise RunError(f"{self.path}: no snapshots")
        return files[-1]

    def read_info(self) -> dict[str, Any]:
        try:
            return json.loads(self.info.read_text())
        except (OSError, ValueError) as exc:
            raise RunError(f"{self.info}: cannot read the run record ({exc})") from None


def prepare_run_folder(path: str | os.PathLike) -> RunFolder:
    """Creates the folder; refuses a non-empty or unwritable one (before any work)."""
    folder = RunFolder(path)
    p = folder.path
    if p.exists() and not p.is_dir():
        raise RunError(f"output {p} exists and is not a folder")
    if p.is_dir() and any(child.name != ".lock" for child in p.iterdir()):  # a lone lock: a start killed at once
        raise RunError(f"output folder {p} is not empty: choose another --out, or continue it with "
                       f"`protoimpact run --resume {p}`")
    try:
        p.mkdir(parents=True, exist_ok=True)
        probe = p / ".write-test"
        probe.write_text("")
        probe.unlink()
    except OSError as exc:
        if DiskFull.raised_by(exc):
            raise DiskFull(p) from None
        raise RunError(f"output folder {p} is not writable ({exc.strerror or exc})") from None
    return folder


# ----------------------------------------------------------------------------------------
# checkpoints
# ----------------------------------------------------------------------------------------
def write_checkpoint(folder: RunFolder, sim: Simulation, *, next_snapshot: int, history: list[tuple],
                     wall_time: float, config: RunConfig) -> None:
    state = sim.checkpoint()
    with atomic_hdf5(folder.checkpoint) as f:
        write_state(f.create_group("state"), state)
        columns = history_columns(config)
        checked_dataset(f, "history", np.array(history, dtype=float).reshape(-1, len(columns)))
        f.attrs["history_columns"] = ",".join(columns)
        f.attrs["next_snapshot"] = next_snapshot
        f.attrs["wall_time_s"] = wall_time
        f.attrs["config_digest"] = config.digest()
        f.attrs["version"] = __version__
        f.attrs["threads"] = num_threads()
        f.attrs["simd"] = simd_info()["level"]


def read_checkpoint(folder: RunFolder, config: RunConfig) -> dict[str, Any]:
    """The checkpoint's contents; RunError naming the file and problem if corrupt (its checksum
    included) or foreign."""
    import h5py

    path = folder.checkpoint
    refuse = "refusing to resume from it (delete it to run again from the start)"
    try:
        with h5py.File(path, "r") as f:
            damage = verify_hdf5(f)
            if damage:
                raise RunError(f"corrupt checkpoint {path}: {damage}; {refuse}")
            state = read_state(f["state"])
            out = {
                "state": state,
                "history": [tuple(row) for row in f["history"][()]],
                "next_snapshot": int(f.attrs["next_snapshot"]),
                "wall_time_s": float(f.attrs["wall_time_s"]),
                "config_digest": str(f.attrs["config_digest"]),
                "threads": int(f.attrs["threads"]),
                "simd": str(f.attrs.get("simd", "")),  # (not in checkpoints before 0.3)
            }
    except (OSError, KeyError, ValueError) as exc:
        raise RunError(f"corrupt checkpoint {path}: {' '.join(str(exc).split())}; {refuse}") from None
    if out["config_digest"] != config.digest():
        raise RunError(f"checkpoint {path} was written for a different configuration than {folder.config}")
    problem = state_problem(state, config.particles)
    if problem:
        raise RunError(f"corrupt checkpoint {path}: {problem}")
    return out


# ----------------------------------------------------------------------------------------
# the run
# ----------------------------------------------------------------------------------------
def _history_row(sim: Simulation, config: RunConfig) -> tuple:
    d = sim.diagnostics()
    p, l = d["momentum"], d["angular_momentum"]
    row = (sim.steps, sim.time, sim.time / units.T_P, sim.dt, d["kinetic"], d["internal"], d["gravitational"],
           d["total"], p[0], p[1], p[2], l[0], l[1], l[2])
    if config.viscosity == "balsara":
        f = sim.viscosity_switch
        row += (float(f.mean()), float(np.mean(f < 0.1)))
    return row


def _history_csv(history: list[tuple], config: RunConfig) -> str:
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(history_columns(config))
    for row in history:
        w.writerow([int(row[0])] + [repr(float(v)) for v in row[1:]])
    return buf.getvalue()


def describe_collision(config: RunConfig) -> Collision:
    """What every snapshot of the run says about its collision (the analysis reads it there): the
    bodies' masses and radii — the polytropes' or the layered profiles' (SPEC §10) — and layers."""
    return Collision.of_bodies(*config.bodies(), config.encounter(),
                               **{key: getattr(config, key) for key in Collision.run_settings()
                                  if key not in ("target_mass", "separation")})


def _thermal_fields(sim: Simulation, config: RunConfig) -> dict[str, np.ndarray]:
    """The snapshot's fields of the energy equation (SPEC §10): each particle's u, material and T
    (SWIFT's InternalEnergies, MaterialIDs and our Temperatures); for the paper's barotrope, u of
    P = K ρ^γ and the bodies' IDs 900/901, as they always were."""
    rho, origin = sim.density, sim.tags
    if not config.layered:
        return {"internal_energy": sim.pressure / ((config.gamma - 1.0) * rho),
                "material": np.where(origin == ORIGIN_IMPACTOR, MATERIAL_IMPACTOR, MATERIAL_TARGET)}
    u, material = sim.u, sim.material_ids
    return {"internal_energy": u, "material": material,
            "temperature": temperatures(run_eos(config)["materials"], material, rho, u)}


def _snapshot_of(sim: Simulation, config: RunConfig, collision: Collision, index: int, name: str) -> Snapshot:
    rho, p = sim.density, sim.pressure
    acc_h, acc_g = sim.acc_hydro, sim.acc_grav
    origin = sim.tags.astype(np.int8)
    fields = {
        "positions": sim.positions, "velocities": sim.velocities, "masses": sim.masses, "h": sim.h,
        "density": rho, "pressure": p, "sound_speed": sim.sound_speed, "potential": sim.potential,
        "acceleration": acc_h + acc_g, "acc_hydro": acc_h, "n_sph": sim.n_sph,
        "ids": np.arange(len(rho), dtype=np.uint64), "origin": origin, **_thermal_fields(sim, config),
    }
    if config.viscosity == "balsara":  # (without the switch f is 1 everywhere: nothing to write)
        fields["viscosity_switch"] = sim.viscosity_switch
    return Snapshot(time=sim.time, fields=fields, collision=collision,
                    parameters={**config.to_dict(), "snapshot_index": index}, step=sim.steps, run_name=name)


class _Progress:
    """tqdm bar over simulated time in t_P; silent when ``quiet``."""

    def __init__(self, config: RunConfig, start_t_p: float, quiet: bool) -> None:
        self.bar = None
        self.last = 0.0
        if not quiet:
            from tqdm import tqdm

            self.bar = tqdm(total=config.t_end, initial=start_t_p, unit="t_P", dynamic_ncols=True,
                            bar_format="{l_bar}{bar}| {n:.3f}/{total:.2f} t_P [{elapsed}<{remaining}{postfix}]")

    def update(self, sim: Simulation, force: bool = False) -> None:
        if self.bar is None:
            return
        now = time.monotonic()
        if force or now - self.last > 0.5:
            self.last = now
            self.bar.n = min(sim.time / units.T_P, self.bar.total)
            self.bar.set_postfix_str(f"step {sim.steps}, dt {sim.dt / units.T_P:.2e} t_P", refresh=False)
            self.bar.refresh()

    def message(self, text: str) -> None:
        if self.bar is not None:
            self.bar.write(text)

    def close(self) -> None:
        if self.bar is not None:
            self.bar.close()


@contextlib.contextmanager
def run_lock(folder: RunFolder, wait: bool):
    """One process at a time works in a run folder (``fcntl.flock`` on ``.lock``); the lock dies
    with its process, so a killed run never blocks its resumption."""
    handle = open(folder.path / ".lock", "a+")
    try:
        try:
            fcntl.flock(handle, fcntl.LOCK_EX | (0 if wait else fcntl.LOCK_NB))
        except BlockingIOError:
            raise RunFolderInUse(f"run folder {folder.path} is in use by another process") from None
        yield
    finally:
        handle.close()


#: how long a coordinator waits for a dead worker's run lock to be let go [s]: the kernel closes a
#: killed process's files one by one, so the pool can see the worker gone (its sentinel pipe
#: closed) a moment before the lock on the run folder is released
LOST_RUN_PATIENCE = 5.0


def record_lost_run(path: str | os.PathLike, reason: str, patience: float = LOST_RUN_PATIENCE) -> bool:
    """For a coordinator whose worker died with a run (killed, out of memory): when no process
    works in the run folder — its lock is free, or freed within ``patience`` seconds — and its
    run.json still says 'running' — nobody marked it, so its process is gone — marks it 'failed'
    with ``reason``.  Returns whether it did."""
    folder = RunFolder(path)
    if not folder.info.is_file():
        return False
    deadline = time.monotonic() + patience
    while True:
        try:
            with run_lock(folder, wait=False):
                info = folder.read_info()
                if info.get("status") != "running":
                    return False
                info.update(status="failed", error=reason)
                write_json_atomic(folder.info, info)
                return True
        except RunFolderInUse:  # a process still stops it, or a dead one's files are still closing
            if time.monotonic() >= deadline:
                return False
            time.sleep(0.05)
        except (RunError, OSError):  # unreadable or unwritable: leave it
            return False


def start_run(config: RunConfig, out: str | os.PathLike, *, quiet: bool = False,
              log: Callable[[str], None] | None = None) -> RunFolder:
    """Runs ``config`` from the start into the new folder ``out`` (which must be empty)."""
    folder = prepare_run_folder(out)
    with run_lock(folder, wait=False):
        return _start_locked(folder, config, quiet, log)


def _start_locked(folder: RunFolder, config: RunConfig, quiet: bool, log) -> RunFolder:
    write_text_atomic(folder.config, dump_toml(config, f"protoimpact {__version__} run configuration"))
    folder.snapshots.mkdir(exist_ok=True)
    info = _new_info(config)
    write_json_atomic(folder.info, info)
    with _failure_recorded(folder, info):
        ic = build_initial_conditions(config, progress=log)
        info["bodies"] = ic.bodies
        info["encounter"] = ic.encounter.summary()
        info["n_target"], info["n_impactor"] = config.particle_split()
        write_json_atomic(folder.info, info)
        sim = new_simulation(config, ic)
    return _drive(folder, config, sim, info, next_snapshot=0, history=[], wall_before=0.0, quiet=quiet)


@contextlib.contextmanager
def _failure_recorded(folder: RunFolder, info: dict[str, Any]):
    """Before the run loop (relaxing the bodies, building the simulation): a failure or an
    interrupt is recorded in run.json, which never stays 'running' for a run nobody runs."""
    def stopped(status: str, exc: BaseException | None = None) -> None:
        _write_status(folder, info, status, exc)

    try:
        yield
    except KeyboardInterrupt:
        stopped("interrupted")
        raise
    except Exception as exc:
        _record_failure(folder, stopped, exc)


def _write_status(folder: RunFolder, info: dict[str, Any], status: str, exc: BaseException | None = None) -> None:
    """run.json with ``status`` and, for a failure, the error ``exc``."""
    info["status"] = status
    if exc is not None:
        info["error"] = f"{type(exc).__name__}: {exc}"
    write_json_atomic(folder.info, info)


def resume_run(out: str | os.PathLike, *, quiet: bool = False, log: Callable[[str], None] | None = None,
               wait: bool = False) -> RunFolder:
    """Continues the run in folder ``out`` from its checkpoint (or from the start if it has none).

    ``wait``: if another process works in the folder, wait for it instead of failing."""
    folder = RunFolder(out)
    if not folder.config.is_file():
        raise RunError(f"{folder.path} is not a run folder (no config.toml)")
    with run_lock(folder, wait=wait):
        for place in (folder.path, folder.snapshots):  # left by a process killed while it wrote them
            remove_stale_temporaries(place)
        return _resume_locked(folder, quiet, log)


def _resume_locked(folder: RunFolder, quiet: bool, log) -> RunFolder:
    try:
        config = load_config(folder.config)
    except ConfigError as exc:
        raise RunError(f"cannot resume {folder.path}: {exc}") from None
    info = folder.read_info() if folder.info.exists() else _new_info(config)
    if info.get("status") == "done":
        if log:
            log(f"{folder.path}: run already finished")
        return folder
    folder.snapshots.mkdir(exist_ok=True)
    if not folder.checkpoint.exists():
        if log:
            log(f"{folder.path}: no checkpoint yet, starting from the beginning")
        with _failure_recorded(folder, info):
            ic = build_initial_conditions(config, progress=log)
            info.update(bodies=ic.bodies, encounter=ic.encounter.summary())
            sim = new_simulation(config, ic)
        return _drive(folder, config, sim, info, next_snapshot=0, history=[], wall_before=0.0, quiet=quiet)
    ck = read_checkpoint(folder, config)
    if ck["threads"] != num_threads() and log:
        log(f"warning: checkpoint written with {ck['threads']} threads, resuming with {num_threads()}: "
            "the result will not be bitwise identical to an uninterrupted run")
    level = simd_info()["level"]
    if ck["simd"] and ck["simd"] != level and "avx512" in (ck["simd"], level) and log:
        # (scalar and avx2 give the same bits; avx512 differs in round-off: docs/engine.md)
        log(f"warning: checkpoint written with SIMD level {ck['simd']}, resuming with {level}: "
            "the result will not be bitwise identical to an uninterrupted run")
    # (the checkpoint's state holds u and the material IDs: SPEC §10's runs resume bit for bit too)
    sim = Simulation.restore(ck["state"], **run_eos(config), **config.engine_params())
    info.setdefault("resumed", []).append({"at": _now(), "time_tP": sim.time / units.T_P, "step": sim.steps})
    return _drive(folder, config, sim, info, next_snapshot=ck["next_snapshot"], history=ck["history"],
                  wall_before=ck["wall_time_s"], quiet=quiet)


def _new_info(config: RunConfig) -> dict[str, Any]:
    return {
        "code": "protoimpact", "version": __version__, "config_digest": config.digest(),
        "status": "running", "started": _now(), "host": socket.gethostname(),
        "platform": platform.platform(), "python": platform.python_version(), "threads": num_threads(),
        "simd": simd_info()["level"],
    }


def _drive(folder: RunFolder, config: RunConfig, sim: Simulation, info: dict[str, Any], *, next_snapshot: int,
           history: list[tuple], wall_before: float, quiet: bool) -> RunFolder:
    times = snapshot_times(config)
    collision = describe_collision(config)
    started = time.perf_counter()
    last_checkpoint = time.monotonic()
    progress = _Progress(config, sim.time / units.T_P, quiet)
    info["status"] = "running"
    write_json_atomic(folder.info, info)

    def wall() -> float:
        return wall_before + time.perf_counter() - started

    def save_checkpoint(next_index: int) -> None:
        nonlocal last_checkpoint
        write_checkpoint(folder, sim, next_snapshot=next_index, history=history, wall_time=wall(), config=config)
        write_text_atomic(folder.history, _history_csv(history, config))
        last_checkpoint = time.monotonic()

    index = next_snapshot
    at_snapshot = False  # advance_to reached times[index]; the snapshot is not written yet

    def record_history(s: Simulation) -> None:
        # rows come between gravity steps (where the state is synchronised): the first after
        # every history_every hydro steps
        if s.steps - history[-1][0] >= config.history_every:
            history.append(_history_row(s, config))

    def write_reached_snapshot() -> None:
        nonlocal index, at_snapshot
        if history[-1][0] != sim.steps:  # the snapshot's step gets a history row
            history.append(_history_row(sim, config))
        path = folder.snapshot(index)
        write_snapshot(path, _snapshot_of(sim, config, collision, index, folder.path.name))
        # read back at once: a file the disk did not keep is found while its state is in memory,
        # and before the checkpoint that would skip it on resume
        _check_snapshot(path)
        index += 1
        at_snapshot = False

    def on_step(s: Simulation) -> bool:
        # a signal whose KeyboardInterrupt Python dropped, or one to be delivered again (protoimpact.stopping)
        raise_if_stop_requested("stop requested")
        record_history(s)
        # not at a snapshot time: the snapshot is written (and a checkpoint saved) right after this step,
        # and a checkpoint taken before it would resume, after a crash, to a state with no ρ or P to
        # write that snapshot from (restored states have none until their next step)
        snapshot_due = s.time >= times[index] * units.T_P
        if time.monotonic() - last_checkpoint > config.checkpoint_every and not snapshot_due:
            save_checkpoint(index)
        progress.update(s)
        return True

    def stopped(status: str, exc: BaseException | None = None) -> None:
        progress.close()
        info.update(wall_time_s=wall(), steps=sim.steps, time_tP=sim.time / units.T_P)
        _write_status(folder, info, status, exc)

    try:
        try:
            if not history:
                history.append(_history_row(sim, config))
            sim.reset_timers()
            while index < len(times):
                sim.advance_to(times[index] * units.T_P, on_step, every=1)
                at_snapshot = True
                write_reached_snapshot()
                save_checkpoint(index)
                progress.update(sim, force=True)
            for k in range(len(times)):  # every snapshot, also those of earlier sessions, before "done"
                _check_snapshot(folder.snapshot(k))
        except KeyboardInterrupt:
            # the signal may land after a step and before its callback recorded the step's history row,
            # or after reaching a snapshot time and before the snapshot was written: finish those first
            # (a restored run has no ρ, P until its next step, so it could not write that snapshot)
            record_history(sim)
            if at_snapshot:
                write_reached_snapshot()
            save_checkpoint(index)
            stopped("interrupted")
            raise
    except Exception as exc:
        _record_failure(folder, stopped, exc)
    progress.close()
    timers = sim.timers()
    info.update(status="done", finished=_now(), wall_time_s=wall(), steps=sim.steps, time_tP=sim.time / units.T_P,
                phase_seconds_this_session=timers, snapshots=len(times))
    info.pop("error", None)
    write_json_atomic(folder.info, info)
    return folder


def _check_snapshot(path: Path) -> None:
    """RunError unless the snapshot at ``path`` reads back whole (its checksum included)."""
    from .snapshot import SnapshotError, read_snapshot

    try:
        read_snapshot(path)
    except SnapshotError as exc:
        raise RunError(f"snapshot unreadable after it was written: {exc}") from None


def _record_failure(folder: RunFolder, stopped: Callable[..., None], exc: Exception) -> None:
    """Marks the run failed in run.json (``stopped``) and raises :class:`RunFailed` with one line
    that says what failed and how to go on; the last checkpoint and the snapshots before it stay."""
    reason = " ".join(str(exc).split()) or type(exc).__name__
    try:
        stopped("failed", exc)
    except OSError as record:  # (the disk that failed the run may not take run.json either)
        reason += f"; run.json could not record the failure ({record})"
    raise RunFailed(f"{reason} — the run in {folder.path} stopped (status 'failed'); continue it from its last "
                    f"checkpoint with `protoimpact run --resume {folder.path}`",
                    disk_full=DiskFull.raised_by(exc)) from exc
