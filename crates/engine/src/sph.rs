//! SPH per-particle and pair functions (SPEC §4, paper eqs. 3–14, A.6), in the SWIFT
//! style: a density pass (eq. 4 and the n_SPH count of eq. 5), the EOS, and a force
//! pass built on one symmetric pair term.

use crate::eos::Eos;
use crate::kernel;
use crate::neighbours::NeighbourLists;
use crate::params::SphParams;
use crate::particles::{Particles, Vec3};
use rayon::prelude::*;

/// Density ρ_j = m_j W(0, h_j) + Σ_k m_k W(r_jk, h_jk) (eq. 4 with h_jk of eq. A.6),
/// n_SPH (particles within `count_factor`·h_j, eq. 5), and the number within 2h_j, by a
/// plain scalar loop over the neighbour lists.  The production path computes the same
/// sums fused into the SIMD neighbour search (`neighbours::build`); this function is
/// its reference.
pub fn density(p: &Particles, lists: &NeighbourLists, count_factor: f64, rho: &mut [f64], n_sph: &mut [u32], n_2h: &mut [u32]) {
    rho.par_iter_mut()
        .zip(n_sph.par_iter_mut())
        .zip(n_2h.par_iter_mut())
        .enumerate()
        .for_each(|(j, ((rho_j, ns), n2))| {
            let xj = p.pos[j];
            let hj = p.h[j];
            let count_r2 = (count_factor * hj) * (count_factor * hj);
            let two_h2 = 4.0 * hj * hj;
            let mut sum = p.mass[j] * kernel::w(0.0, hj);
            let mut count = 0u32;
            let mut count2 = 0u32;
            for &k in lists.of(j) {
                let k = k as usize;
                let dx = xj[0] - p.pos[k][0];
                let dy = xj[1] - p.pos[k][1];
                let dz = xj[2] - p.pos[k][2];
                let r2 = dx * dx + dy * dy + dz * dz;
                count += (r2 < count_r2) as u32;
                count2 += (r2 < two_h2) as u32;
                let hjk = 0.5 * (hj + p.h[k]);
                if r2 < 4.0 * hjk * hjk {
                    sum += p.mass[k] * kernel::w(r2.sqrt(), hjk);
                }
            }
            *rho_j = sum;
            *ns = count;
            *n2 = count2;
        });
}

/// Pressure and sound speed from the EOS (eqs. 2, 14).
pub fn equation_of_state(eos: &dyn Eos, rho: &[f64], pressure: &mut [f64], sound: &mut [f64]) {
    pressure.par_iter_mut().zip(sound.par_iter_mut()).zip(rho.par_iter()).for_each(|((p, c), &r)| {
        *p = eos.pressure(r);
        *c = eos.sound_speed(r, *p);
    });
}

/// What one side of a pair needs to know about a particle for the force term.
#[derive(Clone, Copy, Debug)]
pub struct PairSide {
    pub x: Vec3,
    pub v: Vec3,
    pub h: f64,
    pub rho: f64,
    /// P/ρ²
    pub p_rho2: f64,
    pub c: f64,
}

/// The symmetric scalar of eq. 6 for a pair: with r_jk = x_j − x_k,
/// dv_j/dt += −m_k · s · r_jk and dv_k/dt += +m_j · s · r_jk, where
/// s = (P_j/ρ_j² + P_k/ρ_k² + Π_jk) · dW/dr(r_jk, h_jk) / r_jk  (SPEC §4 sign erratum:
/// dW/dr < 0, so the pressure term is repulsive).  Π_jk is the Monaghan viscosity of
/// eqs. 9–13.  Every operation is symmetric in (j, k) in floating point (sums and
/// products of commuting operands, r_jk and v_jk enter through their dot products), so
/// s_jk == s_kj bit for bit and the pair forces cancel exactly.
/// Returns (s, μ_jk) with μ_jk = 0 for receding pairs.
#[inline(always)]
pub fn pair_scalar(dx: Vec3, dv: Vec3, r2: f64, j: &PairSide, k: &PairSide, sp: &SphParams) -> (f64, f64) {
    let hjk = 0.5 * (j.h + k.h);
    if !(r2 < 4.0 * hjk * hjk) || r2 == 0.0 {
        return (0.0, 0.0);
    }
    let r = r2.sqrt();
    let mut term = j.p_rho2 + k.p_rho2;
    let mut mu = 0.0;
    if sp.viscosity {
        let vr = dv[0] * dx[0] + dv[1] * dx[1] + dv[2] * dx[2];
        if vr < 0.0 {
            // eq. 10, with c_jk and ρ_jk of eqs. 11, 13
            mu = hjk * vr / (r2 + sp.eta2 * hjk * hjk);
            let cjk = 0.5 * (j.c + k.c);
            let rhojk = 0.5 * (j.rho + k.rho);
            term += (-sp.alpha * cjk * mu + sp.beta * mu * mu) / rhojk;
        }
    }
    (term * kernel::dw_dr(r, hjk) / r, mu.abs())
}

