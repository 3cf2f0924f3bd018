//! Morton (Z-order) keys: 21 bits per axis interleaved into 63 bits.

use crate::particles::Vec3;
use rayon::prelude::*;

#[inline]
fn spread_bits(v: u64) -> u64 {
    // Insert two zero bits between each of the low 21 bits.
    let mut x = v & 0x1f_ffff;
    x = (x | x << 32) & 0x1f00000000ffff;
    x = (x | x << 16) & 0x1f0000ff0000ff;
    x = (x | x << 8) & 0x100f00f00f00f00f;
    x = (x | x << 4) & 0x10c30c30c30c30c3;
    x = (x | x << 2) & 0x1249249249249249;
    x
}

/// Returns the permutation that sorts `pos` along the Morton curve of their bounding
/// cube, and the sorted keys.  Ties are broken by index, so the order depends on the
/// positions (and their current order) only: the same arrays always give the same tree.
pub fn morton_order(pos: &[Vec3]) -> (Vec<u32>, Vec<u64>) {
    let mut s = MortonScratch::default();
    morton_order_into(pos, &mut s);
    (s.order, s.keys)
}

/// The buffers of `morton_order_into`, kept from one step to the next.
#[derive(Clone, Debug, Default)]
pub struct MortonScratch {
    pub order: Vec<u32>,
    pub keys: Vec<u64>,
    pairs: Vec<(u64, u32)>,
}

/// `morton_order` into reused buffers: `s.order` and `s.keys`.
pub fn morton_order_into(pos: &[Vec3], s: &mut MortonScratch) {
    let mut lo = [f64::INFINITY; 3];
    let mut hi = [f64::NEG_INFINITY; 3];
    for p in pos {
        for a in 0..3 {
            lo[a] = lo[a].min(p[a]);
            hi[a] = hi[a].max(p[a]);
        }
    }
    let side = (0..3).map(|a| hi[a] - lo[a]).fold(0.0f64, f64::max).max(f64::MIN_POSITIVE);
    let scale = ((1u64 << 21) as f64) / side;
    let max_cell = (1u64 << 21) - 1;
    s.pairs.clear();
    s.pairs.par_extend(pos.par_iter().enumerate().map(|(i, p)| {
        let mut key = 0u64;
        for a in 0..3 {
            let c = (((p[a] - lo[a]) * scale) as u64).min(max_cell);
            key |= spread_bits(c) << (2 - a);
        }
        (key, i as u32)
    }));
    s.pairs.par_sort_unstable();
    s.order.clear();
    s.keys.clear();
    s.order.extend(s.pairs.iter().map(|&(_, i)| i));
    s.keys.extend(s.pairs.iter().map(|&(k, _)| k));
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn spread_interleaves() {
        assert_eq!(spread_bits(0b1), 0b1);
        assert_eq!(spread_bits(0b11), 0b1001);
        assert_eq!(spread_bits(0x1f_ffff).count_ones(), 21);
    }

    #[test]
    fn order_is_a_permutation_and_keys_sorted() {
        let pos: Vec<Vec3> = (0..1000).map(|i| {
            let t = i as f64;
            [(t * 0.37).sin(), (t * 0.11).cos(), (t * 0.07).sin()]
        }).collect();
        let (order, keys) = morton_order(&pos);
        let mut seen = vec![false; pos.len()];
        for &i in &order {
            assert!(!seen[i as usize]);
            seen[i as usize] = true;
        }
        assert!(keys.windows(2).all(|w| w[0] <= w[1]));
    }
}
