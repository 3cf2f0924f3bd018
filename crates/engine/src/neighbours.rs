//! Neighbour lists from the tree (SPEC §4): for particle j, every k ≠ j with
//! r_jk < h_j + max((c − 1) h_j, h_k), where c is the counting-sphere factor (1 for
//! "within h", 2 for "within 2h").  That covers the kernel support 2h_jk = h_j + h_k
//! of every pair term and the sphere n_SPH is counted in.  The lists are built once
//! per step, with the density of eq. 4 and the counts of eq. 5 computed from the same
//! distances, and reused by the force loop (DESIGN performance notes).
//!
//! The search narrows in three stages: each interaction group (≤ `group_size` particles)
//! walks the tree once and lists every leaf within its reach; each subgroup of ≤ `SUBGROUP`
//! particles gathers the particles of the listed leaves within its own reach; each particle
//! tests those, eight at a time.  Each particle's list is padded to a multiple of eight lanes
//! with the particle's own index (a pair at distance 0 contributes nothing), so the force loop
//! runs on whole SIMD chunks.  A group's lists are appended to one store per thread of the
//! build (`NeighbourLists`), and all buffers are kept and reused from one step to the next.
//! `tests/neighbours_oracle.rs` checks the lists, counts and densities against brute force
//! over all pairs.

use crate::error::{EngineError, Result};
use crate::kernel;
use crate::particles::{Particles, Vec3};
use crate::simd::{dispatch, Lanes, Real, LANES};
use crate::tree::{box_box_dist2, split_by_lengths, Node, Tree};
use rayon::prelude::*;
use std::cell::RefCell;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::Mutex;

/// The most list entries `build` stores per particle on average: 64 N_SPH, at least
/// 2,048.  Smoothing lengths that follow eq. 5 list about N_SPH (n_SPH counted within 2h)
/// or 8 N_SPH (within h, where the lists reach 2h): a margin of 64 or 8.  Far more means h
/// far too large for the spacing or many particles at one position, where the lists grow
/// as N² (40 GB at 100,000 particles) and the allocation would abort the process.
pub fn list_budget(n: usize, n_sph: f64) -> usize {
    let per_particle = (64.0 * n_sph).max(2048.0) as usize;
    n.saturating_mul(per_particle)
}

/// The reach of j towards k: pairs closer than this are listed.
#[inline(always)]
pub fn reach<T: Real>(h_j: T, h_k: T, count_factor: T) -> T {
    h_j + ((count_factor - T::splat(1.0)) * h_j).max(h_k)
}

/// The reach of a search from particles with smoothing length up to `h_j` towards
/// particles with `h_k`: the listing reach, and at least 2h_j, the sphere `n_2h` counts.
#[inline(always)]
pub(crate) fn search_reach<T: Real>(h_j: T, h_k: T, count_factor: T) -> T {
    reach(h_j, h_k, count_factor).max(T::splat(2.0) * h_j)
}

/// Where one interaction group's lists lie: particles `start .. start + len` (tree order),
/// their lists from `base` on in store `store` of `NeighbourLists`.
#[derive(Clone, Copy, Debug, Default)]
struct GroupSpan {
    start: usize,
    len: usize,
    store: usize,
    base: usize,
}

/// The lists of one interaction group, borrowed from `NeighbourLists::group`.
#[derive(Clone, Copy)]
pub struct GroupLists<'a> {
    /// The group's first particle (tree order).
    pub start: usize,
    /// Where each particle's padded list begins in `indices`.
    offsets: &'a [u32],
    /// Each particle's number of neighbours (its list without the padding).
    pub lens: &'a [u32],
    /// The group's lists, one after another.
    indices: &'a [u32],
}

impl<'a> GroupLists<'a> {
    /// The padded list of the group's `local`-th particle (a multiple of `LANES` long).
    #[inline]
    pub fn padded(&self, local: usize) -> &'a [u32] {
        let s = self.offsets[local] as usize;
        &self.indices[s..s + (self.lens[local] as usize).next_multiple_of(LANES)]
    }
    /// The neighbours of the group's `local`-th particle.
    #[inline]
    pub fn of(&self, local: usize) -> &'a [u32] {
        let s = self.offsets[local] as usize;
        &self.indices[s..s + self.lens[local] as usize]
    }
    pub fn len(&self) -> usize {
        self.lens.len()
    }
    pub fn is_empty(&self) -> bool {
        self.lens.is_empty()
    }
}