/// Both accelerations of a pair at once: (dv_j/dt, dv_k/dt) contributions.
#[inline]
pub fn pair_symmetric(j: &PairSide, mj: f64, k: &PairSide, mk: f64, sp: &SphParams) -> (Vec3, Vec3) {
    let dx = [j.x[0] - k.x[0], j.x[1] - k.x[1], j.x[2] - k.x[2]];
    let dv = [j.v[0] - k.v[0], j.v[1] - k.v[1], j.v[2] - k.v[2]];
    let r2 = dx[0] * dx[0] + dx[1] * dx[1] + dx[2] * dx[2];
    let (s, _) = pair_scalar(dx, dv, r2, j, k, sp);
    (
        [-mk * s * dx[0], -mk * s * dx[1], -mk * s * dx[2]],
        [mj * s * dx[0], mj * s * dx[1], mj * s * dx[2]],
    )
}

/// One side only: the acceleration of j due to k (what the gather loop computes).
#[inline]
pub fn pair_one_sided(j: &PairSide, k: &PairSide, mk: f64, sp: &SphParams) -> Vec3 {
    let dx = [j.x[0] - k.x[0], j.x[1] - k.x[1], j.x[2] - k.x[2]];
    let dv = [j.v[0] - k.v[0], j.v[1] - k.v[1], j.v[2] - k.v[2]];
    let r2 = dx[0] * dx[0] + dx[1] * dx[1] + dx[2] * dx[2];
    let (s, _) = pair_scalar(dx, dv, r2, j, k, sp);
    [-mk * s * dx[0], -mk * s * dx[1], -mk * s * dx[2]]
}

/// Per-particle inputs of the force pass, gathered once so the pair loop reads
/// contiguous arrays.
pub struct ForceInputs<'a> {
    pub pos: &'a [Vec3],
    pub vel: &'a [Vec3],
    pub mass: &'a [f64],
    pub h: &'a [f64],
    pub rho: &'a [f64],
    pub pressure: &'a [f64],
    pub sound: &'a [f64],
}

impl ForceInputs<'_> {
    /// P/ρ² of every particle, computed once per pass.
    fn p_over_rho2(&self) -> Vec<f64> {
        self.pressure.par_iter().zip(self.rho.par_iter()).map(|(&p, &r)| p / (r * r)).collect()
    }

    #[inline(always)]
    fn side(&self, i: usize, p_rho2: &[f64]) -> PairSide {
        PairSide { x: self.pos[i], v: self.vel[i], h: self.h[i], rho: self.rho[i], p_rho2: p_rho2[i], c: self.sound[i] }
    }
}

/// Pressure + viscosity acceleration of every particle (eq. 6, first sum, gathered
/// over the neighbour lists) and max_k |μ_jk| for the time step.
pub fn forces(inp: &ForceInputs, lists: &NeighbourLists, sp: &SphParams, acc: &mut [Vec3], max_mu: &mut [f64]) {
    let p_rho2 = inp.p_over_rho2();
    let side = |i: usize| inp.side(i, &p_rho2);
    acc.par_iter_mut().zip(max_mu.par_iter_mut()).enumerate().for_each(|(j, (a, mmu))| {
        let sj = side(j);
        let mut ax = 0.0;
        let mut ay = 0.0;
        let mut az = 0.0;
        let mut mu_max: f64 = 0.0;
        for &k in lists.of(j) {
            let k = k as usize;
            let sk = side(k);
            let dx = [sj.x[0] - sk.x[0], sj.x[1] - sk.x[1], sj.x[2] - sk.x[2]];
            let dv = [sj.v[0] - sk.v[0], sj.v[1] - sk.v[1], sj.v[2] - sk.v[2]];
            let r2 = dx[0] * dx[0] + dx[1] * dx[1] + dx[2] * dx[2];
            let (s, mu) = pair_scalar(dx, dv, r2, &sj, &sk, sp);
            let f = -inp.mass[k] * s;
            ax += f * dx[0];
            ay += f * dx[1];
            az += f * dx[2];
            mu_max = mu_max.max(mu);
        }
        *a = [ax, ay, az];
        *mmu = mu_max;
    });
}

/// The scalar sum of eq. 17 (isolated particles, SPEC §5.2), per unit m_j:
/// Σ_k m_k (P_j/ρ_j² + P_k/ρ_k² + Π_jk) dW/dr(r_jk, h_jk).  As printed in the paper it is a
/// sum of scalars (dW/dr, not ∇W), so it measures how strongly a particle is pressed by its
/// neighbours, and — unlike the vector force — does not vanish at the centre of an aggregate.
/// Every term is ≤ 0 (dW/dr ≤ 0, P ≥ 0, Π ≥ 0).
pub fn pressure_contact(inp: &ForceInputs, lists: &NeighbourLists, sp: &SphParams, out: &mut [f64]) {
    let p_rho2 = inp.p_over_rho2();
    let side = |i: usize| inp.side(i, &p_rho2);
    out.par_iter_mut().enumerate().for_each(|(j, o)| {
        let sj = side(j);
        let mut sum = 0.0;
        for &k in lists.of(j) {
            let k = k as usize;
            let sk = side(k);
            let dx = [sj.x[0] - sk.x[0], sj.x[1] - sk.x[1], sj.x[2] - sk.x[2]];
            let dv = [sj.v[0] - sk.v[0], sj.v[1] - sk.v[1], sj.v[2] - sk.v[2]];
            let r2 = dx[0] * dx[0] + dx[1] * dx[1] + dx[2] * dx[2];
            let (s, _) = pair_scalar(dx, dv, r2, &sj, &sk, sp);
            sum += inp.mass[k] * s * r2.sqrt(); // s = term · dW/dr / r
        }
        *o = sum;
    });
}

