//! Neighbour lists from the tree (SPEC §4): for particle j, every k ≠ j with
//! r_jk < h_j + max((c − 1) h_j, h_k), where c is the counting-sphere factor (1 for
//! "within h", 2 for "within 2h").  That covers the kernel support 2h_jk = h_j + h_k
//! of every pair term and the sphere n_SPH is counted in.  The lists are built once
//! per step and reused by the density and force loops (DESIGN performance notes).

use crate::error::{EngineError, Result};
use crate::particles::Particles;
use crate::tree::{box_box_dist2, Tree};
use rayon::prelude::*;
use crate::simd::{f64x8, load, recip, LANES};
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};

/// The most list entries `build` stores per particle on average: 64 N_SPH, at least
/// 2,048.  Smoothing lengths that follow eq. 5 list about N_SPH (n_SPH counted within 2h)
/// or 8 N_SPH (within h, where the lists reach 2h): a margin of 64 or 8.  Far more means h
/// far too large for the spacing or many particles at one position, where the lists grow
/// as N² (40 GB at 100,000 particles) and the allocation would abort the process.
pub fn list_budget(n: usize, n_sph: f64) -> usize {
    let per_particle = (64.0 * n_sph).max(2048.0) as usize;
    n.saturating_mul(per_particle)
}

/// Compressed neighbour lists: the neighbours of particle j are
/// `indices[offsets[j]..offsets[j+1]]`, in tree order.
#[derive(Clone, Debug, Default)]
pub struct NeighbourLists {
    pub offsets: Vec<usize>,
    pub indices: Vec<u32>,
}

impl NeighbourLists {
    #[inline]
    pub fn of(&self, j: usize) -> &[u32] {
        &self.indices[self.offsets[j]..self.offsets[j + 1]]
    }
    pub fn len(&self) -> usize {
        self.offsets.len().saturating_sub(1)
    }
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
}

/// The reach of j towards k: pairs closer than this are listed.
#[inline(always)]
pub fn reach(h_j: f64, h_k: f64, count_factor: f64) -> f64 {
    h_j + ((count_factor - 1.0) * h_j).max(h_k)
}

/// What the neighbour pass computes besides the lists: the density of eq. 4 and the
/// counts of eq. 5, from the same distances (DESIGN: gather once, reuse).
#[derive(Clone, Debug, Default)]
pub struct DensityPass {
    pub rho: Vec<f64>,
    pub n_sph: Vec<u32>,
    pub n_2h: Vec<u32>,
}

#[derive(Default)]
struct Candidates {
    x: Vec<f64>,
    y: Vec<f64>,
    z: Vec<f64>,
    h: Vec<f64>,
    m: Vec<f64>,
    idx: Vec<u32>,
}

impl Candidates {
    fn clear(&mut self) {
        self.x.clear();
        self.y.clear();
        self.z.clear();
        self.h.clear();
        self.m.clear();
        self.idx.clear();
    }
    fn push(&mut self, p: &Particles, k: usize) {
        self.x.push(p.pos[k][0]);
        self.y.push(p.pos[k][1]);
        self.z.push(p.pos[k][2]);
        self.h.push(p.h[k]);
        self.m.push(p.mass[k]);
        self.idx.push(k as u32);
    }
    /// Pads to a multiple of LANES with far-away massless entries that match nothing.
    fn pad(&mut self) {
        while self.x.len() % LANES != 0 {
            self.x.push(f64::INFINITY);
            self.y.push(0.0);
            self.z.push(0.0);
            self.h.push(1.0);
            self.m.push(0.0);
            self.idx.push(u32::MAX);
        }
    }
}

/// M4 kernel shape (eq. 3 without 1/4πh³) for 8 values of q, 0 beyond q = 2.
#[inline(always)]
fn w_shape_x8(q: f64x8) -> f64x8 {
    let c = f64x8::splat;
    let inner = (c(3.0) * q - c(6.0)) * q * q + c(4.0);
    let t = (c(2.0) - q).max(f64x8::ZERO);
    let outer = t * t * t;
    q.simd_lt(f64x8::ONE).select(inner, outer)
}