/// The neighbour lists of all particles, in tree order, by interaction group of the tree they
/// were built on.
///
/// Each thread of the build appends the lists of the groups it searches to its own store, one
/// growing buffer kept from step to step.  (They were one buffer per group, reused by other
/// groups every step: trimming each to its use churned thousands of small allocations a step,
/// and the allocator kept what they freed — 12 MiB of a 21,200-particle run's resident set,
/// docs/engine.md.)  Which thread took a group changes from run to run, but a group's lists
/// do not: everything computed from them is the same bit for bit.
#[derive(Clone, Debug, Default)]
pub struct NeighbourLists {
    groups: Vec<GroupSpan>,
    /// per particle: where its padded list begins, from its group's base
    offsets: Vec<u32>,
    /// per particle: its number of neighbours
    lens: Vec<u32>,
    stores: Vec<Vec<u32>>,
}

impl NeighbourLists {
    /// Lists for no particle (hydro off).
    pub fn clear(&mut self) {
        self.groups.clear();
        self.offsets.clear();
        self.lens.clear();
        self.stores.iter_mut().for_each(Vec::clear);
    }
    /// Number of interaction groups.
    pub fn group_count(&self) -> usize {
        self.groups.len()
    }
    /// The lists of group `g`.
    pub fn group(&self, g: usize) -> GroupLists<'_> {
        let s = self.groups[g];
        let range = s.start..s.start + s.len;
        GroupLists { start: s.start, offsets: &self.offsets[range.clone()], lens: &self.lens[range], indices: &self.stores[s.store][s.base..] }
    }
    /// Each group's number of particles, in order.
    pub fn group_lengths(&self) -> impl Iterator<Item = usize> + '_ {
        self.groups.iter().map(|g| g.len)
    }
    /// Every group's lists, in parallel.
    pub fn par_groups(&self) -> impl IndexedParallelIterator<Item = GroupLists<'_>> {
        (0..self.groups.len()).into_par_iter().map(|g| self.group(g))
    }
    /// The neighbours of particle j.
    pub fn of(&self, j: usize) -> &[u32] {
        let g = self.groups.partition_point(|g| g.start <= j) - 1;
        self.group(g).of(j - self.groups[g].start)
    }
    /// Bytes the lists use now and bytes their buffers hold (kept from one step to the next).
    pub fn bytes(&self) -> (usize, usize) {
        let word = std::mem::size_of::<u32>();
        let (mut used, mut held) = (self.offsets.len() + self.lens.len(), self.offsets.capacity() + self.lens.capacity());
        for s in &self.stores {
            used += s.len();
            held += s.capacity();
        }
        (used * word, held * word)
    }
    /// Number of listed pairs (without the padding).
    pub fn total(&self) -> usize {
        self.lens.iter().map(|&l| l as usize).sum()
    }
}

/// Gives back what a store holds beyond twice its use (and some slack): a thread's share of
/// the search changes from step to step, and twice the use keeps reallocations rare.
fn release_excess(store: &mut Vec<u32>) {
    const SLACK: usize = 16 * 1024;
    if store.capacity() > 2 * store.len() + SLACK {
        store.shrink_to(2 * store.len() + SLACK / 2);
    }
}

/// What a search appends to: the thread's store and the group's per-particle entries.
struct ListWriter<'a> {
    indices: &'a mut Vec<u32>,
    base: usize,
    offsets: &'a mut [u32],
    lens: &'a mut [u32],
}

