//! The M4 cubic B-spline kernel (paper eq. 3) and the Gingold–Monaghan softened mass
//! M(q) (paper eq. 15, with the sign erratum of SPEC §4), plus the matching softened
//! potential.  All functions take the pair distance `r` and the pair smoothing length
//! `h` (SPEC §4: h_jk = (h_j + h_k)/2); the support is 2h.

use std::f64::consts::PI;

/// Kernel support radius in units of h.
pub const SUPPORT: f64 = 2.0;

/// W(r, h), eq. 3: 1/(4πh³)·{3q³ − 6q² + 4 (q<1); (2−q)³ (1≤q<2); 0}.
#[inline(always)]
pub fn w(r: f64, h: f64) -> f64 {
    let q = r / h;
    let norm = 1.0 / (4.0 * PI * h * h * h);
    norm * w_shape(q)
}

/// The dimensionless shape of eq. 3 (without 1/(4πh³)).
#[inline(always)]
pub fn w_shape(q: f64) -> f64 {
    if q < 1.0 {
        (3.0 * q - 6.0) * q * q + 4.0
    } else if q < 2.0 {
        let t = 2.0 - q;
        t * t * t
    } else {
        0.0
    }
}

/// dW/dr (r, h) = 1/(4πh⁴)·{9q² − 12q (q<1); −3(2−q)² (1≤q<2); 0}.
#[inline(always)]
pub fn dw_dr(r: f64, h: f64) -> f64 {
    let q = r / h;
    let norm = 1.0 / (4.0 * PI * h * h * h * h);
    norm * dw_shape(q)
}

/// d(w_shape)/dq.
#[inline(always)]
pub fn dw_shape(q: f64) -> f64 {
    if q < 1.0 {
        (9.0 * q - 12.0) * q
    } else if q < 2.0 {
        let t = 2.0 - q;
        -3.0 * t * t
    } else {
        0.0
    }
}

/// Softened mass fraction M(q) of eq. 15 (the kernel's mass inside radius q·h), with
/// the SPEC §4 erratum (−q⁶/6 in the outer branch) so that M is continuous at q = 1
/// (M(1) = 19/30) and M(2) = 1.
#[inline(always)]
pub fn softened_mass(q: f64) -> f64 {
    if q < 1.0 {
        let q3 = q * q * q;
        q3 * (4.0 / 3.0 + q * q * (-6.0 / 5.0 + 0.5 * q))
    } else if q < 2.0 {
        let q3 = q * q * q;
        -1.0 / 15.0 + q3 * (8.0 / 3.0 + q * (-3.0 + q * (6.0 / 5.0 - q / 6.0)))
    } else {
        1.0
    }
}

/// Dimensionless softened potential g(q) such that the potential of a unit mass at
/// distance r is −g(r/h)/h; g(q) = 1/q for q ≥ 2 and dg/dq = −M(q)/q², so that the
/// force −∇φ = −M(q)/r² r̂ is exactly the eq. 15 force (Price & Monaghan 2007, M4).
#[inline(always)]
pub fn softened_potential(q: f64) -> f64 {
    if q < 1.0 {
        let q2 = q * q;
        7.0 / 5.0 + q2 * (-2.0 / 3.0 + q2 * (3.0 / 10.0 - q / 10.0))
    } else if q < 2.0 {
        let q2 = q * q;
        8.0 / 5.0 - 1.0 / (15.0 * q)
            + q2 * (-4.0 / 3.0 + q * (1.0 + q * (-3.0 / 10.0 + q / 30.0)))
    } else {
        1.0 / q
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// ∫ W dV = 1 by Simpson's rule over the support.
    #[test]
    fn kernel_is_normalised() {
        for &h in &[0.3, 1.0, 2.7] {
            let n = 20_000;
            let dr = SUPPORT * h / n as f64;
            let mut s = 0.0;
            for i in 0..=n {
                let r = i as f64 * dr;
                let wgt = if i == 0 || i == n { 1.0 } else if i % 2 == 1 { 4.0 } else { 2.0 };
                s += wgt * 4.0 * PI * r * r * w(r, h);
            }
            s *= dr / 3.0;
            assert!((s - 1.0).abs() < 1e-10, "h={h}: integral {s}");
        }
    }

    #[test]
    fn derivative_matches_finite_difference() {
        let h = 0.7;
        for i in 1..400 {
            let r = i as f64 * 0.0035; // up to 1.4 = 2h
            if (r / h - 1.0).abs() < 1e-3 || (r / h - 2.0).abs() < 1e-3 {
                continue;
            }
            let e = 1e-6;
            let fd = (w(r + e, h) - w(r - e, h)) / (2.0 * e);
            let an = dw_dr(r, h);
            assert!((fd - an).abs() < 1e-6 * (1.0 + an.abs()), "r={r}: fd {fd} vs {an}");
        }
    }

    #[test]
    fn softened_mass_continuous_and_complete() {
        let left = softened_mass(1.0 - 1e-12);
        let right = softened_mass(1.0);
        assert!((left - 19.0 / 30.0).abs() < 1e-10, "M(1-) = {left}");
        assert!((right - 19.0 / 30.0).abs() < 1e-10, "M(1+) = {right}");
        assert!((softened_mass(2.0 - 1e-12) - 1.0).abs() < 1e-10);
        assert_eq!(softened_mass(2.0), 1.0);
        assert_eq!(softened_mass(0.0), 0.0);
    }

    /// M(q) is the kernel mass inside q: dM/dq = 4π q² w(q)/(4π) in shape units.
    #[test]
    fn softened_mass_is_kernel_mass() {
        let n = 4000;
        let mut acc = 0.0;
        let dq = 2.0 / n as f64;
        for i in 0..n {
            let q = (i as f64 + 0.5) * dq;
            acc += q * q * w_shape(q) * dq; // 4π q² W h³ dq with W h³ = w_shape/(4π)
            let qe = (i + 1) as f64 * dq;
            assert!((acc - softened_mass(qe)).abs() < 1e-6, "q={qe}");
        }
    }

    #[test]
    fn potential_is_consistent_with_force() {
        for i in 1..399 {
            let q = i as f64 * 0.01;
            let e = 1e-6;
            let dg = (softened_potential(q + e) - softened_potential(q - e)) / (2.0 * e);
            let expect = -softened_mass(q) / (q * q);
            assert!((dg - expect).abs() < 1e-7 * (1.0 + expect.abs()), "q={q}: {dg} vs {expect}");
        }
        assert!((softened_potential(2.0) - 0.5).abs() < 1e-14);
        assert!((softened_potential(1.0 - 1e-13) - softened_potential(1.0)).abs() < 1e-10);
    }
}
