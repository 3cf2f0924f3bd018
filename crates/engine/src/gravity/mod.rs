//! Self-gravity (paper eq. 6, second sum; eq. 15 softening with h_jk, SPEC §4).
//! `direct` is the O(N²) reference oracle; `tree` the production Barnes–Hut walk.

pub mod direct;
pub mod tree;

use crate::kernel;
use crate::particles::Vec3;

/// Softened pair interaction (acceleration factor and potential factor):
/// a_j += −G m_k · f · r_jk and φ_j += −G m_k · g with
/// f = M(r/h_jk)/r³, g = g(r/h_jk)/h_jk inside 2h_jk, and 1/r³, 1/r outside.
#[inline(always)]
pub fn softened_pair(r2: f64, hjk: f64) -> (f64, f64) {
    let r = r2.sqrt();
    let inv_r = 1.0 / r;
    if r < kernel::SUPPORT * hjk {
        let q = r / hjk;
        (kernel::softened_mass(q) * inv_r * inv_r * inv_r, kernel::softened_potential(q) / hjk)
    } else {
        (inv_r * inv_r * inv_r, inv_r)
    }
}

/// Accelerations and potentials from one gravity evaluation, plus the work done.
#[derive(Clone, Debug, Default)]
pub struct GravityStats {
    /// Mean number of multipole (cell) interactions per particle.
    pub cells_per_particle: f64,
    /// Mean number of direct particle–particle interactions per particle.
    pub particles_per_particle: f64,
}

#[inline(always)]
pub fn sub(a: &Vec3, b: &Vec3) -> Vec3 {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}