/// Positions, h and masses of candidate particles, one array each (SIMD loads), padded
/// to a multiple of `LANES` with far-away massless entries that match nothing.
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
        for v in [&mut self.x, &mut self.y, &mut self.z, &mut self.h, &mut self.m] {
            v.clear();
        }
        self.idx.clear();
    }
    /// Appends particles `range` (contiguous in tree order: a leaf).
    fn extend_from(&mut self, p: &Particles, range: std::ops::Range<usize>) {
        let pos = &p.pos[range.clone()];
        self.x.extend(pos.iter().map(|x| x[0]));
        self.y.extend(pos.iter().map(|x| x[1]));
        self.z.extend(pos.iter().map(|x| x[2]));
        self.h.extend_from_slice(&p.h[range.clone()]);
        self.m.extend_from_slice(&p.mass[range.clone()]);
        self.idx.extend(range.map(|k| k as u32));
    }
    /// Appends particles `idx` (a neighbour list).
    fn extend_indexed(&mut self, p: &Particles, idx: &[u32]) {
        // (one array at a time: measured faster than one pass over the particles)
        self.x.extend(idx.iter().map(|&k| p.pos[k as usize][0]));
        self.y.extend(idx.iter().map(|&k| p.pos[k as usize][1]));
        self.z.extend(idx.iter().map(|&k| p.pos[k as usize][2]));
        self.h.extend(idx.iter().map(|&k| p.h[k as usize]));
        self.m.extend(idx.iter().map(|&k| p.mass[k as usize]));
        self.idx.extend_from_slice(idx);
    }
    fn pad(&mut self) {
        let n = self.x.len().next_multiple_of(LANES);
        self.x.resize(n, f64::INFINITY);
        for v in [&mut self.y, &mut self.z, &mut self.m] {
            v.resize(n, 0.0);
        }
        self.h.resize(n, 1.0);
        self.idx.resize(n, u32::MAX);
    }
    fn len(&self) -> usize {
        self.x.len()
    }
}

/// The search filters a group's leaves for each of its subtrees of at most this many
/// particles (or leaves) before testing their particles one by one.
const SUBGROUP: usize = 16;

/// A particle with h above this many times the smallest h of its subgroup is searched alone.
const WIDE: f64 = 2.0;

/// The leaves within reach of a group: their particle ranges, boxes and largest h, one
/// array each (SIMD loads), padded to a multiple of `LANES` with boxes that reach nothing.
#[derive(Default)]
struct Leaves {
    start: Vec<u32>,
    count: Vec<u32>,
    lo: [Vec<f64>; 3],
    hi: [Vec<f64>; 3],
    h: Vec<f64>,
}

impl Leaves {
    fn clear(&mut self) {
        self.start.clear();
        self.count.clear();
        self.lo.iter_mut().chain(self.hi.iter_mut()).for_each(|v| v.clear());
        self.h.clear();
    }
    fn push(&mut self, start: u32, count: u32, lo: [f64; 3], hi: [f64; 3], h: f64) {
        self.start.push(start);
        self.count.push(count);
        for a in 0..3 {
            self.lo[a].push(lo[a]);
            self.hi[a].push(hi[a]);
        }
        self.h.push(h);
    }
    fn pad(&mut self) {
        while !self.h.len().is_multiple_of(LANES) {
            self.push(0, 0, [f64::INFINITY; 3], [f64::INFINITY; 3], 0.0);
        }
    }
}

/// Per-thread search scratch, kept across steps.
#[derive(Default)]
struct Scratch {
    leaves: Leaves,
    sub: Candidates,
    own: Candidates,
}

thread_local! {
    static SCRATCH: RefCell<Scratch> = RefCell::new(Scratch::default());
}

/// Every leaf within reach of the box of `gn` (the group), the reach widened by `skin` h.
fn gather_group_leaves(tree: &Tree, gn: &Node, count_factor: f64, skin: f64, out: &mut Leaves) {
    out.clear();
    let mut i = 0;
    while i < tree.nodes.len() {
        let n = &tree.nodes[i];
        let r = search_reach(gn.h_max, n.h_max, count_factor) + skin * gn.h_max;
        if box_box_dist2(&gn.bmin, &gn.bmax, &n.bmin, &n.bmax) >= r * r {
            i = n.next as usize;
        } else if n.leaf {
            out.push(n.start, n.count, n.bmin, n.bmax, n.h_max);
            i = n.next as usize;
        } else {
            i += 1;
        }
    }
    out.pad();
}

