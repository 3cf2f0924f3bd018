//! Octree on Morton-sorted particles, shared by the neighbour search and gravity
//! (DESIGN: one tree per step).  Nodes are stored depth-first: the first child of an
//! internal node i is i + 1 and `next` points past its subtree, so every walk is a
//! stackless loop.  Each node carries its tight bounding box, the largest h inside it
//! (neighbour and softening reach) and its mass moments up to the quadrupole.

mod morton;

use crate::particles::{Particles, Vec3};
use rayon::prelude::*;

pub use morton::{morton_order, morton_order_into, MortonScratch};

#[derive(Clone, Debug, Default)]
pub struct Node {
    /// First particle (index into the sorted arrays) and number of particles.
    pub start: u32,
    pub count: u32,
    /// Index of the node that follows this node's subtree in depth-first order.
    pub next: u32,
    pub leaf: bool,
    pub bmin: Vec3,
    pub bmax: Vec3,
    /// Largest smoothing length in the node.
    pub h_max: f64,
    pub mass: f64,
    pub com: Vec3,
    /// Traceless quadrupole about the centre of mass, Q_ab = Σ m (3 x_a x_b − r² δ_ab),
    /// stored as (xx, yy, zz, xy, xz, yz).
    pub quad: [f64; 6],
    /// Distance from the centre of mass to the farthest corner of the box (the cell
    /// size of the opening criterion).
    pub b_max: f64,
}

impl Node {
    #[inline]
    pub fn range(&self) -> std::ops::Range<usize> {
        self.start as usize..(self.start + self.count) as usize
    }
}

#[derive(Clone, Debug, Default)]
pub struct Tree {
    pub nodes: Vec<Node>,
    /// Nodes that are interaction groups: the largest subtrees with at most
    /// `group_size` particles (or leaves).  They partition the particles, in order.
    pub groups: Vec<u32>,
}

/// Squared distance from point `p` to the box [bmin, bmax] (0 inside).
#[inline(always)]
pub fn point_box_dist2(p: &Vec3, bmin: &Vec3, bmax: &Vec3) -> f64 {
    let mut d2 = 0.0;
    for a in 0..3 {
        let d = (bmin[a] - p[a]).max(p[a] - bmax[a]).max(0.0);
        d2 += d * d;
    }
    d2
}

/// Squared distance between two boxes (0 if they overlap).
#[inline(always)]
pub fn box_box_dist2(amin: &Vec3, amax: &Vec3, bmin: &Vec3, bmax: &Vec3) -> f64 {
    let mut d2 = 0.0;
    for a in 0..3 {
        let d = (amin[a] - bmax[a]).max(bmin[a] - amax[a]).max(0.0);
        d2 += d * d;
    }
    d2
}

impl Tree {
    /// Builds the tree over particles that are already in Morton order (`keys` are
    /// their sorted Morton keys, as returned with the order by `morton_order`).
    pub fn build(p: &Particles, keys: &[u64], leaf_size: usize, group_size: usize) -> Tree {
        let mut tree = Tree::default();
        tree.rebuild(p, keys, leaf_size, group_size);
        tree
    }

    /// `build` into this tree, reusing its buffers.
    pub fn rebuild(&mut self, p: &Particles, keys: &[u64], leaf_size: usize, group_size: usize) {
        self.nodes.clear();
        build_range(&mut self.nodes, keys, 0, p.len(), 0, leaf_size);
        compute_moments(&mut self.nodes, p);
        self.groups.clear();
        find_groups(&self.nodes, group_size, &mut self.groups);
    }

    /// The same nodes over the particles' new positions and h (the order unchanged): every
    /// box, h_max and moment recomputed, so that every walk stays exact (`lasting`: lists that
    /// last between Morton sorts).  The boxes are looser than a new tree's would be.
    pub fn refit(&mut self, p: &Particles) {
        compute_moments(&mut self.nodes, p);
    }
}

/// Depth of the Morton keys: 21 bits per axis.
pub const LEVELS: u32 = 21;

fn build_range(nodes: &mut Vec<Node>, keys: &[u64], lo: usize, hi: usize, level: u32, leaf_size: usize) {
    let idx = nodes.len();
    nodes.push(Node { start: lo as u32, count: (hi - lo) as u32, ..Default::default() });
    // Skip levels at which every key of the range falls in the same octant, so that
    // the tree has no chains of single-child nodes.
    let diff = keys[lo] ^ keys[hi - 1];
    let first_split = if diff == 0 { LEVELS } else { (diff.leading_zeros() - (64 - 3 * LEVELS)) / 3 };
    let level = level.max(first_split);
    if hi - lo <= leaf_size || level >= LEVELS {
        nodes[idx].leaf = true;
        nodes[idx].next = nodes.len() as u32;
        return;
    }
    let shift = 3 * (LEVELS - 1 - level);
    let mut start = lo;
    while start < hi {
        let oct = (keys[start] >> shift) & 7;
        // Keys are sorted, so this octant's run ends at the first larger octant.
        let len = keys[start..hi].partition_point(|&k| ((k >> shift) & 7) <= oct);
        build_range(nodes, keys, start, start + len, level + 1, leaf_size);
        start += len;
    }
    nodes[idx].next = nodes.len() as u32;
}

