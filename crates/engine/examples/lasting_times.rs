//! The neighbour pass three ways on the benchmark configuration (`cargo run --release --example
//! lasting_times -- 21200 20 0.2`): a search, a search with a skin, and the lists filtered from
//! that superset with the refit and the check before it (`lasting`); minimum time over repeats.
use protoimpact_engine::lasting::LastingLists;
use protoimpact_engine::neighbours::{self, NeighbourLists};
use protoimpact_engine::tree::{morton_order, Tree};
use protoimpact_engine::{sample, NeighbourCount, Params};
use std::time::Instant;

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
    let skin: f64 = args.get(3).map(|s| s.parse().expect("skin")).unwrap_or(0.2);
    let mut params = Params::default();
    params.sph.count = NeighbourCount::Within2H;
    let cf = params.sph.count.radius_factor();
    let mut p = sample::two_spheres(n, 32.0, 2.0, 1);
    let (order, keys) = morton_order(&p.pos);
    p.permute(&order);
    let tree = Tree::build(&p, &keys, params.tree.leaf_size, params.tree.group_size);
    let budget = neighbours::list_budget(n, 32.0);
    let (mut lists, mut rho, mut ns, mut n2) = (NeighbourLists::default(), vec![0.0; n], vec![0u32; n], vec![0u32; n]);
    // PI_ONLY=filter: only the filter repeats (for a profiler)
    let only_filter = std::env::var("PI_ONLY").is_ok_and(|v| v == "filter");
    let searches = if only_filter { 1 } else { repeats };
    let t_search = min_time(searches, || neighbours::build(&tree, &p, cf, budget, &mut lists, &mut rho, &mut ns, &mut n2).unwrap());
    let plain = lists.total();
    let t_skin = min_time(searches, || {
        neighbours::build_groups(&tree, &p, cf, budget, &mut lists, &mut rho, &mut ns, &mut n2, |_| neighbours::Plan::Search(skin)).unwrap()
    });
    let superset = lists.total();
    let mut lasting = LastingLists::default();
    lasting.search_superset(&tree, &p, cf, skin, budget, 0).unwrap();
    let mut tree = tree;
    let t_filter = min_time(repeats, || {
        lasting.refit(&mut tree, &p, cf, skin, &params.tree, budget, 1).unwrap();
        lasting.keeps(&tree, &p, cf, skin);
        lasting.build(&tree, &p, cf, budget, &mut lists, &mut rho, &mut ns, &mut n2).unwrap()
    });
    println!(
        "N = {n}, skin {skin}: search {:.2} ms ({:.1} listed per particle), search with the skin {:.2} ms ({:.1}), \
         check and filter {:.2} ms ({:?})",
        1e3 * t_search,
        plain as f64 / n as f64,
        1e3 * t_skin,
        superset as f64 / n as f64,
        1e3 * t_filter,
        lasting.counts
    );
}
