//! Neighbour lists from the tree (SPEC §4): for particle j, every k ≠ j with
//! r_jk < h_j + max((c − 1) h_j, h_k), where c is the counting-sphere factor (1 for
//! "within h", 2 for "within 2h").  That covers the kernel support 2h_jk = h_j + h_k
//! of every pair term and the sphere n_SPH is counted in.  The lists are built once
//! per step and reused by the density and force loops (DESIGN performance notes).

use crate::particles::Particles;
use crate::tree::{box_box_dist2, point_box_dist2, Tree};
use rayon::prelude::*;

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

/// Builds the lists with a group walk: each group collects the leaves within its
/// reach once, then each particle of the group filters leaf boxes and particles.
pub fn build(tree: &Tree, p: &Particles, count_factor: f64) -> NeighbourLists {
    let per_group: Vec<(Vec<u32>, Vec<u32>)> = tree
        .groups
        .par_iter()
        .map_init(Vec::new, |leaves: &mut Vec<u32>, &g| {
            let gn = &tree.nodes[g as usize];
            let h_g = gn.h_max;
            leaves.clear();
            let mut i = 0;
            while i < tree.nodes.len() {
                let n = &tree.nodes[i];
                let r = reach(h_g, n.h_max, count_factor);
                if box_box_dist2(&gn.bmin, &gn.bmax, &n.bmin, &n.bmax) >= r * r {
                    i = n.next as usize;
                } else if n.leaf {
                    leaves.push(i as u32);
                    i = n.next as usize;
                } else {
                    i += 1;
                }
            }
            let mut counts = Vec::with_capacity(gn.count as usize);
            let mut idx = Vec::new();
            for j in gn.range() {
                let xj = p.pos[j];
                let hj = p.h[j];
                let before = idx.len();
                for &l in leaves.iter() {
                    let ln = &tree.nodes[l as usize];
                    let rl = reach(hj, ln.h_max, count_factor);
                    if point_box_dist2(&xj, &ln.bmin, &ln.bmax) >= rl * rl {
                        continue;
                    }
                    for k in ln.range() {
                        let dx = xj[0] - p.pos[k][0];
                        let dy = xj[1] - p.pos[k][1];
                        let dz = xj[2] - p.pos[k][2];
                        let r2 = dx * dx + dy * dy + dz * dz;
                        let rk = reach(hj, p.h[k], count_factor);
                        if r2 < rk * rk && k != j {
                            idx.push(k as u32);
                        }
                    }
                }
                counts.push((idx.len() - before) as u32);
            }
            (counts, idx)
        })
        .collect();
    let n = p.len();
    let mut offsets = Vec::with_capacity(n + 1);
    offsets.push(0usize);
    let total: usize = per_group.iter().map(|(_, idx)| idx.len()).sum();
    let mut indices = Vec::with_capacity(total);
    for (counts, idx) in per_group {
        for c in counts {
            let last = *offsets.last().unwrap();
            offsets.push(last + c as usize);
        }
        indices.extend_from_slice(&idx);
    }
    NeighbourLists { offsets, indices }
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

    #[test]
    fn tree_neighbours_equal_brute_force() {
        for &(count_factor, seed) in &[(1.0, 1u64), (2.0, 2u64)] {
            let mut p = clustered_particles(6000, seed);
            let (order, keys) = morton_order(&p.pos);
            p.permute(&order);
            let tree = Tree::build(&p, &keys, 8, 32);
            let lists = build(&tree, &p, count_factor);
            let brute = brute_force(&p, count_factor);
            let mut total = 0;
            for j in 0..p.len() {
                let mut a: Vec<u32> = lists.of(j).to_vec();
                a.sort_unstable();
                assert_eq!(a, brute[j], "particle {j}, factor {count_factor}");
                total += a.len();
            }
            assert!(total > 10 * p.len(), "test set too sparse: {total}");
        }
    }
}
