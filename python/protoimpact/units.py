"""Internal units and conversions (SPEC §1).

Internal units are G = 1, M⊕ = 1, R⊕ = 1.  The paper's target has M_t = 1 and R_t = 1 in
these units.  Derived internal units:

* time      T_u = sqrt(R⊕³ / (G M⊕))           (≈ 805.5 s)
* velocity  V_u = R⊕ / T_u = sqrt(G M⊕ / R⊕)   (≈ 7.91 km/s)
* density   M⊕ / R⊕³
* pressure  M⊕ / (R⊕ T_u²) = G M⊕² / R⊕⁴

The paper's time unit t_P is the Keplerian period at the target's surface,
t_P = 2π sqrt(R⊕³ / (G M⊕)), i.e. t_P = 2π in internal units (SPEC §1).

Note: with the SI constants below t_P = 5061 s (84.3 min); SPEC §1 quotes "≈ 5,067 s ≈ 84.4 min",
which corresponds to slightly different Earth constants (e.g. the equatorial radius).  Every
result expressed in t_P is independent of this choice.

The ``*_SI`` factors convert an internal quantity to SI by multiplication, e.g.
``v_m_per_s = v_internal * VELOCITY_SI``.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike

__all__ = [
    "G_SI",
    "M_EARTH_KG",
    "R_EARTH_M",
    "G",
    "T_P",
    "TIME_SI",
    "T_P_SECONDS",
    "T_P_HOURS",
    "LENGTH_SI",
    "MASS_SI",
    "VELOCITY_SI",
    "DENSITY_SI",
    "PRESSURE_SI",
    "ENERGY_SI",
    "ANGULAR_MOMENTUM_SI",
    "SECONDS_PER_HOUR",
    "t_p_to_internal",
    "internal_to_t_p",
    "internal_to_seconds",
    "internal_to_hours",
    "t_p_to_hours",
    "hours_to_internal",
]

# --- SI constants ---------------------------------------------------------------------------
G_SI: float = 6.67430e-11
"""Gravitational constant [m³ kg⁻¹ s⁻²] (CODATA 2018)."""
M_EARTH_KG: float = 5.972e24
"""Earth mass M⊕ [kg]; the internal mass unit."""
R_EARTH_M: float = 6.371e6
"""Earth (mean) radius R⊕ [m]; the internal length unit."""
SECONDS_PER_HOUR: float = 3600.0

# --- internal units -------------------------------------------------------------------------
G: float = 1.0
"""Gravitational constant in internal units (SPEC §1)."""
T_P: float = 2.0 * math.pi
"""Keplerian period at the target's surface, t_P = 2π sqrt(R⊕³/(G M⊕)), in internal time units
(SPEC §1)."""

# --- SI factors of the internal units (multiply an internal value to get SI) ----------------
LENGTH_SI: float = R_EARTH_M
"""Internal length unit R⊕ in metres."""
MASS_SI: float = M_EARTH_KG
"""Internal mass unit M⊕ in kilograms."""
TIME_SI: float = math.sqrt(R_EARTH_M**3 / (G_SI * M_EARTH_KG))
"""Internal time unit sqrt(R⊕³/(G M⊕)) in seconds (≈ 805.5 s)."""
VELOCITY_SI: float = LENGTH_SI / TIME_SI
"""Internal velocity unit sqrt(G M⊕/R⊕) in m/s (≈ 7.91e3 m/s)."""
DENSITY_SI: float = MASS_SI / LENGTH_SI**3
"""Internal density unit M⊕/R⊕³ in kg/m³ (≈ 2.31e4 kg/m³)."""
PRESSURE_SI: float = MASS_SI / (LENGTH_SI * TIME_SI**2)
"""Internal pressure unit G M⊕²/R⊕⁴ in Pa."""
ENERGY_SI: float = MASS_SI * VELOCITY_SI**2
"""Internal energy unit G M⊕²/R⊕ in J."""
ANGULAR_MOMENTUM_SI: float = MASS_SI * LENGTH_SI * VELOCITY_SI
"""Internal angular-momentum unit M⊕ R⊕ sqrt(G M⊕/R⊕) in kg m² s⁻¹."""

T_P_SECONDS: float = T_P * TIME_SI
"""t_P in seconds (≈ 5061 s with the constants above; SPEC §1 quotes ≈ 5067 s)."""
T_P_HOURS: float = T_P_SECONDS / SECONDS_PER_HOUR
"""t_P in hours (≈ 1.406 h)."""


def t_p_to_internal(t: ArrayLike) -> np.ndarray | float:
    """Convert a time from units of t_P to internal time units (t_internal = 2π t) (SPEC §1)."""
    return _maybe_scalar(np.asarray(t, dtype=float) * T_P)


def internal_to_t_p(t: ArrayLike) -> np.ndarray | float:
    """Convert a time from internal units to units of t_P (t / 2π) (SPEC §1)."""
    return _maybe_scalar(np.asarray(t, dtype=float) / T_P)


def internal_to_seconds(t: ArrayLike) -> np.ndarray | float:
    """Convert a time from internal units to seconds."""
    return _maybe_scalar(np.asarray(t, dtype=float) * TIME_SI)


def internal_to_hours(t: ArrayLike) -> np.ndarray | float:
    """Convert a time from internal units to hours."""
    return _maybe_scalar(np.asarray(t, dtype=float) * (TIME_SI / SECONDS_PER_HOUR))


def t_p_to_hours(t: ArrayLike) -> np.ndarray | float:
    """Convert a time from units of t_P to hours."""
    return _maybe_scalar(np.asarray(t, dtype=float) * T_P_HOURS)


def hours_to_internal(t: ArrayLike) -> np.ndarray | float:
    """Convert a time from hours to internal time units."""
    return _maybe_scalar(np.asarray(t, dtype=float) * (SECONDS_PER_HOUR / TIME_SI))


def _maybe_scalar(a: np.ndarray) -> np.ndarray | float:
    """Return a Python float for 0-d arrays, the array otherwise."""
    return float(a) if a.ndim == 0 else a