/// Builds the lists with a group walk and computes the density pass: each group
/// gathers the particles of the leaves within its reach once (into contiguous
/// arrays), then each particle tests them 8 at a time.  ρ_j includes the self term
/// W(0, h_j) (eq. 4); n_SPH and n_2h exclude the particle itself.
/// Stops with an error, before allocating it, when the lists would exceed `budget`
/// entries (see `list_budget`).
pub fn build(tree: &Tree, p: &Particles, count_factor: f64, budget: usize) -> Result<(NeighbourLists, DensityPass)> {
    #[derive(Default)]
    struct GroupOut {
        counts: Vec<u32>,
        idx: Vec<u32>,
        rho: Vec<f64>,
        n_sph: Vec<u32>,
        n_2h: Vec<u32>,
        /// the group's longest list: (particle index, length), named in the error
        longest: (usize, usize),
    }
    let norm = 1.0 / (4.0 * std::f64::consts::PI);
    let stored = AtomicUsize::new(0);
    let over_budget = AtomicBool::new(false);
    let per_group: Vec<GroupOut> = tree
        .groups
        .par_iter()
        .map_init(Candidates::default, |cand: &mut Candidates, &g| {
            if over_budget.load(Ordering::Relaxed) {
                return GroupOut::default();
            }
            let gn = &tree.nodes[g as usize];
            let h_g = gn.h_max;
            cand.clear();
            let mut i = 0;
            while i < tree.nodes.len() {
                let n = &tree.nodes[i];
                let r = reach(h_g, n.h_max, count_factor);
                if box_box_dist2(&gn.bmin, &gn.bmax, &n.bmin, &n.bmax) >= r * r {
                    i = n.next as usize;
                } else if n.leaf {
                    for k in n.range() {
                        cand.push(p, k);
                    }
                    i = n.next as usize;
                } else {
                    i += 1;
                }
            }
            cand.pad();
            let m = gn.count as usize;
            let mut out = GroupOut { counts: Vec::with_capacity(m), rho: Vec::with_capacity(m), n_sph: Vec::with_capacity(m), n_2h: Vec::with_capacity(m), ..Default::default() };
            let stored_before = stored.load(Ordering::Relaxed);
            let c = f64x8::splat;
            for j in gn.range() {
                let xj = p.pos[j];
                let hj = p.h[j];
                let (x0, y0, z0, h0) = (c(xj[0]), c(xj[1]), c(xj[2]), c(hj));
                let count_r2 = c((count_factor * hj) * (count_factor * hj));
                let two_h2 = c(4.0 * hj * hj);
                let extra = c((count_factor - 1.0) * hj);
                let mut rho = f64x8::ZERO;
                let mut n_count = 0u32;
                let mut n_two = 0u32;
                let before = out.idx.len();
                for b in (0..cand.x.len()).step_by(LANES) {
                    let r = b..b + LANES;
                    let dx = x0 - load(&cand.x[r.clone()]);
                    let dy = y0 - load(&cand.y[r.clone()]);
                    let dz = z0 - load(&cand.z[r.clone()]);
                    let hk = load(&cand.h[r.clone()]);
                    let r2 = dx * dx + dy * dy + dz * dz;
                    // listed: r < h_j + max((c−1) h_j, h_k)  (see `reach`)
                    let rr = h0 + extra.max(hk);
                    let listed = r2.simd_lt(rr * rr).to_bitmask();
                    if listed == 0 {
                        // nothing of these 8 is listed, so nothing is inside 2h_jk (the kernel
                        // adds exactly 0) or inside the counting sphere: skip the arithmetic
                        continue;
                    }
                    n_count += r2.simd_lt(count_r2).to_bitmask().count_ones();
                    n_two += (listed & r2.simd_lt(two_h2).to_bitmask()).count_ones();
                    // eq. 4 with h_jk = (h_j + h_k)/2
                    let hjk = c(0.5) * (h0 + hk);
                    let inv_h = recip(hjk);
                    let q = r2.sqrt() * inv_h;
                    rho += load(&cand.m[r.clone()]) * w_shape_x8(q) * inv_h * inv_h * inv_h;
                    let mut bits = listed;
                    while bits != 0 {
                        let l = bits.trailing_zeros() as usize;
                        bits &= bits - 1;
                        let k = cand.idx[b + l];
                        if k as usize != j {
                            out.idx.push(k);
                        }
                    }
                }
                let len = out.idx.len() - before;
                if len > out.longest.1 {
                    out.longest = (j, len);
                }
                out.counts.push(len as u32);
                out.rho.push(norm * rho.reduce_add());
                // the particle itself is inside both spheres: do not count it
                // (saturating: a particle at a NaN position does not find itself)
                out.n_sph.push(n_count.saturating_sub(1));
                out.n_2h.push(n_two.saturating_sub(1));
                // (stored_before may be stale: the exact test is the one after the group)
                if stored_before + out.idx.len() > budget {
                    break;
                }
            }
            if stored.fetch_add(out.idx.len(), Ordering::Relaxed) + out.idx.len() > budget {
                over_budget.store(true, Ordering::Relaxed);
            }
            out
        })
        .collect();
    if over_budget.into_inner() {
        // the longest list of the groups that ran: which groups ran depends on the threads
        let (j, len) = per_group.iter().map(|g| g.longest).max_by_key(|&(_, len)| len).unwrap_or((0, 0));
        return Err(EngineError::invalid(format!(
            "neighbour lists exceed {budget} entries ({} per particle on average): the smoothing lengths are far \
             too large for the particle spacing, or many particles share one position (e.g. particle {} lists \
             {len} neighbours at h = {:e})",
            budget / p.len().max(1),
            p.id[j],
            p.h[j]
        )));
    }
    let n = p.len();
    let total: usize = per_group.iter().map(|g| g.idx.len()).sum();
    let mut lists = NeighbourLists { offsets: Vec::with_capacity(n + 1), indices: Vec::with_capacity(total) };
    let mut dens = DensityPass { rho: Vec::with_capacity(n), n_sph: Vec::with_capacity(n), n_2h: Vec::with_capacity(n) };
    lists.offsets.push(0);
    for g in per_group {
        for c in g.counts {
            let last = *lists.offsets.last().unwrap();
            lists.offsets.push(last + c as usize);
        }
        lists.indices.extend_from_slice(&g.idx);
        dens.rho.extend_from_slice(&g.rho);
        dens.n_sph.extend_from_slice(&g.n_sph);
        dens.n_2h.extend_from_slice(&g.n_2h);
    }
    Ok((lists, dens))
}

