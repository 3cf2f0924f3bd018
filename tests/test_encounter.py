"""Tests of protoimpact.encounter (SPEC §1, §3; paper eqs. 22, 25)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from protoimpact.encounter import (
    encounter_from_polytropes,
    integrate_relative_orbit,
    make_encounter,
    mutual_escape_speed,
    parabolic_angular_momentum,
)
from protoimpact.polytrope import Polytrope
from protoimpact.units import T_P

M_T, M_I, R_T = 1.0, 0.06, 1.0
R_I = 0.06**0.25


def paper(x: float, **kw: float):
    return make_encounter(M_T, M_I, R_T, R_I, x=x, **kw)


@pytest.mark.parametrize("x, t_peri_t_p", [(0.6, 1.003), (0.7, 1.028)])
def test_time_to_pericentre_spec(x: float, t_peri_t_p: float) -> None:
    """SPEC §1: parabolic from 5 R_t reaches pericentre at 1.003 t_P (x = 0.6), 1.028 t_P (0.7)."""
    enc = paper(x)
    assert enc.time_to_pericentre_t_p == pytest.approx(t_peri_t_p, abs=5e-4)
    assert enc.time_to_pericentre == pytest.approx(enc.time_to_pericentre_t_p * T_P)


@pytest.mark.parametrize("x, v_inf", [(0.6, 0.0), (0.7, 0.0), (0.05, 0.0), (2.5, 0.0), (0.6, 0.3), (1.35, 2.0)])
def test_numerical_pericentre(x: float, v_inf: float) -> None:
    """Integrating the two-body ODE reaches pericentre at the predicted time and at r_min."""
    enc = paper(x, v_inf=v_inf)
    t_num, r_num = integrate_relative_orbit(enc, rtol=1e-12)
    assert t_num == pytest.approx(enc.time_to_pericentre, rel=1e-6)
    assert r_num == pytest.approx(enc.r_min, rel=1e-6)


def test_parabolic_elements() -> None:
    enc = paper(0.6)
    contact = R_T + R_I
    mu = M_T + M_I
    assert enc.is_parabolic and enc.eccentricity == 1.0 and math.isinf(enc.semi_major_axis)
    assert enc.r_min == pytest.approx(0.6 * contact)
    assert enc.v_esc == pytest.approx(math.sqrt(2.0 * mu / contact))  # eq. 25
    assert enc.speed_at_contact == pytest.approx(enc.v_esc)  # parabola: v = v_esc at contact
    assert enc.speed_at_pericentre == pytest.approx(math.sqrt(2.0 * mu / enc.r_min))
    l22 = M_I * M_T / mu * math.sqrt(2.0 * mu * enc.r_min)  # eq. 22
    assert enc.l_ini == pytest.approx(l22, rel=1e-14)
    assert parabolic_angular_momentum(M_T, M_I, enc.r_min) == pytest.approx(l22)
    # initial state: separation d0 = 5 R_t, approaching, energy 0, h along +z
    r, v = enc.rel_position, enc.rel_velocity
    assert np.linalg.norm(r) == pytest.approx(5.0)
    assert np.dot(r, v) < 0.0
    assert 0.5 * np.dot(v, v) - mu / np.linalg.norm(r) == pytest.approx(0.0, abs=1e-14)
    assert np.cross(r, v)[2] == pytest.approx(enc.specific_angular_momentum)
    assert r[2] == 0.0 and v[2] == 0.0


def test_centre_of_mass_at_rest() -> None:
    enc = paper(0.7)
    com = M_T * enc.target_position + M_I * enc.impactor_position
    mom = M_T * enc.target_velocity + M_I * enc.impactor_velocity
    np.testing.assert_allclose(com, 0.0, atol=1e-15)
    np.testing.assert_allclose(mom, 0.0, atol=1e-15)
    np.testing.assert_allclose(enc.impactor_position - enc.target_position, enc.rel_position, atol=1e-15)
    np.testing.assert_allclose(enc.impactor_velocity - enc.target_velocity, enc.rel_velocity, atol=1e-15)
    l_z = M_T * np.cross(enc.target_position, enc.target_velocity)[2] + M_I * np.cross(
        enc.impactor_position, enc.impactor_velocity
    )[2]
    assert l_z == pytest.approx(enc.l_ini, rel=1e-12)


def test_hyperbolic() -> None:
    v_inf = 0.5
    enc = paper(0.8, v_inf=v_inf)
    mu = M_T + M_I
    v_abs = v_inf * mutual_escape_speed(M_T, M_I, R_T, R_I)
    assert enc.eccentricity > 1.0
    assert enc.eccentricity == pytest.approx(1.0 + enc.r_min * v_abs**2 / mu)
    assert enc.semi_major_axis == pytest.approx(-mu / v_abs**2)
    assert enc.semi_major_axis * (1.0 - enc.eccentricity) == pytest.approx(enc.r_min)
    r, v = enc.rel_position, enc.rel_velocity
    energy = 0.5 * np.dot(v, v) - mu / np.linalg.norm(r)
    assert energy == pytest.approx(0.5 * v_abs**2, rel=1e-12)
    assert enc.specific_energy == pytest.approx(0.5 * v_abs**2)
    assert enc.speed_at_contact == pytest.approx(math.sqrt(v_abs**2 + 2.0 * mu / (R_T + R_I)))
    assert enc.l_ini == pytest.approx(enc.reduced_mass * np.cross(r, v)[2], rel=1e-12)
    assert enc.l_ini > paper(0.8).l_ini


def test_hyperbolic_tends_to_parabolic() -> None:
    t_par = paper(0.6).time_to_pericentre
    for v_inf in (1e-9, 1e-6):
        assert paper(0.6, v_inf=v_inf).time_to_pericentre == pytest.approx(t_par, rel=1e-9)


def test_r_min_input_and_polytropes() -> None:
    target, impactor = Polytrope.from_mass(1.0), Polytrope.from_mass(0.06)
    enc = encounter_from_polytropes(target, impactor, x=0.6)
    assert enc.r_impactor == pytest.approx(R_I, rel=1e-12)
    enc2 = make_encounter(M_T, M_I, R_T, R_I, r_min=enc.r_min)
    assert enc2.x == pytest.approx(0.6)
    assert enc2.time_to_pericentre == pytest.approx(enc.time_to_pericentre, rel=1e-12)
    s = enc.summary()
    for key in ("r_min", "x", "eccentricity", "semi_major_axis", "time_to_pericentre", "time_to_pericentre_t_p",
                "speed_at_contact", "v_esc", "l_ini", "target_position", "impactor_velocity"):
        assert key in s
    assert isinstance(s["impactor_position"], list)


@pytest.mark.parametrize(
    "kwargs, match",
    [
        ({"x": 0.0}, "x"),
        ({"x": -0.5}, "x"),
        ({"x": float("nan")}, "x"),
        ({"x": 0.5, "v_inf": -0.1}, "v_inf"),
        ({"x": 0.5, "d0": 1.2}, "inside contact"),
        ({"x": 3.0, "d0": 4.0}, "r_min"),
        ({"x": 0.5, "r_min": 0.5}, "exactly one"),
        ({}, "exactly one"),
    ],
)
def test_bad_input(kwargs: dict, match: str) -> None:
    with pytest.raises(ValueError, match=match):
        make_encounter(M_T, M_I, R_T, R_I, **kwargs)


def test_bad_masses() -> None:
    with pytest.raises(ValueError, match="m_impactor"):
        make_encounter(M_T, 0.0, R_T, R_I, x=0.5)
    with pytest.raises(ValueError, match="mass ratio"):
        make_encounter(0.06, 1.0, R_I, R_T, x=0.5)
    enc = make_encounter(0.06, 1.0, R_I, R_T, x=0.5, allow_heavier_impactor=True)
    assert enc.eccentricity == 1.0
