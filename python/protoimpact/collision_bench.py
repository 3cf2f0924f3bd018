"""One whole collision on the engine alone, timed (``protoimpact bench --collision``).

The initial conditions (the run's relaxed bodies on their encounter orbit) are made once
and saved to a file; :func:`run` then integrates them to ``t_end`` with nothing of
protoimpact but the engine's Python face (``protoimpact.engine``), stopping at every t_P as
a run stops for its snapshots, and reports the wall time, the steps, the time per phase and
the drift of momentum and angular momentum.  Because it needs no more than that face, this
file also runs under other installed versions of protoimpact (``scripts/engine_race.py``
loads it by path), so two engines are compared on the same particles in one sitting.
"""

from __future__ import annotations

import json
import math
import resource
import time
from typing import Any

import numpy as np

#: Engine parameters that the 0.1.0 engine does not know (dropped when running under it).
NEW_ENGINE_PARAMETERS = ("far_ratio", "far_tolerance")
#: The phase timers of either engine ("density" timed the EOS in 0.1.0, "eos" does now).
PHASES = ("tree", "neighbours", "density", "eos", "hydro", "gravity", "integrate")
#: What the neighbour lists did (engines with `list_skin`): searches with a skin, and the
#: groups whose lists were searched anew or filtered from the superset, summed over evaluations.
LIST_COUNTS = ("skin_searches", "groups_searched", "groups_filtered")
T_P = 2.0 * math.pi  # the Keplerian period at the target's surface, internal units (SPEC §1)


def save_initial_conditions(path: str, ic, engine_params: dict[str, Any], meta: dict[str, Any]) -> None:
    """Writes ``ic`` (a ``run.InitialConditions``) with the engine parameters to an .npz file."""
    np.savez(path, positions=ic.positions, velocities=ic.velocities, masses=ic.masses, h=ic.h,
             origin=ic.origin, gamma=ic.target.gamma, K=ic.target.k,
             params=json.dumps(engine_params), meta=json.dumps(meta))


def load_initial_conditions(path: str) -> dict[str, Any]:
    with np.load(path) as f:
        ic = {k: f[k] for k in ("positions", "velocities", "masses", "h", "origin")}
        ic.update(gamma=float(f["gamma"]), K=float(f["K"]), params=json.loads(str(f["params"])),
                  meta=json.loads(str(f["meta"])))
    return ic


def _momenta(sim) -> tuple[np.ndarray, float]:
    d = sim.diagnostics()
    return np.asarray(d["momentum"]), float(d["angular_momentum"][2])


def run(ic: dict[str, Any], t_end_tp: float, progress=None) -> dict[str, Any]:
    """Integrates ``ic`` from its start to ``t_end_tp`` t_P; the measurements as a dict."""
    from protoimpact import engine

    params = dict(ic["params"])
    if not hasattr(engine, "parameters"):  # protoimpact 0.1.0
        params = {k: v for k, v in params.items() if k not in NEW_ENGINE_PARAMETERS}
    wall0 = time.perf_counter()
    sim = engine.Simulation(ic["positions"], ic["velocities"], ic["masses"], ic["h"],
                            np.asarray(ic["origin"], dtype=np.int32), gamma=ic["gamma"], K=ic["K"], **params)
    p0, lz0 = _momenta(sim)
    scale = float(np.sum(ic["masses"] * np.linalg.norm(ic["velocities"], axis=1)))
    drift_max = 0.0
    stops = [min(float(k), t_end_tp) for k in range(1, int(math.ceil(t_end_tp)) + 1)]
    for stop in stops:
        sim.advance_to(stop * T_P)
        p, _ = _momenta(sim)
        drift_max = max(drift_max, float(np.linalg.norm(p - p0)) / scale)
        if progress:
            progress(f"t = {stop:g} t_P, {sim.steps} steps, {time.perf_counter() - wall0:.0f} s")
    wall = time.perf_counter() - wall0
    p, lz = _momenta(sim)
    timers = sim.timers()
    phases = {k: timers[k] for k in PHASES if k in timers}
    lists = {k: int(timers[k]) for k in LIST_COUNTS if k in timers}
    return {
        "engine_version": getattr(engine._core, "__version__", "?"),
        "N": int(len(ic["masses"])),
        "x": ic["meta"].get("x"),
        "threads": engine.num_threads(),
        "simd": engine.simd_info()["level"],
        "t_end_tP": t_end_tp,
        "wall_s": wall,
        "steps": int(sim.steps),
        "gravity_steps": int(getattr(sim, "far_steps", sim.steps)),
        "ms_per_step": 1e3 * wall / max(sim.steps, 1),
        "phases": phases,
        "lists": lists,
        "momentum_drift": float(np.linalg.norm(p - p0)) / scale,
        "momentum_drift_max": drift_max,
        "angular_momentum_drift": (lz - lz0) / abs(lz0),
        "peak_rss_mib": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0,
    }


#: the deepest bin of :func:`step_bins`: steps 2^K longer than the shortest (SWIFT and GADGET allow
#: far more; the gravity step here already takes up to 16 hydro steps)
DEEPEST_BIN = 8


def step_bins(dt: np.ndarray) -> dict[str, Any]:
    """What individual power-of-two time steps would give (docs/engine.md, "Individual time steps"):
    each particle's bin k = ⌊log₂(dt_i / dt_min)⌋ (at most :data:`DEEPEST_BIN`) from its own step
    limits ``dt`` (``Simulation.time_step``), the share of particles per bin, and the work of the hydro
    passes, Σ 2^-k / N of today's — an upper bound of the gain (no neighbour limiter, no overheads)."""
    dt = np.asarray(dt, dtype=float)
    dt_min = float(dt.min())
    k = np.minimum(np.floor(np.log2(dt / dt_min)), DEEPEST_BIN).astype(int)
    share = np.bincount(k, minlength=DEEPEST_BIN + 1) / len(dt)
    work = float(np.mean(2.0 ** -k))
    return {"dt_min": dt_min, "share": [round(float(x), 4) for x in share], "work": work, "gain": 1.0 / work}


def step_bins_over_run(config, times_tp, progress=None) -> list[dict[str, Any]]:
    """:func:`step_bins` of the run ``config`` (a :class:`protoimpact.config.RunConfig`) at each of
    ``times_tp`` [t_P], from its initial conditions."""
    from protoimpact import units
    from protoimpact.run import build_initial_conditions, new_simulation

    sim = new_simulation(config, build_initial_conditions(config))
    rows = []
    for t in times_tp:
        sim.advance_to(t * units.T_P)
        rows.append({"t_tP": t, "steps": int(sim.steps), **step_bins(sim.time_step)})
        if progress:
            progress(rows[-1])
    return rows