fn leaf_moments(node: &mut Node, p: &Particles) {
    let r = node.range();
    let mut bmin = [f64::INFINITY; 3];
    let mut bmax = [f64::NEG_INFINITY; 3];
    let mut m = 0.0;
    let mut mx = [0.0; 3];
    let mut h_max: f64 = 0.0;
    for i in r.clone() {
        let x = &p.pos[i];
        for a in 0..3 {
            bmin[a] = bmin[a].min(x[a]);
            bmax[a] = bmax[a].max(x[a]);
            mx[a] += p.mass[i] * x[a];
        }
        m += p.mass[i];
        h_max = h_max.max(p.h[i]);
    }
    let com = [mx[0] / m, mx[1] / m, mx[2] / m];
    let mut q = [0.0; 6];
    for i in r {
        let d = [p.pos[i][0] - com[0], p.pos[i][1] - com[1], p.pos[i][2] - com[2]];
        add_point_quadrupole(&mut q, p.mass[i], &d);
    }
    node.bmin = bmin;
    node.bmax = bmax;
    node.mass = m;
    node.com = com;
    node.quad = q;
    node.h_max = h_max;
}

#[inline]
fn add_point_quadrupole(q: &mut [f64; 6], m: f64, d: &Vec3) {
    let r2 = d[0] * d[0] + d[1] * d[1] + d[2] * d[2];
    q[0] += m * (3.0 * d[0] * d[0] - r2);
    q[1] += m * (3.0 * d[1] * d[1] - r2);
    q[2] += m * (3.0 * d[2] * d[2] - r2);
    q[3] += m * 3.0 * d[0] * d[1];
    q[4] += m * 3.0 * d[0] * d[2];
    q[5] += m * 3.0 * d[1] * d[2];
}

fn compute_moments(nodes: &mut [Node], p: &Particles) {
    // Leaves first, in parallel: they hold all the per-particle work.
    nodes.par_iter_mut().filter(|n| n.leaf).for_each(|n| leaf_moments(n, p));
    // Internal nodes bottom-up: children follow their parent in depth-first order.
    for i in (0..nodes.len()).rev() {
        if nodes[i].leaf {
            continue;
        }
        let end = nodes[i].next as usize;
        let mut bmin = [f64::INFINITY; 3];
        let mut bmax = [f64::NEG_INFINITY; 3];
        let mut m = 0.0;
        let mut mx = [0.0; 3];
        let mut h_max: f64 = 0.0;
        let mut c = i + 1;
        while c < end {
            let ch = &nodes[c];
            for a in 0..3 {
                bmin[a] = bmin[a].min(ch.bmin[a]);
                bmax[a] = bmax[a].max(ch.bmax[a]);
                mx[a] += ch.mass * ch.com[a];
            }
            m += ch.mass;
            h_max = h_max.max(ch.h_max);
            c = ch.next as usize;
        }
        let com = [mx[0] / m, mx[1] / m, mx[2] / m];
        let mut q = [0.0; 6];
        let mut c = i + 1;
        while c < end {
            let ch = &nodes[c];
            let d = [ch.com[0] - com[0], ch.com[1] - com[1], ch.com[2] - com[2]];
            add_point_quadrupole(&mut q, ch.mass, &d);
            for k in 0..6 {
                q[k] += ch.quad[k];
            }
            c = ch.next as usize;
        }
        let n = &mut nodes[i];
        n.bmin = bmin;
        n.bmax = bmax;
        n.mass = m;
        n.com = com;
        n.quad = q;
        n.h_max = h_max;
    }
    nodes.par_iter_mut().for_each(|n| {
        let mut b2: f64 = 0.0;
        for corner in 0..8 {
            let mut d2 = 0.0;
            for a in 0..3 {
                let x = if corner & (1 << a) != 0 { n.bmax[a] } else { n.bmin[a] };
                d2 += (x - n.com[a]) * (x - n.com[a]);
            }
            b2 = b2.max(d2);
        }
        n.b_max = b2.sqrt();
    });
}

fn find_groups(nodes: &[Node], group_size: usize, groups: &mut Vec<u32>) {
    let mut i = 0;
    while i < nodes.len() {
        if nodes[i].leaf || nodes[i].count as usize <= group_size {
            groups.push(i as u32);
            i = nodes[i].next as usize;
        } else {
            i += 1;
        }
    }
}

/// Splits `data` into consecutive mutable chunks with the given lengths, so that
/// per-group results can be written in parallel without locks.
pub fn split_by_lengths<'a, T>(mut data: &'a mut [T], lengths: impl Iterator<Item = usize>) -> Vec<&'a mut [T]> {
    let mut out = Vec::new();
    for len in lengths {
        let (a, b) = std::mem::take(&mut data).split_at_mut(len);
        out.push(a);
        data = b;
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sample::clustered_particles;

    #[test]
    fn tree_partitions_particles_and_moments_add_up() {
        let mut p = clustered_particles(5000, 7);
        let (order, keys) = morton_order(&p.pos);
        p.permute(&order);
        let t = Tree::build(&p, &keys, 8, 32);
        let root = &t.nodes[0];
        assert_eq!(root.count as usize, p.len());
        let m: f64 = p.mass.iter().sum();
        assert!((root.mass - m).abs() < 1e-12 * m);
        // Groups cover all particles exactly once, in order.
        let mut next = 0;
        for &g in &t.groups {
            let n = &t.nodes[g as usize];
            assert_eq!(n.start as usize, next);
            next += n.count as usize;
        }
        assert_eq!(next, p.len());
        // Every particle lies in the box of each node containing it.
        for n in &t.nodes {
            for i in n.range() {
                assert_eq!(point_box_dist2(&p.pos[i], &n.bmin, &n.bmax), 0.0);
                assert!(p.h[i] <= n.h_max);
            }
        }
        // Quadrupole of the root against a direct sum.
        let mut q = [0.0; 6];
        for i in 0..p.len() {
            let d = [p.pos[i][0] - root.com[0], p.pos[i][1] - root.com[1], p.pos[i][2] - root.com[2]];
            add_point_quadrupole(&mut q, p.mass[i], &d);
        }
        for k in 0..6 {
            assert!((q[k] - root.quad[k]).abs() < 1e-10 * (1.0 + q[k].abs()));
        }
    }
}
