//! Neighbour lists that last from one sort to the next (`lasting`) against lists searched every
//! hydro step, on a collision: the same lists, summed in another order, and the far field taken
//! on a refitted tree instead of a new one (other cells, other multipole errors).

mod common;

use protoimpact_engine::{Checkpoint, NeighbourCount, Params, Polytrope, Simulation};

fn run(state: &Checkpoint, list_skin: f64, courant: f64, t_end: f64) -> Simulation {
    let mut params = Params::default();
    params.sph.count = NeighbourCount::Within2H;
    params.tree.list_skin = list_skin;
    params.step.courant = courant;
    let mut sim = Simulation::restore(state.clone(), params, Box::new(Polytrope::new(common::N1_K, 2.0).unwrap())).unwrap();
    sim.advance_to(t_end, |_| true).unwrap();
    sim
}

/// Through the approach and the impact of common::encounter (1.2 time units, the default
/// Courant factor C), lists with a skin of 0.2 h filter most groups' lists instead of searching
/// them, and the run ends where the searched one does to within the integration's own error:
/// positions closer to the searched run's than those of the searched run with steps 10 %
/// shorter, energy within 1e-4 of |E| (the multiple-time-step test's bound).
#[test]
fn lasting_lists_follow_searched_lists() {
    let start = common::encounter();
    let t_end = start.time + 1.2;
    let c = Params::default().step.courant;
    let searched = run(&start, 0.0, c, t_end);
    let finer = run(&start, 0.0, 0.9 * c, t_end);
    let lasting = run(&start, 0.2, c, t_end);
    let counts = lasting.list_counts();
    assert_eq!(searched.list_counts().skin_searches, 0);
    let a = searched.checkpoint().particles;
    let n = a.len();
    let h_mean = a.h.iter().sum::<f64>() / n as f64;
    let rms_from_searched = |b: &Simulation| {
        let b = b.checkpoint().particles;
        ((0..n).map(|i| common::norm(&common::sub(&a.pos[i], &b.pos[i])).powi(2)).sum::<f64>() / n as f64).sqrt() / h_mean
    };
    let (rms, rms_finer) = (rms_from_searched(&lasting), rms_from_searched(&finer));
    let (ea, eb) = (searched.diagnostics().total_energy(), lasting.diagnostics().total_energy());
    println!(
        "{} hydro / {} gravity steps (searched: {} / {}); {} sorts with a search with the skin, groups filtered {} and \
         searched {}; rms position difference {rms:.2e} h (steps 10 % shorter: {rms_finer:.2e} h); energy {:.2e} of |E|",
        lasting.steps - start.steps,
        lasting.far_steps - start.far_steps,
        searched.steps - start.steps,
        searched.far_steps - start.far_steps,
        counts.skin_searches,
        counts.groups_filtered,
        counts.groups_searched,
        (eb - ea).abs() / ea.abs()
    );
    assert!(counts.skin_searches > 0 && counts.groups_filtered > 2 * counts.groups_searched, "{counts:?}");
    assert!(rms < rms_finer, "positions left the searched run's by {rms:.2e} h (10 % shorter steps: {rms_finer:.2e} h)");
    assert!((eb - ea).abs() <= 1e-4 * ea.abs(), "energy {eb} against {ea}");
}
