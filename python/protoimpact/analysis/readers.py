"""Snapshots → ParticleSet: protoimpact's own files and SWIFT planetary snapshots.

SWIFT files use the same ``PartType0`` names.  What differs, and is converted here:

* units — read from the ``Units`` group (cgs factors) and converted to G = M⊕ = R⊕ = 1;
* smoothing length — SWIFT stores h with kernel support H = γ_K h (γ_K = 1.825742 for its cubic
  spline, Dehnen & Aly 2012); our M4 kernel has support 2h, so h_ours = γ_K h_SWIFT / 2;
* origin — from a ``ParticleIDs`` range or from ``MaterialIDs`` (options), since SWIFT has no
  ``Origin`` dataset;
* sound speed — ``SoundSpeeds`` when present, else c = √(γP/ρ) with a given γ.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np

from .. import units
from ..snapshot import SnapshotError, open_particle_file, read_snapshot
from .aggregates import AnalysisError
from .core import AnalysisParams, ParticleSet, analyze

__all__ = ["load_particles", "analyze_file", "SWIFT_CUBIC_KERNEL_GAMMA"]

SWIFT_CUBIC_KERNEL_GAMMA = 1.825742
_CGS_MASS = units.MASS_SI * 1e3
_CGS_LENGTH = units.LENGTH_SI * 1e2
_CGS_TIME = units.TIME_SI


def _is_protoimpact(path: Path) -> bool:
    import h5py

    try:
        with h5py.File(path, "r") as f:
            code = f["Header"].attrs.get("Code", b"") if "Header" in f else b""
            code = code.decode() if isinstance(code, bytes) else str(code)
            return code == "protoimpact" and "PartType0/Origin" in f
    except OSError as exc:
        raise SnapshotError(f"{path}: not a readable HDF5 file ({exc})") from None


def load_particles(path: str | Path, *, impactor_ids: tuple[int, int] | None = None,
                   impactor_material: int | None = None, gamma: float | None = None,
                   r_t: float | None = None, m_t: float | None = None, l_ini: float | None = None,
                   kernel_gamma: float = SWIFT_CUBIC_KERNEL_GAMMA) -> ParticleSet:
    """Reads a snapshot for the analysis.

    protoimpact snapshots carry everything (origin, parameters → R_t, M_t, γ, L_ini, viscosity).
    For other (SWIFT) snapshots give the impactor as an ID range [start, stop) or a MaterialIDs
    value; r_t [R⊕] and m_t [M⊕] default to the target-origin mass with R = (M/M⊕)^{1/4} (γ = 4,
    SPEC §2); gamma is needed only without a SoundSpeeds dataset; l_ini (internal units) defaults
    to the snapshot's own total L_z.
    """
    path = Path(path)
    if not path.is_file():
        raise SnapshotError(f"{path}: no such snapshot file")
    if _is_protoimpact(path):
        return _load_protoimpact(path, r_t=r_t, m_t=m_t, l_ini=l_ini, gamma=gamma)
    return _load_swift(path, impactor_ids=impactor_ids, impactor_material=impactor_material, gamma=gamma,
                       r_t=r_t, m_t=m_t, l_ini=l_ini, kernel_gamma=kernel_gamma)


def _load_protoimpact(path: Path, **override: Any) -> ParticleSet:
    from ..config import from_dict
    from ..polytrope import Polytrope

    snap = read_snapshot(path, require=("positions", "velocities", "masses", "h", "density", "pressure",
                                        "sound_speed", "origin"))
    p = snap.parameters
    known = {k: v for k, v in p.items() if k not in ("G", "K", "snapshot_index")}
    try:
        config = from_dict(known, f"{path} Parameters")
    except ValueError as exc:
        raise SnapshotError(f"{path}: cannot read the run parameters ({exc})") from None
    from ..run import make_run_encounter

    target = Polytrope.from_mass(config.target_mass, gamma=config.gamma)
    return ParticleSet(
        positions=snap["positions"], velocities=snap["velocities"], masses=snap["masses"], h=snap["h"],
        density=snap["density"], pressure=snap["pressure"], sound_speed=snap["sound_speed"], origin=snap["origin"],
        time=snap.time, r_t=_given(override["r_t"], target.radius), m_t=_given(override["m_t"], target.mass),
        gamma=_given(override["gamma"], config.gamma),
        l_ini=override["l_ini"] if override["l_ini"] is not None else make_run_encounter(config).l_ini,
        viscosity={"alpha": config.alpha, "beta": config.beta, "eta2": config.eta2},
        acc_hydro=snap.fields.get("acc_hydro"), source=str(path))


def _given(value: Any, default: Any) -> Any:
    """A user's value (checked by ParticleSet, so a 0 is refused, not replaced) or the default."""
    return default if value is None else value