/// The gap along axis `a` between the box [lo, hi] and the leaves `b .. b + LANES`' boxes (0
/// where they overlap).
#[inline(always)]
fn gap<V: Lanes>(lo: Vec3, hi: Vec3, leaves: &Leaves, a: usize, b: usize) -> V {
    let r = b..b + LANES;
    (V::splat(lo[a]) - V::load(&leaves.hi[a][r.clone()])).max(V::load(&leaves.lo[a][r]) - V::splat(hi[a])).max(V::zero())
}

dispatch! {
    /// The particles of the group's leaves within reach of the box [lo, hi] holding particles of
    /// smoothing length up to `h_max` (a subgroup, or one particle), the reach widened by
    /// `skin` h_max.
    fn candidates_in_reach(lo: Vec3, hi: Vec3, h_max: f64, leaves: &Leaves, p: &Particles, count_factor: f64, skin: f64, out: &mut Candidates) -> () = candidates_lanes;
}

#[inline(always)]
fn candidates_lanes<V: Lanes>(lo: Vec3, hi: Vec3, h_max: f64, leaves: &Leaves, p: &Particles, count_factor: f64, skin: f64, out: &mut Candidates) {
    let c = V::splat;
    let load = V::load;
    let (h_s, cf, widen) = (c(h_max), c(count_factor), c(skin * h_max));
    out.clear();
    let mut run = 0..0;
    for b in (0..leaves.h.len()).step_by(LANES) {
        let r = b..b + LANES;
        // box–box distance per axis
        // (no closure here: `simd::Isa` notes)
        let (dx, dy, dz) = (gap::<V>(lo, hi, leaves, 0, b), gap::<V>(lo, hi, leaves, 1, b), gap::<V>(lo, hi, leaves, 2, b));
        let reach = search_reach(h_s, load(&leaves.h[r.clone()]), cf) + widen;
        let mut bits = (dx * dx + dy * dy + dz * dz).lt_bits(reach * reach);
        while bits != 0 {
            let l = b + bits.trailing_zeros() as usize;
            bits &= bits - 1;
            let start = leaves.start[l] as usize;
            let end = start + leaves.count[l] as usize;
            // leaves that follow each other in the tree are copied as one range (the same
            // candidates in the same order, in far fewer copies: a leaf holds ~3 particles)
            if run.end == start {
                run.end = end;
            } else {
                out.extend_from(p, run.clone());
                run = start..end;
            }
        }
    }
    out.extend_from(p, run);
    out.pad();
}

/// For each 8-bit mask, the set lanes first (in order), then the others.
const COMPRESS: [[u8; LANES]; 256] = {
    let mut t = [[0u8; LANES]; 256];
    let mut m = 0;
    while m < 256 {
        let (mut n, mut l) = (0, 0);
        while l < LANES {
            if m & (1 << l) != 0 {
                t[m][n] = l as u8;
                n += 1;
            }
            l += 1;
        }
        let mut l = 0;
        while l < LANES {
            if m & (1 << l) == 0 {
                t[m][n] = l as u8;
                n += 1;
            }
            l += 1;
        }
        m += 1;
    }
    t
};

/// What one particle's search found.
struct Found {
    rho: f64,
    n_sph: u32,
    n_2h: u32,
}

dispatch! {
    /// Tests particle j (the `local`-th of its group) against `cand`: appends its neighbours
    /// (and the padding) to `lists`,
    /// and returns ρ_j = Σ_k m_k W(r_jk, h_jk) over all k including j itself (eq. 4 with h_jk of
    /// eq. A.6), n_SPH (particles within c·h_j, eq. 5) and the number within 2h_j, both
    /// without j.  With a `skin` > 0 the list holds every particle within the search's
    /// reach (`search_reach`) and `skin` h_j more: a superset for `lasting`.
    fn search_particle(j: usize, local: usize, p: &Particles, cand: &Candidates, count_factor: f64, skin: f64, lists: &mut ListWriter) -> Found = search_particle_lanes;
}

