//! Lanes of f64 for the pair loops, and the `Real` trait that lets one function evaluate
//! an equation for one value (`f64`) or for eight at once (`f64x8`, via `wide`).
//!
//! Every equation of the paper that a hot loop evaluates (the kernel of eq. 3, the softened
//! mass of eq. 15, the pair force of eq. 6) is written once, generic over `Real`, and the
//! scalar and the SIMD paths both call it (SWIFT's `kernel_hydro.h` does the same with one
//! coefficient table for its scalar and vector kernels).  Only `+ − ×`, comparisons and
//! selects appear in the polynomials, so a lane of the SIMD result equals the scalar
//! result bit for bit; the square roots and reciprocals are the one place where the two
//! differ (the SIMD estimates below agree with IEEE division to ~1e-16 relative).
//!
//! On AVX-512 the hardware's 14-bit estimates of 1/√x and 1/x, refined by two Newton steps
//! to full double precision, cost a fraction of `vdivpd` and `vsqrtpd`.  On AVX2 the exact
//! instructions are used: single-precision estimates refined the same way measured slower
//! on an AMD EPYC (Zen 3) machine, whose divider is fast (gravity 101 against 91 ms per
//! evaluation at N = 21,200, one thread, `examples/phase_times`).

use std::ops::{Add, AddAssign, Mul, Neg, Sub};

pub use wide::f64x8;

pub const LANES: usize = 8;

/// A number the pair loops compute with: `f64` (one pair) or `f64x8` (eight pairs).
pub trait Real:
    Copy + Add<Output = Self> + Sub<Output = Self> + Mul<Output = Self> + Neg<Output = Self> + AddAssign
{
    /// The result of a comparison, one flag per lane.
    type Mask: Copy;
    fn splat(x: f64) -> Self;
    fn lt(self, other: Self) -> Self::Mask;
    fn le(self, other: Self) -> Self::Mask;
    fn eq(self, other: Self) -> Self::Mask;
    fn and(a: Self::Mask, b: Self::Mask) -> Self::Mask;
    /// Whether every lane's flag is set.
    fn all(m: Self::Mask) -> bool;
    /// `if m { a } else { b }`, lane by lane.
    fn select(m: Self::Mask, a: Self, b: Self) -> Self;
    fn max(self, other: Self) -> Self;
    fn sqrt(self) -> Self;
    /// 1/√x for x > 0.
    fn rsqrt(self) -> Self;
    /// 1/x for x ≠ 0.
    fn recip(self) -> Self;
}

impl Real for f64 {
    type Mask = bool;
    #[inline(always)]
    fn splat(x: f64) -> Self {
        x
    }
    #[inline(always)]
    fn lt(self, o: Self) -> bool {
        self < o
    }
    #[inline(always)]
    fn le(self, o: Self) -> bool {
        self <= o
    }
    #[inline(always)]
    fn eq(self, o: Self) -> bool {
        self == o
    }
    #[inline(always)]
    fn and(a: bool, b: bool) -> bool {
        a & b
    }
    #[inline(always)]
    fn all(m: bool) -> bool {
        m
    }
    #[inline(always)]
    fn select(m: bool, a: Self, b: Self) -> Self {
        if m {
            a
        } else {
            b
        }
    }
    #[inline(always)]
    fn max(self, o: Self) -> Self {
        f64::max(self, o)
    }
    #[inline(always)]
    fn sqrt(self) -> Self {
        f64::sqrt(self)
    }
    #[inline(always)]
    fn rsqrt(self) -> Self {
        1.0 / f64::sqrt(self)
    }
    #[inline(always)]
    fn recip(self) -> Self {
        1.0 / self
    }
}

