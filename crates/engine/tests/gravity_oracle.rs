//! Tree gravity against direct summation (the oracle), SPEC §4 target: rms relative
//! force error ≤ 1e-3 at the default opening angle.

mod common;

use protoimpact_engine::gravity::{direct::direct, tree::tree_gravity, Part};
use protoimpact_engine::tree::{morton_order, Tree};
use protoimpact_engine::{sample, Params, Particles};

fn errors(p: &mut Particles, theta: f64) -> (f64, f64, f64, f64) {
    let (order, keys) = morton_order(&p.pos);
    p.permute(&order);
    let tp = Params::default().tree;
    let tree = Tree::build(p, &keys, tp.leaf_size, tp.group_size);
    let n = p.len();
    let (mut at, mut pt) = (vec![[0.0; 3]; n], vec![0.0; n]);
    let (mut ad, mut pd) = (vec![[0.0; 3]; n], vec![0.0; n]);
    let stats = tree_gravity(&tree, p, 1.0, theta, Part::Whole, &mut at, &mut pt);
    direct(&p.pos, &p.mass, &p.h, 1.0, Part::Whole, &mut ad, &mut pd);
    let mut s2 = 0.0;
    let mut max: f64 = 0.0;
    let mut ps2 = 0.0;
    for i in 0..n {
        let e = common::norm(&common::sub(&at[i], &ad[i])) / common::norm(&ad[i]);
        s2 += e * e;
        max = max.max(e);
        let ep = (pt[i] - pd[i]) / pd[i];
        ps2 += ep * ep;
    }
    let rms = (s2 / n as f64).sqrt();
    let interactions = stats.cells_per_particle + stats.particles_per_particle;
    println!(
        "N={n} theta={theta}: rms force error {rms:.3e}, max {max:.3e}, rms potential error {:.3e}, \
         interactions/particle {interactions:.0} (cells {:.0}, particles {:.0})",
        (ps2 / n as f64).sqrt(),
        stats.cells_per_particle,
        stats.particles_per_particle
    );
    (rms, max, (ps2 / n as f64).sqrt(), interactions)
}

#[test]
fn tree_matches_direct_on_20000_particle_polytrope() {
    let mut p = common::n1_polytrope(20_000, 32.0, 3);
    let theta = Params::default().gravity.theta;
    let (rms, _max, prms, inter) = errors(&mut p, theta);
    assert!(rms <= 1e-3, "rms relative force error {rms:.3e} > 1e-3");
    assert!(prms <= 1e-4, "rms relative potential error {prms:.3e}");
    assert!(inter < 20_000.0, "tree does no better than direct: {inter}");
}

#[test]
fn tree_matches_direct_on_two_bodies_and_clusters() {
    let mut p = sample::two_spheres(21_200, 32.0, 1.0, 5);
    let (rms, _, _, _) = errors(&mut p, Params::default().gravity.theta);
    assert!(rms <= 1e-3, "two spheres: rms {rms:.3e}");
    // Strongly clustered, h over two decades: the softened near field is exercised.
    let mut p = sample::clustered_particles(8000, 11);
    let (rms, _, _, _) = errors(&mut p, Params::default().gravity.theta);
    assert!(rms <= 1e-3, "clustered: rms {rms:.3e}");
}

#[test]
fn error_decreases_with_opening_angle() {
    let mut p = common::n1_polytrope(5000, 32.0, 9);
    let (e_big, ..) = errors(&mut p, 0.8);
    let (e_small, ..) = errors(&mut p, 0.3);
    assert!(e_small < e_big / 3.0, "theta 0.3: {e_small:.3e}, 0.8: {e_big:.3e}");
}