#[inline(always)]
fn search_particle_lanes<V: Lanes>(j: usize, local: usize, p: &Particles, cand: &Candidates, count_factor: f64, skin: f64, lists: &mut ListWriter) -> Found {
    let c = V::splat;
    let load = V::load;
    let (xj, hj) = (p.pos[j], p.h[j]);
    let (x0, y0, z0, h0) = (c(xj[0]), c(xj[1]), c(xj[2]), c(hj));
    let (widened, widen) = (skin > 0.0, c(skin * hj));
    let (cf, count_r2, two_h2) = (c(count_factor), c((count_factor * hj) * (count_factor * hj)), c(4.0 * hj * hj));
    let mut rho = V::zero();
    let (mut n_count, mut n_two) = (0u32, 0u32);
    let before = lists.indices.len();
    for b in (0..cand.len()).step_by(LANES) {
        let r = b..b + LANES;
        let dx = x0 - load(&cand.x[r.clone()]);
        let dy = y0 - load(&cand.y[r.clone()]);
        let dz = z0 - load(&cand.z[r.clone()]);
        let hk = load(&cand.h[r.clone()]);
        let r2 = dx * dx + dy * dy + dz * dz;
        let rr = if widened { search_reach(h0, hk, cf) + widen } else { reach(h0, hk, cf) };
        let listed = r2.lt_bits(rr * rr);
        let within_2h = r2.lt_bits(two_h2);
        if listed | within_2h == 0 {
            continue; // nothing to count, and every kernel term is exactly 0 (r ≥ 2h_jk)
        }
        n_count += r2.lt_bits(count_r2).count_ones();
        n_two += within_2h.count_ones();
        if listed == 0 {
            continue;
        }
        // eq. 4 with h_jk = (h_j + h_k)/2 (zero for the unlisted lanes, which lie beyond 2h_jk)
        let hjk = c(0.5) * (h0 + hk);
        let inv_h = hjk.recip();
        let q = r2.sqrt() * inv_h;
        rho += kernel::density_term(load(&cand.m[r]), q, inv_h);
        // append the listed lanes' indices without a branch per lane: all eight are written,
        // in the order `COMPRESS` gives for the mask, and the length advances by the count
        let at = lists.indices.len();
        let order = &COMPRESS[listed as usize];
        lists.indices.extend(order.iter().map(|&l| cand.idx[b + l as usize]));
        lists.indices.truncate(at + listed.count_ones() as usize);
    }
    // j found itself exactly once (distance 0): take it out
    if let Some(at) = lists.indices[before..].iter().position(|&k| k as usize == j) {
        lists.indices.swap_remove(before + at);
    }
    let len = lists.indices.len() - before;
    while !(lists.indices.len() - before).is_multiple_of(LANES) {
        lists.indices.push(j as u32);
    }
    lists.offsets[local] = (before - lists.base) as u32;
    lists.lens[local] = len as u32;
    // the particle itself is inside both spheres: do not count it
    // (saturating: a particle at a NaN position does not find itself)
    Found { rho: kernel::density_from_sum(rho.reduce_add()), n_sph: n_count.saturating_sub(1), n_2h: n_two.saturating_sub(1) }
}

/// How one group's lists are made.
#[derive(Clone, Copy)]
pub enum Plan<'a> {
    /// Searched on the tree, the lists widened by this skin (in units of each particle's h;
    /// 0: exactly the neighbours).
    Search(f64),
    /// Filtered from the group's lists of an earlier search with a skin (`lasting`), which
    /// must still hold every particle in reach.
    Filter(GroupLists<'a>),
}

/// What one group's pass found: the particles it listed and its longest list (particle
/// index, length).
struct GroupFound {
    listed: usize,
    longest: (usize, usize),
}

