//! Barnes–Hut gravity with quadrupoles and a group walk (DESIGN performance notes):
//! each group of ≤ group_size particles walks the tree once and collects an
//! interaction list of cells (multipoles) and particles (softened direct terms),
//! then evaluates it in tight loops over contiguous arrays.
//!
//! A cell is accepted as a multipole when b_max < θ·d (d: from the cell's centre of
//! mass to the nearest point of the group's box) and the boxes are farther apart than
//! any softening length reaches (h_G + h_N), so that every accepted interaction is
//! exactly Newtonian; everything else is opened down to leaves and summed directly
//! with the eq. 15 softening.

use super::{softened_pair, GravityStats};
use crate::particles::{Particles, Vec3};
use crate::tree::{box_box_dist2, point_box_dist2, split_by_lengths, Tree};
use rayon::prelude::*;

#[derive(Default)]
struct Scratch {
    // cells: centre of mass, mass, quadrupole
    cx: Vec<f64>,
    cy: Vec<f64>,
    cz: Vec<f64>,
    cm: Vec<f64>,
    cq: Vec<[f64; 6]>,
    // particles: position, mass, h
    px: Vec<f64>,
    py: Vec<f64>,
    pz: Vec<f64>,
    pm: Vec<f64>,
    ph: Vec<f64>,
    pidx: Vec<u32>,
}

impl Scratch {
    fn clear(&mut self) {
        self.cx.clear();
        self.cy.clear();
        self.cz.clear();
        self.cm.clear();
        self.cq.clear();
        self.px.clear();
        self.py.clear();
        self.pz.clear();
        self.pm.clear();
        self.ph.clear();
        self.pidx.clear();
    }
}

/// Tree gravity for particles in tree order.  Returns the interaction counts.
pub fn tree_gravity(tree: &Tree, p: &Particles, g: f64, theta: f64, acc: &mut [Vec3], pot: &mut [f64]) -> GravityStats {
    let lengths = tree.groups.iter().map(|&gi| tree.nodes[gi as usize].count as usize);
    let acc_chunks = split_by_lengths(acc, lengths.clone());
    let pot_chunks = split_by_lengths(pot, lengths);
    let counts: Vec<(usize, usize)> = tree
        .groups
        .par_iter()
        .zip(acc_chunks.into_par_iter().zip(pot_chunks.into_par_iter()))
        .map_init(Scratch::default, |s, (&gi, (acc_g, pot_g))| {
            let gn = &tree.nodes[gi as usize];
            s.clear();
            let mut i = 0;
            while i < tree.nodes.len() {
                let n = &tree.nodes[i];
                let d2 = point_box_dist2(&n.com, &gn.bmin, &gn.bmax);
                let soft = gn.h_max + n.h_max;
                if n.b_max * n.b_max < theta * theta * d2
                    && box_box_dist2(&gn.bmin, &gn.bmax, &n.bmin, &n.bmax) >= soft * soft
                {
                    s.cx.push(n.com[0]);
                    s.cy.push(n.com[1]);
                    s.cz.push(n.com[2]);
                    s.cm.push(n.mass);
                    s.cq.push(n.quad);
                    i = n.next as usize;
                } else if n.leaf {
                    for k in n.range() {
                        s.px.push(p.pos[k][0]);
                        s.py.push(p.pos[k][1]);
                        s.pz.push(p.pos[k][2]);
                        s.pm.push(p.mass[k]);
                        s.ph.push(p.h[k]);
                        s.pidx.push(k as u32);
                    }
                    i = n.next as usize;
                } else {
                    i += 1;
                }
            }
            for (local, j) in gn.range().enumerate() {
                let (a, phi) = evaluate(s, j, &p.pos[j], p.h[j]);
                acc_g[local] = [g * a[0], g * a[1], g * a[2]];
                pot_g[local] = g * phi;
            }
            (s.cx.len() * gn.count as usize, s.px.len() * gn.count as usize)
        })
        .collect();
    let n = p.len() as f64;
    GravityStats {
        cells_per_particle: counts.iter().map(|c| c.0).sum::<usize>() as f64 / n,
        particles_per_particle: counts.iter().map(|c| c.1).sum::<usize>() as f64 / n,
    }
}

/// Sums one particle's interaction list (G = 1).
#[inline]
fn evaluate(s: &Scratch, j: usize, x: &Vec3, hj: f64) -> (Vec3, f64) {
    let (mut ax, mut ay, mut az, mut phi) = (0.0, 0.0, 0.0, 0.0);
    // Multipoles: φ = −M/r − rᵀQr/(2r⁵); a = −M r/r³ + Q r/r⁵ − (5/2)(rᵀQr) r/r⁷.
    for c in 0..s.cx.len() {
        let dx = x[0] - s.cx[c];
        let dy = x[1] - s.cy[c];
        let dz = x[2] - s.cz[c];
        let r2 = dx * dx + dy * dy + dz * dz;
        let inv_r2 = 1.0 / r2;
        let inv_r = inv_r2.sqrt();
        let inv_r3 = inv_r * inv_r2;
        let inv_r5 = inv_r3 * inv_r2;
        let q = &s.cq[c];
        let qx = q[0] * dx + q[3] * dy + q[4] * dz;
        let qy = q[3] * dx + q[1] * dy + q[5] * dz;
        let qz = q[4] * dx + q[5] * dy + q[2] * dz;
        let rqr = dx * qx + dy * qy + dz * qz;
        let m = s.cm[c];
        let radial = -m * inv_r3 - 2.5 * rqr * inv_r5 * inv_r2;
        ax += radial * dx + qx * inv_r5;
        ay += radial * dy + qy * inv_r5;
        az += radial * dz + qz * inv_r5;
        phi -= m * inv_r + 0.5 * rqr * inv_r5;
    }
    for k in 0..s.px.len() {
        let dx = x[0] - s.px[k];
        let dy = x[1] - s.py[k];
        let dz = x[2] - s.pz[k];
        let r2 = dx * dx + dy * dy + dz * dz;
        if s.pidx[k] as usize == j || r2 == 0.0 {
            continue;
        }
        let (f, gp) = softened_pair(r2, 0.5 * (hj + s.ph[k]));
        let m = s.pm[k];
        ax -= m * f * dx;
        ay -= m * f * dy;
        az -= m * f * dz;
        phi -= m * gp;
    }
    ([ax, ay, az], phi)
}