def _unit(attrs: Any, key: str, path: Path) -> float:
    if key not in attrs:
        raise SnapshotError(f"{path}: Units group lacks '{key}'")
    value = float(np.ravel(attrs[key])[0])
    if not (math.isfinite(value) and value > 0):
        raise SnapshotError(f"{path}: unit '{key}' = {value} is not a positive number")
    return value


def _load_swift(path: Path, *, impactor_ids, impactor_material, gamma, r_t, m_t, l_ini, kernel_gamma) -> ParticleSet:
    names = {"positions": "Coordinates", "velocities": "Velocities", "masses": "Masses", "h": "SmoothingLengths",
             "density": "Densities", "pressure": "Pressures", "ids": "ParticleIDs"}
    with open_particle_file(path) as f:
        part = f["PartType0"]
        missing = [n for n in names.values() if n not in part]
        if missing:
            raise SnapshotError(f"{path}: missing dataset(s) {', '.join('PartType0/' + m for m in missing)}")
        if "Units" not in f:
            raise SnapshotError(f"{path}: no Units group, cannot convert to internal units")
        u = f["Units"].attrs
        um = _unit(u, "Unit mass in cgs (U_M)", path) / _CGS_MASS
        ul = _unit(u, "Unit length in cgs (U_L)", path) / _CGS_LENGTH
        ut = _unit(u, "Unit time in cgs (U_t)", path) / _CGS_TIME
        try:
            data = {k: part[n][()] for k, n in names.items()}
            sound = part["SoundSpeeds"][()] if "SoundSpeeds" in part else None
            material = part["MaterialIDs"][()] if "MaterialIDs" in part else None
        except OSError as exc:
            raise SnapshotError(f"{path}: a dataset cannot be read ({exc})") from None
        time_attr = f["Header"].attrs.get("Time", 0.0) if "Header" in f else 0.0
    n = len(data["masses"])
    for key, arr in data.items():
        if len(arr) != n:
            raise SnapshotError(f"{path}: PartType0/{names[key]} has {len(arr)} rows, expected {n}")
    ids = data["ids"]
    if impactor_ids is not None:
        start, stop = impactor_ids
        origin = ((ids >= start) & (ids < stop)).astype(np.int8)
    elif impactor_material is not None:
        if material is None:
            raise SnapshotError(f"{path}: no PartType0/MaterialIDs dataset to select the impactor by material")
        origin = (material == impactor_material).astype(np.int8)
    else:
        raise AnalysisError(f"{path}: not a protoimpact snapshot — tell the target and impactor apart with an "
                            "impactor ParticleIDs range or a MaterialIDs value")
    n_impactor = int(origin.sum())
    if n_impactor in (0, n):
        found = (f"MaterialIDs {', '.join(str(v) for v in np.unique(material)[:10])}" if impactor_ids is None
                 else f"ParticleIDs {int(ids.min())} … {int(ids.max())}")
        chosen = (f"ParticleIDs {impactor_ids[0]} ≤ id < {impactor_ids[1]}" if impactor_ids is not None
                  else f"MaterialIDs = {impactor_material}")
        raise AnalysisError(f"{path}: {chosen} selects {'none' if n_impactor == 0 else 'all'} of the {n} particles "
                            f"as the impactor (the file has {found}): both bodies must have particles")
    pos = data["positions"] * ul
    vel = data["velocities"] * (ul / ut)
    mass = data["masses"] * um
    rho = data["density"] * (um / ul**3)
    pressure = data["pressure"] * (um / (ul * ut**2))
    if sound is not None:
        c = sound * (ul / ut)
    elif gamma is not None:
        c = np.sqrt(gamma * np.maximum(pressure, 0.0) / rho)
    else:
        raise AnalysisError(f"{path}: no PartType0/SoundSpeeds dataset: give gamma to compute c = sqrt(γP/ρ)")
    target_mass = float(mass[origin == 0].sum())
    mt = m_t if m_t is not None else target_mass
    rt = r_t if r_t is not None else mt ** 0.25
    return ParticleSet(positions=pos, velocities=vel, masses=mass, h=data["h"] * ul * kernel_gamma / 2.0,
                       density=rho, pressure=pressure, sound_speed=c, origin=origin,
                       time=float(np.ravel(time_attr)[0]) * ut, r_t=rt, m_t=mt, gamma=gamma or 4.0,
                       l_ini=l_ini, source=str(path))


def analyze_file(path: str | Path, params: AnalysisParams = AnalysisParams(), **load: Any) -> dict[str, Any]:
    """:func:`analyze` of the snapshot at ``path`` (options of :func:`load_particles`)."""
    result = analyze(load_particles(path, **load), params)
    result["snapshot"] = str(path)
    return result
