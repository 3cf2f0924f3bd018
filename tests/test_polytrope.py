"""Tests of protoimpact.polytrope and protoimpact.units (SPEC §1–2)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import trapezoid

from protoimpact import units
from protoimpact.polytrope import (
    Polytrope,
    a_coefficient,
    b_coefficient,
    lane_emden,
    mass_radius_exponent,
    polytropic_index,
    polytropic_k,
    radius_for_mass,
    validate_gamma,
)


# --- units (SPEC §1) ------------------------------------------------------------------------
def test_t_p_units() -> None:
    assert units.T_P == pytest.approx(2.0 * math.pi)
    assert units.T_P_SECONDS == pytest.approx(5067.0, rel=2e-3)  # SPEC: ≈ 5,067 s ≈ 84.4 min
    assert units.T_P_HOURS * 60.0 == pytest.approx(84.4, abs=0.1)
    assert units.internal_to_t_p(units.t_p_to_internal(14.3)) == pytest.approx(14.3)
    assert units.hours_to_internal(units.internal_to_hours(3.0)) == pytest.approx(3.0)
    assert units.t_p_to_hours(1.0) == pytest.approx(units.T_P_HOURS)
    assert units.VELOCITY_SI == pytest.approx(7.91e3, rel=1e-3)
    assert units.PRESSURE_SI == pytest.approx(units.G_SI * units.MASS_SI**2 / units.LENGTH_SI**4)


# --- coefficients (SPEC §2, eq. 16) -----------------------------------------------------------
def test_a_b_gamma_4() -> None:
    assert a_coefficient(4.0) == pytest.approx(1.5069, abs=5e-5)
    assert b_coefficient(4.0) == pytest.approx(0.17454, abs=5e-6)


def test_lane_emden_n1_analytic() -> None:
    """n = 1 (γ = 2): θ = sin ξ / ξ, ξ₁ = π, θ'(ξ₁) = −1/π."""
    le = lane_emden(1.0)
    assert le.xi1 == pytest.approx(math.pi, rel=1e-10)
    assert le.dtheta_dxi_at_xi1 == pytest.approx(-1.0 / math.pi, rel=1e-10)
    xi = np.linspace(1e-3, math.pi, 500)
    np.testing.assert_allclose(le.theta_at(xi), np.sin(xi) / xi, atol=1e-10)
    assert polytropic_index(2.0) == 1.0
    assert a_coefficient(2.0) == pytest.approx(math.pi**2 / 3.0, rel=1e-10)
    assert b_coefficient(2.0) == pytest.approx(1.0 / (8.0 * math.pi) * math.pi**2, rel=1e-10)


def test_lane_emden_n0_analytic() -> None:
    """n = 0: θ = 1 − ξ²/6, ξ₁ = √6; γ → ∞ approaches it (uniform density, a → 1)."""
    le = lane_emden(0.0)
    assert le.xi1 == pytest.approx(math.sqrt(6.0), rel=1e-12)
    xi = np.linspace(0.0, math.sqrt(6.0), 200)
    np.testing.assert_allclose(le.theta_at(xi), 1.0 - xi**2 / 6.0, atol=1e-12)
    le_big = lane_emden(polytropic_index(1e6))
    assert le_big.xi1 == pytest.approx(math.sqrt(6.0), rel=1e-5)
    assert a_coefficient(1e6) == pytest.approx(1.0, rel=1e-5)


@pytest.mark.parametrize("n, xi1", [(1.5, 3.65375), (3.0, 6.89685), (4.0, 14.97155)])
def test_lane_emden_tabulated(n: float, xi1: float) -> None:
    """Chandrasekhar (1939) Table 4 values of ξ₁."""
    assert lane_emden(n).xi1 == pytest.approx(xi1, abs=1e-5)


# --- validation ------------------------------------------------------------------------------
@pytest.mark.parametrize("gamma", [1.2, 4.0 / 3.0, 1.0, 0.5, float("nan"), float("inf")])
def test_validate_gamma_rejects(gamma: float) -> None:
    with pytest.raises(ValueError, match="gamma"):
        validate_gamma(gamma)
    with pytest.raises(ValueError):
        Polytrope.from_mass(1.0, gamma=gamma)


@pytest.mark.parametrize("gamma", [1.21, 1.3, 1.4, 2.0, 4.0])
def test_validate_gamma_accepts(gamma: float) -> None:
    assert validate_gamma(gamma) == gamma


def test_bad_mass_and_k() -> None:
    for kwargs in ({"mass": 0.0, "gamma": 4.0, "k": 1.0}, {"mass": 1.0, "gamma": 4.0, "k": -1.0}):
        with pytest.raises(ValueError):
            Polytrope(**kwargs)