impl Real for f64x8 {
    type Mask = f64x8;
    #[inline(always)]
    fn splat(x: f64) -> Self {
        f64x8::splat(x)
    }
    #[inline(always)]
    fn lt(self, o: Self) -> f64x8 {
        self.simd_lt(o)
    }
    #[inline(always)]
    fn le(self, o: Self) -> f64x8 {
        self.simd_le(o)
    }
    #[inline(always)]
    fn eq(self, o: Self) -> f64x8 {
        self.simd_eq(o)
    }
    #[inline(always)]
    fn and(a: f64x8, b: f64x8) -> f64x8 {
        a & b
    }
    #[inline(always)]
    fn all(m: f64x8) -> bool {
        m.all()
    }
    #[inline(always)]
    fn select(m: f64x8, a: Self, b: Self) -> Self {
        m.select(a, b)
    }
    #[inline(always)]
    fn max(self, o: Self) -> Self {
        f64x8::max(self, o)
    }
    #[inline(always)]
    fn sqrt(self) -> Self {
        f64x8::sqrt(self)
    }
    #[inline(always)]
    fn rsqrt(self) -> Self {
        rsqrt(self)
    }
    #[inline(always)]
    fn recip(self) -> Self {
        recip(self)
    }
}

/// Loads 8 consecutive values.
#[inline(always)]
pub fn load(v: &[f64]) -> f64x8 {
    f64x8::from(<[f64; LANES]>::try_from(v).expect("chunk of LANES"))
}

/// Loads `v[idx[l]]` into lane l.
#[inline(always)]
pub fn gather(v: &[f64], idx: &[u32]) -> f64x8 {
    f64x8::from(std::array::from_fn::<f64, LANES, _>(|l| v[idx[l] as usize]))
}

/// 1/√x.
#[inline(always)]
pub fn rsqrt(x: f64x8) -> f64x8 {
    let half_x = f64x8::splat(0.5) * x;
    let three_halves = f64x8::splat(1.5);
    let newton = |y: f64x8| y * (three_halves - half_x * y * y);
    #[cfg(target_feature = "avx512f")]
    {
        use std::arch::x86_64::{__m512d, _mm512_rsqrt14_pd};
        // SAFETY: f64x8 and __m512d are both 64-byte plain vectors of eight f64, and
        // the instruction exists because avx512f is enabled at compile time.
        let y: f64x8 = unsafe { std::mem::transmute::<__m512d, f64x8>(_mm512_rsqrt14_pd(std::mem::transmute::<f64x8, __m512d>(x))) };
        // 14 bits → 28 → 56
        newton(newton(y))
    }
    #[cfg(not(target_feature = "avx512f"))]
    {
        let _ = newton;
        f64x8::ONE / x.sqrt()
    }
}

/// 1/x.
#[inline(always)]
pub fn recip(x: f64x8) -> f64x8 {
    let two = f64x8::splat(2.0);
    let newton = |y: f64x8| y * (two - x * y);
    #[cfg(target_feature = "avx512f")]
    {
        use std::arch::x86_64::{__m512d, _mm512_rcp14_pd};
        // SAFETY: as in `rsqrt`.
        let y: f64x8 = unsafe { std::mem::transmute::<__m512d, f64x8>(_mm512_rcp14_pd(std::mem::transmute::<f64x8, __m512d>(x))) };
        newton(newton(y))
    }
    #[cfg(not(target_feature = "avx512f"))]
    {
        let _ = newton;
        f64x8::ONE / x
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn estimates_reach_double_precision() {
        let mut worst: f64 = 0.0;
        for e in -100..100 {
            let base = 2f64.powi(e);
            let xs: [f64; 8] = std::array::from_fn(|i| base * (1.0 + 0.123 * i as f64));
            let rs = rsqrt(f64x8::from(xs)).to_array();
            let rc = recip(f64x8::from(xs)).to_array();
            for i in 0..8 {
                worst = worst.max((rs[i] * xs[i].sqrt() - 1.0).abs());
                worst = worst.max((rc[i] * xs[i] - 1.0).abs());
            }
        }
        assert!(worst < 1e-15, "worst relative error {worst:e}");
        // negative reciprocals too
        let rc = recip(f64x8::splat(-3.0)).to_array();
        assert!((rc[0] * -3.0 - 1.0).abs() < 1e-15);
    }

    #[test]
    fn scalar_and_simd_real_agree() {
        let x = 0.37;
        let v = f64x8::splat(x);
        assert_eq!(<f64x8 as Real>::select(v.lt(f64x8::splat(0.5)), v, -v).to_array()[3], <f64 as Real>::select(x < 0.5, x, -x));
        assert!((Real::rsqrt(v).to_array()[0] / Real::rsqrt(x) - 1.0).abs() < 1e-15);
    }
}
