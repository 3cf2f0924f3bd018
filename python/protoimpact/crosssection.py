"""Collisional cross-section factors f₁, f₂ (SPEC §8, paper eqs. 26–28).

σ = π (R_t + R_i)² (f₁ + (v_esc/v_∞)² f₂),  f₁ = 2 ∫₀^∞ m(x) x dx,  f₂ = ∫₀^∞ m(x) dx,
with x = r_min/(R_t + R_i) and m(x) = M(r_min)/M_i, the redistributed mass fraction.

Integration rule (stated in every report): m is taken as piecewise linear between the sampled x,
equal to 1 on [0, x_first] (SPEC §8: m → 1 for x → 0; the value at x_first is used if it is not 1,
so the closest approach is not invented), and 0 beyond x_last (m = 0 beyond the sweep), i.e.
m falls linearly from m(x_last) to 0 over no width.  The integrals are exact for that interpolant
(the x·m integrand is integrated analytically per segment), so a piecewise-linear m(x) — and a step
sampled on both sides of its jump — integrates exactly.

``rule="nearest"`` takes each sample's m on the cell between the midpoints to its neighbours (the
first cell starting at x_first, the last ending at x_last): it puts every jump halfway between the
two samples that straddle it.  The spread between the two rules is the sampling uncertainty of f₁,
f₂ — the phase boundaries are jumps, and the paper does not say how it integrated its Fig. 8.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

__all__ = ["cross_section_factors", "effective_radius_factor"]


def cross_section_factors(x: Sequence[float], m: Sequence[float], *, m_at_zero: float | None = 1.0,
                          rule: str = "linear") -> tuple[float, float]:
    """(f₁, f₂) for samples m(x) (see the module docstring for the rules, "linear" or "nearest").

    ``m_at_zero``: the value of m on [0, x_first]; ``None`` uses m(x_first) there.
    Raises ValueError for empty, unsorted, duplicated or non-finite samples, x < 0, or an unknown rule.
    """
    if rule not in ("linear", "nearest"):
        raise ValueError(f"unknown integration rule {rule!r} (linear or nearest)")
    xs = np.asarray(x, dtype=float)
    ms = np.asarray(m, dtype=float)
    if xs.ndim != 1 or xs.shape != ms.shape or len(xs) == 0:
        raise ValueError(f"x and m must be non-empty 1-D arrays of the same length, got {xs.shape} and {ms.shape}")
    if not (np.all(np.isfinite(xs)) and np.all(np.isfinite(ms))):
        raise ValueError("x and m must be finite")
    if xs[0] < 0 or np.any(np.diff(xs) <= 0):
        raise ValueError("x must be >= 0 and strictly increasing")
    m0 = ms[0] if m_at_zero is None else float(m_at_zero)
    # the inner interval [0, x_first] at constant m0
    f2 = m0 * xs[0]
    f1 = m0 * xs[0] ** 2  # 2 ∫ m0 x dx = m0 x²
    if rule == "nearest":
        edges = np.concatenate(([xs[0]], 0.5 * (xs[:-1] + xs[1:]), [xs[-1]]))
        f2 += float(np.sum(ms * np.diff(edges)))
        f1 += float(np.sum(ms * np.diff(edges**2)))  # 2 ∫ m x dx = m (b² − a²) on each cell
        return f1, f2
    x0, x1 = xs[:-1], xs[1:]
    y0, y1 = ms[:-1], ms[1:]
    dx = x1 - x0
    f2 += float(np.sum(0.5 * (y0 + y1) * dx))
    # ∫ (y0 + (y1 − y0)(x − x0)/dx) x dx over [x0, x1], exactly
    slope = (y1 - y0) / dx
    integral = (y0 - slope * x0) * (x1**2 - x0**2) / 2 + slope * (x1**3 - x0**3) / 3
    f1 += 2.0 * float(np.sum(integral))
    return f1, f2


def effective_radius_factor(f1: float) -> float:
    """√f₁: the radius enlargement factor of the cross-section at high speed (paper: ≈ 1.7)."""
    return math.sqrt(f1)