# --- K and the mass–radius relation ----------------------------------------------------------
def test_earth_normalised_k_gives_earth() -> None:
    earth = Polytrope.from_mass(1.0)
    assert earth.radius == pytest.approx(1.0, rel=1e-12)
    assert earth.k == pytest.approx(polytropic_k(4.0))
    assert earth.central_density == pytest.approx(1.5069 * 3.0 / (4.0 * math.pi), rel=1e-4)
    assert earth.central_pressure == pytest.approx(0.17454, rel=1e-4)


def test_impactor_radius_gamma_4() -> None:
    """SPEC §2: R_i = 0.06^(1/4) = 0.4949 R⊕ for M_i = 0.06 M⊕ at γ = 4 (paper: 0.495)."""
    impactor = Polytrope.from_mass(0.06, gamma=4.0)
    assert impactor.radius == pytest.approx(0.06**0.25, rel=1e-12)
    assert impactor.radius == pytest.approx(0.4949, abs=5e-5)


@pytest.mark.parametrize("gamma", [1.25, 1.5, 2.0, 3.0, 4.0, 6.0])
def test_mass_radius_exponent(gamma: float) -> None:
    k = polytropic_k(gamma)
    beta = (gamma - 2.0) / (3.0 * gamma - 4.0)
    assert mass_radius_exponent(gamma) == pytest.approx(beta)
    for m in (0.06, 0.3, 3.0):
        assert radius_for_mass(m, gamma, k) == pytest.approx(m**beta, rel=1e-10)


def test_radius_independent_of_mass_gamma_2() -> None:
    k = 0.37
    radii = [radius_for_mass(m, 2.0, k) for m in (0.01, 1.0, 10.0)]
    assert radii == pytest.approx([radii[0]] * 3, rel=1e-12)
    assert radii[0] == pytest.approx(math.pi * math.sqrt(2.0 * k / (4.0 * math.pi)), rel=1e-10)


def test_radius_gamma_3_arbitrary_k() -> None:
    """γ = 3 (n = 1/2), K not Earth-normalised: R ∝ M^(1/5), and eq. 16 is inverted exactly."""
    k = 2.5
    r1, r2 = radius_for_mass(1.0, 3.0, k), radius_for_mass(32.0, 3.0, k)
    assert r2 / r1 == pytest.approx(2.0, rel=1e-12)
    assert polytropic_k(3.0, 32.0, r2) == pytest.approx(k, rel=1e-12)


# --- profiles ---------------------------------------------------------------------------------
@pytest.mark.parametrize("gamma", [1.5, 2.0, 4.0])
def test_profiles(gamma: float) -> None:
    body = Polytrope.from_mass(0.3, gamma=gamma)
    r_big = body.radius
    assert float(body.enclosed_mass(r_big)) == pytest.approx(0.3, rel=1e-12)
    assert float(body.enclosed_mass(2.0 * r_big)) == 0.3
    assert float(body.density(0.0)) == pytest.approx(body.central_density, rel=1e-12)
    assert float(body.pressure(0.0)) == pytest.approx(body.central_pressure, rel=1e-12)
    assert float(body.density(1.01 * r_big)) == 0.0
    r = np.linspace(0.0, r_big, 200)
    np.testing.assert_allclose(body.pressure(r), body.k * body.density(r) ** gamma, rtol=1e-9, atol=1e-14)
    # dM/dr = 4π r² ρ (checked by a trapezoidal integral of the density)
    r_fine = np.linspace(0.0, 0.8 * r_big, 4001)
    integral = trapezoid(4.0 * math.pi * r_fine**2 * body.density(r_fine), r_fine)
    assert integral == pytest.approx(float(body.enclosed_mass(0.8 * r_big)), rel=1e-6)


def test_radius_of_mass_fraction_inverse() -> None:
    body = Polytrope.from_mass(0.06)
    f = np.linspace(0.0, 1.0, 101)
    r = body.radius_of_mass_fraction(f)
    assert np.all(np.diff(r) > 0)
    assert r[0] == pytest.approx(0.0, abs=1e-12)
    assert r[-1] == pytest.approx(body.radius, rel=1e-12)
    np.testing.assert_allclose(body.enclosed_mass(r) / body.mass, f, atol=1e-12)
    with pytest.raises(ValueError):
        body.radius_of_mass_fraction([0.5, 1.2])


def test_summary_keys() -> None:
    s = Polytrope.from_mass(1.0).summary()
    for key in ("radius", "K", "central_density", "central_pressure", "a", "b", "gamma", "n", "mass"):
        assert key in s
    assert s["n"] == pytest.approx(1.0 / 3.0)