/// The smoothing-length update of eq. 5, h ← h (h_α + (1 − h_α)(N_SPH/n_SPH)^{1/3}),
/// with the growth factor bounded by `h_growth_max` (n_SPH = 0 would give ∞) and h
/// capped at `h_max` (SPEC §4).
#[inline]
pub fn updated_h(h: f64, n_sph: u32, sp: &SphParams) -> f64 {
    let factor = if n_sph == 0 {
        sp.h_growth_max
    } else {
        (sp.h_alpha + (1.0 - sp.h_alpha) * (sp.n_sph / n_sph as f64).cbrt()).min(sp.h_growth_max)
    };
    (h * factor).min(sp.h_max)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn side(x: Vec3, v: Vec3, h: f64, rho: f64, p: f64, c: f64) -> PairSide {
        PairSide { x, v, h, rho, p_rho2: p / (rho * rho), c }
    }

    /// SWIFT's testSymmetry: the symmetric pair interaction equals the two one-sided
    /// ones, bit for bit, for approaching and receding pairs.
    #[test]
    fn symmetric_pair_equals_two_one_sided_bitwise() {
        let sp = SphParams::default();
        let mut rng = crate::sample::Rng::new(42);
        for _ in 0..10_000 {
            let j = side(
                [rng.uniform(), rng.uniform(), rng.uniform()],
                [rng.normal(), rng.normal(), rng.normal()],
                0.2 + 0.5 * rng.uniform(),
                0.5 + rng.uniform(),
                rng.uniform(),
                0.5 + rng.uniform(),
            );
            let k = side(
                [rng.uniform(), rng.uniform(), rng.uniform()],
                [rng.normal(), rng.normal(), rng.normal()],
                0.2 + 0.5 * rng.uniform(),
                0.5 + rng.uniform(),
                rng.uniform(),
                0.5 + rng.uniform(),
            );
            let (mj, mk) = (0.3 + rng.uniform(), 0.3 + rng.uniform());
            let (aj, ak) = pair_symmetric(&j, mj, &k, mk, &sp);
            let aj1 = pair_one_sided(&j, &k, mk, &sp);
            let ak1 = pair_one_sided(&k, &j, mj, &sp);
            for a in 0..3 {
                assert_eq!(aj[a].to_bits(), aj1[a].to_bits());
                assert_eq!(ak[a].to_bits(), ak1[a].to_bits());
            }
        }
    }

    #[test]
    fn pressure_is_repulsive_and_viscosity_resists_approach() {
        let mut sp = SphParams::default();
        sp.viscosity = false;
        let j = side([0.0; 3], [0.0; 3], 1.0, 1.0, 1.0, 1.0);
        let k = side([1.0, 0.0, 0.0], [0.0; 3], 1.0, 1.0, 1.0, 1.0);
        let a = pair_one_sided(&j, &k, 1.0, &sp);
        assert!(a[0] < 0.0, "pressure must push j away from k, got {a:?}");
        // Approaching pair with zero pressure: viscosity must decelerate.
        sp.viscosity = true;
        let j = side([0.0; 3], [1.0, 0.0, 0.0], 1.0, 1.0, 0.0, 1.0);
        let k = side([1.0, 0.0, 0.0], [-1.0, 0.0, 0.0], 1.0, 1.0, 0.0, 1.0);
        let a = pair_one_sided(&j, &k, 1.0, &sp);
        assert!(a[0] < 0.0, "viscosity must oppose the approach, got {a:?}");
        // Receding: no viscosity.
        let j = side([0.0; 3], [-1.0, 0.0, 0.0], 1.0, 1.0, 0.0, 1.0);
        let a = pair_one_sided(&j, &k, 1.0, &sp);
        assert_eq!(a, [0.0; 3]);
    }

    #[test]
    fn h_update_follows_eq5_with_bounds() {
        let sp = SphParams { h_max: 3.0, ..Default::default() };
        assert_eq!(updated_h(1.0, 32, &sp), 1.0);
        let expect = 0.2 + 0.8 * (32.0f64 / 4.0).cbrt();
        assert!((updated_h(1.0, 4, &sp) - expect.min(2.0)).abs() < 1e-15);
        assert_eq!(updated_h(1.0, 0, &sp), 2.0);
        assert_eq!(updated_h(2.0, 0, &sp), 3.0);
        assert!((updated_h(1.0, 256, &sp) - (0.2 + 0.8 * 0.5)).abs() < 1e-15);
    }
}