/// One group's lists by a search of `tree` with `skin`, its density pass into `rho_g`,
/// `ns_g`, `n2_g`; stops early once the lists would pass `budget` (with `stored_before`
/// entries already stored).
#[allow(clippy::too_many_arguments)]
fn search_group(tree: &Tree, g: usize, p: &Particles, count_factor: f64, skin: f64, out: &mut ListWriter, rho_g: &mut [f64], ns_g: &mut [u32], n2_g: &mut [u32], budget: usize, stored_before: usize) -> GroupFound {
    let gn = &tree.nodes[g];
    let mut found = GroupFound { listed: 0, longest: (gn.start as usize, 0) };
    SCRATCH.with(|s| {
        let Scratch { leaves, sub: sub_cand, own: own_cand } = &mut *s.borrow_mut();
        gather_group_leaves(tree, gn, count_factor, skin, leaves);
        let end = gn.next as usize;
        let mut i = g;
        while i < end {
            let sub = &tree.nodes[i];
            if !sub.leaf && sub.count as usize > SUBGROUP {
                i += 1;
                continue;
            }
            // a particle whose h is far above the subgroup's smallest (debris that falls
            // back among dense particles) would widen the subgroup's reach for all: it
            // is searched on its own
            let h_min = sub.range().map(|j| p.h[j]).fold(f64::INFINITY, f64::min);
            let wide = WIDE * h_min;
            let h_reg = sub.range().map(|j| p.h[j]).filter(|&h| h <= wide).fold(0.0, f64::max);
            candidates_in_reach(sub.bmin, sub.bmax, h_reg, leaves, p, count_factor, skin, sub_cand);
            for j in sub.range() {
                let cand = if p.h[j] > wide {
                    candidates_in_reach(p.pos[j], p.pos[j], p.h[j], leaves, p, count_factor, skin, own_cand);
                    &*own_cand
                } else {
                    &*sub_cand
                };
                let local = j - gn.start as usize;
                let f = search_particle(j, local, p, cand, count_factor, skin, out);
                record(&mut found, j, local, f, out, rho_g, ns_g, n2_g);
            }
            // (stored_before may be stale: the exact test is the one after the group)
            if stored_before + found.listed > budget {
                break;
            }
            i = sub.next as usize;
        }
    });
    found
}

/// One group's lists filtered from `superset` (`Plan::Filter`), its density pass into `rho_g`,
/// `ns_g`, `n2_g`: each particle's search (`search_particle`, no skin) over its superset and
/// itself as the candidates — what a search of the tree finds, provided the superset still
/// holds every particle in reach, in the superset's order.
fn filter_group(superset: &GroupLists, p: &Particles, count_factor: f64, out: &mut ListWriter, rho_g: &mut [f64], ns_g: &mut [u32], n2_g: &mut [u32]) -> GroupFound {
    let mut found = GroupFound { listed: 0, longest: (superset.start, 0) };
    SCRATCH.with(|s| {
        let cand = &mut s.borrow_mut().own;
        for local in 0..superset.len() {
            let j = superset.start + local;
            cand.clear();
            cand.extend_from(p, j..j + 1);
            cand.extend_indexed(p, superset.of(local));
            cand.pad();
            let f = search_particle(j, local, p, cand, count_factor, 0.0, out);
            record(&mut found, j, local, f, out, rho_g, ns_g, n2_g);
        }
    });
    found
}

/// Stores what particle j's pass found.
#[allow(clippy::too_many_arguments)]
#[inline]
fn record(found: &mut GroupFound, j: usize, local: usize, f: Found, out: &ListWriter, rho_g: &mut [f64], ns_g: &mut [u32], n2_g: &mut [u32]) {
    rho_g[local] = f.rho;
    ns_g[local] = f.n_sph;
    n2_g[local] = f.n_2h;
    let len = out.lens[local] as usize;
    found.listed += len;
    if len > found.longest.1 {
        found.longest = (j, len);
    }
}

/// Builds the lists of every group of `tree` into `lists` (reusing its buffers) and
/// computes the density pass into `rho`, `n_sph`, `n_2h` (tree order).  Stops with an
/// error when the lists would exceed `budget` entries (see `list_budget`).
#[allow(clippy::too_many_arguments)]
pub fn build(
    tree: &Tree,
    p: &Particles,
    count_factor: f64,
    budget: usize,
    lists: &mut NeighbourLists,
    rho: &mut [f64],
    n_sph: &mut [u32],
    n_2h: &mut [u32],
) -> Result<()> {
    build_groups(tree, p, count_factor, budget, lists, rho, n_sph, n_2h, |_| Plan::Search(0.0))
}

