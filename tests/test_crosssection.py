"""f₁, f₂ (SPEC §8): exact for the Safronov step and for piecewise-linear m(x)."""

import numpy as np
import pytest

from protoimpact.crosssection import cross_section_factors, effective_radius_factor


def test_safronov_step_gives_one_and_one():
    # m = 1 for x <= 1, 0 beyond, sampled on both sides of the jump
    x = [0.1, 0.5, 1.0, 1.0 + 1e-12, 1.5, 2.0]
    m = [1, 1, 1, 0, 0, 0]
    f1, f2 = cross_section_factors(x, m)
    assert f1 == pytest.approx(1.0, abs=1e-9) and f2 == pytest.approx(1.0, abs=1e-9)
    # the sweep ending at x = 1 with m = 1: m = 0 beyond the sweep
    assert cross_section_factors([0.05, 0.5, 1.0], [1, 1, 1]) == pytest.approx((1.0, 1.0))


@pytest.mark.parametrize("samples", [5, 17, 200])
def test_linear_m_integrates_exactly_at_any_sampling(samples):
    # m = 1 − x/2 on [0, 2]: f2 = 1, f1 = 2 ∫ (x − x²/2) dx = 2 (2 − 4/3) = 4/3
    x = np.linspace(0.0, 2.0, samples)
    f1, f2 = cross_section_factors(x, 1 - x / 2)
    assert f2 == pytest.approx(1.0, rel=1e-12) and f1 == pytest.approx(4 / 3, rel=1e-12)


def test_piecewise_linear_with_inner_constant():
    # m = 1 up to 0.5, then linear to 0 at 1.5: f2 = 0.5 + 0.5 = 1; f1 = 0.25 + 2∫_{0.5}^{1.5}(1.5 − x) x dx
    x = [0.5, 1.5]
    f1, f2 = cross_section_factors(x, [1.0, 0.0])
    inner = 2 * ((1.5 * (1.5**2 - 0.25) / 2) - (1.5**3 - 0.125) / 3)
    assert f2 == pytest.approx(1.0) and f1 == pytest.approx(0.25 + inner)


def test_bad_samples_are_refused():
    with pytest.raises(ValueError, match="increasing"):
        cross_section_factors([0.5, 0.2], [1, 1])
    with pytest.raises(ValueError, match="non-empty"):
        cross_section_factors([], [])
    with pytest.raises(ValueError, match="finite"):
        cross_section_factors([0.1, 0.2], [1, float("nan")])


def test_effective_radius_of_the_paper():
    assert effective_radius_factor(2.98) == pytest.approx(1.726, abs=1e-3)


def test_nearest_rule_puts_a_jump_halfway_between_its_samples():
    # m = 1 below x = 1, 0 above, sampled at 0.9 and 1.1: the jump lands at 1.0, so f₁ = f₂ = 1 exactly
    x = [0.3, 0.6, 0.9, 1.1, 1.5]
    m = [1, 1, 1, 0, 0]
    assert cross_section_factors(x, m, rule="nearest") == pytest.approx((1.0, 1.0), abs=1e-12)
    # the linear rule spreads the jump over [0.9, 1.1]: f₂ is the same, f₁ 0.81 + 0.19333… (worked by hand)
    f1, f2 = cross_section_factors(x, m)
    assert f2 == pytest.approx(1.0) and f1 == pytest.approx(0.81 + 0.58 / 3, abs=1e-12)
    # a constant m (held down to x = 0) is integrated out to the last sample
    assert cross_section_factors([0.2, 0.7, 1.3], [0.5] * 3, m_at_zero=None, rule="nearest") == pytest.approx((0.5 * 1.69, 0.5 * 1.3))


def test_unknown_rule_is_refused():
    with pytest.raises(ValueError, match="rule"):
        cross_section_factors([0.1, 0.2], [1, 1], rule="simpson")
