//! Minimum time of each evaluation phase over repeats, on the benchmark configuration
//! (`cargo run --release --example phase_times -- 21200 20`): the minimum is robust to a
//! noisy machine, for comparing two builds of one phase.  The neighbour pass is timed three
//! ways: a search, a search with a skin (PI_SKIN, 0.2 unless given), and the lists of lists that
//! last (`lasting`) — refit, check and filter from that superset — as an evaluation between sorts
//! takes them.
use protoimpact_engine::gravity::{tree::tree_gravity, Part, Softening};
use protoimpact_engine::lasting::LastingLists;
use protoimpact_engine::neighbours::{self, NeighbourLists, Plan};
use protoimpact_engine::balsara;
use protoimpact_engine::sph::{self, ForceInputs, ForceScratch};
use protoimpact_engine::tree::{morton_order, Tree};
use protoimpact_engine::{sample, Materials, NeighbourCount, Params, Polytrope};
use std::time::Instant;

/// With PI_ONLY=<phase>, only that phase is repeated (the others run once), so that the
/// process's CPU time (`perf stat -e task-clock`, unaffected by other processes on a busy
/// machine) measures it.
fn repeats_of(phase: &str, repeats: usize) -> usize {
    match std::env::var("PI_ONLY") {
        Ok(only) if only != phase => 1,
        _ => repeats,
    }
}

fn min_time(repeats: usize, mut f: impl FnMut()) -> f64 {
    (0..repeats)
        .map(|_| {
            let t0 = Instant::now();
            f();
            t0.elapsed().as_secs_f64()
        })
        .fold(f64::INFINITY, f64::min)
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let n: usize = args.get(1).map(|s| s.parse().expect("N")).unwrap_or(21_200);
    let repeats: usize = args.get(2).map(|s| s.parse().expect("repeats")).unwrap_or(20);
    let mut params = Params::default();
    params.sph.count = NeighbourCount::Within2H;
    // Shape overrides for tuning: PI_LEAF, PI_GROUP, PI_THETA.
    let env = |k: &str| std::env::var(k).ok().and_then(|v| v.parse::<f64>().ok());
    if let Some(v) = env("PI_LEAF") {
        params.tree.leaf_size = v as usize;
    }
    if let Some(v) = env("PI_GROUP") {
        params.tree.group_size = v as usize;
    }
    if let Some(v) = env("PI_THETA") {
        params.gravity.opening_angle = v;
    }
    let skin = env("PI_SKIN").unwrap_or(0.2);
    let mut p = sample::two_spheres(n, 32.0, 2.0, 1);
    let (order, keys) = morton_order(&p.pos);
    p.permute(&order);
    let tree = Tree::build(&p, &keys, params.tree.leaf_size, params.tree.group_size);
    let eos = Materials::single(Polytrope::new(0.5, 4.0).unwrap());
    let (mut lists, mut rho, mut ns, mut n2) = (NeighbourLists::default(), vec![0.0; n], vec![0u32; n], vec![0u32; n]);
    let t_tree = min_time(repeats_of("tree", repeats), || {
        let (order, keys) = morton_order(&p.pos);
        let mut q = p.clone();
        q.permute(&order);
        std::hint::black_box(Tree::build(&q, &keys, params.tree.leaf_size, params.tree.group_size));
    });
    let t_nb = min_time(repeats_of("neighbours", repeats), || neighbours::build(&tree, &p, 2.0, usize::MAX, &mut lists, &mut rho, &mut ns, &mut n2).unwrap());
    let listed = lists.total();
    let (mut pr, mut c) = (vec![0.0; n], vec![0.0; n]);
    sph::equation_of_state(&eos, &rho, &p.u, &p.material, &mut pr, &mut c);
    let inp = ForceInputs { pos: &p.pos, vel: &p.vel, mass: &p.mass, h: &p.h, rho: &rho, pressure: &pr, sound: &c };
    let (mut acc, mut near, mut mu, mut max_f, mut du, mut scratch) = (vec![[0.0; 3]; n], vec![[0.0; 3]; n], vec![0.0; n], vec![0.0; n], vec![0.0; n], ForceScratch::default());
    let (mut rows, mut switch) = (Vec::new(), vec![0.0; n]);
    let t_hydro = min_time(repeats_of("hydro", repeats), || {
        balsara::fill_rows(&inp, &lists, &params.sph, &mut rows, &mut switch);
        let out = sph::ForceOutputs { acc: &mut acc, acc_near: &mut near, max_mu: &mut mu, max_switch: &mut max_f, du_dt: &mut du };
        sph::forces(&rows, &lists, &params.sph, Some(1.0), false, &mut scratch, out)
    });
    let (mut ag, mut pot) = (vec![[0.0; 3]; n], vec![0.0; n]);
    let t_grav = min_time(repeats_of("gravity", repeats), || {
        tree_gravity(&tree, &p, 1.0, params.gravity.opening_angle, Softening::Smoothing, Part::Far, &mut ag, &mut pot);
    });
    let t_skin = min_time(repeats_of("skin", repeats), || {
        neighbours::build_groups(&tree, &p, 2.0, usize::MAX, &mut lists, &mut rho, &mut ns, &mut n2, |_| Plan::Search(skin)).unwrap()
    });
    let superset = lists.total();
    let mut lasting = LastingLists::default();
    let mut refitted = tree.clone();
    lasting.search_superset(&refitted, &p, 2.0, skin, usize::MAX, 0).unwrap();
    let t_filter = min_time(repeats_of("filter", repeats), || {
        lasting.refit(&mut refitted, &p, 2.0, skin, &params.tree, usize::MAX, 1).unwrap();
        lasting.keeps(&refitted, &p, 2.0, skin);
        lasting.build(&refitted, &p, 2.0, usize::MAX, &mut lists, &mut rho, &mut ns, &mut n2).unwrap()
    });
    println!(
        "N={n} threads={}: tree {:.2} ms, neighbours {:.2} ms, hydro {:.2} ms, gravity {:.2} ms (min of {repeats}); {listed} pairs listed",
        rayon::current_num_threads(),
        1e3 * t_tree,
        1e3 * t_nb,
        1e3 * t_hydro,
        1e3 * t_grav,
    );
    println!(
        "lists that last, skin {skin}: search with the skin {:.2} ms ({superset} entries), refit + check + filter {:.2} ms",
        1e3 * t_skin,
        1e3 * t_filter
    );
}