/// `build`, each group's lists made as `plan` says (the group's index in `tree.groups`).
#[allow(clippy::too_many_arguments)]
pub fn build_groups<'a>(
    tree: &Tree,
    p: &Particles,
    count_factor: f64,
    budget: usize,
    lists: &mut NeighbourLists,
    rho: &mut [f64],
    n_sph: &mut [u32],
    n_2h: &mut [u32],
    plan: impl Fn(usize) -> Plan<'a> + Sync,
) -> Result<()> {
    let lengths = || tree.groups.iter().map(|&g| tree.nodes[g as usize].count as usize);
    let n = p.len();
    lists.offsets.resize(n, 0);
    lists.lens.resize(n, 0);
    lists.groups.resize(tree.groups.len(), GroupSpan::default());
    // one store per thread, each taken by one group at a time (a group's search does not
    // yield to rayon, so the lock is never contended)
    lists.stores.resize_with(rayon::current_num_threads().max(1), Vec::new);
    let stores: Vec<Mutex<Vec<u32>>> = lists.stores.drain(..).map(|mut s| {
        s.clear();
        Mutex::new(s)
    }).collect();
    let stored = AtomicUsize::new(0);
    let over_budget = AtomicBool::new(false);
    // the longest list each group made: (particle index, length), named in the error
    let longest: Vec<(usize, usize)> = lists
        .groups
        .par_iter_mut()
        .zip(tree.groups.par_iter())
        .zip(split_by_lengths(&mut lists.offsets, lengths()).into_par_iter())
        .zip(split_by_lengths(&mut lists.lens, lengths()).into_par_iter())
        .zip(split_by_lengths(rho, lengths()).into_par_iter())
        .zip(split_by_lengths(n_sph, lengths()).into_par_iter())
        .zip(split_by_lengths(n_2h, lengths()).into_par_iter())
        .enumerate()
        .map(|(gi, ((((((span, &g), offsets_g), lens_g), rho_g), ns_g), n2_g))| {
            let gn = &tree.nodes[g as usize];
            let store = rayon::current_thread_index().unwrap_or(0) % stores.len();
            let mut indices = stores[store].lock().unwrap_or_else(|e| e.into_inner());
            *span = GroupSpan { start: gn.start as usize, len: gn.count as usize, store, base: indices.len() };
            if over_budget.load(Ordering::Relaxed) {
                return (0, 0); // (the lists are cleared on the error below)
            }
            let mut out = ListWriter { indices: &mut *indices, base: span.base, offsets: offsets_g, lens: lens_g };
            let found = match plan(gi) {
                Plan::Search(skin) => search_group(tree, g as usize, p, count_factor, skin, &mut out, rho_g, ns_g, n2_g, budget, stored.load(Ordering::Relaxed)),
                Plan::Filter(superset) => filter_group(&superset, p, count_factor, &mut out, rho_g, ns_g, n2_g),
            };
            if stored.fetch_add(found.listed, Ordering::Relaxed) + found.listed > budget {
                over_budget.store(true, Ordering::Relaxed);
            }
            found.longest
        })
        .collect();
    lists.stores = stores.into_iter().map(|s| {
        let mut s = s.into_inner().unwrap_or_else(|e| e.into_inner());
        release_excess(&mut s);
        s
    }).collect();
    if over_budget.into_inner() {
        // the longest list of the groups that ran: which groups ran depends on the threads
        let (j, len) = longest.iter().copied().max_by_key(|&(_, len)| len).unwrap_or((0, 0));
        lists.clear();
        return Err(EngineError::invalid(format!(
            "neighbour lists exceed {budget} entries ({} per particle on average): the smoothing lengths are far \
             too large for the particle spacing, or many particles share one position (e.g. particle {} lists \
             {len} neighbours at h = {:e})",
            budget / p.len().max(1),
            p.id[j],
            p.h[j]
        )));
    }
    Ok(())
}