/// Brute-force O(N²) lists with the same criterion: the oracle for `build`.
pub fn brute_force(p: &Particles, count_factor: f64) -> Vec<Vec<u32>> {
    (0..p.len())
        .into_par_iter()
        .map(|j| {
            let mut v = Vec::new();
            for k in 0..p.len() {
                if k == j {
                    continue;
                }
                let d = [p.pos[j][0] - p.pos[k][0], p.pos[j][1] - p.pos[k][1], p.pos[j][2] - p.pos[k][2]];
                let r2 = d[0] * d[0] + d[1] * d[1] + d[2] * d[2];
                let rk = reach(p.h[j], p.h[k], count_factor);
                if r2 < rk * rk {
                    v.push(k as u32);
                }
            }
            v
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sample::clustered_particles;
    use crate::tree::morton_order;

    /// A clustered set in tree order, with its tree (leaves of 8, groups of 32).
    fn sorted_with_tree(n: usize, seed: u64) -> (Particles, Tree) {
        let mut p = clustered_particles(n, seed);
        let (order, keys) = morton_order(&p.pos);
        p.permute(&order);
        let tree = Tree::build(&p, &keys, 8, 32);
        (p, tree)
    }

    #[test]
    fn tree_neighbours_equal_brute_force() {
        for &(count_factor, seed) in &[(1.0, 1u64), (2.0, 2u64)] {
            let (p, tree) = sorted_with_tree(6000, seed);
            let (lists, dens) = build(&tree, &p, count_factor, usize::MAX).unwrap();
            let brute = brute_force(&p, count_factor);
            let mut total = 0;
            for j in 0..p.len() {
                let mut a: Vec<u32> = lists.of(j).to_vec();
                a.sort_unstable();
                assert_eq!(a, brute[j], "particle {j}, factor {count_factor}");
                total += a.len();
            }
            assert!(total > 10 * p.len(), "test set too sparse: {total}");
            // The fused SIMD density equals the scalar density over the lists (eq. 4).
            let n = p.len();
            let (mut rho, mut ns, mut n2) = (vec![0.0; n], vec![0u32; n], vec![0u32; n]);
            crate::sph::density(&p, &lists, count_factor, &mut rho, &mut ns, &mut n2);
            for j in 0..n {
                assert!((rho[j] - dens.rho[j]).abs() <= 1e-12 * rho[j], "rho {j}: {} vs {}", rho[j], dens.rho[j]);
                assert_eq!(ns[j], dens.n_sph[j], "n_sph {j}");
                assert_eq!(n2[j], dens.n_2h[j], "n_2h {j}");
            }
        }
    }

    #[test]
    fn the_budget_is_exact_and_an_excess_is_an_error() {
        let (p, tree) = sorted_with_tree(3000, 5);
        let (lists, _) = build(&tree, &p, 2.0, usize::MAX).unwrap();
        let total = lists.indices.len();
        assert!(build(&tree, &p, 2.0, total).is_ok());
        let err = build(&tree, &p, 2.0, total - 1).unwrap_err();
        assert!(matches!(&err, EngineError::InvalidInput(m) if m.contains("neighbour lists exceed")), "{err}");
    }
}
