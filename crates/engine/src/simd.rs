//! Small SIMD helpers shared by the pair loops (8 lanes of f64 via `wide`).
//!
//! Division and square root dominate the gravity and density loops; on AVX-512 the
//! hardware's 14-bit reciprocal estimates refined by two Newton steps reach full
//! double precision (relative error ~1e-16) at a fraction of the cost of `vdivpd`.

pub use wide::f64x8;

pub const LANES: usize = 8;

/// Loads 8 consecutive values.
#[inline(always)]
pub fn load(v: &[f64]) -> f64x8 {
    f64x8::from(<[f64; LANES]>::try_from(v).expect("chunk of LANES"))
}

/// 1/√x.
#[inline(always)]
pub fn rsqrt(x: f64x8) -> f64x8 {
    #[cfg(target_feature = "avx512f")]
    {
        use std::arch::x86_64::{__m512d, _mm512_rsqrt14_pd};
        // SAFETY: f64x8 and __m512d are both 64-byte plain vectors of eight f64, and
        // the instruction exists because avx512f is enabled at compile time.
        let y: f64x8 = unsafe { std::mem::transmute::<__m512d, f64x8>(_mm512_rsqrt14_pd(std::mem::transmute::<f64x8, __m512d>(x))) };
        let half_x = f64x8::splat(0.5) * x;
        let three_halves = f64x8::splat(1.5);
        let y = y * (three_halves - half_x * y * y);
        y * (three_halves - half_x * y * y)
    }
    #[cfg(not(target_feature = "avx512f"))]
    {
        f64x8::ONE / x.sqrt()
    }
}

/// 1/x.
#[inline(always)]
pub fn recip(x: f64x8) -> f64x8 {
    #[cfg(target_feature = "avx512f")]
    {
        use std::arch::x86_64::{__m512d, _mm512_rcp14_pd};
        // SAFETY: as in `rsqrt`.
        let y: f64x8 = unsafe { std::mem::transmute::<__m512d, f64x8>(_mm512_rcp14_pd(std::mem::transmute::<f64x8, __m512d>(x))) };
        let two = f64x8::splat(2.0);
        let y = y * (two - x * y);
        y * (two - x * y)
    }
    #[cfg(not(target_feature = "avx512f"))]
    {
        f64x8::ONE / x
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn estimates_reach_double_precision() {
        let mut worst: f64 = 0.0;
        for e in -40..40 {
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
    }
}
