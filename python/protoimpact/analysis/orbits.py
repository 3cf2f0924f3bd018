"""Keplerian orbits of aggregates about the central body and the Table 1 classes (SPEC §5.4–6)."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..units import LENGTH_SI

__all__ = ["Orbit", "orbit_from_state", "classify_orbit", "hill_radius", "mass_radius", "AU_M", "M_SUN_IN_EARTH",
           "CLASSES"]

AU_M = 1.495978707e11          # IAU 2012 astronomical unit [m]
M_SUN_IN_EARTH = 332_946.0487  # M☉ / M⊕ (IAU nominal GM ratio)
CLASSES = ("escaping", "bounded", "merging")


@dataclass(frozen=True)
class Orbit:
    """Instantaneous two-body orbit (internal units).

    a: semi-major axis (< 0 for a hyperbola, ±inf for a parabola); e: eccentricity;
    pericentre q = h²/(μ(1 + e)) (= a(1 − e), or |a|(e − 1) for e > 1); apocentre a(1 + e)
    (inf for e ≥ 1); h: specific angular momentum vector; moving_away: r·v > 0.
    """

    a: float
    e: float
    pericentre: float
    apocentre: float
    h: np.ndarray
    moving_away: bool


def orbit_from_state(r: np.ndarray, v: np.ndarray, mu: float) -> Orbit:
    """Keplerian elements of relative position r and velocity v with μ = G(M_c + M_a)."""
    r = np.asarray(r, dtype=float)
    v = np.asarray(v, dtype=float)
    dist = float(np.linalg.norm(r))
    if not (dist > 0 and mu > 0):
        raise ValueError(f"an orbit needs r > 0 and mu > 0, got |r| = {dist}, mu = {mu}")
    energy = 0.5 * float(v @ v) - mu / dist
    h = np.cross(r, v)
    h2 = float(h @ h)
    e = math.sqrt(max(0.0, 1.0 + 2.0 * energy * h2 / mu**2))
    a = -mu / (2.0 * energy) if energy != 0 else math.inf
    q = h2 / (mu * (1.0 + e))
    apo = a * (1.0 + e) if e < 1 else math.inf
    return Orbit(a=a, e=e, pericentre=q, apocentre=apo, h=h, moving_away=bool(r @ v > 0))


def classify_orbit(a: float, e: float, moving_away: bool, contact_radius: float, hill_radius: float) -> str:
    """The class of an aggregate by Table 1 of the paper (SPEC §6).

    a: semi-major axis (a < 0 for hyperbolic orbits); e: eccentricity; moving_away: r_a·v_a > 0;
    contact_radius: R_c + R_a; hill_radius: R_h.  With the pericentre q = a(1 − e) for e < 1 and
    |a|(e − 1) for e > 1, P = q > R_c + R_a and U = e ≥ 1 or a(1 + e) > R_h:

    * escaping: (s and U) or (not s and P and U)
    * bounded:  P and not U
    * merging:  (s and not P and not U) or (not s and not P)
    """
    for name, value in (("e", e), ("contact_radius", contact_radius), ("hill_radius", hill_radius)):
        if not (isinstance(value, (int, float, np.floating)) and math.isfinite(value) and value >= 0):
            raise ValueError(f"{name} must be finite and >= 0, got {value!r}")
    if isinstance(a, (int, float, np.floating)) and math.isnan(a):
        raise ValueError("a must not be NaN")
    if e == 1.0 or math.isinf(a):
        raise ValueError("a parabolic orbit (e = 1, a infinite) has no pericentre from a and e: "
                         "classify it from its pericentre q = h²/(2μ) instead")
    q = a * (1.0 - e) if e < 1 else abs(a) * (e - 1.0)
    s = bool(moving_away)
    p = q > contact_radius
    u = e >= 1 or a * (1.0 + e) > hill_radius
    if (s and u) or (not s and p and u):
        return "escaping"
    if p and not u:
        return "bounded"
    return "merging"


def hill_radius(m_central: float, distance_au: float = 1.0, m_sun: float = M_SUN_IN_EARTH) -> float:
    """R_h = d (M_c / (3 M☉))^{1/3} [R⊕] for M_c [M⊕] at d [AU] (SPEC §5.5)."""
    if not (m_central > 0 and distance_au > 0):
        raise ValueError(f"hill_radius needs M_c > 0 and d > 0, got {m_central}, {distance_au}")
    return distance_au * AU_M / LENGTH_SI * (m_central / (3.0 * m_sun)) ** (1.0 / 3.0)


def mass_radius(mass: float, gamma: float, m_ref: float = 1.0, r_ref: float = 1.0) -> float:
    """R = R_ref (M/M_ref)^((γ−2)/(3γ−4)) — the polytropic mass–radius relation (SPEC §2, §5.4)."""
    if mass <= 0:
        return 0.0
    return r_ref * (mass / m_ref) ** ((gamma - 2.0) / (3.0 * gamma - 4.0))
